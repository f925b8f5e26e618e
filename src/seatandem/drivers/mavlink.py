"""ArduSub over MAVLink 2 (pymavlink): RC override, heartbeat, arm/disarm, modes, telemetry.

Sources: MAVLink common.xml (HEARTBEAT #0, SET_MODE #11, ATTITUDE #30, SCALED_PRESSURE #29 /
SCALED_PRESSURE2 #137, RC_CHANNELS_OVERRIDE #70, COMMAND_LONG #76, COMMAND_ACK #77,
MAV_CMD_COMPONENT_ARM_DISARM 400), ardupilotmega.xml (SUB_MODE), the ArduSub parameter list
(RC_OVERRIDE_TIME, FS_PILOT_TIMEOUT; SYSID_MYGCS = 255 is the GCS the vehicle obeys).

RC_CHANNELS_OVERRIDE semantics (common.xml): for chan1..chan8 UINT16_MAX (65535) means
"ignore this field" (no change) and 0 means "release the channel back to the RC radio"; for
chan9..chan18 0 or UINT16_MAX mean ignore. The AUV autopilot (paper /rc_channel3, 4, 5) sets
ch3 (throttle: heave), ch4 (yaw) and ch5 (forward) and leaves every other channel at 65535.
ArduPilot drops an override not refreshed within RC_OVERRIDE_TIME (default 3 s; ArduSub's
pilot-input failsafe uses FS_PILOT_TIMEOUT), so :class:`ArduSubLink` repeats the last one every
``override_period`` (0.2 s by default), well inside that.

Decoded messages: HEARTBEAT -> MavHeartbeat; ATTITUDE -> messages.Attitude (NED/FRD, rad);
SCALED_PRESSURE/2/3 -> MavPressure [Pa] (depth needs the surface pressure and water
density: :class:`DepthModel`); RC_CHANNELS_OVERRIDE -> MavRcOverride; COMMAND_LONG(400) ->
MavArm; SET_MODE -> MavSetMode; COMMAND_ACK -> MavCommandAck. Others are skipped.
"""

from __future__ import annotations

import math
import socket
import time as _time
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from ..errors import ConfigError, ProtocolError, TransportError
from ..frames import ssa
from ..messages import Attitude, Depth, Heading, RcCommand
from .messages import MavArm, MavCommandAck, MavHeartbeat, MavPressure, MavRcOverride, MavSetMode

NO_CHANGE = 0xFFFF  # UINT16_MAX: "ignore this channel" (chan1..chan18)
RELEASE = 0  # give chan1..chan8 back to the RC radio
MAV_CMD_COMPONENT_ARM_DISARM = 400
MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MAV_MODE_FLAG_SAFETY_ARMED = 128
MAV_TYPE_GCS = 6
MAV_AUTOPILOT_INVALID = 8

#: ArduSub custom modes (ardupilotmega.xml SUB_MODE)
SUB_MODES = {"STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "CIRCLE": 7, "SURFACE": 9,
             "POSHOLD": 16, "MANUAL": 19, "MOTOR_DETECT": 20}
SUB_MODE_NAMES = {v: k for k, v in SUB_MODES.items()}


def _mav(system_id: int, component_id: int) -> mavlink2.MAVLink:
    m = mavlink2.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
    m.robust_parsing = True
    return m


# --------------------------------------------------------------------------- decode
def _convert(m, stamp: float | None, frame_id: str) -> list:
    name = m.get_type()
    if name == "BAD_DATA":
        raise ProtocolError(f"MAVLink: {getattr(m, 'reason', 'bad data')}")
    if name.startswith("UNKNOWN"):
        raise ProtocolError(f"MAVLink: unknown message id ({name}): its CRC cannot be checked")
    t = stamp
    if name == "HEARTBEAT":
        return [MavHeartbeat(stamp or 0.0, frame_id, m.type, m.autopilot, m.base_mode, m.custom_mode,
                             m.system_status, m.get_srcSystem(), m.get_srcComponent())]
    if name == "ATTITUDE":
        return [Attitude(m.time_boot_ms / 1000.0 if t is None else t, frame_id, m.roll, m.pitch, m.yaw,
                         m.rollspeed, m.pitchspeed, m.yawspeed)]
    if name in ("SCALED_PRESSURE", "SCALED_PRESSURE2", "SCALED_PRESSURE3"):
        sensor = {"SCALED_PRESSURE": 1, "SCALED_PRESSURE2": 2, "SCALED_PRESSURE3": 3}[name]
        return [MavPressure(m.time_boot_ms / 1000.0 if t is None else t, frame_id, m.press_abs * 100.0,
                            m.temperature / 100.0, sensor)]
    if name == "RC_CHANNELS_OVERRIDE":
        ch = tuple(getattr(m, f"chan{i}_raw") for i in range(1, 19))
        return [MavRcOverride(stamp or 0.0, frame_id, ch, m.target_system, m.target_component)]
    if name == "COMMAND_LONG" and m.command == MAV_CMD_COMPONENT_ARM_DISARM:
        return [MavArm(stamp or 0.0, frame_id, m.param1 > 0.5, m.target_system, m.target_component)]
    if name == "SET_MODE":
        mode = SUB_MODE_NAMES.get(m.custom_mode, str(m.custom_mode))
        return [MavSetMode(stamp or 0.0, frame_id, mode, m.target_system)]
    if name == "COMMAND_ACK":
        return [MavCommandAck(stamp or 0.0, frame_id, m.command, m.result)]
    return []


def decode(data: bytes, stamp: float | None = None, frame_id: str = "auv", parser: mavlink2.MAVLink | None = None) -> list:
    """Decode whole MAVLink 1/2 frames. Bad CRC or garbage -> ProtocolError (nothing else).

    A trailing partial frame is an error here (use :class:`MavlinkFramer` for streams).
    """
    mav = parser or _mav(255, 190)
    try:
        msgs = mav.parse_buffer(bytes(data)) or []
        out: list = []
        for m in msgs:
            out.extend(_convert(m, stamp, frame_id))
        if mav.buf_len():
            raise ProtocolError("MAVLink data ends inside a frame")
        return out
    except ProtocolError:
        raise
    except Exception as exc:  # pymavlink raises MAVError, struct.error, ... : all become ProtocolError
        raise ProtocolError(f"MAVLink: {type(exc).__name__}: {exc}") from exc


class MavlinkFramer:
    """Stream side: feed bytes, get decoded messages; garbage and bad CRCs are counted and skipped."""

    def __init__(self, frame_id: str = "auv") -> None:
        from .stream import FramerStats

        self.mav = _mav(255, 190)
        self.frame_id = frame_id
        self.stats = FramerStats()

    def feed_messages(self, data: bytes, stamp: float | None = None) -> list:
        out: list = []
        try:
            msgs = self.mav.parse_buffer(bytes(data)) or []
        except Exception:  # a corrupted length can make pymavlink raise: drop the buffer, resync
            self.stats.bad_checksum += 1
            self.mav = _mav(255, 190)
            return out
        for m in msgs:
            if m.get_type() == "BAD_DATA" or m.get_type().startswith("UNKNOWN"):
                self.stats.garbage_bytes += len(m.get_msgbuf())
                if "crc" in str(getattr(m, "reason", "")).lower():
                    self.stats.bad_checksum += 1
                continue
            self.stats.frames += 1
            out.extend(_convert(m, stamp, self.frame_id))
        return out


# --------------------------------------------------------------------------- encode
_ENC = _mav(255, 190)


def rc_override_channels(cmd: RcCommand, channels: tuple[int, ...] = (3, 4, 5)) -> tuple[int, ...]:
    """18 override values: the given channels from `cmd`, every other one NO_CHANGE (65535)."""
    ch = [NO_CHANGE] * 18
    for c in channels:
        v = int(getattr(cmd, f"ch{c}_pwm_us"))
        if not 800 <= v <= 2200:
            raise ProtocolError(f"ch{c}_pwm_us = {v} outside 800..2200 us")
        ch[c - 1] = v
    return tuple(ch)


def encode(msg, system_id: int = 255, component_id: int = 190, target_system: int = 1,
           target_component: int = 1, mav: mavlink2.MAVLink | None = None) -> bytes:
    """Encode one message as a MAVLink 2 frame (sender 255/190, the GCS ArduSub obeys, by default)."""
    m = mav or _ENC
    if mav is None:
        m.srcSystem, m.srcComponent = system_id, component_id
    try:
        if isinstance(msg, RcCommand):
            ch = rc_override_channels(msg)
            return m.rc_channels_override_encode(target_system, target_component, *ch).pack(m)
        if isinstance(msg, MavRcOverride):
            if len(msg.channels_us) != 18:
                raise ProtocolError("MavRcOverride needs 18 channels")
            return m.rc_channels_override_encode(msg.target_system, msg.target_component, *msg.channels_us).pack(m)
        if isinstance(msg, MavHeartbeat):
            return m.heartbeat_encode(msg.type, msg.autopilot, msg.base_mode, msg.custom_mode, msg.system_status,
                                      3).pack(m)
        if isinstance(msg, MavArm):
            return m.command_long_encode(msg.target_system, msg.target_component, MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                         1.0 if msg.arm else 0.0, 0, 0, 0, 0, 0, 0).pack(m)
        if isinstance(msg, MavSetMode):
            if msg.mode not in SUB_MODES:
                raise ProtocolError(f"unknown ArduSub mode {msg.mode!r}; known: {', '.join(SUB_MODES)}")
            return m.set_mode_encode(msg.target_system, MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, SUB_MODES[msg.mode]).pack(m)
        if isinstance(msg, MavCommandAck):
            return m.command_ack_encode(msg.command, msg.result).pack(m)
        if isinstance(msg, Attitude):
            return m.attitude_encode(int(round(msg.stamp * 1000)) & 0xFFFFFFFF, msg.roll, msg.pitch, msg.yaw,
                                     _z(msg.p), _z(msg.q), _z(msg.r)).pack(m)
        if isinstance(msg, MavPressure):
            args = (int(round(msg.stamp * 1000)) & 0xFFFFFFFF, msg.pressure_pa / 100.0, 0.0,
                    int(round(_z(msg.temperature_c) * 100)))
            enc = {1: m.scaled_pressure_encode, 2: m.scaled_pressure2_encode, 3: m.scaled_pressure3_encode}
            return enc[msg.sensor](*args).pack(m)
    except ProtocolError:
        raise
    except Exception as exc:
        raise ProtocolError(f"cannot encode {type(msg).__name__}: {exc}") from exc
    raise ProtocolError(f"the MAVLink driver cannot encode {type(msg).__name__}")


def _z(v: float) -> float:
    return 0.0 if not math.isfinite(v) else float(v)


# --------------------------------------------------------------------------- link
@dataclass(frozen=True)
class DepthModel:
    """Depth from absolute pressure: d = (p - p_surface) / (rho g). Defaults: sea water, 1 atm."""

    surface_pressure_pa: float = 101325.0
    density_kgm3: float = 1025.0
    g: float = 9.80665
    sensor: int = 2  # ArduSub's external depth sensor (Bar30) reports SCALED_PRESSURE2

    def __post_init__(self) -> None:
        if not 900.0 <= self.density_kgm3 <= 1100.0:
            raise ConfigError(f"density_kgm3 = {self.density_kgm3} outside 900..1100")
        if self.sensor not in (1, 2, 3):
            raise ConfigError(f"sensor = {self.sensor}: SCALED_PRESSURE 1, 2 or 3")

    def depth(self, pressure_pa: float) -> float:
        return (pressure_pa - self.surface_pressure_pa) / (self.density_kgm3 * self.g)

    def pressure(self, depth_m: float) -> float:
        return self.surface_pressure_pa + depth_m * self.density_kgm3 * self.g


class ArduSubLink:
    """The AUV autopilot's MAVLink end point to ArduSub over UDP (no threads: call `service`).

    ``remote`` is the autopilot's (host, port); when None the link answers whoever sends to
    ``local`` first (like pymavlink's ``udpin``). Heading and depth read back from ATTITUDE and
    SCALED_PRESSURE land in ``heading``, ``depth`` and ``attitude``.
    """

    def __init__(self, local: tuple[str, int] = ("127.0.0.1", 14550), remote: tuple[str, int] | None = None,
                 override_period: float = 0.2, override_timeout: float = 3.0, depth_model: DepthModel | None = None,
                 frame_id: str = "auv", clock: Callable[[], float] = _time.monotonic,
                 system_id: int = 255, component_id: int = 190, target_system: int = 1) -> None:
        if not 0.0 < override_period < override_timeout:
            raise ConfigError(f"override_period = {override_period} s must be in (0, override_timeout = "
                              f"{override_timeout} s)")
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind(local)
        except OSError as exc:
            self.sock.close()
            raise TransportError(f"cannot bind UDP {local}: {exc}") from exc
        self.sock.setblocking(False)
        self.remote = remote
        self.override_period = override_period
        self.depth_model = depth_model or DepthModel()
        self.frame_id = frame_id
        self.clock = clock
        self.target_system = target_system
        self.tx = _mav(system_id, component_id)
        self.rx = MavlinkFramer(frame_id)
        self.last_override: tuple[int, ...] | None = None
        self._t_override = -math.inf
        self._t_heartbeat = -math.inf
        self.heartbeat: MavHeartbeat | None = None
        self.attitude: Attitude | None = None
        self.heading: Heading | None = None
        self.depth: Depth | None = None
        self.acks: list[MavCommandAck] = []

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def _send(self, frame: bytes) -> None:
        if self.remote is None:
            return  # nobody heard yet
        try:
            self.sock.sendto(frame, self.remote)
        except OSError as exc:
            raise TransportError(f"UDP send to {self.remote} failed: {exc}") from exc

    def send_rc(self, cmd: RcCommand) -> None:
        """Set ch3/ch4/ch5 from `cmd` (others NO_CHANGE) and send now; `service` repeats it."""
        self.last_override = rc_override_channels(cmd)
        self._send_override()

    def release_rc(self) -> None:
        """Give ch1..ch8 back to the RC radio (0) and stop repeating."""
        self.last_override = None
        self._send(self.tx.rc_channels_override_encode(self.target_system, 1, *([RELEASE] * 8 + [NO_CHANGE] * 10))
                   .pack(self.tx))

    def _send_override(self) -> None:
        if self.last_override is not None:
            self._send(self.tx.rc_channels_override_encode(self.target_system, 1, *self.last_override).pack(self.tx))
            self._t_override = self.clock()

    def arm(self, arm: bool = True) -> None:
        self._send(encode(MavArm(0.0, self.frame_id, arm, self.target_system), mav=self.tx))

    def set_mode(self, mode: str) -> None:
        self._send(encode(MavSetMode(0.0, self.frame_id, mode, self.target_system), mav=self.tx))

    def service(self) -> list:
        """Send the heartbeat (1 Hz) and the override refresh when due; read what arrived."""
        now = self.clock()
        if now - self._t_heartbeat >= 1.0:
            self._send(self.tx.heartbeat_encode(MAV_TYPE_GCS, MAV_AUTOPILOT_INVALID, 0, 0, 4, 3).pack(self.tx))
            self._t_heartbeat = now
        if self.last_override is not None and now - self._t_override >= self.override_period:
            self._send_override()
        return self.poll()

    def poll(self) -> list:
        """Read every pending datagram; return GNC messages (Attitude, Heading, Depth) from them."""
        out: list = []
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                break
            except OSError as exc:
                raise TransportError(f"UDP receive failed: {exc}") from exc
            if self.remote is None:
                self.remote = addr
            now = self.clock()
            for m in self.rx.feed_messages(data, None):
                if isinstance(m, MavHeartbeat):
                    self.heartbeat = m
                elif isinstance(m, Attitude):
                    m.stamp = now
                    self.attitude = m
                    self.heading = Heading(now, self.frame_id, float(ssa(m.yaw)) % (2 * math.pi))
                    out += [m, self.heading]
                elif isinstance(m, MavPressure) and m.sensor == self.depth_model.sensor:
                    self.depth = Depth(now, self.frame_id, self.depth_model.depth(m.pressure_pa))
                    out.append(self.depth)
                elif isinstance(m, MavCommandAck):
                    self.acks.append(m)
        return out

    def close(self) -> None:
        self.sock.close()


class FakeArduSub:
    """A loopback ArduSub stand-in for tests: records overrides, arm and mode commands, ACKs
    them, and sends HEARTBEAT / ATTITUDE / SCALED_PRESSURE2 on `emit`. Binds 127.0.0.1 only."""

    def __init__(self, port: int = 0, clock: Callable[[], float] = _time.monotonic) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.setblocking(False)
        self.clock = clock
        self.tx = _mav(1, 1)
        self.rx = MavlinkFramer("ardusub")
        self.peer: tuple[str, int] | None = None
        self.overrides: list[tuple[float, tuple[int, ...]]] = []
        self.channels = [1500] * 18
        self.armed = False
        self.mode = "MANUAL"
        self.gcs_heartbeats = 0

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def step(self) -> None:
        while True:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (BlockingIOError, InterruptedError):
                return
            self.peer = addr
            for m in self.rx.feed_messages(data):
                if isinstance(m, MavRcOverride):
                    self.overrides.append((self.clock(), m.channels_us))
                    for i, v in enumerate(m.channels_us):
                        if v == NO_CHANGE or (i >= 8 and v == 0):
                            continue
                        self.channels[i] = 1500 if v == RELEASE else v
                elif isinstance(m, MavArm):
                    self.armed = m.arm
                    self._sendto(self.tx.command_ack_encode(MAV_CMD_COMPONENT_ARM_DISARM, 0).pack(self.tx))
                elif isinstance(m, MavSetMode):
                    self.mode = m.mode
                elif isinstance(m, MavHeartbeat):
                    self.gcs_heartbeats += 1

    def _sendto(self, frame: bytes) -> None:
        if self.peer is not None:
            self.sock.sendto(frame, self.peer)

    def emit(self, roll: float, pitch: float, yaw: float, depth_m: float, model: DepthModel | None = None) -> None:
        model = model or DepthModel()
        t_ms = int(self.clock() * 1000) & 0xFFFFFFFF
        base = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
        self._sendto(self.tx.heartbeat_encode(12, 3, base, SUB_MODES[self.mode], 4, 3).pack(self.tx))
        self._sendto(self.tx.attitude_encode(t_ms, roll, pitch, yaw, 0.0, 0.0, 0.0).pack(self.tx))
        self._sendto(self.tx.scaled_pressure2_encode(t_ms, model.pressure(depth_m) / 100.0, 0.0, 1500).pack(self.tx))

    def close(self) -> None:
        self.sock.close()
