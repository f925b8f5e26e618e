"""seatandem messages <-> ROS 2 CDR bytes (the MCAP log, the network transport, ros2 bag).

Every `seatandem.messages` dataclass has one ROS 2 type (`ros_type_of`): a standard one where
it exists (sensor_msgs, nav_msgs, geometry_msgs, std_msgs) and a ``seatandem_msgs/msg/...``
definition otherwise (`CUSTOM_MSGS`, .msg text registered in a rosbags typestore for ROS 2
Humble). The paper's scalar topics (/Joy_u, /Joy_r, /rc_channel3..5) carry one number each in
ROS, so `encode(msg, topic)` with such a topic gives a std_msgs scalar (`SCALAR_TOPICS`).

API:
- ``encode(msg, topic=None) -> (ros_type_name, bytes)``
- ``decode(ros_type_name, data, topic=None) -> message`` (a seatandem dataclass; for a
  std_msgs scalar without a known topic, the plain number). Any malformed payload raises
  `ProtocolError` and nothing else.
- ``schema_text(ros_type_name) -> str``: the concatenated definition (dependencies after a
  ``===`` line each, ``MSG: pkg/Type`` headers) that MCAP's ``ros2msg`` schema encoding needs.

Frames (REP-103 vs seatandem): ROS geometry is ENU (x east, y north, z up) for the world and
FLU (x forward, y left, z up) for bodies; seatandem is NED / FRD. Standard geometry types are
converted in ONE place, the `_ned_*` / `_enu_*` helpers below built on `frames.enu_to_ned`
and `frames.flu_to_frd`. Custom ``seatandem_msgs`` types keep seatandem's own NED/FRD fields
(their .msg comments say so). Worked example (tested): a vehicle at north 10, east 20,
depth 3 heading east (yaw pi/2) is ENU position (20, 10, -3) with ROS yaw 0 (facing +x = east).

Stamps are ``builtin_interfaces/Time`` (sec, nanosec) from the float seconds of the dataclass.

Lossy fields (documented, tested): GnssFix.speed_mps/course/num_sats are not in NavSatFix
(``hdop`` rides in the covariance diagonal as hdop^2, fix_quality maps to NavSatStatus and
back to 1 GPS / 2 DGPS (SBAS) / 4 RTK (GBAS)); Heading.valid=False is a NaN quaternion; a
LidarScan goes to sensor_msgs/LaserScan with one echo (the last, as the perception uses) and
its layer in the frame id (``usv/lidar/layer2``), the elevation from the MRS1000 layer table.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np

from .. import frames
from .. import messages as m
from ..errors import ProtocolError

__all__ = ["encode", "decode", "schema_text", "ros_type_of", "typestore", "CUSTOM_MSGS", "SCALAR_TOPICS",
           "stamp_to_time", "time_to_stamp", "ned_pose_to_enu", "enu_pose_to_ned", "MRS1000_LAYERS_DEG"]

PKG = "seatandem_msgs/msg/"

#: .msg text of the seatandem_msgs types (ROS 2 IDL-compatible .msg syntax).
CUSTOM_MSGS: dict[str, str] = {
    PKG + "SonarBeam": """\
# One ping of a mechanical scanning sonar (Tritech Micron mtHeadData).
# bearing [rad] clockwise from the head's forward axis (head frame FRD, header.frame_id).
std_msgs/Header header
float64 bearing
float64[] ranges
uint8[] intensities
float64 range_max
""",
    PKG + "UsblFix": """\
# A SeaTrac ACOFIX_T fix of a remote beacon, USBL head frame FRD (x fwd, y stbd, z down).
# azimuth [rad] clockwise from x, elevation [rad] positive DOWN, position [m] in the head frame.
std_msgs/Header header
int32 beacon_id
float64 range
float64 azimuth
float64 elevation
float64[3] position
float64 fit_error
float64 rssi
bool range_valid
bool usbl_valid
bool position_valid
bool position_enhanced
float64 measurement_time
float64 remote_depth
""",
    PKG + "Depth": """\
# Depth below the surface [m], positive down.
std_msgs/Header header
float64 depth
""",
    PKG + "Target": """\
# A detected target. position: ENU [m] (REP-103) in header.frame_id; latitude/longitude WGS84 [deg].
std_msgs/Header header
geometry_msgs/Point position
float64 latitude
float64 longitude
float64 extent
uint32 hits
uint32 confirmations
int32 target_id
""",
    PKG + "Obstacle": """\
# An axis-aligned obstacle box in the mission's NED frame [m]: centre and half extents.
float64 north
float64 east
float64 half_north
float64 half_east
int32 obstacle_id
""",
    PKG + "ObstacleList": """\
std_msgs/Header header
seatandem_msgs/Obstacle[] obstacles
""",
    PKG + "HeadingCommand": """\
# Desired heading [rad, true, NED] and surge speed [m/s] (NaN: none), depth [m] (NaN: none).
std_msgs/Header header
float64 heading
float64 speed
float64 depth
""",
    PKG + "JoystickCommand": """\
# The USV three-axis joystick: joy_u surge 0..1000, joy_r yaw -1000..1000 (positive: starboard).
std_msgs/Header header
float64 joy_u
float64 joy_r
""",
    PKG + "RcCommand": """\
# ArduSub RC channel PWM [us]: ch3 throttle (heave), ch4 yaw, ch5 forward, ch6 lateral.
std_msgs/Header header
uint16 ch3
uint16 ch4
uint16 ch5
uint16 ch6
""",
    PKG + "MissionState": """\
# A vehicle's mission state (paper Fig 9).
std_msgs/Header header
string vehicle
string state
string detail
""",
    PKG + "TargetAck": """\
# The USV's acknowledgement of a /target: the target's id and stamp.
std_msgs/Header header
int32 target_id
builtin_interfaces/Time target_stamp
""",
    PKG + "GuidanceStatus": """\
# LOS guidance state (paper Eqs 19-24): e [m] positive to starboard, angles [rad, true, NED].
std_msgs/Header header
builtin_interfaces/Time path_stamp
int32 leg
float64 cross_track_error
float64 along_track
float64 path_angle
float64 heading_cmd
bool finished
""",
    PKG + "Command": """\
# A ground-station command to a vehicle: abort, hold, resume (or manual, auto).
std_msgs/Header header
string vehicle
string command
""",
}

#: The paper's scalar topics: topic -> (ROS type, message class, field).
SCALAR_TOPICS: dict[str, tuple[str, type, str]] = {
    "/Joy_u": ("std_msgs/msg/Float64", m.JoystickCommand, "joy_u"),
    "/Joy_r": ("std_msgs/msg/Float64", m.JoystickCommand, "joy_r"),
    "/rc_channel3": ("std_msgs/msg/UInt16", m.RcCommand, "ch3_pwm_us"),
    "/rc_channel4": ("std_msgs/msg/UInt16", m.RcCommand, "ch4_pwm_us"),
    "/rc_channel5": ("std_msgs/msg/UInt16", m.RcCommand, "ch5_pwm_us"),
}

MRS1000_LAYERS_DEG = (-2.5, 0.0, 2.5, 5.0)

_TYPE_OF: dict[type, str] = {
    m.GnssFix: "sensor_msgs/msg/NavSatFix",
    m.Heading: "geometry_msgs/msg/QuaternionStamped",
    m.Attitude: "sensor_msgs/msg/Imu",
    m.Depth: PKG + "Depth",
    m.UsblFix: PKG + "UsblFix",
    m.SonarBeam: PKG + "SonarBeam",
    m.LidarScan: "sensor_msgs/msg/LaserScan",
    m.Target: PKG + "Target",
    m.ObstacleList: PKG + "ObstacleList",
    m.Odometry: "nav_msgs/msg/Odometry",
    m.Path: "nav_msgs/msg/Path",
    m.HeadingCommand: PKG + "HeadingCommand",
    m.JoystickCommand: PKG + "JoystickCommand",
    m.RcCommand: PKG + "RcCommand",
    m.MissionState: PKG + "MissionState",
    m.TargetAck: PKG + "TargetAck",
    m.Command: PKG + "Command",
}


@lru_cache(maxsize=1)
def typestore():
    """The rosbags typestore: ROS 2 Humble plus the seatandem_msgs definitions."""
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    ts = get_typestore(Stores.ROS2_HUMBLE)
    types: dict = {}
    for name, text in CUSTOM_MSGS.items():
        types.update(get_types_from_msg(text, name))
    ts.register(types)
    return ts


def _stack_types() -> None:
    """Stack-internal message types (stack.nodes.GuidanceStatus), registered on first use."""
    from ..stack.nodes import GuidanceStatus

    _TYPE_OF[GuidanceStatus] = PKG + "GuidanceStatus"


def ros_type_of(msg: Any, topic: str | None = None) -> str:
    """The ROS 2 type name a message is encoded as (on `topic`, if it is a scalar topic)."""
    if topic in SCALAR_TOPICS and isinstance(msg, SCALAR_TOPICS[topic][1]):
        return SCALAR_TOPICS[topic][0]
    name = _TYPE_OF.get(type(msg))
    if name is None and type(msg).__name__ == "GuidanceStatus":
        _stack_types()
        name = _TYPE_OF.get(type(msg))
    if name is None:
        raise TypeError(f"no ROS 2 type for {type(msg).__name__}")
    return name


@lru_cache(maxsize=None)
def schema_text(ros_type_name: str) -> str:
    """The ros2msg schema text (the type and all its dependencies) for MCAP."""
    ts = typestore()
    if ros_type_name not in ts.types:
        raise KeyError(f"unknown ROS 2 type {ros_type_name!r}")
    text, _ = ts.generate_msgdef(ros_type_name, ros_version=2)
    return text


# --------------------------------------------------------------------------- stamps
def stamp_to_time(stamp: float) -> tuple[int, int]:
    """Float seconds -> (sec, nanosec) of builtin_interfaces/Time (nanosec in 0..999999999)."""
    if not math.isfinite(stamp):
        return 0, 0
    ns = int(round(stamp * 1e9))
    sec, nsec = divmod(ns, 1_000_000_000)
    return int(sec), int(nsec)


def time_to_stamp(sec: int, nanosec: int) -> float:
    return sec + nanosec * 1e-9


# --------------------------------------------------------------------------- frames (the ONE place)
def _quat_from_matrix(r: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method)."""
    t = np.trace(r)
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        w, x, y, z = 0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s
    elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
        s = math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
        w, x, y, z = (r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s
    elif r[1, 1] > r[2, 2]:
        s = math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
        w, x, y, z = (r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s
    else:
        s = math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
        w, x, y, z = (r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s
    return float(x), float(y), float(z), float(w)


def _matrix_from_quat(x: float, y: float, z: float, w: float) -> np.ndarray:
    n = math.sqrt(x * x + y * y + z * z + w * w)
    if not (n > 0 and math.isfinite(n)):
        raise ProtocolError("quaternion has zero or non-finite norm")
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


# Columns of the identity through the named converters: A_ENU<-NED and A_FLU<-FRD (both symmetric,
# their own inverses), so R_enu_flu = A_en R_ned_frd A_fd.
_A_EN = frames.ned_to_enu(np.eye(3)).T
_A_FD = frames.frd_to_flu(np.eye(3)).T


def ned_pose_to_enu(north: float, east: float, down: float, roll: float, pitch: float,
                    yaw: float) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """NED position + zyx Euler (FRD body) -> ENU position + FLU-body quaternion (x, y, z, w)."""
    pos = frames.ned_to_enu(np.array([north, east, down]))
    r = _A_EN @ frames.rot_zyx(roll, pitch, yaw) @ _A_FD
    return (float(pos[0]), float(pos[1]), float(pos[2])), _quat_from_matrix(r)


def enu_pose_to_ned(pos_enu, quat_xyzw) -> tuple[float, float, float, float, float, float]:
    """Inverse of `ned_pose_to_enu`: -> (north, east, down, roll, pitch, yaw)."""
    n, e, d = frames.enu_to_ned(np.asarray(pos_enu, dtype=float))
    r = _A_EN @ _matrix_from_quat(*quat_xyzw) @ _A_FD  # R_ned_frd
    pitch = -math.asin(max(-1.0, min(1.0, r[2, 0])))
    roll = math.atan2(r[2, 1], r[2, 2])
    yaw = math.atan2(r[1, 0], r[0, 0])
    return float(n), float(e), float(d), roll, pitch, yaw


def _ned_vec_to_enu(v) -> np.ndarray:
    return frames.ned_to_enu(np.asarray(v, dtype=float))


def _frd_vec_to_flu(v) -> np.ndarray:
    return frames.frd_to_flu(np.asarray(v, dtype=float))


# Covariance over (n, e, d, roll, pitch, yaw) [FRD rotations] -> ROS (x, y, z, rx, ry, rz) ENU/FLU.
_P6 = np.zeros((6, 6))
_P6[:3, :3] = _A_EN
_P6[3:, 3:] = _A_FD


def _cov_to_ros(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=float).reshape(6, 6)
    return (_P6 @ c @ _P6.T).reshape(36)


def _cov_from_ros(c) -> np.ndarray:
    c = np.asarray(c, dtype=float).reshape(6, 6)
    return _P6.T @ c @ _P6


# --------------------------------------------------------------------------- to ROS objects
def _T(name: str):
    return typestore().types[name]


def _header(msg) -> Any:
    sec, nsec = stamp_to_time(msg.stamp)
    return _T("std_msgs/msg/Header")(stamp=_T("builtin_interfaces/msg/Time")(sec=sec, nanosec=nsec),
                                      frame_id=str(msg.frame_id))


def _time(stamp: float):
    sec, nsec = stamp_to_time(stamp)
    return _T("builtin_interfaces/msg/Time")(sec=sec, nanosec=nsec)


def _point(x, y, z):
    return _T("geometry_msgs/msg/Point")(x=float(x), y=float(y), z=float(z))


def _quat(q):
    return _T("geometry_msgs/msg/Quaternion")(x=q[0], y=q[1], z=q[2], w=q[3])


def _vec3(v):
    return _T("geometry_msgs/msg/Vector3")(x=float(v[0]), y=float(v[1]), z=float(v[2]))


_GGA_TO_STATUS = {0: -1, 1: 0, 2: 1, 4: 2, 5: 2}
_STATUS_TO_GGA = {-1: 0, 0: 1, 1: 2, 2: 4}


def _to_ros(msg: Any, topic: str | None) -> tuple[str, Any]:
    name = ros_type_of(msg, topic)
    T = _T(name)
    if topic in SCALAR_TOPICS and name == SCALAR_TOPICS[topic][0]:
        v = getattr(msg, SCALAR_TOPICS[topic][2])
        return name, T(data=int(v) if name.endswith("UInt16") else float(v))
    h = _header(msg)
    if isinstance(msg, m.GnssFix):
        hd = msg.hdop
        cov = np.zeros(9)
        ctype = 0
        if math.isfinite(hd):
            cov[0] = cov[4] = hd * hd
            cov[8] = (2 * hd) ** 2
            ctype = 1
        st = _T("sensor_msgs/msg/NavSatStatus")(status=_GGA_TO_STATUS.get(int(msg.fix_quality), 0), service=1)
        return name, T(header=h, status=st, latitude=float(msg.lat_deg), longitude=float(msg.lon_deg),
                       altitude=float(msg.alt_m), position_covariance=cov, position_covariance_type=ctype)
    if isinstance(msg, m.Heading):
        if msg.valid and math.isfinite(msg.heading):
            _, q = ned_pose_to_enu(0.0, 0.0, 0.0, 0.0, 0.0, msg.heading)
        else:
            q = (math.nan,) * 4
        return name, T(header=h, quaternion=_quat(q))
    if isinstance(msg, m.Attitude):
        _, q = ned_pose_to_enu(0.0, 0.0, 0.0, msg.roll, msg.pitch, msg.yaw)
        w = _frd_vec_to_flu([msg.p, msg.q, msg.r])
        cov_unknown = np.zeros(9)
        cov_unknown[0] = -1.0  # REP-145: -1 in [0] means "not provided"
        return name, T(header=h, orientation=_quat(q), orientation_covariance=np.zeros(9),
                       angular_velocity=_vec3(w), angular_velocity_covariance=np.zeros(9),
                       linear_acceleration=_vec3((0, 0, 0)), linear_acceleration_covariance=cov_unknown)
    if isinstance(msg, m.Depth):
        return name, T(header=h, depth=float(msg.depth_m))
    if isinstance(msg, m.UsblFix):
        return name, T(header=h, beacon_id=int(msg.beacon_id), range=float(msg.range_m), azimuth=float(msg.azimuth),
                       elevation=float(msg.elevation), position=np.asarray(msg.position_xyz, dtype=np.float64).reshape(3),
                       fit_error=float(msg.fit_error), rssi=float(msg.rssi_db), range_valid=bool(msg.range_valid),
                       usbl_valid=bool(msg.usbl_valid), position_valid=bool(msg.position_valid),
                       position_enhanced=bool(msg.position_enhanced), measurement_time=float(msg.measurement_time),
                       remote_depth=float(msg.remote_depth_m))
    if isinstance(msg, m.SonarBeam):
        return name, T(header=h, bearing=float(msg.bearing), ranges=np.asarray(msg.ranges_m, dtype=np.float64),
                       intensities=np.asarray(msg.intensities, dtype=np.uint8), range_max=float(msg.range_max_m))
    if isinstance(msg, m.LidarScan):
        r = np.asarray(msg.ranges_m, dtype=float)
        q = np.asarray(msg.rssi, dtype=float)
        if r.ndim == 1:
            r, q = r[None, :], q[None, :]
        valid = ~np.isnan(r)
        k = r.shape[0] - 1 - np.argmax(valid[::-1], axis=0)  # last echo
        rr = np.take_along_axis(r, k[None, :], 0)[0]
        qq = np.take_along_axis(q, k[None, :], 0)[0]
        h.frame_id = f"{msg.frame_id}/layer{int(msg.layer)}"
        n = rr.size
        return name, T(header=h, angle_min=float(msg.angle_min),
                       angle_max=float(msg.angle_min + msg.angle_increment * max(n - 1, 0)),
                       angle_increment=float(msg.angle_increment), time_increment=0.0, scan_time=0.02,
                       range_min=float(msg.range_min_m), range_max=float(msg.range_max_m),
                       ranges=rr.astype(np.float32), intensities=np.nan_to_num(qq, nan=0.0).astype(np.float32))
    if isinstance(msg, m.Target):
        pe = _ned_vec_to_enu([msg.north, msg.east, msg.down])
        return name, T(header=h, position=_point(*pe), latitude=float(msg.lat_deg), longitude=float(msg.lon_deg),
                       extent=float(msg.extent_m), hits=int(msg.hits), confirmations=int(msg.confirmations),
                       target_id=int(msg.target_id))
    if isinstance(msg, m.ObstacleList):
        O = _T(PKG + "Obstacle")
        obs = [O(north=float(o.north), east=float(o.east), half_north=float(o.half_north_m),
                 half_east=float(o.half_east_m), obstacle_id=int(o.obstacle_id)) for o in msg.obstacles]
        return name, T(header=h, obstacles=obs)
    if isinstance(msg, m.Odometry):
        pos, q = ned_pose_to_enu(msg.north, msg.east, msg.down, msg.roll, msg.pitch, msg.yaw)
        lin = _frd_vec_to_flu([msg.u, msg.v, msg.w])
        ang = _frd_vec_to_flu([0.0, 0.0, msg.r])
        pc = _T("geometry_msgs/msg/PoseWithCovariance")(
            pose=_T("geometry_msgs/msg/Pose")(position=_point(*pos), orientation=_quat(q)),
            covariance=_cov_to_ros(msg.covariance))
        tc = _T("geometry_msgs/msg/TwistWithCovariance")(
            twist=_T("geometry_msgs/msg/Twist")(linear=_vec3(lin), angular=_vec3(ang)), covariance=np.zeros(36))
        child = msg.frame_id if msg.frame_id != "ned" else ""
        return name, T(header=h, child_frame_id=child, pose=pc, twist=tc)
    if isinstance(msg, m.Path):
        w = np.asarray(msg.waypoints, dtype=float).reshape(-1, np.shape(msg.waypoints)[-1] if np.ndim(msg.waypoints) == 2 else 3)
        if w.shape[1] == 2:
            w = np.concatenate([w, np.zeros((w.shape[0], 1))], 1)
        PS = _T("geometry_msgs/msg/PoseStamped")
        P = _T("geometry_msgs/msg/Pose")
        poses = [PS(header=_header(msg), pose=P(position=_point(*_ned_vec_to_enu(p)), orientation=_quat((0, 0, 0, 1))))
                 for p in w]
        return name, T(header=h, poses=poses)
    if isinstance(msg, m.HeadingCommand):
        return name, T(header=h, heading=float(msg.heading), speed=float(msg.speed_mps), depth=float(msg.depth_m))
    if isinstance(msg, m.JoystickCommand):
        return name, T(header=h, joy_u=float(msg.joy_u), joy_r=float(msg.joy_r))
    if isinstance(msg, m.RcCommand):
        return name, T(header=h, ch3=int(msg.ch3_pwm_us), ch4=int(msg.ch4_pwm_us), ch5=int(msg.ch5_pwm_us),
                       ch6=int(msg.ch6_pwm_us))
    if isinstance(msg, m.MissionState):
        return name, T(header=h, vehicle=str(msg.vehicle), state=str(msg.state), detail=str(msg.detail))
    if isinstance(msg, m.TargetAck):
        return name, T(header=h, target_id=int(msg.target_id), target_stamp=_time(msg.target_stamp))
    if isinstance(msg, m.Command):
        return name, T(header=h, vehicle=str(msg.vehicle), command=str(msg.command))
    if name == PKG + "GuidanceStatus":
        return name, T(header=h, path_stamp=_time(msg.path_stamp), leg=int(msg.leg),
                       cross_track_error=float(msg.cross_track_error), along_track=float(msg.along_track),
                       path_angle=float(msg.path_angle), heading_cmd=float(msg.heading_cmd), finished=bool(msg.finished))
    raise TypeError(f"no ROS 2 type for {type(msg).__name__}")  # pragma: no cover


def encode(msg: Any, topic: str | None = None) -> tuple[str, bytes]:
    """A seatandem message -> (ROS 2 type name, CDR bytes, little endian with the 4-byte header)."""
    name, obj = _to_ros(msg, topic)
    return name, bytes(typestore().serialize_cdr(obj, name))


# --------------------------------------------------------------------------- from ROS objects
def _stamp(h) -> float:
    return time_to_stamp(h.stamp.sec, h.stamp.nanosec)


def _from_ros(name: str, o: Any, topic: str | None) -> Any:
    if name in ("std_msgs/msg/Float64", "std_msgs/msg/UInt16", "std_msgs/msg/Int32"):
        if topic in SCALAR_TOPICS:
            _, cls, fld = SCALAR_TOPICS[topic]
            base = cls(stamp=math.nan, frame_id="", joy_u=math.nan, joy_r=math.nan) if cls is m.JoystickCommand \
                else cls(stamp=math.nan, frame_id="")
            setattr(base, fld, o.data)
            return base
        return o.data
    h = o.header
    st, fid = _stamp(h), h.frame_id
    if name == "sensor_msgs/msg/NavSatFix":
        hd = math.sqrt(o.position_covariance[0]) if o.position_covariance_type > 0 else math.nan
        return m.GnssFix(st, fid, float(o.latitude), float(o.longitude), float(o.altitude),
                         _STATUS_TO_GGA.get(int(o.status.status), 1), 0, hd)
    if name == "geometry_msgs/msg/QuaternionStamped":
        q = o.quaternion
        if not all(math.isfinite(v) for v in (q.x, q.y, q.z, q.w)):
            return m.Heading(st, fid, math.nan, False)
        return m.Heading(st, fid, enu_pose_to_ned((0, 0, 0), (q.x, q.y, q.z, q.w))[5], True)
    if name == "sensor_msgs/msg/Imu":
        q = o.orientation
        _, _, _, roll, pitch, yaw = enu_pose_to_ned((0, 0, 0), (q.x, q.y, q.z, q.w))
        av = o.angular_velocity
        p, qq, r = frames.flu_to_frd(np.array([av.x, av.y, av.z]))
        return m.Attitude(st, fid, roll, pitch, yaw, float(p), float(qq), float(r))
    if name == PKG + "Depth":
        return m.Depth(st, fid, float(o.depth))
    if name == PKG + "UsblFix":
        pos = np.asarray(o.position, dtype=float)
        if pos.shape != (3,):
            raise ProtocolError("UsblFix.position must have 3 elements")
        return m.UsblFix(st, fid, int(o.beacon_id), float(o.range), float(o.azimuth), float(o.elevation), pos.copy(),
                         float(o.fit_error), float(o.rssi), bool(o.range_valid), bool(o.usbl_valid),
                         bool(o.position_valid), bool(o.position_enhanced), float(o.measurement_time),
                         float(o.remote_depth))
    if name == PKG + "SonarBeam":
        return m.SonarBeam(st, fid, float(o.bearing), np.array(o.ranges, dtype=np.float64),
                           np.array(o.intensities, dtype=np.uint8), float(o.range_max))
    if name == "sensor_msgs/msg/LaserScan":
        base, layer = fid, 0
        if "/layer" in fid:
            base, _, num = fid.rpartition("/layer")
            try:
                layer = int(num)
            except ValueError:
                raise ProtocolError(f"LaserScan frame id {fid!r}: bad layer suffix") from None
        el = math.radians(MRS1000_LAYERS_DEG[layer]) if 0 <= layer < len(MRS1000_LAYERS_DEG) else 0.0
        r = np.array(o.ranges, dtype=np.float64)[None, :]
        q = np.array(o.intensities, dtype=np.float64)
        q = np.where(np.isnan(r[0]), np.nan, q if q.size == r.shape[1] else np.full(r.shape[1], np.nan))[None, :]
        return m.LidarScan(st, base, layer, el, float(o.angle_min), float(o.angle_increment), r, q,
                           float(o.range_min), float(o.range_max))
    if name == PKG + "Target":
        n, e, d = frames.enu_to_ned(np.array([o.position.x, o.position.y, o.position.z]))
        return m.Target(st, fid, float(n), float(e), float(d), float(o.latitude), float(o.longitude), float(o.extent),
                        int(o.hits), int(o.confirmations), int(o.target_id))
    if name == PKG + "ObstacleList":
        return m.ObstacleList(st, fid, [m.Obstacle(st, fid, float(b.north), float(b.east), float(b.half_north),
                                                   float(b.half_east), int(b.obstacle_id)) for b in o.obstacles])
    if name == "nav_msgs/msg/Odometry":
        p, q = o.pose.pose.position, o.pose.pose.orientation
        n, e, d, roll, pitch, yaw = enu_pose_to_ned((p.x, p.y, p.z), (q.x, q.y, q.z, q.w))
        lin, ang = o.twist.twist.linear, o.twist.twist.angular
        u, v, w = frames.flu_to_frd(np.array([lin.x, lin.y, lin.z]))
        r = -float(ang.z)
        return m.Odometry(st, o.child_frame_id or fid, n, e, d, roll, pitch, yaw, float(u), float(v), float(w), r,
                          _cov_from_ros(o.pose.covariance))
    if name == "nav_msgs/msg/Path":
        w = np.array([[ps.pose.position.x, ps.pose.position.y, ps.pose.position.z] for ps in o.poses],
                     dtype=float).reshape(-1, 3)
        return m.Path(st, fid, frames.enu_to_ned(w) if w.size else np.zeros((0, 3)))
    if name == PKG + "HeadingCommand":
        return m.HeadingCommand(st, fid, float(o.heading), float(o.speed), float(o.depth))
    if name == PKG + "JoystickCommand":
        return m.JoystickCommand(st, fid, float(o.joy_u), float(o.joy_r))
    if name == PKG + "RcCommand":
        return m.RcCommand(st, fid, int(o.ch3), int(o.ch4), int(o.ch5), int(o.ch6))
    if name == PKG + "MissionState":
        return m.MissionState(st, fid, str(o.vehicle), str(o.state), str(o.detail))
    if name == PKG + "TargetAck":
        return m.TargetAck(st, fid, int(o.target_id), time_to_stamp(o.target_stamp.sec, o.target_stamp.nanosec))
    if name == PKG + "Command":
        return m.Command(st, fid, str(o.vehicle), str(o.command))
    if name == PKG + "GuidanceStatus":
        from ..stack.nodes import GuidanceStatus

        return GuidanceStatus(st, fid, time_to_stamp(o.path_stamp.sec, o.path_stamp.nanosec), int(o.leg),
                              float(o.cross_track_error), float(o.along_track), float(o.path_angle),
                              float(o.heading_cmd), bool(o.finished))
    raise ProtocolError(f"no seatandem message for ROS 2 type {name!r}")


def decode(ros_type_name: str, data: bytes | bytearray | memoryview, topic: str | None = None) -> Any:
    """CDR bytes of `ros_type_name` -> a seatandem message. Raises only `ProtocolError`."""
    ts = typestore()
    if not isinstance(ros_type_name, str) or ros_type_name not in ts.types:
        raise ProtocolError(f"unknown ROS 2 type {ros_type_name!r}")
    try:
        raw = bytes(data)
    except Exception as exc:
        raise ProtocolError(f"{ros_type_name}: payload is not bytes ({type(data).__name__})") from exc
    if len(raw) < 4 or raw[0] != 0 or raw[1] not in (0, 1):
        raise ProtocolError(f"{ros_type_name}: not a CDR payload (bad encapsulation header)")
    try:
        obj = ts.deserialize_cdr(raw, ros_type_name)
    except Exception as exc:  # rosbags raises struct.error, IndexError, ValueError, UnicodeDecodeError, ...
        raise ProtocolError(f"{ros_type_name}: malformed CDR payload ({type(exc).__name__}: {exc})") from None
    try:
        return _from_ros(ros_type_name, obj, topic)
    except ProtocolError:
        raise
    except Exception as exc:
        raise ProtocolError(f"{ros_type_name}: payload does not make a message ({type(exc).__name__}: {exc})") from None
