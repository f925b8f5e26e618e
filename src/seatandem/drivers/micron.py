"""Tritech Micron mechanical scanning sonar: the SeaNet serial protocol.

Source: Tritech "SeaNet Low Level Protocol" (DSP/ARCNET packet format, mtHeadCommand,
mtHeadData, mtAlive, mtVersionData), cross-read with public drivers of the Micron (the layouts
below are written from the protocol description, not copied).

Packet (all words little-endian)::

    0     '@' (0x40)
    1-4   hex length: 4 ASCII hex digits = the binary length below
    5-6   binary length u16 = packet length - 6 (from this field up to, not incl., the LF)
    7     source node (Tx)      8  destination node (Rx); the host is 255, the head 2
    9     byte count = packet length - 11 (for a long mtHeadData over 255: 0 is sent, and
          0 or the low byte is accepted)
    10    message type          11 sequence (0x80 = last/only packet)    12 the sonar's node
          (the destination of a host command, the source of a head reply)
    13..  message body          last: LF (0x0A)

There is no checksum in SeaNet; a packet is accepted only when '@', both lengths, the byte
count and the closing LF agree. Lengths are checked against ``MAX_PACKET`` before waiting.

Bodies (offsets from the start of the packet):
- mtAlive (4): 13 spare, 14-17 head time [ms], 18-19 motor position [1/16 grad], 20 head info.
- mtVersionData (1): 13 software version, 14 info bits, 15-16 unique id, 17-20 program
  length, 21-22 checksum, 23 spare.
- mtHeadCommand (19), the 82-byte V3B form (13 = 0x1D) or the 66-byte normal form (13 = 1):
  14-15 HdCtrl, 16 head type, 17-32 TxN/RxN ch1/ch2 (4 x u32), 33-34 Tx pulse length,
  35-36 RangeScale [dm], 37-38 LeftLim, 39-40 RightLim [1/16 grad], 41 ADSpan, 42 ADLow,
  43-44 IGain ch1/ch2 (0..210), 45-48 Slope ch1/ch2, 49 MoTime [10 us], 50 Step [1/16 grad],
  51-52 ADInterval [640 ns], 53-54 NBins, 55-56 MaxADBuf, 57-58 Lockout, 59-60 MinorAxisDir,
  61 MajorAxisPan, 62 Ctl2, 63-64 ScanZ; V3B: 65-66 ADSpan ch1/2, 67-68 ADLow ch1/2,
  69-70 IGain ch1/2, 71-72 ADC set point, 73-76 Slope ch1/2, 77-80 slope delay ch1/2.
- mtSendData (25): 13-16 host time [ms].
- mtHeadData (2): 13-14 total byte count, 15 device type, 16 head status, 17 sweep code,
  18-19 HdCtrl, 20-21 RangeScale (bits 0-13 value [0.1 unit], bits 14-15 unit: m, ft,
  fathom, yard), 22-25 TxN, 26 gain, 27-28 slope, 29 ADSpan, 30 ADLow, 31-32 heading offset,
  33-34 ADInterval, 35-36 LeftLim, 37-38 RightLim, 39 step, 40-41 bearing [1/16 grad],
  42-43 data bytes, 44.. bins (8-bit: one per byte; 4-bit: two per byte, first bin in the
  HIGH nibble), then LF.

Angles: 6400 units of 1/16 gradian per turn. ``SonarBeam.bearing`` is the bearing from the
head's zero mark, clockwise, minus ``bearing_offset`` (pass 3200 for a head mounted with its
180-degree mark forward), negated when HdCtrl bit 3 (invert, head upside down) is set.
"""

from __future__ import annotations

import math
import struct
import time as _time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ProtocolError, TransportError
from ..messages import SonarBeam
from .messages import MicronAlive, MicronCommand, MicronHeader, MicronParams, MicronVersion
from .stream import BufferedFramer, StreamReader

MT_VERSION_DATA = 1
MT_HEAD_DATA = 2
MT_ALIVE = 4
MT_BB_USER_DATA = 6
MT_REBOOT = 16
MT_HEAD_COMMAND = 19
MT_SEND_VERSION = 23
MT_SEND_BB_USER = 24
MT_SEND_DATA = 25
MT_STOP_ALIVE = 66

HOST_NODE = 255
HEAD_NODE = 2
MAX_PACKET = 8192  # a 1500-bin 8-bit mtHeadData is ~1550 bytes
MAX_BINS = 1500
GRAD16_PER_TURN = 6400
_G2R = 2.0 * math.pi / GRAD16_PER_TURN
_UNIT_M = (1.0, 0.3048, 1.8288, 0.9144)  # metres, feet, fathoms, yards
HDCTRL_ADC8ON = 0x0001
HDCTRL_CONT = 0x0002
HDCTRL_SCANRIGHT = 0x0004
HDCTRL_INVERT = 0x0008


# --------------------------------------------------------------------------- packet framing
def pack(mtype: int, body: bytes, src: int, dst: int, seq: int = 0x80) -> bytes:
    n_total = 13 + len(body) + 1
    binlen = n_total - 6
    if n_total > MAX_PACKET:
        raise ProtocolError(f"SeaNet packet of {n_total} bytes exceeds {MAX_PACKET}")
    count = n_total - 11
    if count > 255:
        count = 0
    node = dst if src == HOST_NODE else src  # byte 12 names the sonar node in both directions
    return (b"@" + f"{binlen:04X}".encode() + struct.pack("<HBBBBBB", binlen, src, dst, count, mtype, seq, node)
            + body + b"\n")


def unpack(pkt: bytes) -> tuple[MicronHeader, int, bytes]:
    """Validate one whole packet; return (header, message type, body)."""
    n = len(pkt)
    if n < 14 or pkt[0] != 0x40:
        raise ProtocolError("SeaNet packet must start with '@' and hold a 13-byte header")
    if n > MAX_PACKET:
        raise ProtocolError(f"SeaNet packet longer than {MAX_PACKET}")
    try:
        hexlen = int(pkt[1:5].decode("ascii"), 16)
    except (ValueError, UnicodeDecodeError):
        raise ProtocolError("SeaNet hex length is not 4 hex digits") from None
    if not all(c in b"0123456789ABCDEFabcdef" for c in pkt[1:5]):
        raise ProtocolError("SeaNet hex length is not 4 hex digits")
    binlen, src, dst, count, mtype, seq, node = struct.unpack_from("<HBBBBBB", pkt, 5)
    if hexlen != binlen:
        raise ProtocolError(f"SeaNet hex length {hexlen} != binary length {binlen}")
    if binlen + 6 != n:
        raise ProtocolError(f"SeaNet packet is {n} bytes, its length says {binlen + 6}")
    if count != n - 11 and not (n - 11 > 255 and count in (0, (n - 11) & 0xFF)):
        raise ProtocolError(f"SeaNet byte count {count} != {n - 11}")
    if pkt[-1] != 0x0A:
        raise ProtocolError("SeaNet packet does not end with LF")
    if node != (dst if src == HOST_NODE else src):
        raise ProtocolError(f"SeaNet node byte {node} does not name the sonar node ({src} -> {dst})")
    return MicronHeader(src, dst, seq), mtype, bytes(pkt[13:-1])


class MicronFramer(BufferedFramer):
    """Resynchronising SeaNet framer: '@', consistent lengths (<= MAX_PACKET), LF at the end."""

    def _next_frame(self) -> bytes | None:
        buf = self.buf
        while True:
            i = buf.find(b"@")
            if i < 0:
                if buf:
                    self._drop(len(buf))
                return None
            if i:
                self._drop(i)
            if len(buf) < 7:
                return None
            try:
                hexlen = int(bytes(buf[1:5]).decode("ascii"), 16)
                ok = all(c in b"0123456789ABCDEFabcdef" for c in buf[1:5])
            except (ValueError, UnicodeDecodeError):
                ok, hexlen = False, -1
            binlen = buf[5] | (buf[6] << 8)
            if not ok or hexlen != binlen or binlen + 6 > MAX_PACKET or binlen < 8:
                self.stats.bad_length += 1
                self._drop(1)
                continue
            n = binlen + 6
            if len(buf) < n:
                return None
            pkt = bytes(buf[:n])
            try:
                unpack(pkt)
            except ProtocolError:
                self.stats.bad_checksum += 1  # inconsistent packet: no checksum in SeaNet
                self._drop(1)
                continue
            del buf[:n]
            return pkt


def iter_packets(data: bytes) -> list[bytes]:
    """Split back-to-back packets strictly."""
    out = []
    pos = 0
    n = len(data)
    while pos < n:
        if n - pos < 7 or data[pos] != 0x40:
            raise ProtocolError(f"no SeaNet packet at offset {pos}")
        binlen = data[pos + 5] | (data[pos + 6] << 8)
        if binlen + 6 > MAX_PACKET:
            raise ProtocolError(f"SeaNet length {binlen} exceeds {MAX_PACKET}")
        end = pos + binlen + 6
        if end > n:
            raise ProtocolError("truncated SeaNet packet")
        out.append(data[pos:end])
        pos = end
    return out


# --------------------------------------------------------------------------- parameters
def _g16(rad: float, what: str, lo: int = 0, hi: int = GRAD16_PER_TURN - 1) -> int:
    v = int(round(rad / _G2R))
    if not lo <= v <= hi:
        raise ProtocolError(f"{what} = {rad} rad is outside {lo}..{hi} x 1/16 grad")
    return v


def ad_interval_units(p: MicronParams) -> int:
    """ADInterval in 640 ns units: the sampling period of one bin, 2 R / (c N)."""
    if math.isfinite(p.ad_interval_s):
        t = p.ad_interval_s
    else:
        t = 2.0 * p.range_m / p.vos_mps / p.n_bins
    v = int(math.floor(t / 640e-9 + 0.5))
    if not 1 <= v <= 0xFFFF:
        raise ProtocolError(f"ADInterval {v} (x 640 ns) out of range")
    return v


_HC_FMT = struct.Struct("<BHBIIIIHHHHBBBBHHBBHHHHHBBH")
_HC_V3B = struct.Struct("<BBBBBBHHHHH")


def encode_head_command(p: MicronParams, src: int = HOST_NODE) -> bytes:
    """mtHeadCommand (V3B, 82 bytes) from SI parameters."""
    if not 0.0 <= p.gain <= 1.0:
        raise ProtocolError(f"gain {p.gain} outside 0..1")
    if not 1 <= p.n_bins <= MAX_BINS:
        raise ProtocolError(f"n_bins {p.n_bins} outside 1..{MAX_BINS}")
    if not 0.1 <= p.range_m <= 1600.0:
        raise ProtocolError(f"range_m {p.range_m} outside 0.1..1600")
    step = _g16(p.step, "step", 1, 255)
    igain = int(round(p.gain * 210))
    rng_dm = int(round(p.range_m * 10))
    mo = int(round(p.mo_time_s / 10e-6))
    if not 0 <= mo <= 255:
        raise ProtocolError(f"mo_time_s {p.mo_time_s} out of range")
    for name in ("ad_span", "ad_low"):
        if not 0 <= getattr(p, name) <= 255:
            raise ProtocolError(f"{name} {getattr(p, name)} outside 0..255")
    body = _HC_FMT.pack(0x1D, p.hd_ctrl & 0xFFFF, 11, 0x02999999, 0x05666666, 0x063D70A3, 0x090A3D70, 40,
                        rng_dm, _g16(p.left_limit, "left_limit"), _g16(p.right_limit, "right_limit"),
                        p.ad_span, p.ad_low, igain, igain, 90, 125, mo, step, ad_interval_units(p), p.n_bins,
                        1000, 919, 1600, 1, 0, 0)
    body += _HC_V3B.pack(p.ad_span, p.ad_span, p.ad_low, p.ad_low, igain, igain, 0, 90, 125, 0, 0)
    return pack(MT_HEAD_COMMAND, body, src, HEAD_NODE if src == HOST_NODE else HOST_NODE)


def decode_head_command(body: bytes, stamp: float, frame_id: str, vos_mps: float = 1500.0) -> MicronParams:
    if len(body) not in (_HC_FMT.size, _HC_FMT.size + _HC_V3B.size):
        raise ProtocolError(f"mtHeadCommand body of {len(body)} bytes (expected {_HC_FMT.size} or "
                            f"{_HC_FMT.size + _HC_V3B.size})")
    (v3b, hd_ctrl, _ht, _t1, _t2, _r1, _r2, _pl, rng_dm, llim, rlim, ad_span, ad_low, ig1, _ig2, _s1, _s2, mo,
     step, adi, nbins, *_rest) = _HC_FMT.unpack_from(body, 0)
    if (v3b == 0x1D) != (len(body) > _HC_FMT.size):
        raise ProtocolError("mtHeadCommand type byte does not match its length")
    if not 1 <= nbins <= MAX_BINS or ig1 > 210 or llim >= GRAD16_PER_TURN or rlim >= GRAD16_PER_TURN:
        raise ProtocolError("mtHeadCommand field out of range")
    if rng_dm == 0 or step == 0 or adi == 0:
        raise ProtocolError("mtHeadCommand with zero range, step or ADInterval")
    return MicronParams(stamp=stamp, frame_id=frame_id, range_m=rng_dm / 10.0, gain=ig1 / 210.0, step=step * _G2R,
                        left_limit=llim * _G2R, right_limit=rlim * _G2R, ad_span=ad_span, ad_low=ad_low,
                        n_bins=nbins, ad_interval_s=adi * 640e-9, hd_ctrl=hd_ctrl, mo_time_s=mo * 10e-6,
                        vos_mps=vos_mps)


# --------------------------------------------------------------------------- head data
_HD_FMT = struct.Struct("<HBBBHHIBHBBHHHHBHH")  # offsets 13..43


@dataclass(slots=True)
class HeadDataInfo:
    """mtHeadData fields beyond SonarBeam (device units), for re-encoding and diagnostics."""

    head_status: int = 0x10
    sweep_code: int = 0
    hd_ctrl: int = 0x2383
    gain: int = 84
    ad_span: int = 81
    ad_low: int = 8
    ad_interval: int = 141
    left_lim: int = 0
    right_lim: int = 6399
    step: int = 16
    bearing: int = 0


def decode_head_data(body: bytes, stamp: float, frame_id: str, bearing_offset: int = 0) -> SonarBeam:
    if len(body) < _HD_FMT.size:
        raise ProtocolError(f"mtHeadData body of {len(body)} bytes is shorter than its {_HD_FMT.size}-byte header")
    (_total, _dev, _status, _sweep, hd_ctrl, rng, _txn, _gain, _slope, _ad_span, _ad_low, _hoff, _adi, _llim, _rlim, _step,
     bearing, dbytes) = _HD_FMT.unpack_from(body, 0)
    if dbytes > MAX_BINS or len(body) != _HD_FMT.size + dbytes:
        raise ProtocolError(f"mtHeadData says {dbytes} data bytes, carries {len(body) - _HD_FMT.size}")
    # `total` (13-14) is informational: the data-bytes count and the packet length are what we check
    if bearing >= GRAD16_PER_TURN:
        raise ProtocolError(f"bearing {bearing} >= 6400")
    data = np.frombuffer(body, dtype=np.uint8, count=dbytes, offset=_HD_FMT.size)
    if hd_ctrl & HDCTRL_ADC8ON:
        bins = data.copy()
    else:
        bins = np.empty(2 * dbytes, dtype=np.uint8)
        bins[0::2] = data >> 4
        bins[1::2] = data & 0x0F
        bins *= 17  # 0..15 -> 0..255
    n = bins.size
    range_m = (rng & 0x3FFF) / 10.0 * _UNIT_M[rng >> 14]
    b = ((bearing - bearing_offset) % GRAD16_PER_TURN) * _G2R
    if hd_ctrl & HDCTRL_INVERT:
        b = -b
    b = (b + math.pi) % (2 * math.pi) - math.pi
    ranges = (np.arange(n) + 0.5) * (range_m / n) if n else np.zeros(0)
    return SonarBeam(stamp=stamp, frame_id=frame_id, bearing=b, ranges_m=ranges, intensities=bins,
                     range_max_m=range_m)


def encode_head_data(beam: SonarBeam, info: HeadDataInfo | None = None, bearing_offset: int = 0,
                     src: int = HEAD_NODE) -> bytes:
    """mtHeadData for `beam` (8-bit bins if HdCtrl bit 0 is set in `info`, else 4-bit)."""
    info = info or HeadDataInfo()
    bins = np.asarray(beam.intensities)
    if bins.size > MAX_BINS or (bins.size and (bins.min() < 0 or bins.max() > 255)):
        raise ProtocolError("SonarBeam intensities must be 0..255 and at most 1500 bins")
    if info.hd_ctrl & HDCTRL_ADC8ON:
        data = bins.astype(np.uint8).tobytes()
    else:
        q = np.clip(np.rint(bins / 17.0), 0, 15).astype(np.uint8)
        if q.size % 2:
            q = np.append(q, 0)
        data = ((q[0::2] << 4) | q[1::2]).astype(np.uint8).tobytes()
    b = beam.bearing if not info.hd_ctrl & HDCTRL_INVERT else -beam.bearing
    bearing = (int(round(b / _G2R)) + bearing_offset) % GRAD16_PER_TURN
    rng = int(round(beam.range_max_m * 10))
    if not 0 < rng < 0x4000:
        raise ProtocolError(f"range_max_m {beam.range_max_m} does not fit RangeScale")
    body = _HD_FMT.pack(_HD_FMT.size + len(data) - 2, 11, info.head_status, info.sweep_code, info.hd_ctrl, rng,
                        0x02999999, info.gain, 90, info.ad_span, info.ad_low, 0, info.ad_interval, info.left_lim,
                        info.right_lim, info.step, bearing, len(data)) + data
    return pack(MT_HEAD_DATA, body, src, HOST_NODE)


# --------------------------------------------------------------------------- decode / encode
def decode_packet(pkt: bytes, stamp: float = 0.0, frame_id: str = "sonar", bearing_offset: int = 0) -> list:
    hdr, mtype, body = unpack(pkt)
    if mtype == MT_HEAD_DATA:
        return [decode_head_data(body, stamp, frame_id, bearing_offset)]
    if mtype == MT_ALIVE:
        if len(body) != 8:
            raise ProtocolError(f"mtAlive body of {len(body)} bytes (expected 8)")
        _spare, t_ms, motor, info = struct.unpack("<BIHB", body)
        return [MicronAlive(stamp, frame_id, t_ms / 1000.0, motor, info, hdr.src)]
    if mtype == MT_VERSION_DATA:
        if len(body) != 11:
            raise ProtocolError(f"mtVersionData body of {len(body)} bytes (expected 11)")
        sw, info, uid, plen, csum, _spare = struct.unpack("<BBHIHB", body)
        return [MicronVersion(stamp, frame_id, sw, info, uid, plen, csum, hdr.src)]
    if mtype == MT_HEAD_COMMAND:
        return [replace(decode_head_command(body, stamp, frame_id), node=hdr.dst)]
    if mtype == MT_SEND_DATA:
        if len(body) != 4:
            raise ProtocolError(f"mtSendData body of {len(body)} bytes (expected 4)")
        return [MicronCommand(stamp, frame_id, mtype, hdr.dst, struct.unpack("<I", body)[0])]
    if mtype in (MT_SEND_VERSION, MT_REBOOT, MT_SEND_BB_USER, MT_STOP_ALIVE):
        if body:
            raise ProtocolError(f"SeaNet message {mtype} takes no body")
        return [MicronCommand(stamp, frame_id, mtype, hdr.dst)]
    raise ProtocolError(f"unsupported SeaNet message type {mtype}")


def decode(data: bytes, stamp: float = 0.0, frame_id: str = "sonar", bearing_offset: int = 0) -> list:
    """Decode one or more whole SeaNet packets. Raises only ProtocolError."""
    try:
        out: list = []
        for pkt in iter_packets(bytes(data)):
            out.extend(decode_packet(pkt, stamp, frame_id, bearing_offset))
        return out
    except ProtocolError:
        raise
    except (ValueError, struct.error, IndexError, OverflowError) as exc:  # defensive
        raise ProtocolError(f"malformed SeaNet packet: {exc}") from exc


def encode(msg, info: HeadDataInfo | None = None, bearing_offset: int = 0) -> bytes:
    """Encode a SonarBeam (mtHeadData), MicronAlive, MicronVersion, MicronParams or MicronCommand."""
    try:
        if isinstance(msg, SonarBeam):
            return encode_head_data(msg, info, bearing_offset)
        if isinstance(msg, MicronAlive):
            body = struct.pack("<BIHB", 0x80, int(round(msg.head_time_s * 1000)) & 0xFFFFFFFF,
                               msg.motor_pos_grad16 & 0xFFFF, msg.head_info & 0xFF)
            return pack(MT_ALIVE, body, msg.node, HOST_NODE)
        if isinstance(msg, MicronVersion):
            body = struct.pack("<BBHIHB", msg.software_version, msg.info_bits, msg.unique_id, msg.program_length,
                               msg.checksum, 0)
            return pack(MT_VERSION_DATA, body, msg.node, HOST_NODE)
        if isinstance(msg, MicronParams):
            pkt = bytearray(encode_head_command(msg))
            pkt[8] = msg.node
            return bytes(pkt)
        if isinstance(msg, MicronCommand):
            body = struct.pack("<I", msg.time_ms & 0xFFFFFFFF) if msg.mtype == MT_SEND_DATA else b""
            return pack(msg.mtype, body, HOST_NODE, msg.node)
    except (struct.error, ValueError, OverflowError) as exc:
        raise ProtocolError(f"cannot encode {type(msg).__name__}: {exc}") from exc
    raise ProtocolError(f"the Micron driver cannot encode {type(msg).__name__}")


# --------------------------------------------------------------------------- session
class MicronSession:
    """Host side of a Micron session: alive -> version -> parameters -> data loop.

    ``transport`` has ``read(n)`` (returns b"" on timeout) and ``write(b)``. The session is
    half duplex, as SeaNet: one mtSendData, then the head's mtHeadData replies.
    """

    def __init__(self, transport, params: MicronParams, frame_id: str = "sonar", bearing_offset: int = 0,
                 clock: Callable[[], float] = _time.monotonic, timeout: float = 2.0) -> None:
        self.transport = transport
        self.params = params
        self.frame_id = frame_id
        self.clock = clock
        self.timeout = timeout
        self.reader = StreamReader(transport, MicronFramer(), self._decode)
        self.bearing_offset = bearing_offset
        self.version: MicronVersion | None = None
        self.state = "wait_alive"
        self._pending: list = []

    def _decode(self, pkt: bytes) -> list:
        return decode_packet(pkt, self.clock(), self.frame_id, self.bearing_offset)

    def _wait(self, pred: Callable[[object], bool]):
        t_end = self.clock() + self.timeout
        while True:
            while self._pending:
                m = self._pending.pop(0)
                if pred(m):
                    return m
            if self.clock() > t_end:
                raise TransportError(f"Micron session: timeout in state {self.state}")
            self._pending.extend(self.reader.poll())

    def start(self) -> MicronVersion:
        """Wait for mtAlive, ask the version, send the parameters, wait for the head to accept them."""
        self.state = "wait_alive"
        self._wait(lambda m: isinstance(m, MicronAlive))
        self.state = "wait_version"
        self.transport.write(encode(MicronCommand(0.0, self.frame_id, MT_SEND_VERSION)))
        self.version = self._wait(lambda m: isinstance(m, MicronVersion))
        self.state = "wait_params"
        self.transport.write(encode_head_command(self.params))
        self._wait(lambda m: isinstance(m, MicronAlive) and not m.no_params)
        self.state = "scanning"
        return self.version

    def ping(self) -> SonarBeam:
        """One mtSendData -> the next mtHeadData as a SonarBeam."""
        if self.state != "scanning":
            raise TransportError("Micron session: call start() first")
        t_ms = int(self.clock() * 1000) & 0xFFFFFFFF
        self.transport.write(encode(MicronCommand(0.0, self.frame_id, MT_SEND_DATA, HEAD_NODE, t_ms)))
        return self._wait(lambda m: isinstance(m, SonarBeam))

    def scan(self, n: int) -> list[SonarBeam]:
        return [self.ping() for _ in range(n)]


class FakeMicronHead:
    """A simulated Micron head behind a transport interface (``read``/``write``), for tests.

    Answers like the device: sends mtAlive (no params) until configured, mtVersionData to
    mtSendVersion, an mtAlive with params accepted to mtHeadCommand, and one mtHeadData per
    mtSendData, stepping the head between the sector limits. `echo(bearing, ranges) -> uint8`
    gives each ping's bins. `garbage` bytes are injected before every reply (resync tests).
    """

    def __init__(self, echo: Callable[[float, np.ndarray], np.ndarray] | None = None, garbage: bytes = b"",
                 version: MicronVersion | None = None) -> None:
        self.echo = echo or (lambda b, r: np.clip(255 * np.exp(-((r - 5.0) ** 2)), 0, 255).astype(np.uint8))
        self.garbage = garbage
        self.version = version or MicronVersion(0.0, "sonar", software_version=0x15, info_bits=0x01,
                                                unique_id=0x1234, program_length=54321, checksum=0xBEEF)
        self.params: MicronParams | None = None
        self.position = 0
        self.direction = 1
        self.time_ms = 0
        self.out = bytearray()
        self.framer = MicronFramer()
        self.received: list = []

    def _reply(self, pkt: bytes) -> None:
        self.out += self.garbage + pkt

    def write(self, data: bytes) -> int:
        for pkt in self.framer.feed(data):
            (msg,) = decode_packet(pkt)
            self.received.append(msg)
            if isinstance(msg, MicronCommand) and msg.mtype == MT_SEND_VERSION:
                self._reply(encode(self.version))
            elif isinstance(msg, MicronParams):
                self.params = msg
                self.position = int(round(msg.left_limit / _G2R))
                self._reply(encode(MicronAlive(0.0, "sonar", self.time_ms / 1000, self.position, 0x80 | 0x08)))
            elif isinstance(msg, MicronCommand) and msg.mtype == MT_SEND_DATA and self.params is not None:
                p = self.params
                ranges = (np.arange(p.n_bins) + 0.5) * (p.range_m / p.n_bins)
                bearing = self.position * _G2R
                beam = SonarBeam(0.0, "sonar", bearing, ranges, np.asarray(self.echo(bearing, ranges), np.uint8),
                                 p.range_m)
                info = HeadDataInfo(hd_ctrl=p.hd_ctrl, ad_span=p.ad_span, ad_low=p.ad_low,
                                    step=int(round(p.step / _G2R)), bearing=self.position,
                                    left_lim=int(round(p.left_limit / _G2R)), right_lim=int(round(p.right_limit / _G2R)))
                self._reply(encode_head_data(beam, info))
                self._advance()
        return len(data)

    def _advance(self) -> None:
        """Step the head: a continuous scan (HdCtrl bit 1) wraps from the right limit to the
        left one; a sector scan sweeps back and forth between the limits."""
        p = self.params
        step = int(round(p.step / _G2R))
        lo, hi = int(round(p.left_limit / _G2R)), int(round(p.right_limit / _G2R))
        if p.hd_ctrl & HDCTRL_CONT:
            self.position += step
            if self.position > hi:
                self.position = lo
        else:
            nxt = self.position + self.direction * step
            if not lo <= nxt <= hi:
                self.direction = -self.direction
                nxt = self.position + self.direction * step
            self.position = min(max(nxt, lo), hi)
        self.time_ms += 20

    def read(self, n: int = 4096) -> bytes:
        if not self.out and self.params is None:
            self.time_ms += 1000
            self._reply(encode(MicronAlive(0.0, "sonar", self.time_ms / 1000, 0, 0x40)))
        chunk = bytes(self.out[:n])
        del self.out[:n]
        return chunk
