"""The mission log: every topic of both vehicles plus the ground truth, as MCAP with ROS 2 CDR.

Written incrementally (`McapLogger`): schemas are ``ros2msg`` definitions from `io.ros2`
(standard types where they exist, ``seatandem_msgs`` otherwise), messages ``cdr``; records go
into zstd-compressed chunks of ``chunk_size`` bytes, each written straight to the OS (an
unbuffered file), so a run killed with SIGKILL leaves a file readable up to its last complete
chunk (`read_messages(path, recover=True)` reads such a file record by record and stops at the
first damaged one). A finished file has the summary section and opens in Foxglove Studio,
PlotJuggler and ``ros2 bag`` (profile ``ros2``).

Topic names in the file: a vehicle's bus topic ``/x`` is logged as ``/<vehicle>/x`` (``/auv/odometry``,
``/usv/usv_gps``; topics already under ``/<vehicle>/`` keep their name); the truth is
``/truth/usv`` and ``/truth/auv`` (nav_msgs/Odometry, 10 Hz) and ``/truth/targets``.
Log time is the simulation time [ns]; publish time is the message's own stamp.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from . import ros2

__all__ = ["McapLogger", "read_messages", "decode_messages", "log_topic"]


def log_topic(bus: str, topic: str) -> str:
    return topic if topic.startswith(f"/{bus}/") else f"/{bus}{topic}"


class _DurableStream:
    """A buffered file that hands every write to the OS at once (the writer writes only whole
    chunks and records), so a killed process loses at most the chunk being built."""

    def __init__(self, f) -> None:
        self.f = f

    def write(self, data) -> int:
        n = self.f.write(data)
        self.f.flush()
        return n

    def tell(self) -> int:
        return self.f.tell()

    def flush(self) -> None:
        self.f.flush()

    def close(self) -> None:
        self.f.close()


def _ns(t: float) -> int:
    return max(int(round(t * 1e9)), 0) if math.isfinite(t) else 0


class McapLogger:
    """Incremental MCAP writer; tap buses with ``on_bus_message``, the truth with ``on_truth``."""

    def __init__(self, path: str | os.PathLike, chunk_size: int = 256 * 1024, compression: str = "zstd",
                 truth_period_s: float = 0.1, lidar_every: int = 1) -> None:
        from mcap.writer import CompressionType, Writer

        self.path = Path(path)
        self._f = _DurableStream(open(self.path, "wb"))
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}[compression]
        self._w = Writer(self._f, chunk_size=chunk_size, compression=comp)
        self._w.start(profile="ros2", library="seatandem")
        self._schemas: dict[str, int] = {}
        self._channels: dict[tuple[str, str], int] = {}
        self._seq: dict[int, int] = {}
        self.now = 0.0
        self.count = 0
        self.truth_period_s = truth_period_s
        self._next_truth = 0.0
        self.lidar_every = max(int(lidar_every), 1)
        self._lidar_n = 0
        self.closed = False

    def _channel(self, topic: str, ros_type: str) -> int:
        key = (topic, ros_type)
        ch = self._channels.get(key)
        if ch is None:
            sid = self._schemas.get(ros_type)
            if sid is None:
                sid = self._w.register_schema(name=ros_type, encoding="ros2msg",
                                              data=ros2.schema_text(ros_type).encode())
                self._schemas[ros_type] = sid
            ch = self._w.register_channel(topic=topic, message_encoding="cdr", schema_id=sid)
            self._channels[key] = ch
            self._seq[ch] = 0
        return ch

    def write(self, topic: str, msg: Any, src_topic: str | None = None, log_time: float | None = None) -> None:
        if self.closed:
            return
        name, data = ros2.encode(msg, src_topic or topic)
        ch = self._channel(topic, name)
        seq = self._seq[ch] = self._seq[ch] + 1
        st = getattr(msg, "stamp", math.nan)
        lt = self.now if log_time is None else log_time
        self._w.add_message(ch, log_time=_ns(lt), data=data, publish_time=_ns(st if math.isfinite(st) else lt),
                            sequence=seq)
        self.count += 1

    def on_bus_message(self, bus: str, topic: str, msg: Any) -> None:
        if topic == "/lidar_scan" and self.lidar_every > 1:
            self._lidar_n += 1
            if self._lidar_n % self.lidar_every:
                return
        try:
            self.write(log_topic(bus, topic), msg, topic)
        except TypeError:
            pass  # a message type without a ROS 2 mapping is not logged

    def on_truth(self, t: float, usv, auv) -> None:
        """Ground truth at ``truth_period_s`` (sensors.truth.VehicleTruth, over-ground body velocities)."""
        self.now = t
        if t + 1e-9 < self._next_truth:
            return
        self._next_truth += self.truth_period_s
        from ..messages import Odometry

        for name, v in (("usv", usv), ("auv", auv)):
            self.write(f"/truth/{name}", Odometry(t, f"{name}/base_link", v.north, v.east, v.down, v.roll, v.pitch,
                                                  v.yaw, v.u, v.v, v.w, v.r))

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self._w.finish()
        self._f.close()

    def __enter__(self) -> "McapLogger":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_messages(path: str | os.PathLike, recover: bool = True) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, ROS type, log time [ns], CDR bytes) of every message, in file order.

    recover=True reads record by record (mcap's StreamReader) and stops quietly at the first
    damaged or missing record, so a file cut by a crash yields everything up to its last complete
    chunk; recover=False uses the indexed reader (a finished file) and raises on damage.
    """
    from mcap.records import Channel, Message, Schema

    with open(path, "rb") as f:
        if not recover:
            from mcap.reader import make_reader

            for schema, channel, message in make_reader(f).iter_messages():
                yield channel.topic, schema.name if schema else "", message.log_time, message.data
            return
        from mcap.stream_reader import StreamReader

        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, int]] = {}
        it = iter(StreamReader(f, skip_magic=False).records)
        while True:
            try:
                rec = next(it)
            except StopIteration:
                return
            except Exception:  # truncated / damaged tail: stop at the last good record
                return
            if isinstance(rec, Schema):
                schemas[rec.id] = rec.name
            elif isinstance(rec, Channel):
                channels[rec.id] = (rec.topic, rec.schema_id)
            elif isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is not None:
                    yield ch[0], schemas.get(ch[1], ""), rec.log_time, rec.data


def decode_messages(path: str | os.PathLike, recover: bool = True) -> Iterator[tuple[str, int, Any]]:
    """(topic, log time [ns], seatandem message) decoded with `io.ros2.decode` (scalar topics as numbers)."""
    for topic, typ, lt, data in read_messages(path, recover):
        src = "/" + topic.split("/", 2)[-1] if topic.count("/") >= 2 else topic
        yield topic, lt, ros2.decode(typ, data, src if src in ros2.SCALAR_TOPICS else None)
