"""sim.runner: the co-operative mission end to end (paper Sections 3.2.3, 4.2-4.3, Fig 9).

Sized for the default suite (each mission is 100-170 s of simulated time with every sensor at its
native rate); the sweep of every built-in scenario over seeds 0-19 is tests/sim/test_scenario_sweep.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.sim.runner import SUMMARY_KEYS, MissionRunner, run_mission
from seatandem.sim.scenario import builtin_names, load_scenario


def _with(name, **top):
    sc = load_scenario(name)
    return sc.with_(**top) if top else sc


def test_same_seed_same_run_other_seed_other_run():
    sc = load_scenario("pyhajarvi")

    def go(seed):
        r = MissionRunner(sc, seed)
        while r.t < 12.0:
            r.step()
        return np.column_stack([r._rec[k] for k in ("usv_n", "usv_e", "auv_n", "auv_e", "auv_est_n")])

    a, b, c = go(5), go(5), go(6)
    assert np.array_equal(a, b, equal_nan=True)
    assert not np.allclose(a, c, equal_nan=True)


def test_every_sensor_runs_at_its_native_rate():
    sc = load_scenario("pyhajarvi")
    r = MissionRunner(sc, 0)
    while r.t < 10.0 - 1e-9:
        r.step()
    ub, ab = r.usv_bus.counts, r.auv_bus.counts
    assert ub["/lidar_scan"] == pytest.approx(50 * 10, abs=2)  # MRS1000: 50 telegrams/s
    assert ab["/sonar_beam"] == pytest.approx(10 / r.sonar.params.ping_period_s, abs=2)  # one beam per ping
    assert ub["/usv_gps"] == pytest.approx(100, abs=2) and ab["/depth"] == pytest.approx(100, abs=2)
    assert 8 <= ub["/usbl_fix"] <= 11  # ~1 Hz
    # only exchange topics cross the link
    assert "/lidar_scan" not in ab and "/sonar_beam" not in ub and "/usbl_fix" in ab


def test_30_percent_loss_still_reaches_the_target():
    lk = load_scenario("pyhajarvi").link.model_dump()
    lk["loss"] = 0.3
    sc = _with("pyhajarvi", link=lk)
    s = run_mission(sc, 3, record=True).summary
    assert s["outcome"] == "target_reached", s
    assert s["messages_lost"] > 0.2 * s["messages_sent_link"]
    assert s["target_acked"] or s["target_sends"] >= 1
    assert s["target_error_m"] <= 1.0


def test_no_target_finishes_the_path_and_reports_none():
    res = run_mission(load_scenario("no-target"), 0)
    s = res.summary
    assert s["outcome"] == "no_target" and not s["target_detected"] and s["target_estimated_ned"] is None
    assert s["auv_final_state"] == "NO_TARGET" and s["usv_final_state"] == "DP_WAIT"
    # the AUV got to the end of its coverage path (Section 3.2.3 stop criterion) before stopping
    cov = load_scenario("no-target").auv.coverage.waypoints
    ser = res.series
    i = int(np.argmax(ser["auv_state"] == 3))
    assert math.hypot(ser["auv_n"][i] - cov[-1][0], ser["auv_e"][i] - cov[-1][1]) < 2.5
    assert set(SUMMARY_KEYS) <= set(s)


def test_harbour_obstacles_avoided():
    s = run_mission(load_scenario("harbour-obstacles"), 0).summary
    assert s["outcome"] == "target_reached", s
    assert s["min_obstacle_clearance_m"] > 0.5


def test_abort_puts_both_vehicles_in_safe_states():
    sc = _with("pyhajarvi", events=[{"t_s": 20.0, "command": "abort", "vehicle": "all"}],
               time={"dt_s": 0.05, "max_duration_s": 60.0, "hold_s": 5.0})
    r = MissionRunner(sc, 0)
    res = r.run()
    assert res.summary["outcome"] == "aborted" and res.summary["sim_time_s"] < 30
    assert r.auv_bus.latest["/rc_channel5"].ch5_pwm_us == 1500  # thrusters neutral
    assert r.usv_mission.dp_setpoint is not None and r.usv_mission.state.value == "ABORTED"


def test_manual_control_wins():
    sc = _with("pyhajarvi", events=[{"t_s": 5.0, "manual": {"duration_s": 5.0, "joy_u": 600.0, "joy_r": 100.0}}],
               time={"dt_s": 0.05, "max_duration_s": 15.0, "hold_s": 5.0})
    r = MissionRunner(sc, 0)
    states, joys = [], []
    while not r.done:
        r.step()
        if 6.0 < r.t < 9.5:
            states.append(r.usv_mission.state.value)
            joys.append(r.usv_bus.latest["/Joy_u"].joy_u)
    assert set(states) == {"MANUAL"} and set(joys) == {600.0}
    assert r.usv_mission.state.value == "DP_WAIT"


@pytest.mark.parametrize("name", ["strong-current", "lawnmower"])
def test_other_builtins_seed_0(name):
    if name not in builtin_names():
        pytest.skip("not built in")
    sc = load_scenario(name)
    s = run_mission(sc, 0).summary
    assert s["outcome"] == sc.expect.outcome, s
