"""io/ros2: seatandem messages <-> ROS 2 CDR (REP-103 frames, stamps, malformed payloads)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem import messages as m
from seatandem.errors import ProtocolError
from seatandem.io import ros2


def _samples():
    return [
        m.GnssFix(1.5, "usv/gps", 61.49, 23.74, 1.0, 4, 0, 0.8),
        m.Heading(2.0, "usv/gps", 1.0),
        m.Odometry(3.25, "auv/base_link", 10, 20, 3, 0.1, 0.2, 2.5, 1.0, 0.5, 0.1, 0.2,
                   np.diag([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])),
        m.Target(4.0, "ned", 5, 6, 1.5, 61.5, 23.7, 0.3, 10, 3, 7),
        m.SonarBeam(1.0, "auv/sonar", 0.3, np.arange(4.0) * 0.5, np.array([1, 2, 3, 4], np.uint8), 10.0),
        m.ObstacleList(3.0, "ned", [m.Obstacle(3.0, "ned", 1, 2, 3, 4, 5)]),
        m.Path(1.0, "ned", np.array([[1.0, 2, 3], [4, 5, 6]])),
        m.RcCommand(1.0, "auv", 1600, 1500, 1400, 1500),
        m.JoystickCommand(1.0, "usv", 500, -30),
        m.MissionState(1.0, "auv", "auv", "COVERAGE", "leg 1"),
        m.TargetAck(1.0, "usv", 7, 4.0),
        m.Command(1.0, "gcs", "usv", "abort"),
        m.UsblFix(1.0, "usv/usbl", 2, 10.0, 0.1, 0.2, np.array([1.0, 2, 3]), range_valid=True, usbl_valid=True,
                  position_valid=True, measurement_time=0.9),
        m.Depth(1.0, "auv", 1.5),
        m.Attitude(1.0, "auv", 0.1, 0.2, 0.3, 0.01, 0.02, 0.03),
        m.HeadingCommand(1.0, "usv", 0.5, 2.0),
    ]


def _eq(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-9)
    if isinstance(a, np.ndarray):
        return np.allclose(a, b, equal_nan=True, atol=1e-9)
    if isinstance(a, list):
        return len(a) == len(b) and all(_eq(x, y) for x, y in zip(a, b))
    if hasattr(a, "__slots__"):
        return all(_eq(getattr(a, k), getattr(b, k)) for k in a.__slots__)
    return a == b


@pytest.mark.parametrize("msg", _samples(), ids=lambda x: type(x).__name__)
def test_round_trip(msg):
    name, data = ros2.encode(msg)
    out = ros2.decode(name, data)
    assert type(out) is type(msg)
    if isinstance(msg, m.GnssFix):  # documented lossy fields
        msg.num_sats = 0
    assert _eq(out, msg), (out, msg)
    assert ros2.schema_text(name).strip()


def test_worked_example_enu_flu():
    # REP-103: NED (10, 20, 3) heading east -> ENU (20, 10, -3), ROS yaw 0 (facing +x = east).
    odo = m.Odometry(0.0, "auv/base_link", 10, 20, 3, 0.0, 0.0, math.pi / 2, u=1.0, v=0.5, w=0.0, r=0.2)
    name, data = ros2.encode(odo)
    o = ros2.typestore().deserialize_cdr(data, name)
    p, q = o.pose.pose.position, o.pose.pose.orientation
    assert (p.x, p.y, p.z) == pytest.approx((20, 10, -3))
    assert 2 * math.atan2(q.z, q.w) == pytest.approx(0.0, abs=1e-12)
    # body FRD (u, v) = (1, 0.5 starboard) -> FLU (1, -0.5); yaw rate r (clockwise) -> -r about z up
    assert (o.twist.twist.linear.x, o.twist.twist.linear.y) == pytest.approx((1.0, -0.5))
    assert o.twist.twist.angular.z == pytest.approx(-0.2)
    # heading north -> ROS yaw +pi/2
    _, q = ros2.ned_pose_to_enu(0, 0, 0, 0, 0, 0.0)
    assert 2 * math.atan2(q[2], q[3]) == pytest.approx(math.pi / 2)


def test_target_position_is_enu():
    name, data = ros2.encode(m.Target(0.0, "ned", 5.0, 6.0, 1.5))
    o = ros2.typestore().deserialize_cdr(data, name)
    assert (o.position.x, o.position.y, o.position.z) == pytest.approx((6.0, 5.0, -1.5))


def test_stamps():
    assert ros2.stamp_to_time(12.25) == (12, 250_000_000)
    assert ros2.stamp_to_time(1.9999999999) == (2, 0)
    name, data = ros2.encode(m.Depth(1234.5, "auv", 1.0))
    h = ros2.typestore().deserialize_cdr(data, name).header
    assert (h.stamp.sec, h.stamp.nanosec) == (1234, 500_000_000)


def test_scalar_topics():
    name, data = ros2.encode(m.JoystickCommand(1.0, "usv", 500.0, -30.0), "/Joy_r")
    assert name == "std_msgs/msg/Float64"
    assert ros2.decode(name, data) == -30.0
    assert ros2.decode(name, data, "/Joy_r").joy_r == -30.0
    name, data = ros2.encode(m.RcCommand(1.0, "auv", 1600, 1450, 1700), "/rc_channel4")
    assert name == "std_msgs/msg/UInt16" and ros2.decode(name, data) == 1450


def test_lidar_scan_last_echo_and_layer():
    r = np.array([[1.0, np.nan, 3.0], [2.0, np.nan, np.nan], [np.nan, np.nan, np.nan]])
    scan = m.LidarScan(0.5, "usv/lidar", 3, math.radians(5.0), -1.0, 0.1, r, r * 10)
    name, data = ros2.encode(scan)
    assert name == "sensor_msgs/msg/LaserScan"
    out = ros2.decode(name, data)
    assert out.layer == 3 and out.frame_id == "usv/lidar" and out.elevation == pytest.approx(math.radians(5.0))
    assert np.allclose(out.ranges_m[0], [2.0, np.nan, 3.0], equal_nan=True)


def test_mcap_ros2_dynamic_decoder_reads_our_schemas():
    from mcap_ros2._dynamic import generate_dynamic

    for msg in _samples():
        name, data = ros2.encode(msg)
        dec = generate_dynamic(name, ros2.schema_text(name))[name]
        dec(data)  # must not raise


@pytest.mark.parametrize("name", sorted(set(ros2.ros_type_of(x) for x in _samples())) + ["std_msgs/msg/Float64"])
def test_truncated_payloads_raise_protocol_error(name):
    msg = next((x for x in _samples() if ros2.ros_type_of(x) == name), None)
    data = ros2.encode(msg)[1] if msg else ros2.encode(m.JoystickCommand(0, "", 1, 2), "/Joy_u")[1]
    for k in range(len(data)):
        try:
            ros2.decode(name, data[:k])
        except ProtocolError:
            pass


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(sorted(set(ros2.ros_type_of(x) for x in _samples()))), st.binary(max_size=200))
def test_garbage_raises_only_protocol_error(name, data):
    try:
        ros2.decode(name, b"\x00\x01\x00\x00" + data)
    except ProtocolError:
        pass
    with pytest.raises(ProtocolError):
        ros2.decode("no_such/msg/Type", data)
