"""Real device wire protocols: bytes <-> messages, plus thin serial/TCP/UDP/CAN readers.

One module per device, each with ``decode(bytes) -> list[message]`` (strict: raises only
``ProtocolError``) and ``encode(message) -> bytes``; stream readers resynchronise after
garbage (``stream.py``):

- ``seatrac``      Blueprint SeaTrac X150/X110 USBL (``#``/``$`` ASCII hex, CRC-16/ARC)
- ``micron``       Tritech Micron sonar (SeaNet ``@`` packets), session driver, fake head
- ``sick``         SICK MRS1000 LiDAR (CoLa A / CoLa B, LMDscandata, IMU), TCP port 2112
- ``nmea``         NMEA 0183 GPS-compass (GGA, RMC, HDT, THS, PASHR)
- ``mavlink``      ArduSub over MAVLink 2 (pymavlink), link and fake autopilot
- ``can_waterjet`` USV joystick -> waterjet control units over CAN (python-can)

:data:`PROTOCOLS` maps a protocol name to its :class:`Protocol` (used by ``seatandem decode``,
``encode`` and ``replay``). GNC code never imports this package.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import ProtocolError


@dataclass(frozen=True)
class Protocol:
    name: str
    description: str
    make_stream: Callable[[], Any]  # -> object with feed(bytes) -> list[message] and .stats
    encode: Callable[..., bytes]
    decode: Callable[[bytes], list]


class _FramedStream:
    """A framer + per-frame decoder: tolerant ``feed`` for recordings and live streams."""

    def __init__(self, framer, decode_frame: Callable[[bytes], list]) -> None:
        self.framer = framer
        self.decode_frame = decode_frame

    @property
    def stats(self):
        return self.framer.stats

    def feed(self, data: bytes) -> list:
        out: list = []
        for frame in self.framer.feed(data):
            try:
                out.extend(self.decode_frame(frame))
            except ProtocolError:
                self.framer.stats.decode_errors += 1
        return out


class _MavStream:
    def __init__(self) -> None:
        from .mavlink import MavlinkFramer

        self.f = MavlinkFramer()

    @property
    def stats(self):
        return self.f.stats

    def feed(self, data: bytes) -> list:
        return self.f.feed_messages(data)


def _seatrac():
    from . import seatrac

    return _FramedStream(seatrac.SeatracFramer(), seatrac.decode_line)


def _micron():
    from . import micron

    return _FramedStream(micron.MicronFramer(), micron.decode_packet)


def _sick():
    from . import sick

    return _FramedStream(sick.SickFramer(), sick.decode_frame)


def _nmea():
    from . import nmea

    r = nmea.NmeaReader()
    return _FramedStream(r.framer, r._decode_line)


def _lazy(module: str, name: str) -> Callable:
    def call(*a, **kw):
        import importlib

        return getattr(importlib.import_module(f"{__name__}.{module}"), name)(*a, **kw)

    return call


PROTOCOLS: dict[str, Protocol] = {
    "seatrac": Protocol("seatrac", "SeaTrac X150/X110 USBL serial (# commands, $ responses)", _seatrac,
                        _lazy("seatrac", "encode"), _lazy("seatrac", "decode")),
    "micron": Protocol("micron", "Tritech Micron SeaNet packets", _micron, _lazy("micron", "encode"),
                       _lazy("micron", "decode")),
    "sick": Protocol("sick", "SICK MRS1000 CoLa A/B (TCP 2112)", _sick, _lazy("sick", "encode"), _lazy("sick", "decode")),
    "nmea": Protocol("nmea", "NMEA 0183 GGA/RMC/HDT/THS/PASHR", _nmea, _lazy("nmea", "encode"), _lazy("nmea", "decode")),
    "mavlink": Protocol("mavlink", "MAVLink 2 (ArduSub)", _MavStream, _lazy("mavlink", "encode"),
                        _lazy("mavlink", "decode")),
}

__all__ = ["PROTOCOLS", "Protocol"]
