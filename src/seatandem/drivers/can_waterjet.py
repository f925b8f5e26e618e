"""The USV's joystick commands to the waterjet control units over CAN (python-can).

In the paper (Section 4.2, Fig 11) the display computers translate ROS /Joy_u, /Joy_r into
CAN frames for the waterjet control units. The AJ245's frame layout is not public, so every
frame id, byte position, size, signedness and scale lives in :class:`WaterjetCanConfig`.

Documented default (``WaterjetCanConfig.default()``; replace it with the unit's real layout):
- command, extended id 0x18FF2010 (J1939 proprietary-B PGN 0xFF20 from source address 0x10),
  DLC 8: bytes 0-1 Joy_u uint16 LE (0..1000), bytes 2-3 Joy_r int16 LE (-1000..1000, positive
  = starboard), byte 7 a rolling counter 0..255 (the unit's command watchdog);
- engine speed read back from J1939 EEC1 (PGN 61444, id 0x0CF004xx, source address 0x00):
  bytes 3-4 uint16 LE, 0.125 rpm/bit (SAE J1939-71 SPN 190);
- nozzle position read back from a proprietary frame, extended id 0x18FF2100: bytes 0-1
  uint16 LE in the paper's nozzle units (0..9325, Table 2).

Values are sent in device units (the joystick's own units are already the device's); an
out-of-range value saturates to the field's limits (counted in ``saturated``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from ..errors import ConfigError, ProtocolError
from ..messages import JoystickCommand
from .messages import WaterjetFeedback


@dataclass(frozen=True)
class CanField:
    """One numeric field in a CAN payload: value = raw * scale + offset."""

    byte: int
    size: int = 2
    signed: bool = False
    scale: float = 1.0
    offset: float = 0.0
    little_endian: bool = True

    def __post_init__(self) -> None:
        if self.size not in (1, 2, 4):
            raise ConfigError(f"CanField.size = {self.size}: must be 1, 2 or 4 bytes")
        if not 0 <= self.byte <= 8 - self.size:
            raise ConfigError(f"CanField.byte = {self.byte}: a {self.size}-byte field must start in 0..{8 - self.size}")
        if not (math.isfinite(self.scale) and self.scale != 0.0 and math.isfinite(self.offset)):
            raise ConfigError(f"CanField.scale = {self.scale} / offset = {self.offset}: need finite, non-zero scale")

    @property
    def raw_range(self) -> tuple[int, int]:
        bits = 8 * self.size
        return (-(1 << (bits - 1)), (1 << (bits - 1)) - 1) if self.signed else (0, (1 << bits) - 1)

    def pack_into(self, data: bytearray, value: float) -> bool:
        """Write `value`; returns True if it had to saturate."""
        lo, hi = self.raw_range
        raw = round((value - self.offset) / self.scale)
        sat = not lo <= raw <= hi
        raw = min(max(raw, lo), hi)
        data[self.byte : self.byte + self.size] = int(raw).to_bytes(self.size, "little" if self.little_endian else "big",
                                                                    signed=self.signed)
        return sat

    def unpack(self, data: bytes) -> float:
        if len(data) < self.byte + self.size:
            raise ProtocolError(f"CAN payload of {len(data)} bytes has no field at bytes {self.byte}..")
        raw = int.from_bytes(data[self.byte : self.byte + self.size], "little" if self.little_endian else "big",
                             signed=self.signed)
        return raw * self.scale + self.offset


@dataclass(frozen=True)
class FeedbackFrame:
    """A frame carrying one read-back quantity (``"rpm"`` or ``"nozzle"``) of waterjet `unit`.

    ``mask`` selects the id bits to compare (J1939: ignore the source-address byte with
    0x00FFFF00 when any source may send it).
    """

    can_id: int
    quantity: str
    value: CanField
    unit: int = 0
    extended_id: bool = True
    mask: int = 0x1FFFFFFF

    def __post_init__(self) -> None:
        if self.quantity not in ("rpm", "nozzle"):
            raise ConfigError(f"FeedbackFrame.quantity = {self.quantity!r}: 'rpm' or 'nozzle'")
        _check_id(self.can_id, self.extended_id, "FeedbackFrame.can_id")


def _check_id(can_id: int, extended: bool, what: str) -> None:
    if not 0 <= can_id <= (0x1FFFFFFF if extended else 0x7FF):
        raise ConfigError(f"{what} = {can_id:#x} does not fit a {'29' if extended else '11'}-bit id")


@dataclass(frozen=True)
class WaterjetCanConfig:
    """Frame ids, layout and scaling of the waterjet CAN interface (module docstring: default)."""

    command_id: int = 0x18FF2010
    extended_id: bool = True
    dlc: int = 8
    joy_u: CanField = CanField(0, 2, False)
    joy_r: CanField = CanField(2, 2, True)
    counter_byte: int | None = 7
    feedback: tuple[FeedbackFrame, ...] = field(default_factory=lambda: (
        FeedbackFrame(0x0CF00400, "rpm", CanField(3, 2, False, 0.125), 0, True, 0x1FFFFFFF),
        FeedbackFrame(0x18FF2100, "nozzle", CanField(0, 2, False, 1.0), 0, True, 0x1FFFFFFF),
    ))

    def __post_init__(self) -> None:
        _check_id(self.command_id, self.extended_id, "command_id")
        if not 1 <= self.dlc <= 8:
            raise ConfigError(f"dlc = {self.dlc}: classic CAN carries 1..8 bytes")
        used: list[tuple[str, range]] = [("joy_u", range(self.joy_u.byte, self.joy_u.byte + self.joy_u.size)),
                                         ("joy_r", range(self.joy_r.byte, self.joy_r.byte + self.joy_r.size))]
        if self.counter_byte is not None:
            used.append(("counter_byte", range(self.counter_byte, self.counter_byte + 1)))
        for name, r in used:
            if r.stop > self.dlc:
                raise ConfigError(f"{name} (bytes {r.start}..{r.stop - 1}) does not fit dlc = {self.dlc}")
        for i, (a, ra) in enumerate(used):
            for b, rb in used[i + 1 :]:
                if set(ra) & set(rb):
                    raise ConfigError(f"{a} and {b} overlap in the command frame")

    @classmethod
    def default(cls) -> WaterjetCanConfig:
        return cls()

    @classmethod
    def from_dict(cls, d: dict) -> WaterjetCanConfig:
        """From a configuration mapping; unknown keys are errors naming the key."""
        known = {f.name for f in fields(cls)}
        for k in d:
            if k not in known:
                raise ConfigError(f"unknown waterjet CAN configuration key {k!r} (known: {', '.join(sorted(known))})")
        kw = dict(d)
        for k in ("joy_u", "joy_r"):
            if isinstance(kw.get(k), dict):
                kw[k] = _field_from_dict(kw[k], k)
        if "feedback" in kw:
            fb = []
            for i, item in enumerate(kw["feedback"]):
                item = dict(item)
                item["value"] = _field_from_dict(item.get("value", {}), f"feedback[{i}].value")
                try:
                    fb.append(FeedbackFrame(**item))
                except TypeError as exc:
                    raise ConfigError(f"feedback[{i}]: {exc}") from None
            kw["feedback"] = tuple(fb)
        return cls(**kw)


def _field_from_dict(d: dict, where: str) -> CanField:
    try:
        return CanField(**d)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None


class WaterjetCan:
    """Send JoystickCommand as CAN frames and read engine rpm / nozzle back (python-can bus)."""

    def __init__(self, bus, config: WaterjetCanConfig | None = None, frame_id: str = "usv/waterjet") -> None:
        self.bus = bus
        self.config = config or WaterjetCanConfig.default()
        self.frame_id = frame_id
        self.counter = 0
        self.saturated = 0

    def encode(self, cmd: JoystickCommand):
        import can

        c = self.config
        data = bytearray(c.dlc)
        sat = c.joy_u.pack_into(data, cmd.joy_u) | c.joy_r.pack_into(data, cmd.joy_r)
        self.saturated += int(sat)
        if c.counter_byte is not None:
            data[c.counter_byte] = self.counter
            self.counter = (self.counter + 1) & 0xFF
        return can.Message(arbitration_id=c.command_id, is_extended_id=c.extended_id, data=bytes(data),
                           timestamp=cmd.stamp)

    def send(self, cmd: JoystickCommand) -> None:
        if not (math.isfinite(cmd.joy_u) and math.isfinite(cmd.joy_r)):
            raise ProtocolError(f"joystick command not finite: joy_u={cmd.joy_u}, joy_r={cmd.joy_r}")
        self.bus.send(self.encode(cmd))

    def decode(self, msg) -> list:
        """A received can.Message -> WaterjetFeedback (empty if the frame is not configured)."""
        out = []
        for fb in self.config.feedback:
            if msg.is_extended_id == fb.extended_id and (msg.arbitration_id & fb.mask) == (fb.can_id & fb.mask):
                v = fb.value.unpack(bytes(msg.data))
                m = WaterjetFeedback(stamp=float(msg.timestamp), frame_id=self.frame_id, unit=fb.unit)
                if fb.quantity == "rpm":
                    m.engine_rpm = v
                else:
                    m.nozzle = v
                out.append(m)
        return out

    def decode_command(self, msg) -> JoystickCommand:
        """The inverse of `encode` (for a listener on the same bus, e.g. a fake control unit)."""
        c = self.config
        if msg.arbitration_id != c.command_id or msg.is_extended_id != c.extended_id:
            raise ProtocolError(f"CAN id {msg.arbitration_id:#x} is not the waterjet command {c.command_id:#x}")
        data = bytes(msg.data)
        return JoystickCommand(stamp=float(msg.timestamp), frame_id=self.frame_id, joy_u=c.joy_u.unpack(data),
                               joy_r=c.joy_r.unpack(data))

    def poll(self, timeout: float = 0.0) -> list:
        """Read every frame available within `timeout` s; return the feedback they carry."""
        out = []
        msg = self.bus.recv(timeout)
        while msg is not None:
            out.extend(self.decode(msg))
            msg = self.bus.recv(0.0)
        return out


# --------------------------------------------------------------------------- bytes interface
# Linux SocketCAN ``struct can_frame`` (linux/can.h): u32 can_id (bit 31 EFF, 30 RTR, 29 ERR),
# u8 len, 3 pad bytes, 8 data bytes, little-endian on x86/ARM: 16 bytes per frame. This is what a
# raw CAN socket reads and writes, and what `decode`/`encode` speak.
CAN_EFF_FLAG = 0x80000000
CAN_RTR_FLAG = 0x40000000
CAN_ERR_FLAG = 0x20000000
CAN_FRAME_SIZE = 16


def pack_can_frame(can_id: int, extended: bool, data: bytes) -> bytes:
    if len(data) > 8:
        raise ProtocolError(f"classic CAN carries at most 8 bytes, got {len(data)}")
    if not 0 <= can_id <= (0x1FFFFFFF if extended else 0x7FF):
        raise ProtocolError(f"CAN id {can_id:#x} does not fit")
    return (((can_id | CAN_EFF_FLAG) if extended else can_id).to_bytes(4, "little") + bytes([len(data)])
            + b"\x00\x00\x00" + bytes(data).ljust(8, b"\x00"))


def unpack_can_frames(data: bytes):
    """16-byte SocketCAN frames -> can.Message objects (RTR/error frames rejected)."""
    import can

    data = bytes(data)
    if len(data) % CAN_FRAME_SIZE:
        raise ProtocolError(f"{len(data)} bytes is not a whole number of 16-byte SocketCAN frames")
    out = []
    for i in range(0, len(data), CAN_FRAME_SIZE):
        raw_id = int.from_bytes(data[i : i + 4], "little")
        n = data[i + 4]
        if n > 8:
            raise ProtocolError(f"CAN frame length {n} > 8")
        if raw_id & (CAN_RTR_FLAG | CAN_ERR_FLAG):
            raise ProtocolError("RTR and error frames carry no waterjet data")
        ext = bool(raw_id & CAN_EFF_FLAG)
        can_id = raw_id & (0x1FFFFFFF if ext else 0x7FF)
        if not ext and raw_id & 0x1FFFF800:
            raise ProtocolError(f"standard CAN id {raw_id:#x} has bits above 11")
        out.append(can.Message(arbitration_id=can_id, is_extended_id=ext, data=data[i + 8 : i + 8 + n]))
    return out


def decode(data: bytes, config: WaterjetCanConfig | None = None, frame_id: str = "usv/waterjet") -> list:
    """SocketCAN frames -> JoystickCommand (the command frame) / WaterjetFeedback. Raises only ProtocolError."""
    wj = WaterjetCan(None, config, frame_id)
    out: list = []
    for msg in unpack_can_frames(data):
        c = wj.config
        if msg.arbitration_id == c.command_id and msg.is_extended_id == c.extended_id:
            if len(msg.data) < c.dlc:
                raise ProtocolError(f"waterjet command frame of {len(msg.data)} bytes, configured dlc {c.dlc}")
            out.append(wj.decode_command(msg))
        else:
            out.extend(wj.decode(msg))
    return out


def encode(msg, config: WaterjetCanConfig | None = None) -> bytes:
    """JoystickCommand -> the command frame; WaterjetFeedback -> its configured feedback frame(s)."""
    wj = WaterjetCan(None, config)
    if isinstance(msg, JoystickCommand):
        m = wj.encode(msg)
        return pack_can_frame(m.arbitration_id, m.is_extended_id, bytes(m.data))
    if isinstance(msg, WaterjetFeedback):
        out = b""
        for fb in wj.config.feedback:
            v = msg.engine_rpm if fb.quantity == "rpm" else msg.nozzle
            if fb.unit == msg.unit and math.isfinite(v):
                data = bytearray(8)
                fb.value.pack_into(data, v)
                out += pack_can_frame(fb.can_id, fb.extended_id, bytes(data))
        return out
    raise ProtocolError(f"the waterjet CAN driver cannot encode {type(msg).__name__}")
