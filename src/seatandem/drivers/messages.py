"""Device-level messages that only the drivers (and tools around them) use.

GNC code consumes the shared types in :mod:`seatandem.messages` (``UsblFix``, ``SonarBeam``,
``LidarScan``, ``GnssFix``, ``Heading``, ``Attitude``, ``Depth``, ``RcCommand``,
``JoystickCommand``); the types here keep what a device says beyond those, so that
``encode(decode(frame)) == frame`` and so that sessions (Micron, ArduSub, SeaTrac) can be run.
SI units inside; device units carry their suffix. Every message has ``stamp`` and ``frame_id``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


def _nan3() -> NDArray[np.float64]:
    return np.full(3, np.nan)


# --------------------------------------------------------------------------- SICK
@dataclass(slots=True)
class ImuSample:
    """An IMU sample (SICK MRS1000 InertialMeasurementUnit telegram; ROS sensor_msgs/Imu).

    Device frame (``imu_link``, as sick_scan_xd): acceleration [m/s^2], rates [rad/s],
    orientation quaternion (x, y, z, w).
    """

    stamp: float
    frame_id: str
    linear_acceleration: NDArray[np.float64] = field(default_factory=_nan3)
    angular_velocity: NDArray[np.float64] = field(default_factory=_nan3)
    orientation_xyzw: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    orientation_accuracy: float = 0.0
    device_time_us: int = -1


@dataclass(slots=True)
class SopasReply:
    """Any other SOPAS telegram (command or answer): ``kind`` (sRN, sRA, sMN, sAN, sEN, sEA,
    sWN, sWA, ...), ``name`` (e.g. ``LMCstartmeas``) and the raw argument bytes."""

    stamp: float
    frame_id: str
    kind: str
    name: str
    args: bytes = b""


# --------------------------------------------------------------------------- SeaTrac
@dataclass(slots=True)
class AcoFix:
    """SeaTrac ACOFIX_T in SI units (manual section 6.4.2). Angles in radians, device frame.

    ``azimuth_device``/``elevation_device`` are the device's own angles (elevation as the
    device reports it); ``north_m, east_m, depth_m`` the position block (relative N/E to the
    local beacon, magnetic north; depth of the remote from the surface, positive down).
    """

    dest_id: int
    src_id: int
    msg_type: int = 0
    yaw: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0
    depth_local_m: float = 0.0
    vos_mps: float = 1500.0
    rssi_db: float = 0.0
    range_valid: bool = False
    usbl_valid: bool = False
    position_valid: bool = False
    position_enhanced: bool = False
    position_flt_error: bool = False
    range_count: int = 0
    range_time_s: float = 0.0
    range_m: float = float("nan")
    usbl_rssi_db: tuple[float, ...] = ()
    azimuth_device: float = float("nan")
    elevation_device: float = float("nan")
    fit_error: float = float("nan")
    east_m: float = float("nan")
    north_m: float = float("nan")
    depth_m: float = float("nan")


@dataclass(slots=True)
class SeatracPingSend:
    """CID_PING_SEND command: ping beacon `dest_id` with acoustic message type `msg_type`."""

    stamp: float
    frame_id: str
    dest_id: int
    msg_type: int = 4  # MSG_REQU


@dataclass(slots=True)
class SeatracSendStatus:
    """Response to a send command (CID_PING_SEND, CID_DAT_SEND): status code and beacon id."""

    stamp: float
    frame_id: str
    cid: int
    status: int
    beacon_id: int


@dataclass(slots=True)
class SeatracFixMessage:
    """A response message made of one ACOFIX_T: CID_PING_REQ, CID_PING_RESP or CID_XCVR_FIX."""

    stamp: float
    frame_id: str
    cid: int
    fix: AcoFix


@dataclass(slots=True)
class SeatracPingError:
    """CID_PING_ERROR: status (e.g. CST_XCVR_RESP_TIMEOUT) and the beacon id."""

    stamp: float
    frame_id: str
    status: int
    beacon_id: int


@dataclass(slots=True)
class SeatracStatusRequest:
    """CID_STATUS command with its output-selection bits (STATUS_BITS_E)."""

    stamp: float
    frame_id: str
    output_flags: int = 0x03  # ENVIRONMENT | ATTITUDE


@dataclass(slots=True)
class SeatracStatus:
    """CID_STATUS response. Blocks present by ``output_flags``; absent ones stay NaN/empty.

    ``timestamp_s`` is the beacon clock (u64 milliseconds on the wire). ``extra`` keeps the
    raw bytes of the calibration / raw / compensated AHRS blocks (bits 2..5) for re-encoding.
    """

    stamp: float
    frame_id: str
    output_flags: int
    timestamp_s: float
    supply_v: float = float("nan")
    temperature_c: float = float("nan")
    pressure_bar: float = float("nan")
    depth_m: float = float("nan")
    vos_mps: float = float("nan")
    yaw: float = float("nan")
    pitch: float = float("nan")
    roll: float = float("nan")
    extra: bytes = b""


@dataclass(slots=True)
class SeatracDatSend:
    """CID_DAT_SEND command: an acoustic datagram (0..31 bytes) to `dest_id`."""

    stamp: float
    frame_id: str
    dest_id: int
    data: bytes
    msg_type: int = 0  # MSG_OWAY


@dataclass(slots=True)
class SeatracDatReceive:
    """CID_DAT_RECEIVE: the fix of the received signal, the ACK flag and the datagram."""

    stamp: float
    frame_id: str
    fix: AcoFix
    ack: bool
    data: bytes


# --------------------------------------------------------------------------- Tritech Micron
@dataclass(slots=True)
class MicronHeader:
    """SeaNet packet header: source node, destination node, sequence byte (0x80 = last)."""

    src: int = 2
    dst: int = 255
    seq: int = 0x80


@dataclass(slots=True)
class MicronAlive:
    """mtAlive (4): head clock [s], motor position [1/16 grad], head info bits.

    ``head_info`` bits: 0 in centre, 1 centred, 2 motoring, 3 motor on, 4 dir, 5 in scan,
    6 no params, 7 sent cfg (SeaNet protocol, mtAlive).
    """

    stamp: float
    frame_id: str
    head_time_s: float = 0.0
    motor_pos_grad16: int = 0
    head_info: int = 0x40
    node: int = 2

    @property
    def no_params(self) -> bool:
        return bool(self.head_info & 0x40)

    @property
    def in_scan(self) -> bool:
        return bool(self.head_info & 0x20)


@dataclass(slots=True)
class MicronCommand:
    """A bodiless SeaNet command: mtSendVersion (23), mtReBoot (16), mtSendBBUser (24),
    mtStopAlive (66), or mtSendData (25, with the host clock `time_ms`)."""

    stamp: float
    frame_id: str
    mtype: int
    node: int = 2
    time_ms: int = 0


@dataclass(slots=True)
class MicronVersion:
    """mtVersionData (1): software version, info bits, unique id, program length, checksum."""

    stamp: float
    frame_id: str
    software_version: int = 0
    info_bits: int = 0
    unique_id: int = 0
    program_length: int = 0
    checksum: int = 0
    node: int = 2


@dataclass(slots=True)
class MicronParams:
    """mtHeadCommand (19) parameters in SI at the API; device units on the wire.

    range_m (RangeScale, dm), gain 0..1 (IGain 0..210), step [rad] (StepSize, 1/16 grad),
    left/right limits [rad] (LeftLim/RightLim, 1/16 grad), ad_span/ad_low (dB window of the
    80 dB ADC range, device bytes), n_bins, ad_interval [s] (640 ns units), hd_ctrl bits
    (bit 0 adc8on: 8-bit bins, 1 cont, 2 scanright, 3 invert, ...), mo_time [s] (10 us).
    """

    stamp: float
    frame_id: str
    range_m: float = 10.0
    gain: float = 0.4
    step: float = 2 * np.pi * 16 / 6400  # 16/16 grad = 0.9 deg (medium)
    left_limit: float = 0.0
    right_limit: float = 2 * np.pi * 6399 / 6400
    ad_span: int = 81
    ad_low: int = 8
    n_bins: int = 200
    ad_interval_s: float = float("nan")  # NaN: derived from range, n_bins and vos_mps
    hd_ctrl: int = 0x2383
    mo_time_s: float = 250e-6
    vos_mps: float = 1500.0
    node: int = 2


# --------------------------------------------------------------------------- MAVLink
@dataclass(slots=True)
class MavHeartbeat:
    """MAVLink HEARTBEAT (common.xml #0)."""

    stamp: float
    frame_id: str
    type: int = 12  # MAV_TYPE_SUBMARINE
    autopilot: int = 3  # MAV_AUTOPILOT_ARDUPILOTMEGA
    base_mode: int = 0
    custom_mode: int = 0
    system_status: int = 4  # MAV_STATE_ACTIVE
    system_id: int = 1
    component_id: int = 1

    @property
    def armed(self) -> bool:
        return bool(self.base_mode & 128)  # MAV_MODE_FLAG_SAFETY_ARMED


@dataclass(slots=True)
class MavArm:
    """Arm (True) or disarm (False): COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM (400)."""

    stamp: float
    frame_id: str
    arm: bool
    target_system: int = 1
    target_component: int = 1


@dataclass(slots=True)
class MavSetMode:
    """SET_MODE (#11) with an ArduSub custom mode name (MANUAL, ALT_HOLD, STABILIZE, ...)."""

    stamp: float
    frame_id: str
    mode: str
    target_system: int = 1


@dataclass(slots=True)
class MavCommandAck:
    """COMMAND_ACK (#77): command id and MAV_RESULT."""

    stamp: float
    frame_id: str
    command: int
    result: int


@dataclass(slots=True)
class MavRcOverride:
    """RC_CHANNELS_OVERRIDE (#70) as sent: all 18 channels [us]; 65535 = no change (ch1-8),
    0 = release (ch1-8)."""

    stamp: float
    frame_id: str
    channels_us: tuple[int, ...]
    target_system: int = 1
    target_component: int = 1


@dataclass(slots=True)
class MavPressure:
    """SCALED_PRESSURE / SCALED_PRESSURE2 / SCALED_PRESSURE3 as read: absolute pressure [Pa]."""

    stamp: float
    frame_id: str
    pressure_pa: float
    temperature_c: float = float("nan")
    sensor: int = 1


# --------------------------------------------------------------------------- CAN waterjet
@dataclass(slots=True)
class WaterjetFeedback:
    """Engine speed and nozzle position read back from a waterjet control unit over CAN.

    ``engine_rpm`` [rev/min] and ``nozzle`` (the paper's nozzle units 0..9325, Table 2) are the
    device's units, named with their unit as the rules ask; ``unit`` 0 port, 1 starboard.
    """

    stamp: float
    frame_id: str
    unit: int
    engine_rpm: float = float("nan")
    nozzle: float = float("nan")
