"""The AUV following the paper's three-waypoint path (Section 4.3, Figs 15-16; sim/auv_follow.py)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import seatandem.sim.auv_follow as auv_follow
from seatandem.control.auv_autopilot import AuvAutopilotParams
from seatandem.errors import ConfigError
from seatandem.sim.auv_follow import DEFAULT_WAYPOINTS, PAPER_DEPTH_M, run_auv_follow
from seatandem.sim.follow import FollowResult
from seatandem.vehicles.auv import AuvParams
from seatandem.vehicles.environment import Current

R_ACCEPT = 3 * 0.457  # Eq 23: R = 3 L_AUV


def _settled(res: FollowResult, after_s: float = 10.0) -> np.ndarray:
    """Samples from `after_s` after the vehicle first came within 5 cm of its depth command."""
    first = np.argmax(np.abs(res.down - res.depth_cmd) < 0.05)
    return res.t >= res.t[first] + after_s


@pytest.mark.parametrize("seed", range(20))
def test_completes_the_three_waypoint_path_from_a_random_pose(seed):
    """Section 4.3: three waypoints, constant depth 1.5 m, constant surge PWM, random initial pose."""
    res = run_auv_follow(seed=seed)
    assert res.reached, f"seed {seed} did not reach the last waypoint in {res.time_s} s"
    last = np.asarray(DEFAULT_WAYPOINTS[-1])
    final = np.array([res.north[-1], res.east[-1], res.down[-1]])
    assert np.linalg.norm(final - last) <= R_ACCEPT + 1e-9  # stopped inside the sphere (Eq 23)
    assert res.time_s < 200.0
    # the pose really was random and from the seed
    n0, e0, d0, psi0 = res.extra["initial_pose"]
    assert abs(n0) <= 5 and abs(e0) <= 5 and 0 <= d0 <= 0.5 and -math.pi <= psi0 < math.pi
    # depth held once reached, turns included, and the RC commands stayed in range
    assert np.all(np.abs(res.down[_settled(res)] - PAPER_DEPTH_M) <= 0.1)
    assert 1100 <= res.extra["rc_min_us"] and res.extra["rc_max_us"] <= 1900


def test_holds_1p5_m_within_0p1_m_in_steady_straight_running():
    res = run_auv_follow(waypoints=[(0.0, 0.0), (60.0, 0.0)], random_initial_pose=False)
    assert res.reached
    assert np.array_equal(res.depth_cmd, np.full(len(res.t), 1.5))
    steady = (res.t >= 20.0) & (res.along <= 58.0)
    assert steady.sum() > 1000
    err = res.down[steady] - PAPER_DEPTH_M
    assert np.max(np.abs(err)) <= 0.1
    assert np.max(np.abs(err)) <= 0.02  # in fact within centimetres (trimmed heave P)
    assert np.max(np.abs(res.cte[steady])) < 0.05  # and on the line


def test_pure_p_heave_without_trim_settles_above_the_set_point():
    """The natural reading of Table 5's heave gain (300 us/m) alone: a slightly positive BlueROV2 settles
    where 300 e us past the T200 dead band lift 1 N per vertical thruster: e = (pwm(1 N) - 1500) / 300."""
    p = AuvParams.bluerov2()
    ap = AuvAutopilotParams.paper(surge_pwm_us=1570, heave_trim_us=0.0)
    res = run_auv_follow(waypoints=[(0.0, 0.0), (60.0, 0.0)], random_initial_pose=False, autopilot=ap)
    e_pred = (p.t200.pwm_for_thrust(0.5 * p.net_buoyancy_n) - 1500.0) / 300.0
    assert 0.1 < e_pred < 0.25
    steady = (res.t >= 40.0) & (res.along <= 58.0)
    offset = PAPER_DEPTH_M - res.down[steady]
    assert np.all(offset > 0.1)  # outside +-0.1 m: why the autopilot carries a heave trim
    assert np.mean(offset) == pytest.approx(e_pred, abs=0.02)


@pytest.mark.parametrize("trim_error_us", [-20.0, 20.0])
def test_depth_hold_tolerates_a_mis_trimmed_heave(trim_error_us):
    """An operator's trim 20 us off (about 40 % of the 53 us needed) moves depth by ~20/300 m only."""
    from seatandem.vehicles.auv import hover_ch3_us

    trim = hover_ch3_us(AuvParams.bluerov2()) - 1500.0 + trim_error_us
    ap = AuvAutopilotParams.paper(surge_pwm_us=1570, heave_trim_us=trim)
    res = run_auv_follow(waypoints=[(0.0, 0.0), (60.0, 0.0)], random_initial_pose=False, autopilot=ap)
    steady = (res.t >= 20.0) & (res.along <= 58.0)
    assert np.max(np.abs(res.down[steady] - PAPER_DEPTH_M)) <= 0.1


def test_steady_speed_and_heading_are_plausible():
    res = run_auv_follow(waypoints=[(0.0, 0.0), (60.0, 0.0)], random_initial_pose=False)
    steady = (res.t >= 20.0) & (res.along <= 58.0)
    assert 0.35 < np.median(res.speed[steady]) < 0.55  # ~0.44 m/s at ch5 = 1570 us
    assert np.max(np.abs(res.yaw[steady])) < 0.02


def test_reaches_with_usbl_noise_and_a_cross_current():
    cur = Current(0.1, 180.0)  # toward the south (the river discharge of Section 4.3), 0.1 m/s
    for seed in range(3):
        res = run_auv_follow(seed=seed, current=cur, usbl_sigma_m=0.3, usbl_period_s=1.0)
        assert res.reached
        assert np.all(np.abs(res.down[_settled(res)] - PAPER_DEPTH_M) <= 0.1)
    # proportional LOS in a cross current leaves a steady offset (PAPER_NOTES "Guidance": Delta tan beta):
    # a current toward the west on a northbound leg pushes the AUV to port, so e (Eq 22, > 0 to
    # starboard) settles negative
    res = run_auv_follow(waypoints=[(0.0, 0.0), (60.0, 0.0)], random_initial_pose=False,
                         current=Current(0.1, 270.0))
    steady = (res.t >= 40.0) & (res.along <= 55.0)
    assert np.all(res.cte[steady] < 0)


def test_seeded_runs_are_reproducible():
    a = run_auv_follow(seed=5, usbl_sigma_m=0.2)
    b = run_auv_follow(seed=5, usbl_sigma_m=0.2)
    c = run_auv_follow(seed=6, usbl_sigma_m=0.2)
    assert np.array_equal(a.north, b.north) and np.array_equal(a.yaw_cmd, b.yaw_cmd)
    assert a.extra["initial_pose"] != c.extra["initial_pose"]


def test_result_is_a_follow_result_with_depth_and_json_metrics():
    res = run_auv_follow(seed=0)
    assert isinstance(res, FollowResult) and res.vehicle == "auv" and res.law == "proportional"
    n = len(res.t)
    for arr in (res.north, res.east, res.down, res.depth_cmd, res.yaw, res.yaw_cmd, res.cte, res.along, res.speed):
        assert arr.shape == (n,) and np.all(np.isfinite(arr))
    assert res.waypoints.shape == (3, 3)
    m = json.loads(json.dumps(res.metrics()))
    assert m["reached"] is True and m["cte_max_m"] >= m["cte_rms_m"] > 0


def test_uses_the_shared_line_of_sight(monkeypatch):
    calls = []

    class Spy(auv_follow.LineOfSight):
        def update(self, position, dt):
            calls.append(tuple(position))
            return super().update(position, dt)

    monkeypatch.setattr(auv_follow, "LineOfSight", Spy)
    res = run_auv_follow(seed=1)
    assert len(calls) == len(res.t)
    assert all(len(c) == 3 for c in calls)  # (north, east, down): the sphere of acceptance, Eq 23


@pytest.mark.parametrize("law,kw", [("alos", {"gamma": 0.005}), ("ilos", {"kappa": 0.5}), ("alos", {}),
                                    ("integral", {}), ("ilos", {})])
def test_other_los_laws_run(law, kw):
    res = run_auv_follow(seed=2, law=law, current=Current(0.1, 180.0), **kw)
    assert res.reached and res.law == law


def test_drift_compensating_laws_remove_the_proportional_offset():
    """PAPER_NOTES "Guidance": proportional LOS keeps e = Delta tan(beta) under a crab angle; ALOS and
    ILOS drive it to zero. Straight 120 m leg north, 0.1 m/s current toward the west."""
    wp = [(0.0, 0.0), (120.0, 0.0)]
    cur = Current(0.1, 270.0)
    out, u_ground = {}, {}
    for law in ("proportional", "alos", "ilos"):
        res = run_auv_follow(waypoints=wp, random_initial_pose=False, current=cur, law=law)
        assert res.reached
        window = (res.along >= 80.0) & (res.along <= 115.0)
        out[law] = np.abs(res.cte[window]).max()
        u_ground[law] = np.median(res.speed[window])
    # crab angle on a straight leg: tan(beta) = V_c / U_ground (U_ground ~ 0.43 m/s): Delta tan(beta) ~ 0.7 m
    assert out["proportional"] == pytest.approx(3.003 * 0.1 / u_ground["proportional"], rel=0.05)
    assert out["alos"] < 0.05 and out["ilos"] < 0.05


def test_bad_arguments():
    with pytest.raises(ConfigError, match="t_max"):
        run_auv_follow(t_max=0.0)
    with pytest.raises(ConfigError, match="usbl_sigma_m"):
        run_auv_follow(usbl_sigma_m=-1.0)
    with pytest.raises(ConfigError, match="waypoints"):
        run_auv_follow(waypoints=[1.0, 2.0])
    with pytest.raises(ConfigError, match="unknown LOS gain"):
        run_auv_follow(gains={"kp": 1.0})
    with pytest.raises(ConfigError, match="repeated"):
        run_auv_follow(waypoints=[(0.0, 0.0), (0.0, 0.0), (10.0, 0.0)])


def test_time_out_is_reported_not_reached():
    res = run_auv_follow(seed=0, t_max=20.0)
    assert not res.reached and res.time_s == pytest.approx(20.0)


@pytest.mark.slow
def test_sweep_200_seeds_with_usbl_noise_and_current():
    """Long sweep: 200 random poses, 0.5 m USBL noise at 1 Hz, 0.15 m/s current toward the south."""
    fails, depth_bad = [], []
    for seed in range(200):
        res = run_auv_follow(seed=seed, current=Current(0.15, 180.0), usbl_sigma_m=0.5)
        if not res.reached:
            fails.append(seed)
        elif np.any(np.abs(res.down[_settled(res)] - PAPER_DEPTH_M) > 0.1):
            depth_bad.append(seed)
    assert fails == [] and depth_bad == [], f"not reached: {fails}; depth outside +-0.1 m: {depth_bad}"
