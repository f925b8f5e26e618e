"""Byte-stream plumbing shared by the drivers: framers that resynchronise, serial/TCP readers.

A *framer* turns an arbitrary byte stream (chunks cut anywhere, garbage in between, bytes lost)
into complete, checksum-valid frames. Every framer here follows the same rules:

- it scans for the protocol's sync marker and drops anything before it (counted in
  ``stats.garbage_bytes``);
- a length field is checked against the protocol's hard maximum *before* the framer waits
  for (or allocates) that many bytes; a frame whose length is impossible is dropped by
  skipping its sync byte and scanning on;
- a frame whose checksum fails is dropped the same way (``stats.bad_checksum``), so one
  corrupted frame never swallows the good frames after it;
- its internal buffer never exceeds ``max_buffer`` bytes (the oldest bytes are discarded).

A :class:`StreamReader` couples a transport (anything with ``read(n) -> bytes``: a pyserial
``Serial``, :class:`TcpTransport`, a file) with a framer and a frame decoder; decode errors of
single frames are counted (``stats.decode_errors``) and never stop the stream.
"""

from __future__ import annotations

import socket
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Protocol

from ..errors import ProtocolError, TransportError


@dataclass
class FramerStats:
    """Counters of what a framer saw (for logs and tests)."""

    frames: int = 0
    garbage_bytes: int = 0
    bad_checksum: int = 0
    bad_length: int = 0
    missing_checksum: int = 0
    decode_errors: int = 0


class Framer(Protocol):
    stats: FramerStats

    def feed(self, data: bytes) -> list[bytes]:
        """Add bytes; return the complete frames now available (each one whole frame)."""
        ...


class BufferedFramer:
    """Base class: a bytearray buffer with a size bound; subclasses implement `_next_frame`."""

    max_buffer = 1 << 20

    def __init__(self) -> None:
        self.buf = bytearray()
        self.stats = FramerStats()

    def feed(self, data: bytes) -> list[bytes]:
        self.buf += data
        if len(self.buf) > self.max_buffer:  # cannot happen with sane length checks; bound anyway
            drop = len(self.buf) - self.max_buffer
            del self.buf[:drop]
            self.stats.garbage_bytes += drop
        out: list[bytes] = []
        while True:
            frame = self._next_frame()
            if frame is None:
                break
            self.stats.frames += 1
            out.append(frame)
        return out

    def _drop(self, n: int) -> None:
        del self.buf[:n]
        self.stats.garbage_bytes += n

    def _sync_to(self, marker: bytes) -> bool:
        """Drop bytes before the first `marker`; False (keeping a possible partial marker) if none."""
        i = self.buf.find(marker)
        if i < 0:
            keep = len(marker) - 1
            if len(self.buf) > keep:
                self._drop(len(self.buf) - keep if keep else len(self.buf))
            return False
        if i:
            self._drop(i)
        return True

    def _next_frame(self) -> bytes | None:  # pragma: no cover - abstract
        raise NotImplementedError


class LineFramer(BufferedFramer):
    """Frames = lines starting with one of `starts` and ending with LF (CR optional).

    Lines longer than `max_line` without a terminator are dropped as garbage; text before a
    start character is garbage. Frames are returned without the line terminator.
    """

    def __init__(self, starts: bytes, max_line: int) -> None:
        super().__init__()
        self.starts = starts
        self.max_line = max_line

    def _next_frame(self) -> bytes | None:
        buf = self.buf
        while True:
            # find the first start character
            first = -1
            for ch in self.starts:
                j = buf.find(bytes([ch]))
                if j >= 0 and (first < 0 or j < first):
                    first = j
            if first < 0:
                if buf:
                    self._drop(len(buf))
                return None
            if first:
                self._drop(first)
            end = buf.find(b"\n", 0, self.max_line + 2)
            # a new start character before the end means the previous line was cut short
            nxt = -1
            for ch in self.starts:
                j = buf.find(bytes([ch]), 1, end if end >= 0 else min(len(buf), self.max_line + 2))
                if j >= 0 and (nxt < 0 or j < nxt):
                    nxt = j
            if nxt > 0:
                self._drop(nxt)
                self.stats.bad_length += 1
                continue
            if end < 0:
                if len(buf) > self.max_line + 1:
                    self._drop(1)
                    self.stats.bad_length += 1
                    continue
                return None
            line = bytes(buf[:end]).rstrip(b"\r")
            del buf[: end + 1]
            return line


class TcpTransport:
    """A TCP client with ``read(n)`` / ``write(b)`` / ``close()`` like a pyserial port.

    ``read`` returns ``b""`` when nothing arrived within ``timeout`` seconds; a closed peer
    raises :class:`TransportError`.
    """

    def __init__(self, host: str, port: int, timeout: float = 1.0, connect_timeout: float = 5.0) -> None:
        try:
            self.sock = socket.create_connection((host, port), timeout=connect_timeout)
        except OSError as exc:
            raise TransportError(f"cannot connect to {host}:{port}: {exc}") from exc
        self.sock.settimeout(timeout)

    def read(self, n: int = 4096) -> bytes:
        try:
            data = self.sock.recv(n)
        except (socket.timeout, TimeoutError):
            return b""
        except OSError as exc:
            raise TransportError(f"TCP read failed: {exc}") from exc
        if not data:
            raise TransportError("TCP peer closed the connection")
        return data

    def write(self, data: bytes) -> int:
        try:
            self.sock.sendall(data)
        except OSError as exc:
            raise TransportError(f"TCP write failed: {exc}") from exc
        return len(data)

    def close(self) -> None:
        self.sock.close()


def open_serial(port: str, baudrate: int = 115200, timeout: float = 0.1, **kw: Any):
    """Open a serial port (or a pyserial URL such as ``loop://`` or ``socket://host:port``)."""
    import serial

    try:
        return serial.serial_for_url(port, baudrate=baudrate, timeout=timeout, **kw)
    except (serial.SerialException, ValueError) as exc:
        raise TransportError(f"cannot open serial port {port!r}: {exc}") from exc


class StreamReader:
    """Read a transport, frame it, decode each frame; bad frames are counted and skipped.

    ``decode_frame(frame) -> list[message]`` may raise only ProtocolError (counted in
    ``stats.decode_errors``).
    """

    def __init__(self, transport: Any, framer: Framer, decode_frame: Callable[[bytes], list],
                 chunk: int = 4096, stop_on_empty: bool = False) -> None:
        self.transport = transport
        self.framer = framer
        self.decode_frame = decode_frame
        self.chunk = chunk
        self.stop_on_empty = stop_on_empty  # True for files: an empty read is the end

    @property
    def stats(self) -> FramerStats:
        return self.framer.stats

    def feed(self, data: bytes) -> list:
        """Decode whatever `data` completes (useful without a transport, e.g. replay)."""
        out: list = []
        for frame in self.framer.feed(data):
            try:
                out.extend(self.decode_frame(frame))
            except ProtocolError:
                self.framer.stats.decode_errors += 1
        return out

    def poll(self) -> list:
        """One read from the transport (blocking up to its timeout); the messages it completes."""
        data = self.transport.read(self.chunk)
        return self.feed(data) if data else []

    def messages(self, duration: float | None = None) -> Iterator:
        """Yield messages until `duration` seconds pass (forever if None), the transport closes
        (TransportError) or, with ``stop_on_empty``, a read returns nothing (end of a file)."""
        t_end = None if duration is None else time.monotonic() + duration
        while t_end is None or time.monotonic() < t_end:
            try:
                data = self.transport.read(self.chunk)
            except TransportError:
                return
            if not data and self.stop_on_empty:
                return
            yield from self.feed(data)


def check_max(value: int, maximum: int, what: str) -> int:
    """Validate a length/count field read from the wire before using it."""
    if value < 0 or value > maximum:
        raise ProtocolError(f"{what} = {value} outside 0..{maximum}")
    return value
