"""NMEA 0183 for a GPS-compass: GGA, RMC, HDT, THS, PASHR; checksums; a tolerant line reader.

Source: NMEA 0183 v4.10 (sentence layouts GGA, RMC, HDT, THS), the gpsd NMEA reference
("NMEA Revealed", E. S. Raymond) for PASHR (Ashtech/OxTS/Applanix heading-roll-pitch-heave).
A sentence is ``$TTSSS,f1,f2,...*hh\\r\\n``: ``hh`` = XOR of the bytes between ``$`` and ``*``.

Decoded messages (SI inside):
- GGA  -> GnssFix (lat/lon [deg], alt = MSL altitude [m], fix quality, satellites, HDOP)
- RMC  -> GnssFix with speed over ground [m/s] (knots * 1852/3600) and course [rad, true];
          a ``V`` (void) status gives ``fix_quality`` 0
- HDT  -> Heading [rad, true]
- THS  -> Heading [rad, true]; mode ``V`` (not valid) gives ``valid=False``
- PASHR -> Attitude (yaw = true heading, roll, pitch [rad]; heave is dropped)

``stamp`` is seconds of the UTC day from the sentence time field (``hhmmss.ss``), plus the
RMC date's epoch day when a date is present; a caller that knows the date may pass
``day_epoch`` (UTC seconds of midnight) to get epoch stamps from GGA/PASHR too.

The strict :func:`decode` raises ProtocolError on anything malformed (a missing checksum is
allowed only with ``require_checksum=False``); :class:`NmeaReader` is the tolerant side.
"""

from __future__ import annotations

import calendar
import math

import numpy as np

from ..errors import ProtocolError
from ..messages import Attitude, GnssFix, Heading
from .stream import LineFramer, StreamReader

MAX_SENTENCE = 82 + 40  # NMEA's 82-character limit, with slack for long proprietary sentences
KNOT = 1852.0 / 3600.0
_D2R = math.pi / 180.0
_HEX = "0123456789ABCDEF"


def checksum(body: str | bytes) -> int:
    """XOR of the characters between ``$`` and ``*`` (NMEA 0183 section 5.2.1)."""
    if isinstance(body, str):
        body = body.encode("latin-1")
    n = len(body)
    if n == 0:
        return 0
    x = int.from_bytes(body, "little")
    width = 1 << (n - 1).bit_length()  # bytes, a power of two >= n
    while width > 1:  # fold: XOR the high half onto the low half
        width >>= 1
        x = (x >> (8 * width)) ^ (x & ((1 << (8 * width)) - 1))
    return x


def _num(s: str, what: str) -> float:
    if not s:
        return math.nan
    try:
        v = float(s)
    except ValueError:
        raise ProtocolError(f"{what} {s[:20]!r} is not a number") from None
    if not math.isfinite(v):
        raise ProtocolError(f"{what} {s[:20]!r} is not finite")
    return v


def _latlon(value: str, hemi: str, is_lat: bool) -> float:
    if not value:
        return math.nan
    v = _num(value, "latitude" if is_lat else "longitude")
    deg = math.floor(v / 100.0)
    minutes = v - 100.0 * deg
    if minutes >= 60.0 or v < 0:
        raise ProtocolError(f"bad ddmm.mmmm field {value[:20]!r}")
    x = deg + minutes / 60.0
    if is_lat:
        if hemi not in ("N", "S") or x > 90.0:
            raise ProtocolError(f"bad latitude {value[:20]!r},{hemi[:3]!r}")
        return -x if hemi == "S" else x
    if hemi not in ("E", "W") or x > 180.0:
        raise ProtocolError(f"bad longitude {value[:20]!r},{hemi[:3]!r}")
    return -x if hemi == "W" else x


def _tod(s: str) -> float:
    """hhmmss.ss -> seconds of the day (NaN if empty)."""
    if not s:
        return math.nan
    try:
        if not s[:6].isdigit() or len(s) < 6:
            raise ValueError
        v = float(s)
    except ValueError:
        raise ProtocolError(f"bad time field {s[:20]!r}") from None
    hh = v // 10000.0
    mm = (v // 100.0) % 100.0
    ss = v - hh * 10000.0 - mm * 100.0
    if hh > 23.0 or mm > 59.0 or not 0.0 <= ss < 61.0:
        raise ProtocolError(f"bad time field {s[:20]!r}")
    return hh * 3600.0 + mm * 60.0 + ss


def _date(s: str) -> float:
    """ddmmyy -> UTC epoch seconds of that midnight (years 80..99 -> 19xx)."""
    if len(s) != 6 or not s.isdigit():
        raise ProtocolError(f"bad date field {s[:20]!r}")
    d, m, y = int(s[0:2]), int(s[2:4]), int(s[4:6])
    if not (1 <= d <= 31 and 1 <= m <= 12):
        raise ProtocolError(f"bad date field {s!r}")
    y += 1900 if y >= 80 else 2000
    return float(calendar.timegm((y, m, d, 0, 0, 0, 0, 0, 0)))


def split_sentence(line: str | bytes, require_checksum: bool = True, _xor=None) -> tuple[list[str], bool]:
    """Validate one sentence; return its fields and whether it carried a checksum.

    (`_xor(i, j)`, used by :func:`decode` on many lines at once, gives the XOR of the line's
    characters i..j-1 from a prefix table.)
    """
    if isinstance(line, (bytes, bytearray)):
        try:
            line = bytes(line).decode("ascii")
        except UnicodeDecodeError:
            raise ProtocolError("NMEA sentence is not ASCII") from None
    line = line.rstrip("\r\n")
    if len(line) > MAX_SENTENCE:
        raise ProtocolError(f"NMEA sentence longer than {MAX_SENTENCE} characters")
    if not line or line[0] not in "$!":
        raise ProtocolError("NMEA sentence must start with $ or !")
    star = line.rfind("*")
    if star < 0:
        if require_checksum:
            raise ProtocolError("NMEA sentence without checksum")
        body, has = line[1:], False
    else:
        body = line[1:star]
        cs = line[star + 1 :]
        sent = int(cs, 16) if len(cs) == 2 and cs[0] in _HEXCHARS and cs[1] in _HEXCHARS else -1
        if sent < 0:
            raise ProtocolError(f"bad checksum field {cs[:8]!r}")
        calc = _xor(1, star) if _xor is not None else checksum(body)
        if sent != calc:
            raise ProtocolError(f"NMEA checksum mismatch: sent {cs}, computed {calc:02X}")
        has = True
    fields = body.split(",")
    if len(fields[0]) < 3:
        raise ProtocolError(f"bad NMEA address {fields[0][:10]!r}")
    return fields, has


_HEXCHARS = frozenset("0123456789ABCDEFabcdef")
_HEXVAL = {a + b: int(a + b, 16) for a in "0123456789ABCDEFabcdef" for b in "0123456789ABCDEFabcdef"}


def _need(f: list[str], n: int, kind: str) -> None:
    if len(f) < n:
        raise ProtocolError(f"{kind} has {len(f) - 1} fields, needs {n - 1}")


def decode_sentence(line: str | bytes, frame_id: str = "gnss", day_epoch: float = 0.0,
                    require_checksum: bool = True, stamp: float | None = None) -> list:
    """Decode one sentence. Unknown sentence types decode to an empty list.

    `stamp` (e.g. the receive time) replaces the sentence's own time; HDT/THS carry no time
    and get NaN without it.
    """
    out = _decode_fields(split_sentence(line, require_checksum)[0], frame_id, day_epoch)
    if stamp is not None:
        for m in out:
            m.stamp = stamp
    return out


def _gga(f: list[str], frame_id: str, day_epoch: float) -> list:
    _need(f, 10, "GGA")
    q = f[6]
    if q and not q.isdigit():
        raise ProtocolError(f"bad GGA quality {q[:5]!r}")
    nsat = f[7]
    if nsat and not nsat.isdigit():
        raise ProtocolError(f"bad GGA satellite count {nsat[:5]!r}")
    return [GnssFix(day_epoch + _tod(f[1]), frame_id, _latlon(f[2], f[3], True), _latlon(f[4], f[5], False),
                    _num(f[9], "altitude"), int(q) if q else 0, int(nsat) if nsat else 0, _num(f[8], "HDOP"))]


def _rmc(f: list[str], frame_id: str, day_epoch: float) -> list:
    _need(f, 10, "RMC")
    status = f[2]
    if status not in ("A", "V"):
        raise ProtocolError(f"bad RMC status {status[:3]!r}")
    day = _date(f[9]) if f[9] else day_epoch
    sog = _num(f[7], "speed")
    cog = _num(f[8], "course")
    return [GnssFix(day + _tod(f[1]), frame_id, _latlon(f[3], f[4], True), _latlon(f[5], f[6], False), math.nan,
                    1 if status == "A" else 0, 0, math.nan, sog * KNOT, cog * _D2R)]


def _hdt(f: list[str], frame_id: str, day_epoch: float) -> list:
    _need(f, 3, "HDT")
    if f[2] not in ("T", ""):
        raise ProtocolError(f"HDT reference must be T, got {f[2][:3]!r}")
    h = _num(f[1], "heading")
    return [Heading(math.nan, frame_id, h * _D2R, math.isfinite(h))]


def _ths(f: list[str], frame_id: str, day_epoch: float) -> list:
    _need(f, 3, "THS")
    mode = f[2]
    if mode not in ("A", "E", "M", "S", "V"):
        raise ProtocolError(f"bad THS mode {mode[:3]!r}")
    h = _num(f[1], "heading")
    return [Heading(math.nan, frame_id, h * _D2R, mode != "V" and math.isfinite(h))]


def _pashr(f: list[str], frame_id: str, day_epoch: float) -> list:
    if len(f) < 7:
        raise ProtocolError("PASHR needs 6 fields")
    if f[3] not in ("T", ""):
        raise ProtocolError(f"PASHR heading must be true (T), got {f[3][:3]!r}")
    try:
        h = float(f[2]) if f[2] else math.nan
        roll = float(f[4]) if f[4] else math.nan
        pitch = float(f[5]) if f[5] else math.nan
    except ValueError:
        raise ProtocolError("PASHR angle is not a number") from None
    if math.isinf(h + roll + pitch):
        raise ProtocolError("PASHR angle is not finite")
    return [Attitude(day_epoch + _tod(f[1]), frame_id, roll * _D2R, pitch * _D2R, h * _D2R)]


#: sentence type (address without the talker; proprietary ones whole) -> decoder
HANDLERS = {"GGA": _gga, "RMC": _rmc, "HDT": _hdt, "THS": _ths, "PASHR": _pashr}


def _kind(addr: str) -> str:
    return addr if addr[0] == "P" else addr[2:]


def _decode_fields(f: list[str], frame_id: str, day_epoch: float) -> list:
    fn = HANDLERS.get(_kind(f[0]))
    return fn(f, frame_id, day_epoch) if fn is not None else []


def decode(data: bytes | str, frame_id: str = "gnss", day_epoch: float = 0.0,
           require_checksum: bool = True, stamp: float | None = None) -> list:
    """Decode one or more sentences (one per line; empty lines ignored). Raises only ProtocolError.

    Checksums of all lines come from one vectorised prefix-XOR over the buffer.
    """
    try:
        if isinstance(data, str):
            if not data.isascii():
                raise ProtocolError("NMEA data is not ASCII")
            raw = data.encode("ascii")
            text = data
        else:
            raw = bytes(data)
            if not raw.isascii():
                raise ProtocolError("NMEA data is not ASCII")
            text = raw.decode("ascii")
        if not raw:
            return []
        px = np.bitwise_xor.accumulate(np.frombuffer(raw, dtype=np.uint8)).tobytes()
        out: list = []
        pos = 0
        hexval = _HEXVAL
        handlers = HANDLERS
        crlf = text.count("\r\n") == text.count("\n")  # the usual device stream: split on CR LF at once
        sep_len = 2 if crlf else 1
        if crlf and text.endswith("\r"):
            text = text[:-1]  # a last line ended by a lone CR
        for line in text.split("\r\n" if crlf else "\n"):
            start = pos
            pos += len(line) + sep_len
            if not crlf and line[-1:] == "\r":
                line = line[:-1]
            if line:
                if len(line) > MAX_SENTENCE or line[0] not in "$!":
                    raise ProtocolError("NMEA sentence must start with $ or ! and be at most "
                                        f"{MAX_SENTENCE} characters: {line[:20]!r}")
                star = line.rfind("*")
                if star < 0:
                    if require_checksum:
                        raise ProtocolError("NMEA sentence without checksum")
                    end = len(line)
                else:
                    sent = hexval.get(line[star + 1 :])
                    if sent is None:
                        raise ProtocolError(f"bad checksum field {line[star + 1 : star + 9]!r}")
                    calc = px[start + star - 1] ^ px[start] if star > 1 else 0
                    if sent != calc:
                        raise ProtocolError(f"NMEA checksum mismatch: sent {sent:02X}, computed {calc:02X}")
                    end = star
                c = line.find(",", 1, end)
                addr = line[1:c] if c > 0 else line[1:end]
                if len(addr) < 3:
                    raise ProtocolError(f"bad NMEA address {addr[:10]!r}")
                fn = handlers.get(addr if addr[0] == "P" else addr[2:])
                if fn is None:
                    continue  # a sentence type this driver does not decode
                ms = fn(line[1:end].split(","), frame_id, day_epoch)
                if ms:
                    if stamp is not None:
                        for m in ms:
                            m.stamp = stamp
                    out.extend(ms)
        return out
    except ProtocolError:
        raise
    except (ValueError, IndexError, OverflowError) as exc:  # defensive: never leak
        raise ProtocolError(f"malformed NMEA: {exc}") from exc


# --------------------------------------------------------------------------- encoding
def _sentence(body: str) -> bytes:
    return f"${body}*{checksum(body):02X}\r\n".encode("ascii")


def _fmt_lat(lat: float) -> tuple[str, str]:
    if not math.isfinite(lat):
        return "", ""
    a = abs(lat)
    d = int(a)
    m = (a - d) * 60.0
    if round(m, 7) >= 60.0:
        d, m = d + 1, 0.0
    return f"{d:02d}{m:011.8f}", "N" if lat >= 0 else "S"


def _fmt_lon(lon: float) -> tuple[str, str]:
    if not math.isfinite(lon):
        return "", ""
    a = abs(lon)
    d = int(a)
    m = (a - d) * 60.0
    if round(m, 7) >= 60.0:
        d, m = d + 1, 0.0
    return f"{d:03d}{m:011.8f}", "E" if lon >= 0 else "W"


def _fmt_time(stamp: float) -> str:
    if not math.isfinite(stamp):
        return ""
    tod = stamp % 86400.0
    hh = int(tod // 3600)
    mm = int((tod - hh * 3600) // 60)
    ss = tod - hh * 3600 - mm * 60
    return f"{hh:02d}{mm:02d}{ss:06.3f}"


def _f(v: float, fmt: str) -> str:
    return format(v, fmt) if math.isfinite(v) else ""


def encode(msg, talker: str = "GP", sentence: str | None = None) -> bytes:
    """Encode GnssFix (GGA or RMC), Heading (HDT, or THS), Attitude (PASHR).

    Without `sentence`, a GnssFix with a speed and no altitude (what RMC decodes to) is RMC,
    otherwise GGA, so that decode -> encode keeps the sentence type.
    """
    if isinstance(msg, GnssFix):
        if sentence is None and not math.isfinite(msg.alt_m) and math.isfinite(msg.speed_mps):
            sentence = "RMC"
        lat, ns = _fmt_lat(msg.lat_deg)
        lon, ew = _fmt_lon(msg.lon_deg)
        if sentence in (None, "GGA"):
            body = (f"{talker}GGA,{_fmt_time(msg.stamp)},{lat},{ns},{lon},{ew},{int(msg.fix_quality)},"
                    f"{int(msg.num_sats):02d},{_f(msg.hdop, '.1f')},{_f(msg.alt_m, '.3f')},M,,M,,")
        elif sentence == "RMC":
            day = time_date(msg.stamp)
            body = (f"{talker}RMC,{_fmt_time(msg.stamp)},{'A' if msg.fix_quality else 'V'},{lat},{ns},{lon},{ew},"
                    f"{_f(msg.speed_mps / KNOT, '.3f')},{_f(math.degrees(msg.course) % 360.0, '.3f')},{day},,,A")
        else:
            raise ProtocolError(f"GnssFix encodes as GGA or RMC, not {sentence!r}")
        return _sentence(body)
    if isinstance(msg, Heading):
        h = math.degrees(msg.heading) % 360.0 if math.isfinite(msg.heading) else math.nan
        if sentence in (None, "HDT"):
            return _sentence(f"{talker}HDT,{_f(h, '.2f')},T")
        if sentence == "THS":
            return _sentence(f"{talker}THS,{_f(h, '.2f')},{'A' if msg.valid else 'V'}")
        raise ProtocolError(f"Heading encodes as HDT or THS, not {sentence!r}")
    if isinstance(msg, Attitude):
        h = math.degrees(msg.yaw) % 360.0
        return _sentence(f"PASHR,{_fmt_time(msg.stamp)},{h:.2f},T,{math.degrees(msg.roll):+06.2f},"
                         f"{math.degrees(msg.pitch):+06.2f},,,,,1,0")
    raise ProtocolError(f"the NMEA driver cannot encode {type(msg).__name__}")


def time_date(stamp: float) -> str:
    """UTC epoch seconds -> ddmmyy (empty for a stamp within the first day: time of day only)."""
    if not math.isfinite(stamp) or stamp < 86400.0:
        return ""
    import time as _time

    t = _time.gmtime(stamp)
    return f"{t.tm_mday:02d}{t.tm_mon:02d}{t.tm_year % 100:02d}"


# --------------------------------------------------------------------------- tolerant reader
class NmeaFramer(LineFramer):
    """Lines starting with ``$`` or ``!``; junk, partial lines and over-long lines are dropped."""

    def __init__(self) -> None:
        super().__init__(b"$!", MAX_SENTENCE)


class NmeaReader(StreamReader):
    """Tolerant NMEA stream reader.

    Accepts junk between sentences and cut lines; a sentence without a checksum is decoded
    but counted (``stats.missing_checksum``); a bad checksum is counted in
    ``stats.bad_checksum`` and dropped.
    """

    def __init__(self, transport=None, frame_id: str = "gnss", day_epoch: float = 0.0, chunk: int = 4096) -> None:
        super().__init__(transport, NmeaFramer(), self._decode_line, chunk)
        self.frame_id = frame_id
        self.day_epoch = day_epoch

    def _decode_line(self, line: bytes) -> list:
        try:
            fields_, has = split_sentence(line, require_checksum=False)
        except ProtocolError as exc:
            if "checksum mismatch" in str(exc):
                self.stats.bad_checksum += 1
            raise
        if not has:
            self.stats.missing_checksum += 1
        return _decode_fields(fields_, self.frame_id, self.day_epoch)
