"""`ZenohBus`: a vehicle's bus joined to the other participants' over Eclipse Zenoh.

The same `Transport` interface as the in-process LocalBus (`publish`, `subscribe`, `close`):
a message published on the bus reaches the local subscribers at once, as on LocalBus; it
crosses to another participant only if a `Route` names it (the paper's exchange topics
/target, /usv_gps, /usv_heading, plus what a feature names explicitly: /target_ack, ground
station commands, and in software in the loop the sensor and actuator streams between the
world and each vehicle). Everything else stays inside the vehicle, as with multimaster-fkie's
sync list (paper Section 4.1, Fig 12).

Wire format: the payload is ROS 2 CDR (`seatandem.io.ros2`, the MCAP log's types) on the key
of the route's source namespace (`rmw_zenoh.NativeScheme`: ``seatandem/<source>/<topic>``, or
`rmw_zenoh.RmwZenohScheme` for ROS 2 nodes on rmw_zenoh), with rmw_zenoh's 33-byte attachment
(sequence number, source timestamp, publisher GID).

Quality of service per route (Zenoh ``declare_publisher(congestion_control, reliability,
priority, express)``):

- `SENSOR`: best effort, ``CongestionControl.DROP``: a sample that cannot be queued is
  dropped, the next one is fresher anyway;
- `RELIABLE` (/target, /target_ack, commands): reliable, ``CongestionControl.BLOCK`` (DROP
  would lose them under CPU load), high priority, express. Every put runs on a worker thread
  (one per class), so a blocked link never stalls the control loop that called `publish`.

Receiving: each sample is checked before any node sees it. A payload that does not decode (or
a missing/invalid attachment, or a message of the wrong type) is dropped and counted
(``malformed``); a sample older than the newest already delivered from that publisher, or
older than the route's ``max_age_s`` by the bus clock (buffered during an outage), is dropped
and counted (``stale``). The sample time is the message ``stamp``, or the attachment's source
time for stamp-less scalar topics. With ``dispatch="queued"`` (default) remote messages wait
in an inbox until the owner's loop calls `poll`, so node code runs on one thread, as a ROS
single-threaded executor; ``"inline"`` delivers on Zenoh's thread.

Liveliness: every bus declares the token ``seatandem/alive/<participant>/<zid>`` and watches
``seatandem/alive/**`` (Zenoh liveliness, with history). A peer whose process dies or freezes
stops renewing its link lease (``transport.link.tx.lease``); Zenoh then closes the link and its
token disappears: `peers` and the ``peer_lost`` event report it.
"""

from __future__ import annotations

import collections
import hashlib
import logging
import math
import threading
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from ..errors import ConfigError, ProtocolError, TransportError
from .rmw_zenoh import (NativeScheme, RmwZenohScheme, decode_attachment, encode_attachment, entity_token,
                        node_token, qos_to_keyexpr, BEST_EFFORT)

__all__ = ["TopicQos", "SENSOR", "STATE", "RELIABLE", "Route", "TopicStats", "PeerEvent", "ZenohBus",
           "LIVELINESS_PREFIX", "open_session"]

log = logging.getLogger(__name__)

LIVELINESS_PREFIX = "seatandem/alive"


@dataclass(frozen=True)
class TopicQos:
    """Per-route quality of service. ``max_age_s`` None: never stale by age (only by order)."""

    name: str
    reliable: bool
    block: bool
    priority: str = "DATA"
    express: bool = False
    max_age_s: float | None = None
    queue: int = 64  # worker queue depth for this route's samples (oldest dropped beyond)

    def __post_init__(self) -> None:
        if self.max_age_s is not None and not self.max_age_s > 0:
            raise ConfigError(f"qos {self.name}: max_age_s must be > 0 or None, got {self.max_age_s}")
        if self.queue < 1:
            raise ConfigError(f"qos {self.name}: queue must be >= 1, got {self.queue}")


#: sensor streams: best effort, drop under congestion, stale after 1 s
SENSOR = TopicQos("sensor", reliable=False, block=False, priority="DATA", max_age_s=1.0, queue=64)
#: slow exchanged state (/usv_gps, /usv_heading): best effort, drop, stale after 2 s
STATE = TopicQos("state", reliable=False, block=False, priority="DATA_HIGH", max_age_s=2.0, queue=64)
#: events that must arrive (/target, /target_ack, commands): reliable, block, express
RELIABLE = TopicQos("reliable", reliable=True, block=True, priority="INTERACTIVE_HIGH", express=True,
                    max_age_s=None, queue=1024)


@dataclass(frozen=True)
class Route:
    """One topic that crosses between participants.

    ``topic`` is the topic on the source's bus, ``sink_topic`` the one on the receivers' buses
    (default the same), ``key`` the key suffix under the source namespace (default the topic
    without its leading slash).
    """

    topic: str
    source: str
    sinks: tuple[str, ...] = ("*",)
    qos: TopicQos = SENSOR
    key: str | None = None
    sink_topic: str | None = None
    full_type: bool = False  # encode the seatandem type, not the ROS scalar of a paper topic (/Joy_u, ...)
    msg_type: type | None = None  # the message class the topic carries; anything else is malformed

    def __post_init__(self) -> None:
        if not self.topic or not self.source:
            raise ConfigError(f"route needs a topic and a source, got {self.topic!r} from {self.source!r}")
        suffix = self.key_suffix
        if not suffix or any(c in suffix for c in "*$?#") or "//" in suffix:
            raise ConfigError(f"route {self.topic!r}: invalid key suffix {suffix!r}")
        object.__setattr__(self, "sinks", tuple(self.sinks))

    @property
    def key_suffix(self) -> str:
        return (self.key if self.key is not None else self.topic).strip("/")

    @property
    def local_topic(self) -> str:
        return self.sink_topic if self.sink_topic is not None else self.topic

    def delivers_to(self, name: str) -> bool:
        return name != self.source and ("*" in self.sinks or name in self.sinks)


@dataclass
class TopicStats:
    sent: int = 0
    dropped_queue: int = 0  # could not be queued for sending (link stalled for long)
    send_errors: int = 0
    encode_errors: int = 0
    received: int = 0
    delivered: int = 0
    stale: int = 0
    malformed: int = 0
    gaps: int = 0  # sequence numbers skipped (samples lost on the way)
    callback_errors: int = 0


@dataclass(frozen=True)
class PeerEvent:
    kind: str  # "peer_up" | "peer_lost"
    peer: str
    zid: str
    wall_time: float


def open_session(settings):
    """Open a Zenoh session from `zenoh_config.SessionSettings` (a `TransportError` if it fails)."""
    import zenoh

    from .zenoh_config import session_config, to_zenoh

    cfg = to_zenoh(session_config(settings))
    try:
        return zenoh.open(cfg)
    except Exception as exc:
        raise TransportError(f"cannot open a Zenoh session ({exc})") from None


class _Worker:
    """A thread that performs the puts of one QoS class, so the caller never blocks."""

    def __init__(self, name: str, on_drop: Callable[[str], None], on_error: Callable[[str, Exception], None]):
        self._q: collections.deque = collections.deque()
        self._cv = threading.Condition()
        self._stop = False
        self._on_drop = on_drop
        self._on_error = on_error
        self._busy = False
        self._counts: dict[str, int] = {}
        self._t = threading.Thread(target=self._run, name=f"zenoh-bus-{name}", daemon=True)
        self._t.start()

    def submit(self, topic: str, limit: int, fn: Callable[[], None]) -> None:
        with self._cv:
            if self._counts.get(topic, 0) >= limit:  # drop this topic's oldest queued sample
                for i, (t, _) in enumerate(self._q):
                    if t == topic:
                        del self._q[i]
                        break
                self._counts[topic] -= 1
                self._on_drop(topic)
            self._q.append((topic, fn))
            self._counts[topic] = self._counts.get(topic, 0) + 1
            self._cv.notify()

    def _run(self) -> None:
        while True:
            with self._cv:
                while not self._q and not self._stop:
                    self._cv.wait()
                if not self._q and self._stop:
                    return
                topic, fn = self._q.popleft()
                self._counts[topic] -= 1
                self._busy = True
            try:
                fn()
            except Exception as exc:  # a closed session while shutting down, ...
                self._on_error(topic, exc)
            finally:
                with self._cv:
                    self._busy = False
                    self._cv.notify_all()

    def flush(self, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self._cv:
            while self._q or self._busy:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cv.wait(left)
        return True

    def stop(self, timeout: float) -> None:
        with self._cv:
            self._stop = True
            self._cv.notify_all()
        self._t.join(timeout)


class ZenohBus:
    """A participant's bus over Zenoh (see the module docstring).

    `participant` is this process's name in the fleet (``usv``, ``auv``, ``world``, ``gcs``),
    `routes` the fleet's route table (all of it; the bus picks what it sends and receives).
    Pass an open Zenoh `session` or `settings` (`zenoh_config.SessionSettings`) to open one.
    `codec` has ``encode(msg, topic) -> (ros_type, bytes)`` and ``decode(ros_type, data, topic)``
    (default `seatandem.io.ros2`); `clock()` gives the bus time [s] used for stamps and ages
    (default wall time; the simulation clock in software in the loop).
    """

    def __init__(self, participant: str, routes: Iterable[Route], *, session=None, settings=None,
                 codec=None, clock: Callable[[], float] | None = None, scheme=None, dispatch: str = "queued",
                 inbox_size: int = 10000, on_peer: Callable[[PeerEvent], None] | None = None,
                 ros_graph: bool | None = None, local=None, announce: bool = True) -> None:
        if dispatch not in ("queued", "inline"):
            raise ConfigError(f"dispatch must be 'queued' or 'inline', got {dispatch!r}")
        if (session is None) == (settings is None):
            raise ConfigError("ZenohBus needs exactly one of session= or settings=")
        self.participant = participant
        self.routes = tuple(routes)
        seen = set()
        for r in self.routes:
            if (r.source, r.key_suffix) in seen:
                raise ConfigError(f"two routes publish {r.key_suffix!r} from {r.source!r}")
            seen.add((r.source, r.key_suffix))
        self._exports: dict[str, Route] = {}
        for r in self.routes:
            if r.source == participant:
                if r.topic in self._exports:
                    raise ConfigError(f"{participant}: two routes send its topic {r.topic!r}; give this bus one "
                                      f"(a participant with several buses gets each its own routes)")
                self._exports[r.topic] = r
        self._imports: dict[str, list[Route]] = collections.defaultdict(list)
        for r in self.routes:
            if r.delivers_to(participant):
                self._imports[r.local_topic].append(r)
        if codec is None:
            from ..io import ros2 as codec  # noqa: N813 - the module is the codec
        self._codec = codec
        self._clock = clock or time.time
        self.scheme = scheme or NativeScheme()
        self._dispatch = dispatch
        self._owns_session = session is None
        self.session = session if session is not None else open_session(settings)
        self.zid = str(self.session.zid())
        self._zid_bytes = bytes.fromhex(self.zid.rjust(32, "0"))[:16] if self.zid else b"\0" * 16
        self._lock = threading.RLock()
        self._stats: dict[str, TopicStats] = collections.defaultdict(TopicStats)
        if local is None:
            from .bus import LocalBus

            local = LocalBus(participant)
        self.local = local
        self._types: dict[str, type] = {}
        self._forwarding_in: tuple[str, Any, str] | None = None
        self._zsubs: dict[str, list] = {}
        self._pubs: dict[tuple[str, str], Any] = {}
        self._pub_state: dict[tuple[str, str], list] = {}  # -> [gid, seq]
        self._order: dict[tuple[str, bytes], tuple[float, int]] = {}
        self._inbox: collections.deque = collections.deque(maxlen=inbox_size)
        self._inbox_cv = threading.Condition()
        self._closed = False
        self._on_peer = on_peer
        self.events: collections.deque[PeerEvent] = collections.deque(maxlen=1000)
        self._peers: dict[str, set[str]] = collections.defaultdict(set)
        self._workers = {
            "reliable": _Worker(f"{participant}-reliable", self._count_drop, self._count_send_error),
            "best_effort": _Worker(f"{participant}-best-effort", self._count_drop, self._count_send_error),
        }
        self._tokens: list = []
        self._ros_graph = isinstance(self.scheme, RmwZenohScheme) if ros_graph is None else ros_graph
        self._entity_id = 10
        self._ros_subs: set = set()
        for topic in self._exports:
            self.local.subscribe(topic, None, self._export)
        try:
            for topic in self._imports:  # before the token: who sees us alive can reach our subscribers
                self._declare_import(topic)
            lv = self.session.liveliness()
            if announce:
                self._tokens.append(lv.declare_token(f"{LIVELINESS_PREFIX}/{participant}/{self.zid}"))
            self._lv_sub = lv.declare_subscriber(f"{LIVELINESS_PREFIX}/**", self._on_liveliness, history=True)
            if self._ros_graph and announce:
                self._tokens.append(lv.declare_token(node_token(self._domain, self.zid, 0, f"seatandem_{participant}",
                                                                f"/{participant}")))
        except Exception as exc:
            self.close()
            raise TransportError(f"cannot declare the subscribers and liveliness of {participant!r}: {exc}") from None

    @property
    def latest(self) -> dict[str, Any]:
        """The latest message per topic (the local bus's, ROS depth 1)."""
        return self.local.latest

    def tap(self, callback) -> None:
        self.local.tap(callback)

    # ------------------------------------------------------------------ helpers
    def set_clock(self, clock: Callable[[], float]) -> None:
        """Replace the bus clock (stamps of the attachment, ages of the samples)."""
        self._clock = clock

    @property
    def _domain(self) -> int:
        return getattr(self.scheme, "domain_id", 0)

    def _count(self, topic: str, field_: str, n: int = 1) -> None:
        with self._lock:
            st = self._stats[topic]
            setattr(st, field_, getattr(st, field_) + n)

    def _count_drop(self, topic: str) -> None:
        self._count(topic, "dropped_queue")

    def _count_send_error(self, topic: str, exc: Exception) -> None:
        self._count(topic, "send_errors")
        if not self._closed:
            log.warning("%s: put on %s failed: %s", self.participant, topic, exc)

    def stats(self) -> dict[str, dict[str, int]]:
        """Counters per topic (sent, delivered, stale, malformed, gaps, ...)."""
        with self._lock:
            return {t: dict(vars(s)) for t, s in sorted(self._stats.items())}

    def totals(self) -> dict[str, int]:
        out: dict[str, int] = collections.Counter()
        for s in self.stats().values():
            out.update(s)
        return dict(out)

    @property
    def peers(self) -> dict[str, int]:
        """Participants currently alive on the network -> number of their live sessions."""
        with self._lock:
            return {p: len(z) for p, z in self._peers.items() if z}

    def wait_for_peers(self, names: Iterable[str], timeout: float) -> bool:
        names = set(names)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if names <= set(self.peers):
                return True
            time.sleep(0.02)
        return names <= set(self.peers)

    # ------------------------------------------------------------------ liveliness
    def _on_liveliness(self, sample) -> None:
        try:
            import zenoh

            parts = str(sample.key_expr).split("/")
            if len(parts) != 4:
                return
            peer, zid = parts[2], parts[3]
            if zid == self.zid:
                return
            up = sample.kind == zenoh.SampleKind.PUT
            with self._lock:
                before = bool(self._peers[peer])
                (self._peers[peer].add if up else self._peers[peer].discard)(zid)
                after = bool(self._peers[peer])
            ev = PeerEvent("peer_up" if up else "peer_lost", peer, zid, time.time())
            self.events.append(ev)
            if before != after:
                log.info("%s: %s %s (%s)", self.participant, ev.kind, peer, zid)
            if self._on_peer is not None:
                self._enqueue(("peer", ev))
        except Exception:  # never let a callback escape into Zenoh
            log.exception("liveliness callback")

    # ------------------------------------------------------------------ publish
    def publish(self, topic: str, msg: Any) -> None:
        """Deliver `msg` to local subscribers now and, if `topic` is routed from here, send it."""
        if self._closed:
            raise TransportError(f"{self.participant}: bus is closed")
        self.local.publish(topic, msg)

    def _export(self, topic: str, msg: Any) -> None:
        """Local-bus subscriber of every routed topic: encode and hand to a worker."""
        route = self._exports[topic]
        fwd = self._forwarding_in
        if self._closed or (fwd is not None and fwd[0] == topic and fwd[1] is msg and route.delivers_to(fwd[2])):
            return  # a remote copy is not sent back where it came from (relaying onward is fine)
        try:
            ros_type, payload = self._codec.encode(msg, None if route.full_type else topic)
        except Exception as exc:
            self._count(topic, "encode_errors")
            log.error("%s: cannot encode %s on %s: %s", self.participant, type(msg).__name__, topic, exc)
            return
        self.send_raw(route, ros_type, payload)

    def send_raw(self, route: Route, ros_type: str, payload: bytes, attachment: bytes | None = None) -> None:
        """Put already-encoded bytes on a route's key (the worker thread does the put)."""
        pk = (route.topic, ros_type)
        with self._lock:
            pub = self._pubs.get(pk)
            if pub is None:
                pub = self._declare_publisher(route, ros_type)
            st = self._pub_state[pk]
            st[1] += 1
            seq = st[1]
            gid = st[0]
        t = self._clock()
        t_ns = int(round(t * 1e9)) if math.isfinite(t) else 0
        att = attachment if attachment is not None else encode_attachment(seq, t_ns, gid)
        enc = st[2]

        def put() -> None:
            pub.put(payload, encoding=enc, attachment=att)
            self._count(route.topic, "sent")

        worker = self._workers["reliable" if route.qos.reliable else "best_effort"]
        worker.submit(route.topic, route.qos.queue, put)

    def _declare_publisher(self, route: Route, ros_type: str):
        import zenoh

        key = self.scheme.key(route, ros_type)
        q = route.qos
        try:
            pub = self.session.declare_publisher(
                key,
                congestion_control=zenoh.CongestionControl.BLOCK if q.block else zenoh.CongestionControl.DROP,
                reliability=zenoh.Reliability.RELIABLE if q.reliable else zenoh.Reliability.BEST_EFFORT,
                priority=getattr(zenoh.Priority, q.priority),
                express=q.express,
            )
        except Exception as exc:
            raise TransportError(f"cannot declare a publisher on {key!r}: {exc}") from None
        schema = self.scheme.encoding_schema(ros_type)
        enc = zenoh.Encoding.APPLICATION_CDR.with_schema(schema) if schema else zenoh.Encoding.APPLICATION_CDR
        gid = hashlib.sha256(self._zid_bytes + key.encode()).digest()[:16]
        self._pubs[(route.topic, ros_type)] = pub
        self._pub_state[(route.topic, ros_type)] = [gid, 0, enc]
        if self._ros_graph:
            self._declare_ros_entity("MP", route, ros_type, q)
        return pub

    def _declare_ros_entity(self, kind: str, route: Route, ros_type: str | None, q: TopicQos) -> None:
        if ros_type is None:
            return
        try:
            self._entity_id += 1
            qos = qos_to_keyexpr(reliability=1 if q.reliable else BEST_EFFORT, depth=10)
            tok = entity_token(self._domain, self.zid, 0, self._entity_id, kind, f"seatandem_{self.participant}",
                               f"/{route.source}/{route.key_suffix}", ros_type, qos=qos,
                               namespace=f"/{self.participant}")
            self._tokens.append(self.session.liveliness().declare_token(tok))
        except Exception as exc:  # the graph tokens are informative; data flows without them
            log.warning("%s: rmw_zenoh graph token for %s not declared: %s", self.participant, route.topic, exc)

    # ------------------------------------------------------------------ subscribe
    def subscribe(self, topic: str, msg_type: type, callback: Callable[[str, Any], None]) -> None:
        """Call ``callback(topic, msg)`` for every message on `topic`, local or routed here."""
        if self._closed:
            raise TransportError(f"{self.participant}: bus is closed")
        if msg_type is not None:
            self._types[topic] = msg_type
        self.local.subscribe(topic, msg_type, callback)

    def _declare_import(self, topic: str) -> None:
        subs = []
        for route in self._imports[topic]:
            key = self.scheme.pattern(route)
            try:
                subs.append(self.session.declare_subscriber(key, lambda s, r=route: self._on_sample(r, s)))
            except Exception as exc:
                raise TransportError(f"cannot subscribe to {key!r}: {exc}") from None
        self._zsubs[topic] = subs

    def _on_sample(self, route: Route, sample) -> None:
        """Zenoh's callback: validate, then queue or deliver. Never raises."""
        topic = route.local_topic
        try:
            self._count(topic, "received")
            try:
                att = decode_attachment(sample.attachment.to_bytes() if sample.attachment is not None else None)
                key = str(sample.key_expr)
                enc = sample.encoding
                schema = None
                if enc is not None:
                    text = str(enc)
                    _, sep, schema = text.partition(";")
                    schema = schema if sep else None
                ros_type = self.scheme.ros_type_of(key, schema)
                msg = self._codec.decode(ros_type, sample.payload.to_bytes(), None if route.full_type else route.topic)
                if self._ros_graph and (route.source, route.key_suffix) not in self._ros_subs:
                    self._ros_subs.add((route.source, route.key_suffix))
                    self._declare_ros_entity("MS", route, ros_type, route.qos)
                want = route.msg_type or self._types.get(topic)
                if want is not None and not isinstance(msg, want):
                    raise ProtocolError(f"{topic}: got {type(msg).__name__}, expected {want.__name__}")
            except Exception as exc:
                self._count(topic, "malformed")
                log.warning("%s: dropped a malformed sample on %s: %s", self.participant, topic, exc)
                return
            t_sample = getattr(msg, "stamp", math.nan)
            try:
                t_sample = float(t_sample)
            except (TypeError, ValueError):
                t_sample = math.nan
            if not math.isfinite(t_sample):
                t_sample = att.source_time
            okey = (topic, att.gid)
            with self._lock:
                last = self._order.get(okey)
                stale = last is not None and t_sample < last[0]
                if last is not None and att.sequence_number > last[1] + 1:
                    self._stats[topic].gaps += att.sequence_number - last[1] - 1
                if not stale:
                    self._order[okey] = (t_sample, max(att.sequence_number, last[1] if last else 0))
            if not stale and route.qos.max_age_s is not None:
                now = self._clock()
                stale = math.isfinite(now) and now - t_sample > route.qos.max_age_s
            if stale:
                self._count(topic, "stale")
                return
            if self._dispatch == "inline":
                self._deliver(topic, msg, route.source)
            else:
                self._enqueue(("msg", topic, msg, route.source))
        except Exception:
            log.exception("%s: sample handler on %s", self.participant, topic)

    def _enqueue(self, item) -> None:
        with self._inbox_cv:
            if len(self._inbox) == self._inbox.maxlen and item[0] == "msg":
                self._count(item[1], "dropped_queue")
            self._inbox.append(item)
            self._inbox_cv.notify()

    def poll(self, timeout: float = 0.0, max_items: int | None = None) -> int:
        """Deliver queued remote messages on the caller's thread; wait up to `timeout` for the first."""
        n = 0
        with self._inbox_cv:
            if not self._inbox and timeout > 0:
                self._inbox_cv.wait(timeout)
        while max_items is None or n < max_items:
            with self._inbox_cv:
                if not self._inbox:
                    break
                item = self._inbox.popleft()
            if item[0] == "msg":
                self._deliver(item[1], item[2], item[3])
            elif self._on_peer is not None:
                try:
                    self._on_peer(item[1])
                except Exception:
                    log.exception("%s: peer callback", self.participant)
            n += 1
        return n

    def _deliver(self, topic: str, msg: Any, source: str) -> None:
        """Publish a remote message on the local bus; a subscriber that raises is counted, not fatal."""
        self._count(topic, "delivered")
        self._forwarding_in = (topic, msg, source)
        try:
            self.local.publish(topic, msg)
        except Exception:
            self._count(topic, "callback_errors")
            log.exception("%s: a subscriber of %s raised on a remote message", self.participant, topic)
        finally:
            self._forwarding_in = None

    # ------------------------------------------------------------------ close
    def flush(self, timeout: float = 2.0) -> bool:
        """Wait until every queued put has been handed to Zenoh."""
        return all(w.flush(timeout) for w in self._workers.values())

    def close(self) -> None:
        """Flush and stop the workers, withdraw this bus's declarations, close an owned session."""
        if self._closed:
            return
        self._closed = True
        for w in self._workers.values():
            w.flush(1.0)
            w.stop(1.0)
        decls = [*self._tokens, *(s for subs in self._zsubs.values() for s in subs), *self._pubs.values()]
        if getattr(self, "_lv_sub", None) is not None:
            decls.append(self._lv_sub)
        for d in decls:
            try:
                d.undeclare()
            except Exception:
                pass
        if self._owns_session:
            try:
                self.session.close()
            except Exception:
                pass

    def __enter__(self) -> "ZenohBus":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _exchange_routes() -> tuple[Route, ...]:
    from ..messages import Command, GnssFix, Heading, MissionState, Target, TargetAck

    return (
        Route("/target", "auv", ("usv", "gcs"), RELIABLE, msg_type=Target),
        Route("/target_ack", "usv", ("auv", "gcs"), RELIABLE, msg_type=TargetAck),
        Route("/usv_gps", "usv", ("auv", "gcs"), STATE, msg_type=GnssFix),
        Route("/usv_heading", "usv", ("auv", "gcs"), STATE, msg_type=Heading),
        Route("/usv/mission_state", "usv", ("gcs",), RELIABLE, key="mission_state", msg_type=MissionState),
        Route("/auv/mission_state", "auv", ("usv", "gcs"), RELIABLE, key="mission_state", msg_type=MissionState),
        Route("/command", "gcs", ("usv", "auv"), RELIABLE, msg_type=Command),
    )


#: Between the vehicles: the paper's three topics, the acknowledgement, states and commands.
EXCHANGE_ROUTES: tuple[Route, ...] = _exchange_routes()
