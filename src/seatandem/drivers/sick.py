"""SICK MRS1000 (MRS1104) over SOPAS CoLa A / CoLa B on TCP port 2112.

Sources: SICK "Telegram listing, LMS1xx/LMS5xx/MRS1000..." (LMDscandata, section "sSN
LMDscandata"), SICK sick_scan_xd (the public ROS driver) for the MRS1000 layer field and the
IMU telegram, cross-checked against the real recording in ``../shared/data/sick_mrs1104``.

Framing
- CoLa B: ``02 02 02 02`` | u32 BE payload length | payload | u8 XOR of the payload.
- CoLa A: ``02`` | ASCII payload (space-separated tokens, numbers in hex) | ``03``.

LMDscandata payload (after ``"sSN LMDscandata "``), all big-endian in CoLa B:
  u16 version, u16 device number, u32 serial, u8 u8 device status, u16 telegram counter,
  u16 scan counter, u32 time since start-up [us], u32 time of transmission [us],
  2 x u8 inputs, 2 x u8 outputs, i16 *layer angle* [1/100 deg] (the "reserved" word; MRS1000),
  u32 scan frequency [1/100 Hz], u32 measurement frequency [100 Hz],
  u16 n encoders (+ n x (u32 position, u16 speed)),
  u16 n 16-bit channels, each: 5 chars content ("DIST1".."DIST3", "RSSI1"..), f32 scale,
  f32 offset, i32 start angle [1/10000 deg], u16 step [1/10000 deg], u16 n, n x u16 data;
  u16 n 8-bit channels, the same with u8 data;
  then optional blocks (position, name, comment, time, event), each behind a u16 flag.

Conventions (data README, sick_scan_xd): elevation = -layer/100 deg (layer field 250 is the
layer at -2.5 deg); ROS azimuth = SICK azimuth - 90 deg; distances DIST*scale+offset are in
mm; a distance of 0 is "no echo" and becomes NaN. Output :class:`messages.LidarScan`:
``layer`` = the index of the layer in the MRS1000's elevations (-2.5, 0, +2.5, +5.0 deg), as
the simulated MRS1000 (``sensors.lidar``) numbers them, i.e. layer field 250 -> 0, 0 -> 1,
-250 -> 2, -500 -> 3 (-1 for any other field value: ``elevation`` always holds the angle);
``ranges_m`` (n_echoes, n_points) in metres.

InertialMeasurementUnit payload (after ``"sSN InertialMeasurementUnit "``, CoLa B, BE):
  3 x f32 acceleration [m/s^2], 3 x f32 angular velocity [rad/s], 3 x f32 (reserved, zero in
  the recording), 4 x f32 orientation quaternion (w, x, y, z), f32 quaternion accuracy,
  u32 time stamp [us, the same clock as LMDscandata's time since start-up].
"""

from __future__ import annotations

import calendar
import math
import re
import struct
from dataclasses import dataclass

import numpy as np

from ..errors import ProtocolError
from ..messages import LidarScan
from .messages import ImuSample, SopasReply
from .stream import BufferedFramer

TCP_PORT = 2112
#: the MRS1000 layer fields [1/100 deg] in layer-index order (elevations -2.5, 0, +2.5, +5.0 deg)
MRS1000_LAYER_FIELDS = (250, 0, -250, -500)
STX4 = b"\x02\x02\x02\x02"
MAX_COLA_B_PAYLOAD = 1 << 20  # the largest MRS6000 telegram is ~100 kB
MAX_COLA_A_FRAME = 1 << 21
MAX_POINTS = 16384
MAX_CHANNELS = 16
MAX_ENCODERS = 8

#: Start-up dialogue of sick_scan_xd for the MRS1104 (the recording's sequence), CoLa B.
STARTUP_COMMANDS: tuple[bytes, ...] = (
    b"sMN SetAccessMode \x03\xf4\x72\x47\x44",  # level 3, "client" password hash
    b"sWN EIHstCola \x01",  # CoLa B
    b"sMN LMCstopmeas",
    b"sRN DeviceIdent",
    b"sRN FirmwareVersion",
    b"sRN SCdevicestate",
    b"sWN LMDscandatacfg \x07\x00\x01\x00\x00\x00\x00\x00\x00\x00\x01\x00\x01",  # 3 echoes, RSSI, time
    b"sMN LMCstartmeas",
    b"sMN Run",
    b"sEN LMDscandata \x01",
    b"sEN InertialMeasurementUnit \x01",
)


# --------------------------------------------------------------------------- framing
def xor_checksum(payload: bytes) -> int:
    a = np.frombuffer(payload, dtype=np.uint8)
    return int(np.bitwise_xor.reduce(a)) if a.size else 0


def frame_cola_b(payload: bytes) -> bytes:
    """Wrap a CoLa B payload: STX x4, u32 BE length, payload, XOR checksum."""
    return STX4 + struct.pack(">I", len(payload)) + payload + bytes([xor_checksum(payload)])


def unframe_cola_b(frame: bytes) -> bytes:
    """Validate a complete CoLa B frame and return its payload."""
    if len(frame) < 9 or frame[:4] != STX4:
        raise ProtocolError("CoLa B frame must start with 02 02 02 02 and hold a length")
    (n,) = struct.unpack_from(">I", frame, 4)
    if n > MAX_COLA_B_PAYLOAD:
        raise ProtocolError(f"CoLa B length {n} exceeds {MAX_COLA_B_PAYLOAD}")
    if len(frame) != 9 + n:
        raise ProtocolError(f"CoLa B frame is {len(frame)} bytes, its length field says {9 + n}")
    payload = frame[8 : 8 + n]
    if xor_checksum(payload) != frame[8 + n]:
        raise ProtocolError("CoLa B checksum mismatch")
    return bytes(payload)


def frame_cola_a(payload: bytes) -> bytes:
    return b"\x02" + payload + b"\x03"


class SickFramer(BufferedFramer):
    """Resynchronising framer for a SOPAS stream carrying CoLa B frames (and CoLa A ones)."""

    def _next_frame(self) -> bytes | None:
        buf = self.buf
        while True:
            i = buf.find(b"\x02")
            if i < 0:
                if buf:
                    self._drop(len(buf))
                return None
            if i:
                self._drop(i)
            if len(buf) < 4:
                return None
            if buf[:4] == STX4:
                if len(buf) < 8:
                    return None
                (n,) = struct.unpack_from(">I", buf, 4)
                if n > MAX_COLA_B_PAYLOAD or n == 0:
                    self.stats.bad_length += 1
                    self._drop(1)
                    continue
                if len(buf) < 9 + n:
                    return None
                payload = bytes(buf[8 : 8 + n])
                if xor_checksum(payload) != buf[8 + n]:
                    self.stats.bad_checksum += 1
                    self._drop(1)
                    continue
                frame = bytes(buf[: 9 + n])
                del buf[: 9 + n]
                return frame
            # CoLa A: 0x02 printable... 0x03
            end = buf.find(b"\x03", 1, MAX_COLA_A_FRAME)
            nxt = buf.find(b"\x02", 1, end if end >= 0 else len(buf))
            if nxt > 0:
                self.stats.bad_length += 1
                self._drop(nxt)
                continue
            if end < 0:
                if len(buf) > MAX_COLA_A_FRAME:
                    self._drop(1)
                    continue
                return None
            frame = bytes(buf[: end + 1])
            del buf[: end + 1]
            return frame


def iter_frames(data: bytes) -> list[bytes]:
    """Split a whole byte string into frames strictly (garbage -> ProtocolError)."""
    out = []
    pos = 0
    n = len(data)
    while pos < n:
        if data.startswith(STX4, pos):
            if n - pos < 9:
                raise ProtocolError("truncated CoLa B frame")
            (ln,) = struct.unpack_from(">I", data, pos + 4)
            if ln > MAX_COLA_B_PAYLOAD:
                raise ProtocolError(f"CoLa B length {ln} exceeds {MAX_COLA_B_PAYLOAD}")
            end = pos + 9 + ln
            if end > n:
                raise ProtocolError("truncated CoLa B frame")
            out.append(data[pos:end])
            pos = end
        elif data[pos] == 0x02:
            end = data.find(b"\x03", pos + 1)
            if end < 0:
                raise ProtocolError("CoLa A frame without ETX (03)")
            out.append(data[pos : end + 1])
            pos = end + 1
        else:
            raise ProtocolError(f"byte {data[pos]:#04x} at offset {pos} does not start a CoLa frame")
    return out


# --------------------------------------------------------------------------- field readers
class _BinReader:
    """Bounds-checked big-endian reader over a CoLa B payload."""

    __slots__ = ("b", "p")

    def __init__(self, b: bytes, p: int) -> None:
        self.b = b
        self.p = p

    def _take(self, fmt: str, size: int):
        if self.p + size > len(self.b):
            raise ProtocolError(f"telegram truncated at byte {self.p} (needs {size} more)")
        v = struct.unpack_from(fmt, self.b, self.p)[0]
        self.p += size
        return v

    def unpack(self, st: struct.Struct) -> tuple:
        if self.p + st.size > len(self.b):
            raise ProtocolError(f"telegram truncated at byte {self.p} (needs {st.size} more)")
        v = st.unpack_from(self.b, self.p)
        self.p += st.size
        return v

    def u8(self) -> int:
        return self._take(">B", 1)

    def u16(self) -> int:
        return self._take(">H", 2)

    def i16(self) -> int:
        return self._take(">h", 2)

    def u32(self) -> int:
        return self._take(">I", 4)

    def i32(self) -> int:
        return self._take(">i", 4)

    def f32(self) -> float:
        return self._take(">f", 4)

    def text(self, n: int) -> str:
        if self.p + n > len(self.b):
            raise ProtocolError("telegram truncated in a text field")
        s = self.b[self.p : self.p + n]
        self.p += n
        return s.decode("latin-1")

    def array(self, n: int, itemsize: int) -> np.ndarray:
        if self.p + n * itemsize > len(self.b):
            raise ProtocolError(f"channel of {n} values runs past the telegram end")
        a = np.frombuffer(self.b, dtype=">u2" if itemsize == 2 else np.uint8, count=n, offset=self.p)
        self.p += n * itemsize
        return a

    def skip(self, n: int, itemsize: int) -> int:
        """Check that n values fit and step over them; the caller views them later (returns itemsize)."""
        if self.p + n * itemsize > len(self.b):
            raise ProtocolError(f"channel of {n} values runs past the telegram end")
        self.p += n * itemsize
        return itemsize

    def done(self) -> bool:
        return self.p >= len(self.b)


class _AsciiReader:
    """CoLa A token reader: every value is one space-separated token (numbers in hex)."""

    __slots__ = ("t", "p")

    def __init__(self, tokens: list[bytes], p: int) -> None:
        self.t = tokens
        self.p = p

    def _tok(self) -> bytes:
        if self.p >= len(self.t):
            raise ProtocolError("CoLa A telegram has too few fields")
        tok = self.t[self.p]
        self.p += 1
        return tok

    def _int(self, bits: int, signed: bool) -> int:
        tok = self._tok()
        try:
            if tok[:1] in (b"+", b"-"):
                v = int(tok, 10)  # decimal with sign (SOPAS allows it)
            else:
                v = int(tok, 16)
        except ValueError:
            raise ProtocolError(f"CoLa A field {tok[:16]!r} is not a number") from None
        if v < 0:
            v &= (1 << bits) - 1
        if v >> bits:
            raise ProtocolError(f"CoLa A field {tok[:16]!r} exceeds {bits} bits")
        if signed and v >> (bits - 1):
            v -= 1 << bits
        return v

    _CODES = {"B": (8, False), "H": (16, False), "h": (16, True), "I": (32, False), "i": (32, True)}

    def unpack(self, st: struct.Struct) -> tuple:
        out: list = []
        fmt = st.format.lstrip(">")
        for code in re.findall(r"\d*[A-Za-z]", fmt):
            c = code[-1]
            if c == "s":
                out.append(self._tok())
            elif c == "f":
                out.append(self.f32())
            else:
                out.append(self._int(*self._CODES[c]))
        return tuple(out)

    def u8(self) -> int:
        return self._int(8, False)

    def u16(self) -> int:
        return self._int(16, False)

    def i16(self) -> int:
        return self._int(16, True)

    def u32(self) -> int:
        return self._int(32, False)

    def i32(self) -> int:
        return self._int(32, True)

    def f32(self) -> float:
        return struct.unpack(">f", struct.pack(">I", self._int(32, False)))[0]

    def text(self, n: int) -> str:
        return self._tok().decode("latin-1")

    def array(self, n: int, itemsize: int) -> np.ndarray:
        if self.p + n > len(self.t):
            raise ProtocolError(f"channel of {n} values runs past the telegram end")
        toks = self.t[self.p : self.p + n]
        self.p += n
        try:
            a = np.array([int(x, 16) for x in toks], dtype=np.int64)
        except ValueError:
            raise ProtocolError("CoLa A channel value is not hex") from None
        if a.size and (a.min() < 0 or a.max() >= (1 << (8 * itemsize))):
            raise ProtocolError("CoLa A channel value out of range")
        return a

    def skip(self, n: int, itemsize: int) -> np.ndarray:
        return self.array(n, itemsize)

    def done(self) -> bool:
        return self.p >= len(self.t)


# --------------------------------------------------------------------------- LMDscandata
@dataclass(slots=True)
class ScanHeader:
    """The LMDscandata header fields kept for re-encoding (device units)."""

    version: int = 1
    device_number: int = 1
    serial_number: int = 0
    device_status: int = 0
    telegram_counter: int = 0
    scan_counter: int = 0
    time_since_startup_us: int = 0
    time_of_transmission_us: int = 0
    inputs: int = 0
    outputs: int = 0
    layer_cdeg: int = 0
    scan_frequency_chz: int = 5000
    measurement_frequency_hhz: int = 0


def _rows(r, chans: list[tuple], n: int) -> np.ndarray:
    """Channels (data, scale, offset, byte position) -> one (k, n) float64 array.

    CoLa B (`data` is the item size): channels of one kind follow each other at a fixed stride
    (21-byte header + data), so all k rows convert in one numpy call through a strided view of
    the telegram; CoLa A (`data` is the parsed array) rows are copied."""
    k = len(chans)
    out = np.empty((k, n))
    if isinstance(r, _BinReader):
        itemsize = chans[0][0]
        dt = np.dtype(">u2" if itemsize == 2 else np.uint8)
        stride = chans[1][3] - chans[0][3] if k > 1 else itemsize * n
        same = all(c[0] == itemsize for c in chans)
        if same and stride > 0 and all(chans[i + 1][3] - chans[i][3] == stride for i in range(k - 1)):
            view = np.ndarray((k, n), dtype=dt, buffer=r.b, offset=chans[0][3], strides=(stride, itemsize))
            out[...] = view
            return out
        for row, c in enumerate(chans):
            out[row] = np.frombuffer(r.b, dtype=">u2" if c[0] == 2 else np.uint8, count=n, offset=c[3])
        return out
    for row, c in enumerate(chans):
        out[row] = c[0]
    return out


_HEAD = struct.Struct(">HHIBBHHIIBBBBhIIH")  # status, inputs and outputs: 2 x u8 each (2 CoLa A tokens)
_CHAN = struct.Struct(">5sffiHH")
_TIME = struct.Struct(">HBBBBBI")


def _parse_scan(r, stamp: float | None, frame_id: str) -> LidarScan:
    h = ScanHeader()
    (h.version, h.device_number, h.serial_number, st_hi, st_lo, h.telegram_counter, h.scan_counter,
     h.time_since_startup_us, h.time_of_transmission_us, in_hi, in_lo, out_hi, out_lo, h.layer_cdeg,
     h.scan_frequency_chz, h.measurement_frequency_hhz, n_enc) = r.unpack(_HEAD)
    h.device_status = (st_hi << 8) | st_lo
    h.inputs, h.outputs = (in_hi << 8) | in_lo, (out_hi << 8) | out_lo
    if n_enc > MAX_ENCODERS:
        raise ProtocolError(f"{n_enc} encoders exceeds {MAX_ENCODERS}")
    for _ in range(n_enc):
        r.u32()
        r.u16()
    dist: dict[int, tuple] = {}  # echo -> (raw view, scale, offset); converted together below
    rssi: dict[int, tuple] = {}
    geometry: tuple[int, int, int] | None = None
    for itemsize in (2, 1):
        n_ch = r.u16()
        if n_ch > MAX_CHANNELS:
            raise ProtocolError(f"{n_ch} channels exceeds {MAX_CHANNELS}")
        for _ in range(n_ch):
            name_b, scale, offset, start, step, n = r.unpack(_CHAN)
            if n > MAX_POINTS:
                raise ProtocolError(f"{n} points exceeds {MAX_POINTS}")
            pos = r.p
            raw = r.skip(n, itemsize)  # CoLa B: bounds-checked, converted later in one call
            if not (math.isfinite(scale) and math.isfinite(offset)):
                raise ProtocolError("channel scale/offset not finite")
            if geometry is None:
                geometry = (start, step, n)
            elif geometry[2] != n:
                raise ProtocolError(f"a channel has {n} points, the first had {geometry[2]}")
            name = name_b.decode("latin-1")
            kind, idx = name[:4], name[4:]
            if kind not in ("DIST", "RSSI") or idx not in ("1", "2", "3", "4", "5"):
                continue  # ANGL, other content types: not used
            (dist if kind == "DIST" else rssi)[int(idx)] = (raw, scale, offset, pos)
    stamp_dev = h.time_since_startup_us * 1e-6
    # optional tail blocks: position, name, comment, time, event
    try:
        if not r.done() and r.u16() == 0:  # position (an unknown-size block if present: stop)
            if r.u16():  # name
                r.text(r.u8())
            if r.u16():  # comment
                r.text(r.u8())
            if r.u16():  # time
                y, mo, d, hh, mi, ss, us = r.unpack(_TIME)
                if 1 <= mo <= 12 and 1 <= d <= 31 and hh < 24 and mi < 60 and ss < 61 and us < 1_000_000:
                    stamp_dev = calendar.timegm((y, mo, d, hh, mi, ss, 0, 0, 0)) + us * 1e-6
    except ProtocolError:
        pass  # a short tail only costs the device clock; the scan itself is complete
    if geometry is None or not dist:
        raise ProtocolError("LMDscandata without a DIST channel")
    start, step, n = geometry
    echoes = sorted(dist)
    k = len(echoes)
    ranges = _rows(r, [dist[e] for e in echoes], n)
    missing = ranges == 0.0  # DIST 0: no echo
    scales = [dist[e][1] for e in echoes]
    offsets = [dist[e][2] for e in echoes]
    if all(v == scales[0] for v in scales) and not any(offsets):
        ranges *= scales[0] * 1e-3  # mm -> m
    else:
        ranges *= np.array(scales)[:, None] * 1e-3
        ranges += np.array(offsets)[:, None] * 1e-3
    ranges[missing] = np.nan
    if all(e in rssi for e in echoes):
        rs = _rows(r, [rssi[e] for e in echoes], n)
    else:
        rs = np.full((k, n), np.nan)
        for row, e in enumerate(echoes):
            if e in rssi:
                rs[row] = _rows(r, [rssi[e]], n)[0]
    for row, e in enumerate(echoes):
        if e in rssi and (rssi[e][1] != 1.0 or rssi[e][2] != 0.0):
            rs[row] = rs[row] * rssi[e][1] + rssi[e][2]
    scan = LidarScan(
        stamp=float(stamp if stamp is not None else stamp_dev),
        frame_id=frame_id,
        layer=MRS1000_LAYER_FIELDS.index(h.layer_cdeg) if h.layer_cdeg in MRS1000_LAYER_FIELDS else -1,
        elevation=math.radians(-h.layer_cdeg / 100.0),
        angle_min=math.radians(start / 10000.0 - 90.0),
        angle_increment=math.radians(step / 10000.0),
        ranges_m=ranges,
        rssi=rs,
    )
    return scan


def _parse_imu(r, stamp: float | None, frame_id: str) -> ImuSample:
    v = [r.f32() for _ in range(14)]
    t_us = r.u32()
    acc, gyro, quat_wxyz = v[0:3], v[3:6], v[9:13]
    return ImuSample(
        stamp=float(stamp if stamp is not None else t_us * 1e-6),
        frame_id=frame_id,
        linear_acceleration=np.array(acc),
        angular_velocity=np.array(gyro),
        orientation_xyzw=np.array([quat_wxyz[1], quat_wxyz[2], quat_wxyz[3], quat_wxyz[0]]),
        orientation_accuracy=float(v[13]),
        device_time_us=int(t_us),
    )


def decode_payload(payload: bytes, stamp: float | None = None, frame_id: str = "lidar") -> list:
    """Decode one CoLa B payload (without framing)."""
    sp = payload.find(b" ")
    if sp < 0:
        sp = len(payload)
    kind = payload[:sp]
    sp2 = payload.find(b" ", sp + 1)
    if sp2 < 0:
        sp2 = len(payload)
    name = payload[sp + 1 : sp2]
    body = sp2 + 1
    if kind == b"sSN" and name == b"LMDscandata":
        return [_parse_scan(_BinReader(payload, body), stamp, frame_id)]
    if kind == b"sSN" and name == b"InertialMeasurementUnit":
        return [_parse_imu(_BinReader(payload, body), stamp, "imu_link" if frame_id == "lidar" else frame_id)]
    if len(kind) != 3 or kind[:1] != b"s":
        raise ProtocolError(f"not a SOPAS telegram: {bytes(payload[:16])!r}")
    return [SopasReply(stamp=float(stamp or 0.0), frame_id=frame_id, kind=kind.decode("latin-1"),
                       name=name.decode("latin-1"), args=bytes(payload[body:]))]


def decode_cola_a(frame: bytes, stamp: float | None = None, frame_id: str = "lidar") -> list:
    """Decode one CoLa A frame ``02 ... 03``."""
    if len(frame) < 2 or frame[0] != 0x02 or frame[-1] != 0x03:
        raise ProtocolError("CoLa A frame must be 02 ... 03")
    if len(frame) > MAX_COLA_A_FRAME:
        raise ProtocolError("CoLa A frame too long")
    toks = frame[1:-1].split()
    if len(toks) < 2:
        raise ProtocolError("CoLa A telegram without a command name")
    if toks[0] == b"sSN" and toks[1] == b"LMDscandata":
        return [_parse_scan(_AsciiReader(toks, 2), stamp, frame_id)]
    if toks[0] == b"sSN" and toks[1] == b"InertialMeasurementUnit":
        return [_parse_imu(_AsciiReader(toks, 2), stamp, frame_id)]
    if len(toks[0]) != 3 or toks[0][:1] != b"s":
        raise ProtocolError(f"not a SOPAS telegram: {bytes(frame[:16])!r}")
    return [SopasReply(stamp=float(stamp or 0.0), frame_id=frame_id, kind=toks[0].decode("latin-1"),
                       name=toks[1].decode("latin-1"), args=b" ".join(toks[2:]))]


def decode_frame(frame: bytes, stamp: float | None = None, frame_id: str = "lidar") -> list:
    if frame[:4] == STX4:
        return decode_payload(unframe_cola_b(frame), stamp, frame_id)
    return decode_cola_a(frame, stamp, frame_id)


def decode(data: bytes, stamp: float | None = None, frame_id: str = "lidar") -> list:
    """Decode one or more complete CoLa A/B frames -> LidarScan / ImuSample / SopasReply.

    `stamp` overrides the device clock (time since start-up, or the telegram's time block).
    Raises only ProtocolError.
    """
    try:
        data = bytes(data)
        out: list = []
        for frame in iter_frames(data):
            out.extend(decode_frame(frame, stamp, frame_id))
        return out
    except ProtocolError:
        raise
    except (ValueError, struct.error, OverflowError, IndexError, UnicodeDecodeError) as exc:  # defensive
        raise ProtocolError(f"malformed SICK telegram: {exc}") from exc


# --------------------------------------------------------------------------- encoders
def _pack_channel(name: str, data: np.ndarray, itemsize: int, scale: float, start: int, step: int) -> bytes:
    head = name.encode("ascii") + struct.pack(">ffiHH", scale, 0.0, start, step, data.size)
    return head + data.astype(">u2" if itemsize == 2 else np.uint8).tobytes()


def encode_scan_payload(scan: LidarScan, header: ScanHeader | None = None) -> bytes:
    """Build the LMDscandata payload for `scan` (DIST in mm, u16; RSSI u8; layer, angles)."""
    h = header or ScanHeader()
    ranges = np.atleast_2d(np.asarray(scan.ranges_m, dtype=float))
    n_echo, n = ranges.shape
    if not 1 <= n_echo <= 5 or n > MAX_POINTS:
        raise ProtocolError(f"cannot encode {n_echo} echoes x {n} points")
    start = int(round((math.degrees(scan.angle_min) + 90.0) * 10000.0))
    step = int(round(math.degrees(scan.angle_increment) * 10000.0))
    if not 0 <= step <= 0xFFFF:
        raise ProtocolError(f"angle increment {scan.angle_increment} rad does not fit the step field")
    layer = layer_field(scan)
    t_us = int(h.time_since_startup_us or round(scan.stamp * 1e6)) & 0xFFFFFFFF
    out = bytearray(b"sSN LMDscandata ")
    out += struct.pack(">HHIBBHHIIHHhII", h.version, h.device_number, h.serial_number,
                       (h.device_status >> 8) & 0xFF, h.device_status & 0xFF, h.telegram_counter & 0xFFFF,
                       h.scan_counter & 0xFFFF, t_us, t_us, h.inputs, h.outputs, layer,
                       h.scan_frequency_chz, h.measurement_frequency_hhz)
    out += struct.pack(">H", 0)  # encoders
    mm = np.where(np.isfinite(ranges), np.rint(ranges * 1000.0), 0.0)
    scale = 1.0
    if mm.size and mm.max() > 0xFFFF:
        scale = 2.0  # MRS1000 switches to a 2 mm resolution beyond 65.535 m
        mm = np.rint(mm / 2.0)
    mm = np.clip(mm, 0, 0xFFFF)
    out += struct.pack(">H", n_echo)
    for k in range(n_echo):
        out += _pack_channel(f"DIST{k + 1}", mm[k], 2, scale, start, step)
    rssi = np.atleast_2d(np.asarray(scan.rssi, dtype=float)) if np.size(scan.rssi) else np.zeros((0, n))
    have_rssi = rssi.shape == ranges.shape and np.isfinite(rssi).all()
    if have_rssi:
        out += struct.pack(">H", n_echo)
        for k in range(n_echo):
            out += _pack_channel(f"RSSI{k + 1}", np.clip(np.rint(rssi[k]), 0, 255), 1, 1.0, start, step)
    else:
        out += struct.pack(">H", 0)
    out += struct.pack(">HHHH", 0, 0, 0, 0)  # position, name, comment, time: absent
    out += struct.pack(">H", 0)  # event info
    return bytes(out)


def encode_imu_payload(imu: ImuSample) -> bytes:
    x, y, z, w = (float(v) for v in imu.orientation_xyzw)
    vals = [*map(float, imu.linear_acceleration), *map(float, imu.angular_velocity), 0.0, 0.0, 0.0,
            w, x, y, z, float(imu.orientation_accuracy)]
    t_us = int(imu.device_time_us if imu.device_time_us >= 0 else round(imu.stamp * 1e6)) & 0xFFFFFFFF
    return b"sSN InertialMeasurementUnit " + struct.pack(">14fI", *vals, t_us)


def encode(msg, cola: str = "B", header: ScanHeader | None = None) -> bytes:
    """Encode a LidarScan / ImuSample / SopasReply into one CoLa B (or CoLa A) frame."""
    if isinstance(msg, LidarScan):
        payload = encode_scan_payload(msg, header)
    elif isinstance(msg, ImuSample):
        payload = encode_imu_payload(msg)
    elif isinstance(msg, SopasReply):
        payload = f"{msg.kind} {msg.name}".encode("latin-1") + ((b" " + msg.args) if msg.args else b"")
    else:
        raise ProtocolError(f"the SICK driver cannot encode {type(msg).__name__}")
    if cola == "B":
        return frame_cola_b(payload)
    if cola == "A":
        return frame_cola_a(binary_to_cola_a(payload))
    raise ProtocolError(f"cola must be 'A' or 'B', got {cola!r}")


def binary_to_cola_a(payload: bytes) -> bytes:
    """Re-express a binary LMDscandata/IMU payload as CoLa A tokens (for tests and the simulator)."""
    sp = payload.find(b" ")
    sp2 = payload.find(b" ", sp + 1)
    kind, name = payload[:sp], payload[sp + 1 : sp2 if sp2 >= 0 else len(payload)]
    if sp2 < 0:
        return payload
    body = payload[sp2 + 1 :]
    toks: list[str] = [kind.decode("latin-1"), name.decode("latin-1")]
    if kind in (b"sEA", b"sEN"):  # event (un)subscription: the binary state byte as a hex token
        return " ".join(toks + [f"{b:X}" for b in body]).encode()
    if name not in (b"InertialMeasurementUnit", b"LMDscandata"):
        if any(b < 0x20 or b > 0x7E for b in body):
            raise ProtocolError(f"SICK {kind.decode('latin-1')} {name.decode('latin-1')}: binary arguments "
                                "cannot be written as CoLa A without their types; encode it as CoLa B")
        return payload
    try:
        return _data_to_cola_a(name, body, toks)
    except (struct.error, ValueError, UnicodeDecodeError) as exc:
        raise ProtocolError(f"SICK {name.decode('latin-1')} payload is malformed: {exc}") from None


def _data_to_cola_a(name: bytes, body: bytes, toks: list[str]) -> bytes:
    if name == b"InertialMeasurementUnit":
        toks += [f"{v:X}" for v in struct.unpack(">15I", body[:60])]
        return " ".join(toks).encode()
    p = 0

    def take(fmt: str) -> int:
        nonlocal p
        v = struct.unpack_from(fmt, body, p)[0]
        p += struct.calcsize(fmt)
        return v

    for fmt in (">H", ">H", ">I", ">B", ">B", ">H", ">H", ">I", ">I", ">B", ">B", ">B", ">B", ">H", ">I", ">I"):
        toks.append(f"{take(fmt):X}")
    n_enc = take(">H")
    toks.append(f"{n_enc:X}")
    for _ in range(n_enc):
        toks += [f"{take('>I'):X}", f"{take('>H'):X}"]
    for itemsize in (2, 1):
        n_ch = take(">H")
        toks.append(f"{n_ch:X}")
        for _ in range(n_ch):
            toks.append(body[p : p + 5].decode())
            p += 5
            for fmt in (">I", ">I", ">I", ">H"):
                toks.append(f"{take(fmt):X}")
            n = take(">H")
            toks.append(f"{n:X}")
            arr = np.frombuffer(body, dtype=">u2" if itemsize == 2 else np.uint8, count=n, offset=p)
            p += n * itemsize
            toks += [f"{int(v):X}" for v in arr]
    while p + 2 <= len(body):
        toks.append(f"{take('>H'):X}")
    return " ".join(toks).encode()


def layer_field(scan: LidarScan) -> int:
    """The telegram's layer field [1/100 deg] of a scan: minus its elevation."""
    if not math.isfinite(scan.elevation):
        raise ProtocolError("LidarScan elevation is not finite")
    v = int(round(-math.degrees(scan.elevation) * 100.0))
    if not -32768 <= v <= 32767:
        raise ProtocolError(f"elevation {scan.elevation} rad does not fit the layer field")
    return v


def ros_frame_id(scan: LidarScan, echo: int) -> str:
    """sick_scan_xd's LaserScan frame id for (layer, echo): ``cloud_POS_250_DIST1`` etc.

    The sign and digits are those of the raw layer field (1/100 deg), not of the elevation:
    layer field 250 (elevation -2.5 deg) is ``POS_250``; -500 (elevation +5 deg) is ``NEG_500``.
    """
    field = layer_field(scan)
    return f"cloud_{'NEG' if field < 0 else 'POS'}_{abs(field):03d}_DIST{echo + 1}"


def sopas_command(text: bytes | str) -> bytes:
    """A start-up command (e.g. ``b"sMN LMCstartmeas"``) as a CoLa B frame."""
    if isinstance(text, str):
        text = text.encode("latin-1")
    return frame_cola_b(text)


# --------------------------------------------------------------------------- client session
_ANSWER = {"sMN": "sAN", "sWN": "sWA", "sRN": "sRA", "sEN": "sEA"}


class SickClient:
    """The host side of an MRS1000 on TCP port 2112 (CoLa B): start-up dialogue, then the stream.

    ``transport`` has ``read(n)`` / ``write(b)`` (a :class:`stream.TcpTransport`). Each command
    waits for its answer (sMN -> sAN, sWN -> sWA, sRN -> sRA, sEN -> sEA with the same name);
    scans and IMU samples arriving meanwhile are kept for :meth:`messages`. A ``sFA`` answer
    (the device's error telegram) raises ProtocolError.
    """

    def __init__(self, transport, frame_id: str = "lidar", timeout: float = 3.0) -> None:
        from .stream import StreamReader

        self.transport = transport
        self.timeout = timeout
        self.reader = StreamReader(transport, SickFramer(), lambda f: decode_frame(f, None, frame_id))
        self.pending: list = []

    def command(self, cmd: bytes) -> SopasReply:
        import time as _time

        from ..errors import TransportError

        kind, _, rest = cmd.partition(b" ")
        name = rest.split(b" ")[0].decode("latin-1")
        want = _ANSWER.get(kind.decode("latin-1"))
        if want is None:
            raise ProtocolError(f"not a SOPAS command: {cmd[:20]!r}")
        self.transport.write(frame_cola_b(cmd))
        t_end = _time.monotonic() + self.timeout
        while _time.monotonic() < t_end:
            for m in self.reader.poll():
                if isinstance(m, SopasReply) and m.kind == "sFA":
                    raise ProtocolError(f"MRS1000 refused {cmd.decode('latin-1', 'replace')[:40]!r}: sFA {m.name}")
                if isinstance(m, SopasReply) and m.kind == want and m.name == name:
                    return m
                if not isinstance(m, SopasReply):
                    self.pending.append(m)
        raise TransportError(f"MRS1000: no answer to {cmd.decode('latin-1', 'replace')[:40]!r} in {self.timeout} s")

    def start(self, commands: tuple[bytes, ...] = STARTUP_COMMANDS) -> list[SopasReply]:
        return [self.command(c) for c in commands]

    def messages(self, duration: float | None = None):
        """Scans and IMU samples (start() first); stops when the connection closes or `duration` ends."""
        while self.pending:
            yield self.pending.pop(0)
        for m in self.reader.messages(duration):
            if not isinstance(m, SopasReply):
                yield m
