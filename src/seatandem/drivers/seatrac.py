"""Blueprint Subsea SeaTrac X150 / X110 serial protocol.

Source: "SeaTrac X100 Series Serial Command Interface Reference" (UM-140-D00221, fw 1.2):
the message-format section (framing, checksum), 6.3.6 CID_E, 6.3.7 CST_E, 6.4 structures
(ACOFIX_T), CID_STATUS with STATUS_BITS_E, 7.6.9 CID_XCVR_FIX, 8.1 PING protocol messages, the
DAT protocol messages (CID_DAT_SEND, CID_DAT_RECEIVE). Field layouts were cross-read with a
public C++ driver of the X150.

Framing: a command is ``#`` + ASCII hex of [CID, payload...] + ASCII hex of the
CRC-16 (the ARC variant: poly 0xA001 reflected, init 0) over those *binary* bytes, sent LOW
byte first, + CR LF. Responses from the beacon start with ``$`` instead. The manual's example:
the bare command CID 0x15 is sent as ``#15C1CF`` (CRC 0xCFC1).

All multi-byte fields are little-endian; angles are deci-degrees, distances decimetres,
VOS dm/s, signal levels centibels; everything is SI at the API (radians, metres, seconds).

ACOFIX_T (structure in 6.4): u8 dest, u8 src, u8 flags, u8 msg type, i16 yaw, i16 pitch, i16 roll,
u16 depth local, u16 VOS, i16 RSSI; then by flag bits:
- bit 0 RANGE_VALID: u32 range count (16 kHz ticks), i32 range time (100 ns), u16 dist (dm);
- bit 1 USBL_VALID: u8 channels (<= 4), i16 x channels RSSI (cB), i16 azimuth (ddeg),
  i16 elevation (ddeg), i16 fit error (1/100);
- bit 2 POSITION_VALID: i16 easting, i16 northing, i16 depth (dm);
- bit 3 POSITION_ENHANCED, bit 4 POSITION_FLT_ERROR (flags only).

Mapping to :class:`messages.UsblFix` (head frame FRD, elevation positive DOWN): azimuth
is the device azimuth (0..360 deg clockwise from the head's forward mark, wrapped to
[-pi, pi)); ``elevation = -device elevation`` because the beacon's elevation is taken as
positive ABOVE its horizontal plane (ASSUMPTION, see ``DEVICE_ELEVATION_POSITIVE_UP``;
check it on the bench with a beacon held below the head); ``position_xyz`` is the device's
N/E/depth offset rotated into the head frame with the ACOFIX attitude (yaw, pitch, roll), so
the magnetic-north reference cancels.
"""

from __future__ import annotations

import math
import struct

import numpy as np

from ..errors import ProtocolError
from ..frames import rot_zyx, ssa
from ..messages import Attitude, Depth, UsblFix
from .messages import (AcoFix, SeatracDatReceive, SeatracDatSend, SeatracFixMessage, SeatracPingError,
                       SeatracPingSend, SeatracSendStatus, SeatracStatus, SeatracStatusRequest)
from .stream import LineFramer

# CID_E (6.3.6)
CID_SYS_ALIVE = 0x01
CID_SYS_INFO = 0x02
CID_STATUS = 0x10
CID_XCVR_FIX = 0x39
CID_PING_SEND = 0x40
CID_PING_REQ = 0x41
CID_PING_RESP = 0x42
CID_PING_ERROR = 0x43
CID_DAT_SEND = 0x60
CID_DAT_RECEIVE = 0x61

# CST_E (6.3.7), the ones a GNC user meets
CST_OK = 0x00
CST_FAIL = 0x01
CST_CMD_PARAM_MISSING = 0x04
CST_CMD_PARAM_INVALID = 0x05
CST_XCVR_BUSY = 0x30
CST_XCVR_RESP_TIMEOUT = 0x34
CST_XCVR_RESP_ERROR = 0x35
CST_XCVR_RESP_WRONG = 0x36

# AMSGTYPE_E (acoustic message type)
MSG_OWAY, MSG_OWAYU, MSG_REQ, MSG_RESP, MSG_REQU, MSG_RESPU, MSG_REQX, MSG_RESPX = range(8)

# STATUS_BITS_E (CID_STATUS output selection) and the block sizes they append
STATUS_ENVIRONMENT = 0x01  # u16 supply mV, i16 temp ddegC, i32 pressure mbar, i32 depth dm, u16 VOS dm/s
STATUS_ATTITUDE = 0x02  # i16 yaw, pitch, roll ddeg
STATUS_MAG_CAL = 0x04  # u8 buf %, u8 valid, u32 age s, u8 fit %
STATUS_ACC_CAL = 0x08  # 6 x i16 limits
STATUS_AHRS_RAW_DATA = 0x10  # 9 x i16
STATUS_AHRS_COMP_DATA = 0x20  # 9 x f32
_STATUS_EXTRA_SIZES = ((STATUS_MAG_CAL, 7), (STATUS_ACC_CAL, 12), (STATUS_AHRS_RAW_DATA, 18), (STATUS_AHRS_COMP_DATA, 36))

#: The beacon's elevation is positive above its horizontal plane (assumption, module docstring).
DEVICE_ELEVATION_POSITIVE_UP = True

MAX_LINE = 2 + 2 * 256 + 4 + 2  # sync + hex of <= 256 bytes + CRC + CRLF (largest message ~ 200 B)
MAX_DAT = 31  # DAT payload limit (CID_DAT_SEND: PACKET_LEN 0..31)

_D = math.pi / 1800.0  # deci-degree -> rad


# --------------------------------------------------------------------------- CRC and framing
def _crc_table() -> list[int]:
    table = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0xA001 if c & 1 else c >> 1
        table.append(c)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16/ARC (poly 0x8005 reflected = 0xA001, init 0, no final XOR), as the manual's framing."""
    c = 0
    for b in data:
        c = (c >> 8) ^ _CRC_TABLE[(c ^ b) & 0xFF]
    return c


def frame(binary: bytes, sync: str = "#") -> bytes:
    """``#`` (command) or ``$`` (response) + hex(binary) + hex(CRC low byte, high byte) + CRLF."""
    if sync not in ("#", "$"):
        raise ProtocolError(f"SeaTrac sync must be '#' or '$', got {sync!r}")
    c = crc16(binary)
    return (sync + binary.hex().upper() + f"{c & 0xFF:02X}{c >> 8:02X}").encode("ascii") + b"\r\n"


def unframe(line: bytes) -> tuple[str, bytes]:
    """Validate one line; return (sync, binary message [CID, payload...])."""
    line = bytes(line).rstrip(b"\r\n")
    if len(line) > MAX_LINE:
        raise ProtocolError(f"SeaTrac line longer than {MAX_LINE} characters")
    if len(line) < 7 or line[:1] not in (b"#", b"$"):
        raise ProtocolError("SeaTrac message must be #/$ + CID + CRC in hex")
    hexpart = line[1:]
    if len(hexpart) % 2:
        raise ProtocolError("SeaTrac message has an odd number of hex digits")
    try:
        raw = bytes.fromhex(hexpart.decode("ascii"))
    except (ValueError, UnicodeDecodeError):
        raise ProtocolError("SeaTrac message is not ASCII hex") from None
    if len(hexpart) != 2 * len(raw):  # fromhex skips spaces; the wire has none
        raise ProtocolError("SeaTrac message contains spaces")
    body, crc = raw[:-2], raw[-2] | (raw[-1] << 8)
    if crc16(body) != crc:
        raise ProtocolError(f"SeaTrac CRC mismatch: sent {crc:04X}, computed {crc16(body):04X}")
    return line[:1].decode(), body


class SeatracFramer(LineFramer):
    """Lines starting with ``#`` or ``$``; junk and cut lines between them are dropped."""

    def __init__(self) -> None:
        super().__init__(b"#$", MAX_LINE)


# --------------------------------------------------------------------------- ACOFIX_T
class _R:
    __slots__ = ("b", "p")

    def __init__(self, b: bytes, p: int = 0) -> None:
        self.b, self.p = b, p

    def take(self, fmt: str):
        size = struct.calcsize("<" + fmt)
        if self.p + size > len(self.b):
            raise ProtocolError(f"SeaTrac message truncated at byte {self.p}")
        v = struct.unpack_from("<" + fmt, self.b, self.p)
        self.p += size
        return v

    def bytes(self, n: int) -> bytes:
        if self.p + n > len(self.b):
            raise ProtocolError("SeaTrac message truncated in a data field")
        v = self.b[self.p : self.p + n]
        self.p += n
        return bytes(v)

    def end(self) -> None:
        if self.p != len(self.b):
            raise ProtocolError(f"SeaTrac message has {len(self.b) - self.p} unexpected trailing bytes")


def _parse_acofix(r: _R) -> AcoFix:
    dest, src, flags, mtype, yaw, pitch, roll, depth, vos, rssi = r.take("BBBBhhhHHh")
    f = AcoFix(dest_id=dest, src_id=src, msg_type=mtype, yaw=yaw * _D, pitch=pitch * _D, roll=roll * _D,
               depth_local_m=depth / 10.0, vos_mps=vos / 10.0, rssi_db=rssi / 10.0,
               range_valid=bool(flags & 1), usbl_valid=bool(flags & 2), position_valid=bool(flags & 4),
               position_enhanced=bool(flags & 8), position_flt_error=bool(flags & 16))
    if flags & 0xE0:
        raise ProtocolError(f"ACOFIX flags {flags:#04x} set reserved bits 5..7")
    if f.range_valid:
        count, t, dist = r.take("IiH")
        f.range_count, f.range_time_s, f.range_m = count, t * 1e-7, dist / 10.0
    if f.usbl_valid:
        (nch,) = r.take("B")
        if nch > 4:
            raise ProtocolError(f"ACOFIX USBL channel count {nch} > 4")
        rs = r.take("h" * nch) if nch else ()
        az, el, fit = r.take("hhh")
        f.usbl_rssi_db = tuple(v / 10.0 for v in rs)
        f.azimuth_device, f.elevation_device, f.fit_error = az * _D, el * _D, fit / 100.0
    if f.position_valid:
        e, n, d = r.take("hhh")
        f.east_m, f.north_m, f.depth_m = e / 10.0, n / 10.0, d / 10.0
    return f


def _i16(x: float, scale: float, what: str) -> int:
    v = int(round(x * scale))
    if not -32768 <= v <= 32767:
        raise ProtocolError(f"{what} = {x} does not fit its int16 field")
    return v


def _u16(x: float, scale: float, what: str) -> int:
    v = int(round(x * scale))
    if not 0 <= v <= 0xFFFF:
        raise ProtocolError(f"{what} = {x} does not fit its uint16 field")
    return v


def _pack_acofix(f: AcoFix) -> bytes:
    flags = (f.range_valid * 1) | (f.usbl_valid * 2) | (f.position_valid * 4) | (f.position_enhanced * 8) \
        | (f.position_flt_error * 16)
    out = struct.pack("<BBBBhhhHHh", f.dest_id, f.src_id, flags, f.msg_type, _i16(f.yaw, 1 / _D, "yaw"),
                      _i16(f.pitch, 1 / _D, "pitch"), _i16(f.roll, 1 / _D, "roll"),
                      _u16(f.depth_local_m, 10, "depth_local_m"), _u16(f.vos_mps, 10, "vos_mps"),
                      _i16(f.rssi_db, 10, "rssi_db"))
    if f.range_valid:
        out += struct.pack("<IiH", f.range_count, int(round(f.range_time_s * 1e7)), _u16(f.range_m, 10, "range_m"))
    if f.usbl_valid:
        if len(f.usbl_rssi_db) > 4:
            raise ProtocolError("at most 4 USBL channels")
        out += struct.pack("<B", len(f.usbl_rssi_db))
        out += b"".join(struct.pack("<h", _i16(v, 10, "usbl_rssi_db")) for v in f.usbl_rssi_db)
        out += struct.pack("<hhh", _i16(f.azimuth_device, 1 / _D, "azimuth"),
                           _i16(f.elevation_device, 1 / _D, "elevation"), _i16(f.fit_error, 100, "fit_error"))
    if f.position_valid:
        out += struct.pack("<hhh", _i16(f.east_m, 10, "east_m"), _i16(f.north_m, 10, "north_m"),
                           _i16(f.depth_m, 10, "depth_m"))
    return out


def acofix_to_usbl_fix(f: AcoFix, stamp: float, frame_id: str = "usbl", measurement_time: float = math.nan) -> UsblFix:
    """ACOFIX_T -> messages.UsblFix (head FRD frame, elevation positive down; module docstring)."""
    fix = UsblFix(stamp=stamp, frame_id=frame_id, beacon_id=f.src_id, rssi_db=f.rssi_db,
                  range_valid=f.range_valid, usbl_valid=f.usbl_valid, position_valid=f.position_valid,
                  position_enhanced=f.position_enhanced, measurement_time=measurement_time)
    if f.range_valid:
        fix.range_m = f.range_m
    if f.usbl_valid:
        fix.azimuth = float(ssa(f.azimuth_device))
        fix.elevation = -f.elevation_device if DEVICE_ELEVATION_POSITIVE_UP else f.elevation_device
        fix.fit_error = f.fit_error
    if f.position_valid:
        ned = np.array([f.north_m, f.east_m, f.depth_m - f.depth_local_m])
        fix.position_xyz = rot_zyx(f.roll, f.pitch, f.yaw).T @ ned
        if f.position_enhanced:
            fix.remote_depth_m = f.depth_m
    return fix


# --------------------------------------------------------------------------- messages
def _decode_body(sync: str, b: bytes, stamp: float, frame_id: str) -> list:
    if not b:
        raise ProtocolError("SeaTrac message without a CID")
    cid = b[0]
    r = _R(b, 1)
    if sync == "#":  # commands (host -> beacon)
        if cid == CID_PING_SEND:
            dest, mtype = r.take("BB")
            r.end()
            return [SeatracPingSend(stamp, frame_id, dest, mtype)]
        if cid == CID_STATUS:
            (flags,) = r.take("B")
            r.end()
            return [SeatracStatusRequest(stamp, frame_id, flags)]
        if cid == CID_DAT_SEND:
            dest, mtype, n = r.take("BBB")
            if n > MAX_DAT:
                raise ProtocolError(f"DAT length {n} > {MAX_DAT}")
            data = r.bytes(n)
            r.end()
            return [SeatracDatSend(stamp, frame_id, dest, data, mtype)]
        raise ProtocolError(f"unsupported SeaTrac command CID {cid:#04x}")
    # responses / events (beacon -> host)
    if cid in (CID_PING_SEND, CID_DAT_SEND):
        status, beacon = r.take("BB")
        r.end()
        return [SeatracSendStatus(stamp, frame_id, cid, status, beacon)]
    if cid in (CID_PING_REQ, CID_PING_RESP, CID_XCVR_FIX):
        fix = _parse_acofix(r)
        r.end()
        return [SeatracFixMessage(stamp, frame_id, cid, fix)]
    if cid == CID_PING_ERROR:
        status, beacon = r.take("BB")
        r.end()
        return [SeatracPingError(stamp, frame_id, status, beacon)]
    if cid == CID_DAT_RECEIVE:
        fix = _parse_acofix(r)
        ack, n = r.take("BB")
        if n > MAX_DAT:
            raise ProtocolError(f"DAT length {n} > {MAX_DAT}")
        data = r.bytes(n)
        r.end()
        return [SeatracDatReceive(stamp, frame_id, fix, bool(ack), data)]
    if cid == CID_STATUS:
        flags, ts = r.take("BQ")
        if flags & 0xC0:
            raise ProtocolError(f"CID_STATUS output flags {flags:#04x} set reserved bits 6..7")
        st = SeatracStatus(stamp, frame_id, flags, ts / 1000.0)
        if flags & STATUS_ENVIRONMENT:
            sup, temp, pres, dep, vos = r.take("HhiiH")
            st.supply_v, st.temperature_c, st.pressure_bar = sup / 1000.0, temp / 10.0, pres / 1000.0
            st.depth_m, st.vos_mps = dep / 10.0, vos / 10.0
        if flags & STATUS_ATTITUDE:
            y, p, ro = r.take("hhh")
            st.yaw, st.pitch, st.roll = y * _D, p * _D, ro * _D
        extra = b""
        for bit, size in _STATUS_EXTRA_SIZES:
            if flags & bit:
                extra += r.bytes(size)
        st.extra = extra
        r.end()
        return [st]
    raise ProtocolError(f"unsupported SeaTrac response CID {cid:#04x}")


def decode_line(line: bytes, stamp: float = 0.0, frame_id: str = "usbl") -> list:
    sync, body = unframe(line)
    return _decode_body(sync, body, stamp, frame_id)


def decode(data: bytes, stamp: float = 0.0, frame_id: str = "usbl") -> list:
    """Decode one or more CRLF-terminated SeaTrac lines. Raises only ProtocolError."""
    try:
        data = bytes(data)
        out: list = []
        for line in data.split(b"\n"):
            line = line.rstrip(b"\r")
            if line:
                out.extend(decode_line(line, stamp, frame_id))
        return out
    except ProtocolError:
        raise
    except (ValueError, struct.error, IndexError, OverflowError) as exc:  # defensive
        raise ProtocolError(f"malformed SeaTrac message: {exc}") from exc


def encode(msg) -> bytes:
    """Encode a SeaTrac driver message into one framed line (commands ``#``, responses ``$``)."""
    try:
        if isinstance(msg, SeatracPingSend):
            return frame(struct.pack("<BBB", CID_PING_SEND, msg.dest_id, msg.msg_type), "#")
        if isinstance(msg, SeatracStatusRequest):
            return frame(struct.pack("<BB", CID_STATUS, msg.output_flags), "#")
        if isinstance(msg, SeatracDatSend):
            if len(msg.data) > MAX_DAT:
                raise ProtocolError(f"DAT payload of {len(msg.data)} bytes > {MAX_DAT}")
            return frame(struct.pack("<BBBB", CID_DAT_SEND, msg.dest_id, msg.msg_type, len(msg.data)) + msg.data, "#")
        if isinstance(msg, SeatracSendStatus):
            return frame(struct.pack("<BBB", msg.cid, msg.status, msg.beacon_id), "$")
        if isinstance(msg, SeatracFixMessage):
            return frame(bytes([msg.cid]) + _pack_acofix(msg.fix), "$")
        if isinstance(msg, SeatracPingError):
            return frame(struct.pack("<BBB", CID_PING_ERROR, msg.status, msg.beacon_id), "$")
        if isinstance(msg, SeatracDatReceive):
            if len(msg.data) > MAX_DAT:
                raise ProtocolError(f"DAT payload of {len(msg.data)} bytes > {MAX_DAT}")
            return frame(bytes([CID_DAT_RECEIVE]) + _pack_acofix(msg.fix)
                         + struct.pack("<BB", int(msg.ack), len(msg.data)) + msg.data, "$")
        if isinstance(msg, SeatracStatus):
            out = struct.pack("<BBQ", CID_STATUS, msg.output_flags, int(round(msg.timestamp_s * 1000)))
            if msg.output_flags & STATUS_ENVIRONMENT:
                out += struct.pack("<HhiiH", _u16(msg.supply_v, 1000, "supply_v"),
                                   _i16(msg.temperature_c, 10, "temperature_c"), int(round(msg.pressure_bar * 1000)),
                                   int(round(msg.depth_m * 10)), _u16(msg.vos_mps, 10, "vos_mps"))
            if msg.output_flags & STATUS_ATTITUDE:
                out += struct.pack("<hhh", _i16(msg.yaw, 1 / _D, "yaw"), _i16(msg.pitch, 1 / _D, "pitch"),
                                   _i16(msg.roll, 1 / _D, "roll"))
            need = sum(size for bit, size in _STATUS_EXTRA_SIZES if msg.output_flags & bit)
            if len(msg.extra) != need:
                raise ProtocolError(f"CID_STATUS flags {msg.output_flags:#04x} need {need} extra bytes, "
                                    f"got {len(msg.extra)}")
            return frame(out + msg.extra, "$")
    except (struct.error, ValueError, OverflowError) as exc:
        raise ProtocolError(f"cannot encode {type(msg).__name__}: {exc}") from exc
    raise ProtocolError(f"the SeaTrac driver cannot encode {type(msg).__name__}")


def to_gnc(msg, frame_id: str = "usbl") -> list:
    """Driver messages -> the shared GNC messages (UsblFix from fixes; Attitude/Depth from status)."""
    if isinstance(msg, (SeatracFixMessage, SeatracDatReceive)):
        return [acofix_to_usbl_fix(msg.fix, msg.stamp, frame_id)]
    if isinstance(msg, SeatracStatus):
        out: list = []
        if msg.output_flags & STATUS_ATTITUDE:
            out.append(Attitude(msg.stamp, frame_id, msg.roll, msg.pitch, msg.yaw))
        if msg.output_flags & STATUS_ENVIRONMENT:
            out.append(Depth(msg.stamp, frame_id, msg.depth_m))
        return out
    return []


# --------------------------------------------------------------------------- /target over DAT
_TARGET = struct.Struct("<cBHdiiii")  # 28 bytes <= the 31-byte DAT payload


def pack_target(t) -> bytes:
    """A messages.Target as a DAT payload (this project's layout, 28 bytes, little-endian):
    'T', version 1, u16 target id, f64 stamp [s], i32 north/east [mm], i32 lat/lon [1e-7 deg]
    (0x7FFFFFFF when unknown). For /target to a surfaced AUV without a tether."""
    def e7(v: float) -> int:
        return 0x7FFFFFFF if not math.isfinite(v) else int(round(v * 1e7))

    try:
        return _TARGET.pack(b"T", 1, t.target_id & 0xFFFF, float(t.stamp), int(round(t.north * 1000)),
                            int(round(t.east * 1000)), e7(t.lat_deg), e7(t.lon_deg))
    except struct.error as exc:
        raise ProtocolError(f"target does not fit the DAT layout: {exc}") from exc


def unpack_target(data: bytes, frame_id: str = "ned"):
    """The inverse of :func:`pack_target` -> messages.Target."""
    from ..messages import Target

    if len(data) != _TARGET.size or data[:2] != b"T\x01":
        raise ProtocolError("not a /target DAT payload (28 bytes starting 'T', version 1)")
    _, _, tid, stamp, n_mm, e_mm, lat, lon = _TARGET.unpack(data)
    if not math.isfinite(stamp):
        raise ProtocolError("/target stamp is not finite")
    return Target(stamp=stamp, frame_id=frame_id, north=n_mm / 1000.0, east=e_mm / 1000.0,
                  lat_deg=math.nan if lat == 0x7FFFFFFF else lat / 1e7,
                  lon_deg=math.nan if lon == 0x7FFFFFFF else lon / 1e7, target_id=tid)


class SeatracLink:
    """Host side of a SeaTrac beacon on a serial transport (``read``/``write``): ping a beacon
    for a USBL fix, send and receive DAT datagrams. No threads: each call reads until its answer."""

    def __init__(self, transport, frame_id: str = "usbl", clock=None, timeout: float = 3.0) -> None:
        import time as _time

        from .stream import StreamReader

        self.transport = transport
        self.frame_id = frame_id
        self.clock = clock or _time.monotonic
        self.timeout = timeout
        self.reader = StreamReader(transport, SeatracFramer(), lambda ln: decode_line(ln, self.clock(), frame_id))
        self.received: list = []  # messages that arrived while waiting for something else

    def _wait(self, pred):
        from ..errors import TransportError

        t_end = self.clock() + self.timeout
        while self.clock() < t_end:
            for m in self.reader.poll():
                if pred(m):
                    return m
                self.received.append(m)
        raise TransportError(f"SeaTrac: no answer within {self.timeout} s")

    def ping(self, dest_id: int, msg_type: int = MSG_REQU) -> UsblFix | None:
        """CID_PING_SEND; the PING_RESP fix as a UsblFix, or None on PING_ERROR (e.g. timeout)."""
        self.transport.write(encode(SeatracPingSend(0.0, self.frame_id, dest_id, msg_type)))
        ack = self._wait(lambda m: isinstance(m, SeatracSendStatus) and m.cid == CID_PING_SEND)
        if ack.status != CST_OK:
            raise ProtocolError(f"CID_PING_SEND refused with status {ack.status:#04x}")
        m = self._wait(lambda m: isinstance(m, SeatracPingError)
                       or (isinstance(m, SeatracFixMessage) and m.cid == CID_PING_RESP))
        if isinstance(m, SeatracPingError):
            return None
        return acofix_to_usbl_fix(m.fix, m.stamp, self.frame_id)

    def send_target(self, target, dest_id: int, msg_type: int = MSG_OWAY) -> None:
        """Send a /target as a DAT datagram (:func:`pack_target`)."""
        self.transport.write(encode(SeatracDatSend(0.0, self.frame_id, dest_id, pack_target(target), msg_type)))
        ack = self._wait(lambda m: isinstance(m, SeatracSendStatus) and m.cid == CID_DAT_SEND)
        if ack.status != CST_OK:
            raise ProtocolError(f"CID_DAT_SEND refused with status {ack.status:#04x}")
