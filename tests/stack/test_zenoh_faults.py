"""Faults on loopback, between this process (the AUV side) and a child process (the USV side).

- a frozen peer (SIGSTOP) is detected by its lease and rejoins when it thaws;
- a killed peer restarted on the same endpoint rejoins at once, and an unacknowledged /target
  repeated by the AUV side is acknowledged by the new process;
- a link outage (a TCP relay between the two that stops forwarding) is survived: the link
  closes after a lease, both sides reconnect when the relay forwards again, the repeated
  /target gets through; samples buffered during a short outage arrive late and are dropped
  as stale by their stamp.

Time is scaled: the lease is 1 s instead of Zenoh's 10 s default and the long outage 3 s
instead of 30 s, the same three leases of silence; `test_30s_outage` (marked slow) runs the
unscaled case. The repetition on the AUV side here is a stand-in loop (publish every 0.2 s
until the matching ack), the behaviour of `mission.auv.AuvMission`, whose own tests cover it.

Every child process is started and killed by the test (bounded lifetime as a second guard).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

pytest.importorskip("zenoh")

from seatandem import messages as m  # noqa: E402
from seatandem.stack.zenoh_bus import RELIABLE, Route, TopicQos, ZenohBus  # noqa: E402
from seatandem.stack.zenoh_config import SessionSettings, endpoint, free_port  # noqa: E402

FAST_SENSOR = TopicQos("fast-sensor", reliable=False, block=False, max_age_s=0.3)
ROUTES = (
    Route("/target", "auv", ("usv",), RELIABLE),
    Route("/target_ack", "usv", ("auv",), RELIABLE),
    Route("/usv_gps", "usv", ("auv",), FAST_SENSOR),
)

PEER = r"""
import json, sys, time
from seatandem import messages as m
from seatandem.stack.zenoh_bus import RELIABLE, Route, TopicQos, ZenohBus
from seatandem.stack.zenoh_config import SessionSettings
cfg = json.loads(sys.argv[1])
FAST_SENSOR = TopicQos("fast-sensor", reliable=False, block=False, max_age_s=0.3)
routes = (Route("/target", "auv", ("usv",), RELIABLE), Route("/target_ack", "usv", ("auv",), RELIABLE),
          Route("/usv_gps", "usv", ("auv",), FAST_SENSOR))
bus = ZenohBus("usv", routes, settings=SessionSettings(listen=tuple(cfg["listen"]), connect=tuple(cfg["connect"]),
                                                     lease_s=cfg["lease"]))
bus.subscribe("/target", m.Target,
              lambda t, x: bus.publish("/target_ack", m.TargetAck(time.time(), "", x.target_id, x.stamp)))
print("ready", flush=True)
end = time.monotonic() + cfg["max_s"]
nxt = time.monotonic()
while time.monotonic() < end:
    bus.poll(timeout=0.01)
    if time.monotonic() >= nxt:
        bus.publish("/usv_gps", m.GnssFix(time.time(), "wgs84", 61.49, 23.74))
        nxt += 0.05
bus.close()
"""


def start_peer(listen, connect, lease, max_s=60):
    cfg = {"listen": [listen], "connect": list(connect), "lease": lease, "max_s": max_s}
    p = subprocess.Popen([sys.executable, "-c", PEER, json.dumps(cfg)], stdout=subprocess.PIPE, text=True)
    line = p.stdout.readline()
    assert line.strip() == "ready", line
    return p


def stop(p):
    if p is None:
        return
    if p.poll() is None:
        try:
            os.kill(p.pid, signal.SIGCONT)
        except ProcessLookupError:
            pass
        p.kill()
    p.wait(10)


def wait_until(pred, timeout, bus=None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if bus is not None:
            bus.poll(timeout=0.02)
        else:
            time.sleep(0.02)
        if pred():
            return True
    return pred()


class Repeater:
    """The AUV side's /target hand-shake: repeat every `period` s until the matching ack."""

    def __init__(self, bus, period=0.2):
        self.bus, self.period = bus, period
        self.acked = None
        self.sends = 0
        self.target = None
        self._next = 0.0
        bus.subscribe("/target_ack", m.TargetAck, self._on_ack)

    def _on_ack(self, topic, a):
        if self.target is not None and a.target_id == self.target.target_id \
                and abs(a.target_stamp - self.target.stamp) < 1e-6:
            self.acked = a

    def detect(self, tid):
        self.target = m.Target(time.time(), "ned", 50.0, 60.0, target_id=tid)
        self.acked, self.sends, self._next = None, 0, 0.0

    def step(self):
        now = time.monotonic()
        if self.target is not None and self.acked is None and now >= self._next:
            self.bus.publish("/target", self.target)
            self.sends += 1
            self._next = now + self.period


class Relay:
    """A TCP relay on 127.0.0.1 that can stop forwarding (an outage) and refuse new links."""

    def __init__(self, target_port):
        self.target_port = target_port
        self.sock = socket.socket()
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.sock.settimeout(0.1)
        self.port = self.sock.getsockname()[1]
        self.up = threading.Event()
        self.up.set()
        self.closed = False
        self.socks = []
        self.threads = [threading.Thread(target=self._accept, daemon=True)]
        self.threads[0].start()

    def _accept(self):
        while not self.closed:
            try:
                c, _ = self.sock.accept()
            except (TimeoutError, OSError):
                continue
            if not self.up.is_set():
                c.close()  # the radio is down: the connect fails, Zenoh retries
                continue
            try:
                u = socket.create_connection(("127.0.0.1", self.target_port), timeout=1)
            except OSError:
                c.close()
                continue
            self.socks += [c, u]
            for a, b in ((c, u), (u, c)):
                t = threading.Thread(target=self._pump, args=(a, b), daemon=True)
                t.start()
                self.threads.append(t)

    def _pump(self, src, dst):
        import select

        src.settimeout(None)
        while not self.closed:
            if not self.up.is_set():
                time.sleep(0.01)  # stall: nothing read, nothing forwarded
                continue
            try:
                r, _, _ = select.select([src], [], [], 0.05)
                if not r:
                    continue
                data = src.recv(65536)
                if not data:
                    break
                dst.sendall(data)
            except (OSError, ValueError):  # closed under us
                break
        for s in (src, dst):
            try:
                s.close()
            except OSError:
                pass

    def cut(self):
        self.up.clear()

    def restore(self):
        self.up.set()

    def close(self):
        self.closed = True
        self.sock.close()
        for s in self.socks:
            try:
                s.close()
            except OSError:
                pass
        for t in self.threads:
            t.join(2)


def test_frozen_peer_is_detected_by_its_lease_and_rejoins():
    lease = 1.0
    pa, pu = free_port(), free_port()
    auv = ZenohBus("auv", ROUTES, settings=SessionSettings(listen=(endpoint(pa),), connect=(endpoint(pu),),
                                                           lease_s=lease))
    peer = None
    try:
        peer = start_peer(endpoint(pu), [endpoint(pa)], lease)
        assert wait_until(lambda: "usv" in auv.peers, 10, auv)
        os.kill(peer.pid, signal.SIGSTOP)
        t0 = time.monotonic()
        assert wait_until(lambda: "usv" not in auv.peers, 10 * lease, auv)
        detected = time.monotonic() - t0
        assert detected < 3 * lease  # the lease, not a long timeout
        assert any(e.kind == "peer_lost" and e.peer == "usv" for e in auv.events)
        os.kill(peer.pid, signal.SIGCONT)
        assert wait_until(lambda: "usv" in auv.peers, 10, auv)  # reconnects when it thaws
    finally:
        stop(peer)
        auv.close()


def test_killed_peer_restarts_rejoins_and_gets_the_repeated_target():
    lease = 1.0
    pa, pu = free_port(), free_port()
    auv = ZenohBus("auv", ROUTES, settings=SessionSettings(listen=(endpoint(pa),), connect=(endpoint(pu),),
                                                           lease_s=lease))
    rep = Repeater(auv)
    peer = None
    try:
        peer = start_peer(endpoint(pu), [endpoint(pa)], lease)
        assert wait_until(lambda: "usv" in auv.peers, 10, auv)
        peer.kill()
        peer.wait(10)
        rep.detect(tid=1)  # the target is found while the USV process is down
        assert not wait_until(lambda: (rep.step(), rep.acked)[1] is not None, 1.0, auv)
        sends_while_down = rep.sends
        peer = start_peer(endpoint(pu), [endpoint(pa)], lease)  # same endpoint, new process
        t0 = time.monotonic()
        assert wait_until(lambda: (rep.step(), rep.acked)[1] is not None, 15, auv)
        assert time.monotonic() - t0 < 5.0
        assert sends_while_down >= 3 and rep.sends > sends_while_down
    finally:
        stop(peer)
        auv.close()


def _outage(lease, outage_s, short_outage_s):
    pa, pu = free_port(), free_port()
    ra, ru = Relay(pa), Relay(pu)  # every link between the two goes through a relay
    auv = ZenohBus("auv", ROUTES, settings=SessionSettings(listen=(endpoint(pa),), connect=(endpoint(ru.port),),
                                                           lease_s=lease))
    gps = []
    auv.subscribe("/usv_gps", m.GnssFix, lambda t, x: gps.append(x.stamp))
    rep = Repeater(auv)
    peer = None
    try:
        peer = start_peer(endpoint(pu), [endpoint(ra.port)], lease, max_s=outage_s + 60)
        assert wait_until(lambda: "usv" in auv.peers and gps, 15, auv)
        # a short outage (half a lease): the link survives, the buffered samples arrive late
        ra.cut(), ru.cut()
        time.sleep(short_outage_s)
        stale0 = auv.stats()["/usv_gps"]["stale"]
        ra.restore(), ru.restore()
        assert wait_until(lambda: auv.stats()["/usv_gps"]["stale"] > stale0, 5, auv)
        assert "usv" in auv.peers
        # a long outage: the lease expires, the peer is reported lost, the target is found meanwhile
        ra.cut(), ru.cut()
        t_cut = time.monotonic()
        rep.detect(tid=2)
        while time.monotonic() - t_cut < outage_s:
            rep.step()
            auv.poll(timeout=0.02)
        assert rep.acked is None
        assert "usv" not in auv.peers
        ra.restore(), ru.restore()
        t0 = time.monotonic()
        assert wait_until(lambda: (rep.step(), rep.acked)[1] is not None, 20, auv)
        assert "usv" in auv.peers
        n = len(gps)
        assert wait_until(lambda: len(gps) > n + 5, 5, auv)  # sensor data flows again
        return time.monotonic() - t0
    finally:
        stop(peer)
        auv.close()
        ra.close()
        ru.close()


def test_link_outage_is_survived_time_scaled():
    """Lease 1 s, outage 3 s (Zenoh default 10 s, 30 s outage: the same three leases)."""
    recovery = _outage(lease=1.0, outage_s=3.0, short_outage_s=0.5)
    assert recovery < 10


@pytest.mark.slow
def test_30s_outage():
    """The unscaled case: Zenoh's default 10 s lease and a 30 s outage."""
    recovery = _outage(lease=10.0, outage_s=30.0, short_outage_s=4.0)
    assert recovery < 20
