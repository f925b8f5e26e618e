"""ZenohBus on loopback: routing, QoS, stale and malformed samples, non-blocking publish.

Everything runs between Zenoh peers on 127.0.0.1 with explicit endpoints on free ports,
multicast and gossip scouting off (`zenoh_config.loopback_mesh`).
"""

from __future__ import annotations

import math
import threading
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

zenoh = pytest.importorskip("zenoh")

from seatandem import messages as m  # noqa: E402
from seatandem.io import ros2  # noqa: E402
from seatandem.stack.interfaces import Transport  # noqa: E402
from seatandem.stack.rmw_zenoh import encode_attachment  # noqa: E402
from seatandem.stack.zenoh_bus import EXCHANGE_ROUTES, RELIABLE, SENSOR, Route, ZenohBus  # noqa: E402
from seatandem.stack.zenoh_config import loopback_mesh  # noqa: E402


def wait_until(pred, timeout=5.0, poll=()):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for b in poll:
            b.poll()
        if pred():
            return True
        time.sleep(0.01)
    return pred()


class Clock:
    def __init__(self, t=100.0):
        self.t = t

    def __call__(self):
        return self.t


ROUTES = EXCHANGE_ROUTES + (Route("/sonar", "auv", ("usv",), SENSOR),)


@pytest.fixture
def pair():
    clock = Clock()
    mesh = loopback_mesh(["usv", "auv"], lease_s=2.0)
    usv = ZenohBus("usv", ROUTES, settings=mesh["usv"], clock=clock)
    auv = ZenohBus("auv", ROUTES, settings=mesh["auv"], clock=clock)
    try:
        assert usv.wait_for_peers(["auv"], 10) and auv.wait_for_peers(["usv"], 10)
        time.sleep(0.3)  # let the subscriber declarations propagate
        yield usv, auv, clock
    finally:
        auv.close()
        usv.close()


def target(stamp, tid=1, north=10.0):
    return m.Target(stamp, "ned", north, 20.0, 0.0, 61.49, 23.74, 0.5, 3, 2, tid)


def test_is_a_transport(pair):
    usv, auv, _ = pair
    assert isinstance(usv, Transport)


def test_exchange_topics_cross_and_round_trip(pair):
    usv, auv, clock = pair
    got_t, got_g = [], []
    usv.subscribe("/target", m.Target, lambda t, x: got_t.append(x))
    auv.subscribe("/usv_gps", m.GnssFix, lambda t, x: got_g.append(x))
    auv.publish("/target", target(99.5))
    usv.publish("/usv_gps", m.GnssFix(99.9, "wgs84", 61.49, 23.74, 0.0, 4, 12, 0.8))
    assert wait_until(lambda: got_t and got_g, poll=(usv, auv))
    t = got_t[0]
    assert (t.north, t.east, t.target_id, t.hits) == pytest.approx((10.0, 20.0, 1, 3))
    assert t.stamp == pytest.approx(99.5, abs=1e-9)
    assert got_g[0].lat_deg == pytest.approx(61.49)
    assert usv.stats()["/target"]["delivered"] == 1
    assert auv.stats()["/target"]["sent"] == 1


def test_local_delivery_is_immediate_and_not_exported(pair):
    usv, auv, _ = pair
    local, remote = [], []
    auv.subscribe("/odometry", m.Odometry, lambda t, x: local.append(x))
    usv.subscribe("/odometry", m.Odometry, lambda t, x: remote.append(x))
    seen_keys = []
    raw = usv.session.declare_subscriber("seatandem/**", lambda s: seen_keys.append(str(s.key_expr)))
    try:
        auv.publish("/odometry", m.Odometry(100.0, "ned", 1.0, 2.0))
        assert len(local) == 1  # synchronous, like LocalBus
        auv.publish("/target", target(100.0))
        assert wait_until(lambda: "seatandem/auv/target" in seen_keys, poll=(usv,))
        time.sleep(0.2)
        usv.poll()
        assert remote == []
        assert seen_keys == ["seatandem/auv/target"]  # only the routed topic left the AUV
    finally:
        raw.undeclare()


def test_qos_per_route(pair):
    usv, auv, _ = pair
    samples = {}
    raw = usv.session.declare_subscriber("seatandem/auv/**", lambda s: samples.setdefault(str(s.key_expr), s))
    try:
        auv.publish("/target", target(100.0))
        auv.publish("/sonar", m.SonarBeam(100.0, "auv/sonar", 0.1, [1.0, 2.0], [0, 200]))
        assert wait_until(lambda: len(samples) == 2)
    finally:
        raw.undeclare()
    tgt, son = samples["seatandem/auv/target"], samples["seatandem/auv/sonar"]
    assert tgt.congestion_control == zenoh.CongestionControl.BLOCK
    assert tgt.priority == zenoh.Priority.INTERACTIVE_HIGH and tgt.express
    assert son.congestion_control == zenoh.CongestionControl.DROP
    assert str(tgt.encoding) == "application/cdr;seatandem_msgs/msg/Target"
    assert len(tgt.attachment.to_bytes()) == 33


def test_publish_never_blocks_on_a_stalled_put(pair):
    """The put runs on a worker thread: a put blocked for good does not hold the caller."""
    usv, auv, _ = pair
    auv.publish("/target", target(100.0))  # declares the publisher
    assert auv.flush(2.0)
    release = threading.Event()
    key = next(k for k in auv._pubs if k[0] == "/target")

    class Stuck:
        def put(self, *a, **k):
            release.wait(10)

    auv._pubs[key] = Stuck()
    try:
        t0 = time.monotonic()
        for i in range(5):
            auv.publish("/target", target(101.0 + i))
        took = time.monotonic() - t0
        assert took < 1.0  # generous: nowhere near the 10 s the put would block
    finally:
        release.set()


def test_stale_samples_are_not_acted_on(pair):
    usv, auv, clock = pair
    got = []
    usv.subscribe("/target", m.Target, lambda t, x: got.append(x.stamp))
    usv.subscribe("/usv_heading", m.Heading, lambda t, x: got.append(("h", x.stamp)))
    auv.publish("/target", target(100.0, north=1.0))
    auv.publish("/target", target(90.0, north=2.0))  # older than the one delivered: stale
    auv.publish("/target", target(100.0, north=1.0))  # a repeat of the same: delivered (re-ack)
    assert wait_until(lambda: usv.stats().get("/target", {}).get("received", 0) == 3, poll=(usv,))
    usv.poll()
    assert got == [100.0, 100.0]
    assert usv.stats()["/target"]["stale"] == 1
    # an exchanged state older than its max age (2 s) by the bus clock is stale
    got.clear()
    auv_h = []
    auv.subscribe("/usv_heading", m.Heading, lambda t, x: auv_h.append(x.stamp))
    usv.publish("/usv_heading", m.Heading(clock.t - 5.0, "usv/base_link", 1.0))
    usv.publish("/usv_heading", m.Heading(clock.t - 0.5, "usv/base_link", 1.0))
    assert wait_until(lambda: auv.stats().get("/usv_heading", {}).get("received", 0) == 2, poll=(auv,))
    auv.poll()
    assert auv_h == [pytest.approx(clock.t - 0.5)]
    assert auv.stats()["/usv_heading"]["stale"] == 1


GARBAGE = [b"", b"\x00", b"\xff" * 7, b"\x00\x01\x00\x00" + b"\x07" * 3, b"not cdr at all"]


def test_malformed_payloads_on_every_route_are_dropped_and_counted(pair):
    usv, auv, clock = pair
    got = []
    for topic in ("/target", "/sonar", "/command"):
        usv.subscribe(topic, None, lambda t, x: got.append(t))
    imports = [r for r in ROUTES if r.delivers_to("usv")]
    att = encode_attachment(1, 0, b"\x01" * 16)
    n = 0
    for r in imports:
        key = usv.scheme.pattern(r)
        for bad in GARBAGE:
            auv.session.put(key, bad, attachment=att, encoding=zenoh.Encoding.APPLICATION_CDR.with_schema(
                "seatandem_msgs/msg/Target"))
            n += 1
        # a valid CDR payload without an attachment, and one with a wrong schema
        auv.session.put(key, ros2.encode(target(100.0))[1],
                        encoding=zenoh.Encoding.APPLICATION_CDR.with_schema("seatandem_msgs/msg/Target"))
        auv.session.put(key, b"\x00\x01\x00\x00", attachment=att,
                        encoding=zenoh.Encoding.APPLICATION_CDR.with_schema("no/such/Type"))
        n += 2
    assert wait_until(lambda: sum(s["malformed"] for s in usv.stats().values()) == n, poll=(usv,))
    assert got == []
    # the bus still works afterwards
    auv.publish("/target", target(101.0))
    assert wait_until(lambda: got == ["/target"], poll=(usv,))


def test_wrong_message_type_is_malformed(pair):
    usv, auv, _ = pair
    got = []
    usv.subscribe("/target", m.Target, lambda t, x: got.append(x))
    # a well-formed Heading put on the /target key: decodes, but is not a Target
    name, data = ros2.encode(m.Heading(100.0, "x", 1.0))
    auv.session.put("seatandem/auv/target", data, attachment=encode_attachment(1, 0, b"\x02" * 16),
                    encoding=zenoh.Encoding.APPLICATION_CDR.with_schema(name))
    assert wait_until(lambda: usv.stats().get("/target", {}).get("malformed") == 1, poll=(usv,))
    assert got == []


def test_subscriber_exception_is_counted_not_fatal(pair):
    usv, auv, _ = pair
    ok = []

    def bad(t, x):
        raise RuntimeError("node bug")

    usv.subscribe("/target", m.Target, bad)
    usv.subscribe("/target_ack", m.TargetAck, lambda t, x: ok.append(x))
    auv.publish("/target", target(100.0))
    assert wait_until(lambda: usv.stats().get("/target", {}).get("callback_errors") == 1, poll=(usv,))
    usv.publish("/target_ack", m.TargetAck(100.1, "", 1, 100.0))
    assert ok  # local delivery still fine


def test_peer_lost_on_close():
    mesh = loopback_mesh(["usv", "auv"], lease_s=2.0)
    events = []
    usv = ZenohBus("usv", ROUTES, settings=mesh["usv"], on_peer=events.append)
    auv = ZenohBus("auv", ROUTES, settings=mesh["auv"])
    try:
        assert usv.wait_for_peers(["auv"], 10)
        auv.close()
        assert wait_until(lambda: "auv" not in usv.peers, timeout=5)
        usv.poll()
        assert [e.kind for e in events if e.peer == "auv"] == ["peer_up", "peer_lost"]
    finally:
        auv.close()
        usv.close()


# ------------------------------------------------------------------ property test, no network
class _Z:
    def __init__(self, b):
        self._b = b

    def to_bytes(self):
        return self._b


class _Sample:
    def __init__(self, key, payload, attachment, schema):
        self.key_expr = key
        self.payload = _Z(payload)
        self.attachment = None if attachment is None else _Z(attachment)
        self.encoding = f"application/cdr;{schema}" if schema else "application/cdr"


@pytest.fixture(scope="module")
def lone_bus():
    mesh = loopback_mesh(["usv"], lease_s=2.0)
    bus = ZenohBus("usv", ROUTES, settings=mesh["usv"], clock=Clock())
    yield bus
    bus.close()


TYPES = ["seatandem_msgs/msg/Target", "seatandem_msgs/msg/TargetAck", "seatandem_msgs/msg/Command",
         "sensor_msgs/msg/NavSatFix", "seatandem_msgs/msg/SonarBeam", "", "x/y/z"]


@settings(max_examples=150)
@given(route=st.sampled_from([r for r in ROUTES if r.delivers_to("usv")]), payload=st.binary(max_size=200),
       att=st.one_of(st.none(), st.binary(max_size=40), st.just(encode_attachment(5, 0, b"\x03" * 16))),
       schema=st.sampled_from(TYPES))
def test_any_bytes_on_any_route_never_raise(lone_bus, route, payload, att, schema):
    before = lone_bus.totals()
    lone_bus._on_sample(route, _Sample(lone_bus.scheme.pattern(route), payload, att, schema))
    after = lone_bus.totals()
    assert after.get("received", 0) == before.get("received", 0) + 1
    handled = sum(after.get(k, 0) - before.get(k, 0) for k in ("malformed", "stale")) \
        + len(lone_bus._inbox) - 0
    assert handled >= 1
    lone_bus._inbox.clear()
    assert math.isfinite(after.get("malformed", 0))


def test_routes_validate():
    from seatandem.errors import ConfigError

    with pytest.raises(ConfigError):
        Route("/a*b", "auv")
    with pytest.raises(ConfigError):
        ZenohBus("usv", (Route("/t", "auv"), Route("/t", "auv")), settings=loopback_mesh(["usv"])["usv"])
    assert RELIABLE.block and not SENSOR.block


def test_a_reply_published_from_a_callback_is_sent(pair):
    """A node that answers a remote /target with /target_ack inside its callback (regression)."""
    usv, auv, _ = pair
    acks = []
    usv.subscribe("/target", m.Target, lambda t, x: usv.publish("/target_ack", m.TargetAck(x.stamp + 0.1, "",
                                                                                            x.target_id, x.stamp)))
    auv.subscribe("/target_ack", m.TargetAck, lambda t, x: acks.append(x))
    auv.publish("/target", target(100.0, tid=7))
    assert wait_until(lambda: acks, poll=(usv, auv))
    assert acks[0].target_id == 7 and acks[0].target_stamp == pytest.approx(100.0)
    assert usv.stats()["/target"]["sent"] == 0  # the remote /target was not echoed back
