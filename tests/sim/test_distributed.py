"""The mission as three processes over Zenoh on loopback (`seatandem.sim.distributed`).

Every process is started and stopped by the test (`DistributedRun` is a context manager that
terminates, then kills, whatever it started); all endpoints are 127.0.0.1 on free ports, with
mutual TLS from a throw-away fleet CA and the fleet ACL.

Sizing for the default suite: the default scenario (pyhajarvi) with its end-of-run hold
shortened to 5 s (``time.hold_s``; the outcome is decided at arrival, the hold only delays the
end) and the world at 3x real time. `test_default_scenario_unmodified` (slow) runs the
scenario as shipped at 1x, as `seatandem run --distributed` does.
"""

from __future__ import annotations

import json
import math
import time

import pytest

pytest.importorskip("zenoh")

from seatandem import messages as m  # noqa: E402
from seatandem.sim.distributed import (AUV, GCS, USV, WORLD, DistributedRun, fleet_routes,  # noqa: E402
                                       run_distributed, session_settings, world_side_routes)
from seatandem.sim.runner import SUMMARY_KEYS, run_mission  # noqa: E402
from seatandem.sim.scenario import load_scenario  # noqa: E402
from seatandem.stack.zenoh_bus import ZenohBus  # noqa: E402
from seatandem.stack.zenoh_config import endpoint, free_port  # noqa: E402

SPEED = 3.0


def short_scenario():
    sc = load_scenario("pyhajarvi")
    return sc.model_copy(update={"time": sc.time.model_copy(update={"hold_s": 5.0})})


@pytest.fixture(scope="module")
def in_process():
    return run_mission(short_scenario(), 0, record=True).summary


def test_routes_only_exchange_topics_between_vehicles():
    between = {(r.source, r.topic) for r in fleet_routes()
               if {r.source} | set(r.sinks) <= {USV, AUV} or (r.source in (USV, AUV) and
                                                          ({USV, AUV} - {r.source}) & set(r.sinks))}
    assert between == {(AUV, "/target"), (USV, "/target_ack"), (USV, "/usv_gps"), (USV, "/usv_heading"),
                       (USV, "/usbl_fix"), (AUV, "/auv/mission_state")}
    assert {r.topic for r in world_side_routes(USV) if r.source == WORLD} == \
        {"/lidar_scan", "/usv_gps", "/usv_heading", "/usbl_fix", "/manual_joy", "/command", "/clock"}


def test_run_distributed_reaches_the_target_as_in_process(in_process, tmp_path):
    t0 = time.monotonic()
    s = run_distributed(short_scenario(), 0, tmp_path / "out", speed=SPEED, timeout_s=240)
    assert time.monotonic() - t0 < 240
    for f in ("summary.json", "report.html", "mission.csv", "mission.mcap"):
        assert (tmp_path / "out" / f).is_file(), f
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["outcome"] == s["outcome"]
    assert set(SUMMARY_KEYS) <= set(s)
    assert in_process["outcome"] == "target_reached"
    assert s["outcome"] == in_process["outcome"]
    assert s["target_detected"] and s["target_error_m"] < 1.0
    assert s["usv_final_state"] == "DP_STANDOFF"
    # the USV's speed control works across processes too (a NavSatFix carries no Doppler velocity:
    # the navigation node differences positions), so it stops at its stand-off as in process
    print("USV final distance: distributed", s["usv_final_distance_m"], "in process", in_process["usv_final_distance_m"])
    assert s["usv_final_distance_m"] <= in_process["usv_final_distance_m"] + 2.0
    assert s["distributed"] and s["reports_received"] == ["auv", "usv"]
    assert s["messages_malformed"] == 0


def observer(run: DistributedRun):
    """A ground-station session (CN gcs) watching the run: /clock and both mission states."""
    port = free_port()
    settings = session_settings(GCS, [endpoint(port, tls=True)], list(run.endpoints.values()), run.tls_dir,
                                lease_s=run.lease_s)
    seen = {"t": math.nan, "usv": None, "auv": None, "target": 0, "ack": 0}
    bus = ZenohBus(GCS, fleet_routes(), settings=settings)
    bus.subscribe("/clock", m.MissionState, lambda t, x: seen.__setitem__("t", x.stamp))
    bus.subscribe("/usv/mission_state", m.MissionState, lambda t, x: seen.__setitem__("usv", x.state))
    bus.subscribe("/auv/mission_state", m.MissionState, lambda t, x: seen.__setitem__("auv", x.state))
    bus.subscribe("/target", m.Target, lambda t, x: seen.__setitem__("target", seen["target"] + 1))
    bus.subscribe("/target_ack", m.TargetAck, lambda t, x: seen.__setitem__("ack", seen["ack"] + 1))
    return bus, seen


def wait_for(bus, pred, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        bus.poll(timeout=0.05)
        if pred():
            return True
    return False


def test_killed_usv_restarts_rejoins_and_the_mission_completes(tmp_path):
    """The USV process is killed during the search and restarted after the AUV found the target:
    the AUV repeats the unacknowledged /target, the new USV process acknowledges it and drives there."""
    sc = short_scenario()
    with DistributedRun(sc, 0, tmp_path / "out", speed=SPEED, lease_s=2.0, figures=False) as run:
        run.start_all()
        bus, seen = observer(run)
        try:
            assert wait_for(bus, lambda: seen["t"] > 20.0, 90), run.log(WORLD)[-2000:]
            run.kill(USV)
            assert wait_for(bus, lambda: USV not in bus.peers, 15)
            assert wait_for(bus, lambda: seen["auv"] == "TARGET_FOUND", 150), run.log(WORLD)[-2000:]
            t_found = seen["t"]
            assert wait_for(bus, lambda: seen["t"] > t_found + 5.0, 30)  # at least two sends unanswered
            assert seen["ack"] == 0 and seen["target"] >= 2
            run.start(USV)
            assert wait_for(bus, lambda: seen["ack"] > 0, 60), run.log(USV)[-2000:]
            rc = run.wait_world(180)
            assert rc == 0, run.log(WORLD)[-3000:]
        finally:
            bus.close()
        run.stop()
        s = json.loads((tmp_path / "out" / "summary.json").read_text())
        auv_log = run.log(AUV)
    assert s["outcome"] == "target_reached"
    assert '"event": "peer_lost", "peer": "usv"' in auv_log  # the AUV reported the lost USV
    assert s["target_acked"]
    assert seen["target"] >= 3  # the unacknowledged /target was repeated (seen by the ground station)


@pytest.mark.slow
def test_default_scenario_unmodified(tmp_path):
    sc = load_scenario("pyhajarvi")
    ref = run_mission(sc, 0, record=False).summary
    s = run_distributed(sc, 0, tmp_path / "out")
    assert s["outcome"] == ref["outcome"] == "target_reached"


def test_vehicle_and_world_commands_user_errors():
    import subprocess
    import sys

    for args in (["vehicle", "usv", "--connect", "tcp/127.0.0.1:notaport"],
                 ["vehicle", "auv"],  # no endpoint at all
                 ["world", "--listen", "tls/127.0.0.1:1", "--tls-dir", "/nonexistent"],
                 ["world", "--listen", "tcp/127.0.0.1:1", "--speed", "0"],
                 ["vehicle", "usv", "--scenario", "no-such-scenario", "--listen", "tcp/127.0.0.1:1"]):
        p = subprocess.run([sys.executable, "-m", "seatandem", *args], capture_output=True, text=True, timeout=60)
        assert p.returncode == 2, (args, p.stderr)
        assert p.stderr.strip().count("\n") == 0 and p.stderr.startswith("seatandem: error:"), p.stderr
    for cmd in (["vehicle", "--help"], ["world", "--help"]):
        p = subprocess.run([sys.executable, "-m", "seatandem", *cmd], capture_output=True, text=True, timeout=60)
        assert p.returncode == 0 and "--connect" in p.stdout and "--json" in p.stdout
