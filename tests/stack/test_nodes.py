"""stack.nodes: the Fig 13 modules as Nodes with the paper's topic names, the executor, per-vehicle builders."""

from __future__ import annotations

import math

import numpy as np

from seatandem.messages import (Attitude, Depth, HeadingCommand, MissionState, Odometry, Target)
from seatandem.sim.scenario import load_scenario
from seatandem.stack.bus import LocalBus
from seatandem.stack.interfaces import Node
from seatandem.stack.nodes import (AuvControllerNode, BaseNode, VehicleStack, auv_autopilot_params, build_auv_stack,
                                   build_usv_stack)


class _Tick(BaseNode):
    name = "tick"
    inputs = {"/in": int}
    outputs = {"/out": int}
    events = ("/ev",)
    period = 0.2

    def __init__(self):
        self.calls, self.events_seen = [], []

    def step(self, t, inputs):
        self.calls.append((round(t, 6), inputs["/in"]))
        return {"/out": len(self.calls)}

    def on_message(self, t, topic, msg):
        self.events_seen.append(msg)
        return {"/out": -msg}


def test_executor_periods_latest_values_and_events():
    bus = LocalBus("x")
    node = _Tick()
    st = VehicleStack(bus, [node])
    assert isinstance(node, Node)
    outs = []
    bus.subscribe("/out", int, lambda tp, m: outs.append(m))
    for k in range(11):
        t = k * 0.05
        if k == 3:
            bus.publish("/in", 7)
            bus.publish("/ev", 1)
            bus.publish("/ev", 2)  # every event message, not only the latest
        st.spin(t)
    assert [c[0] for c in node.calls] == [0.0, 0.2, 0.4]
    assert node.calls[0][1] is None and node.calls[1][1] == 7  # depth 1, None before the first message
    assert node.events_seen == [1, 2] and -1 in outs and -2 in outs


def test_builders_use_the_paper_topics():
    sc = load_scenario("pyhajarvi")
    auv = build_auv_stack(sc, LocalBus("auv"))
    usv = build_usv_stack(sc, LocalBus("usv"))
    a_out = {tp for n in auv.nodes for tp in n.outputs}
    u_out = {tp for n in usv.nodes for tp in n.outputs}
    assert {"/target", "/path_coverage", "/odometry", "/rc_channel3", "/rc_channel4", "/rc_channel5"} <= a_out
    assert {"/Joy_u", "/Joy_r", "/target_ack"} <= u_out
    a_in = {tp for n in auv.nodes for tp in list(n.inputs) + list(n.events)}
    u_in = {tp for n in usv.nodes for tp in list(n.inputs) + list(n.events)}
    assert {"/usv_gps", "/usv_heading", "/usbl_fix", "/target_ack", "/sonar_beam"} <= a_in
    assert {"/target", "/usv_gps", "/usv_heading", "/lidar_scan"} <= u_in
    assert [n.name for n in auv.nodes] == ["navigation", "target_detection", "path", "mission", "guidance", "controller"]
    for n in auv.nodes + usv.nodes:
        assert isinstance(n, Node)


def test_auv_controller_stops_unless_in_coverage():
    sc = load_scenario("pyhajarvi")
    node = AuvControllerNode(auv_autopilot_params(sc))
    ins = {"/auv/heading_cmd": HeadingCommand(0.0, "auv", 1.0, math.nan, 1.5), "/attitude": Attitude(0, "auv", 0, 0, 0.0),
           "/depth": Depth(0.0, "auv", 1.5), "/auv/mission_state": MissionState(0, "auv", "auv", "TARGET_FOUND")}
    out = node.step(0.0, ins)
    rc = out["/rc_channel3"]
    assert (rc.ch3_pwm_us, rc.ch4_pwm_us, rc.ch5_pwm_us) == (1500, 1500, 1500)  # Section 3.2.3: STOP = neutral
    ins["/auv/mission_state"] = MissionState(0.1, "auv", "auv", "COVERAGE")
    rc = node.step(0.1, ins)["/rc_channel5"]
    assert rc.ch5_pwm_us == sc.auv.surge_pwm_us and rc.ch4_pwm_us > 1500  # heading 1 rad to starboard: yaw right
    assert out["/rc_channel3"] is out["/rc_channel4"] is out["/rc_channel5"]


def test_usv_stack_acknowledges_and_plans_on_target():
    sc = load_scenario("pyhajarvi")
    bus = LocalBus("usv")
    st = build_usv_stack(sc, bus)
    got = {}
    for tp in ("/target_ack", "/usv/path", "/usv/mission_state"):
        bus.subscribe(tp, None, lambda t, m, tp=tp: got.setdefault(tp, []).append(m))
    bus.publish("/usv/odometry", Odometry(0.0, "ned", 14.0, 2.0, yaw=0.5, u=0.0))
    st.spin(0.0)
    bus.publish("/target", Target(0.05, "ned", 38.0, 19.0, target_id=4))
    st.spin(0.1)
    assert got["/target_ack"][0].target_id == 4 and got["/target_ack"][0].target_stamp == 0.05
    w = got["/usv/path"][0].waypoints
    assert np.allclose(w[0], (14.0, 2.0))
    legs = np.hypot(*np.diff(w, axis=0).T)
    assert legs.max() <= 10.0 + 1e-9 and legs.min() > sc.usv.acceptance_radius_m  # Section 3.2.3 spacing
    end = w[-1]
    assert math.hypot(end[0] - 38.0, end[1] - 19.0) == pytest_approx(sc.usv.standoff_m)
    assert got["/usv/mission_state"][-1].state == "TRANSIT"


def pytest_approx(v):
    import pytest

    return pytest.approx(v, abs=1e-6)


def test_usv_navigation_without_doppler_speed_differences_positions():
    # a NavSatFix (ROS 2, the distributed run) has no speed or course: the node differences the
    # GNSS positions (low-passed) for the body velocities, and the GPS-compass heading for r
    import math
    from types import SimpleNamespace

    from seatandem.geodesy import LocalNed
    from seatandem.messages import GnssFix, Heading
    from seatandem.stack.nodes import UsvNavigationNode

    origin = LocalNed(61.49, 23.74)
    node = UsvNavigationNode(origin)
    latest = {}
    node._stack = SimpleNamespace(latest=latest)
    out = None
    for k in range(50):  # 1 m/s toward the east, heading east turning at 0.01 rad/s, 10 Hz
        t = 0.1 * k
        lat, lon, _ = origin.to_wgs84(0.0, 1.0 * t, 0.0)
        latest["/usv_heading"] = Heading(t, "usv/gnss", math.pi / 2 + 0.01 * t, True)
        out = node.on_message(t, "/usv_gps", GnssFix(t, "usv/gnss", lat, lon, 0.0, fix_quality=4))
    odo = out["/usv/odometry"]
    assert abs(odo.u - math.cos(0.01 * 4.9)) < 0.01 and abs(odo.v + math.sin(0.01 * 4.9)) < 0.01
    assert abs(odo.r - 0.01) < 1e-6
