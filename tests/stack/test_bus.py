"""stack.bus: LocalBus delivery order and the simulated inter-vehicle link (delay, loss, outages)."""

from __future__ import annotations

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.messages import Heading, Target
from seatandem.stack.bus import Link, LinkParams, LocalBus
from seatandem.stack.interfaces import Transport


def test_local_bus_is_a_transport_with_fifo_breadth_first_order():
    bus = LocalBus("a")
    assert isinstance(bus, Transport)
    seen = []

    def first(tp, m):
        seen.append(("first", tp, m))
        if tp == "/x":
            bus.publish("/y", m + 100)  # queued behind, not delivered re-entrantly

    bus.subscribe("/x", int, first)
    bus.subscribe("/x", int, lambda tp, m: seen.append(("second", tp, m)))
    bus.subscribe("/y", int, lambda tp, m: seen.append(("y", tp, m)))
    taps = []
    bus.tap(lambda b, tp, m: taps.append((b, tp, m)))
    bus.publish("/x", 1)
    assert seen == [("first", "/x", 1), ("second", "/x", 1), ("y", "/y", 101)]
    assert taps == [("a", "/x", 1), ("a", "/y", 101)]
    assert bus.latest == {"/x": 1, "/y": 101} and bus.counts["/x"] == 1
    with pytest.raises(ConfigError):
        bus.subscribe("/x", str, lambda tp, m: None)
    bus.close()
    bus.publish("/x", 2)
    assert bus.latest["/x"] == 1


def _pair(params, seed=0, a_to_b=("/usv_gps",), b_to_a=("/target",)):
    a, b = LocalBus("usv"), LocalBus("auv")
    link = Link(a, b, params, np.random.default_rng(seed), a_to_b, b_to_a)
    got = []
    b.subscribe("/usv_gps", None, lambda tp, m: got.append((link.now, m)))
    a.subscribe("/target", None, lambda tp, m: got.append((link.now, m)))
    return a, b, link, got


def test_only_exchange_topics_cross_with_the_delay():
    a, b, link, got = _pair(LinkParams(delay_s=0.2))
    b.subscribe("/private", None, lambda tp, m: got.append(("leak", m)))
    for k in range(10):
        t = k * 0.05
        link.advance(t)
        a.publish("/usv_gps", k)
        a.publish("/private", k)
    for k in range(10, 40):
        link.advance(k * 0.05)
    assert [m for _, m in got] == list(range(10))
    assert all(abs(t_rx - (m * 0.05 + 0.2)) < 0.05 + 1e-9 for t_rx, m in got)
    assert "/private" not in b.latest
    assert link.stats.sent == 10 and link.stats.delivered == 10 and link.stats.lost == 0


def test_delivery_copy_is_not_sent_back():
    a, b, link, got = _pair(LinkParams(delay_s=0.0), a_to_b=("/usv_gps",), b_to_a=("/usv_gps",))
    link.advance(0.0)
    a.publish("/usv_gps", 1)
    link.advance(0.1)
    link.advance(0.2)
    assert link.stats.sent == 1


def test_loss_is_seeded_and_about_the_rate():
    def run(seed):
        a, b, link, got = _pair(LinkParams(delay_s=0.01, loss=0.3), seed)
        for k in range(2000):
            link.advance(k * 0.01)
            a.publish("/usv_gps", k)
        link.advance(100.0)
        return [m for _, m in got], link.stats

    got1, st1 = run(1)
    got2, _ = run(1)
    got3, _ = run(2)
    assert got1 == got2 and got1 != got3
    assert 0.25 < st1.lost_random / 2000 < 0.35
    assert got1 == sorted(got1)


def test_jitter_keeps_order_and_outage_drops():
    a, b, link, got = _pair(LinkParams(delay_s=0.05, jitter_s=0.5, outages=((1.0, 2.0),)))
    for k in range(60):
        link.advance(k * 0.05)
        a.publish("/usv_gps", k)
    link.advance(10.0)
    ms = [m for _, m in got]
    assert ms == sorted(ms)
    assert not any(20 <= m < 40 for m in ms if 1.0 <= m * 0.05 < 2.0 - 0.55)  # sent in the outage: gone
    assert link.stats.lost_outage > 0


def test_both_directions_and_message_identity():
    a, b, link, got = _pair(LinkParams(delay_s=0.1))
    tg = Target(1.0, "ned", 5.0, 6.0)
    link.advance(1.0)
    b.publish("/target", tg)
    a.publish("/usv_gps", Heading(1.0, "usv", 0.3))
    link.advance(1.1)
    assert got[0][1] is tg or got[1][1] is tg  # no copies on the link (messages are immutable once sent)
    assert a.latest["/target"] is tg


@pytest.mark.parametrize("kw", [dict(delay_s=-1), dict(loss=1.0), dict(loss=-0.1), dict(jitter_s=-1),
                                dict(outages=((2.0, 1.0),))])
def test_link_params_validated(kw):
    with pytest.raises(ConfigError):
        LinkParams(**kw)
