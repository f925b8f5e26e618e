"""The in-process message bus of one vehicle and the simulated link between two buses.

`LocalBus` implements `interfaces.Transport`: ``publish(topic, msg)`` appends to a FIFO and
delivers it, in publish order, to the topic's subscribers in subscription order (a callback
that publishes queues behind, breadth first): the delivery order depends only on the order of
calls, so a seeded run is reproducible. The bus keeps the latest message per topic
(``latest``, ROS depth 1) for the node executor, and taps (``tap(cb)``) see every message
(the MCAP logger, the link).

`Link` joins two buses like the paper's multimaster-fkie WiFi/tether link (Section 4.1,
Fig 12): only the named exchange topics cross, each copy is delayed by ``delay_s`` plus a
uniform jitter (FIFO order kept, like one TCP/Zenoh stream), lost with probability ``loss``
and lost during outage windows; every random draw comes from the Generator given. The link
does not copy messages: messages are treated as immutable once published.
"""

from __future__ import annotations

import heapq
import math
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigError

__all__ = ["LocalBus", "Link", "LinkParams", "LinkStats", "USV_TO_AUV", "AUV_TO_USV"]

#: Exchange topics (paper Fig 12-13: /target, /usv_gps, /usv_heading; beyond: /target_ack and
#: the AUV's mission state for the USV's display).
USV_TO_AUV = ("/usv_gps", "/usv_heading", "/target_ack")
AUV_TO_USV = ("/target", "/auv/mission_state")

Callback = Callable[[str, Any], None]


class LocalBus:
    """One vehicle's in-process bus (the `Transport` interface plus ``latest`` and taps)."""

    def __init__(self, name: str = "bus") -> None:
        self.name = name
        self._subs: dict[str, list[Callback]] = {}
        self._types: dict[str, type] = {}
        self._taps: list[Callable[[str, str, Any], None]] = []
        self._queue: deque = deque()
        self._delivering = False
        self.latest: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def subscribe(self, topic: str, msg_type: type, callback: Callback) -> None:
        known = self._types.get(topic)
        if known is not None and msg_type is not None and known is not msg_type:
            raise ConfigError(f"{self.name}: topic {topic} carries {known.__name__}, not {msg_type.__name__}")
        if msg_type is not None:
            self._types[topic] = msg_type
        self._subs.setdefault(topic, []).append(callback)

    def tap(self, callback: Callable[[str, str, Any], None]) -> None:
        """``callback(bus_name, topic, msg)`` for every published message (after the subscribers)."""
        self._taps.append(callback)

    def publish(self, topic: str, msg: Any) -> None:
        if self.closed:
            return
        self._queue.append((topic, msg))
        if self._delivering:
            return
        self._delivering = True
        try:
            q = self._queue
            while q:
                tp, mm = q.popleft()
                self.latest[tp] = mm
                self.counts[tp] = self.counts.get(tp, 0) + 1
                subs = self._subs.get(tp)
                if subs:
                    for cb in subs:
                        cb(tp, mm)
                for tap in self._taps:
                    tap(self.name, tp, mm)
        finally:
            self._delivering = False

    def close(self) -> None:
        self.closed = True
        self._subs.clear()
        self._taps.clear()
        self._queue.clear()


@dataclass(frozen=True)
class LinkParams:
    """The inter-vehicle link: delay [s], uniform jitter [s], loss probability, outages [(start, end) s]."""

    delay_s: float = 0.05
    jitter_s: float = 0.0
    loss: float = 0.0
    outages: tuple[tuple[float, float], ...] = ()

    def __post_init__(self) -> None:
        if not (math.isfinite(self.delay_s) and self.delay_s >= 0):
            raise ConfigError(f"link.delay_s must be >= 0, got {self.delay_s}")
        if not (math.isfinite(self.jitter_s) and self.jitter_s >= 0):
            raise ConfigError(f"link.jitter_s must be >= 0, got {self.jitter_s}")
        if not 0.0 <= self.loss < 1.0:
            raise ConfigError(f"link.loss must be in [0, 1), got {self.loss}")
        for a, b in self.outages:
            if not (math.isfinite(a) and math.isfinite(b) and 0 <= a < b):
                raise ConfigError(f"link.outages: each outage needs 0 <= start_s < end_s, got ({a}, {b})")

    def in_outage(self, t: float) -> bool:
        return any(a <= t < b for a, b in self.outages)


@dataclass
class LinkStats:
    sent: int = 0
    delivered: int = 0
    lost_random: int = 0
    lost_outage: int = 0
    per_topic: dict = field(default_factory=dict)  # topic -> [sent, delivered, lost]

    @property
    def lost(self) -> int:
        return self.lost_random + self.lost_outage


class Link:
    """Carries the exchange topics between two LocalBus instances with delay, loss and outages.

    Call ``advance(t)`` once per simulation step, before the nodes run: it sets the link's
    clock (the send time of what is published next) and delivers every copy due by t.
    """

    def __init__(self, a: LocalBus, b: LocalBus, params: LinkParams, rng: np.random.Generator,
                 a_to_b: Iterable[str] = USV_TO_AUV, b_to_a: Iterable[str] = AUV_TO_USV) -> None:
        self.a, self.b, self.params, self.rng = a, b, params, rng
        self.now = 0.0
        self.stats = LinkStats()
        self._heap: list = []
        self._seq = 0
        self._last_due = {id(a): -math.inf, id(b): -math.inf}
        self._forwarding = False
        for t in a_to_b:
            a.subscribe(t, None, self._sender(b))
        for t in b_to_a:
            b.subscribe(t, None, self._sender(a))

    def _sender(self, dst: LocalBus) -> Callback:
        def send(topic: str, msg: Any) -> None:
            if self._forwarding:  # a copy being delivered is not sent back
                return
            p = self.params
            st = self.stats
            st.sent += 1
            pt = st.per_topic.setdefault(topic, [0, 0, 0])
            pt[0] += 1
            if p.in_outage(self.now):
                st.lost_outage += 1
                pt[2] += 1
                return
            if p.loss > 0 and self.rng.random() < p.loss:
                st.lost_random += 1
                pt[2] += 1
                return
            due = self.now + p.delay_s + (self.rng.uniform(0.0, p.jitter_s) if p.jitter_s > 0 else 0.0)
            due = max(due, self._last_due[id(dst)])  # FIFO per direction
            self._last_due[id(dst)] = due
            self._seq += 1
            heapq.heappush(self._heap, (due, self._seq, dst.name, topic, msg, dst))
        return send

    def advance(self, t: float) -> None:
        self.now = t
        h = self._heap
        while h and h[0][0] <= t + 1e-12:
            _, _, _, topic, msg, dst = heapq.heappop(h)
            if self.params.in_outage(t):
                self.stats.lost_outage += 1
                self.stats.per_topic[topic][2] += 1
                continue
            self.stats.delivered += 1
            self.stats.per_topic[topic][1] += 1
            self._forwarding = True
            try:
                dst.publish(topic, msg)
            finally:
                self._forwarding = False

    @property
    def in_flight(self) -> int:
        return len(self._heap)
