"""Transport benchmarks: /target latency between two processes over Zenoh on loopback.

This process is the AUV: it publishes /target (reliable, ``CongestionControl.BLOCK``) at
100 Hz and, alongside, 100 Hz of sensor traffic (a 2-layer LiDAR-sized scan and a sonar beam,
best effort) on the same link. A child process is the USV: its `ZenohBus` delivers each
/target on its local bus and answers with /target_ack carrying its receive time. Both buses
stamp with ``time.monotonic`` (CLOCK_MONOTONIC, one clock for all processes on a Linux
host), so the one-way latency is ``ack.stamp - target.stamp``: publish() on one bus to the
local delivery on the other, through CDR encoding, the worker thread, Zenoh over TCP on
127.0.0.1, decoding, the stale check and the subscriber's executor (`ZenohBus.poll`).
Both figures come from the same run (medians and percentiles over the samples).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np

from . import benchmark

_CACHE: dict[bool, dict[str, float]] = {}
_WARMUP_ID = 1_000_000
#: GIL switch interval of a real-time process (CPython's default is 5 ms: a Zenoh callback
#: thread could wait that long for the GIL behind a busy thread). The vehicle and world
#: processes set the same (`seatandem vehicle`, `seatandem world`).
SWITCH_INTERVAL_S = 0.0005


def _routes():
    from ..stack.zenoh_bus import EXCHANGE_ROUTES, SENSOR, Route

    return EXCHANGE_ROUTES + (Route("/lidar", "auv", ("usv",), SENSOR), Route("/sonar", "auv", ("usv",), SENSOR))


def _peer_main(argv: list[str] | None = None) -> int:
    """The USV side: echo every /target as /target_ack with the receive time. Ends on stdin EOF."""
    import threading

    from .. import messages as m
    from ..stack.zenoh_bus import ZenohBus
    from ..stack.zenoh_config import SessionSettings

    cfg = json.loads((argv or sys.argv[1:])[0])
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    settings = SessionSettings(listen=tuple(cfg["listen"]), connect=tuple(cfg["connect"]), lease_s=5.0)
    bus = ZenohBus("usv", _routes(), settings=settings, clock=time.monotonic)
    stop = threading.Event()

    def on_target(topic, t):
        now = time.monotonic()
        bus.publish("/target_ack", m.TargetAck(now, "", t.target_id, t.stamp))

    bus.subscribe("/target", m.Target, on_target)
    bus.subscribe("/lidar", m.LidarScan, lambda *_: None)
    bus.subscribe("/sonar", m.SonarBeam, lambda *_: None)
    threading.Thread(target=lambda: (sys.stdin.read(), stop.set()), daemon=True).start()
    print("ready", flush=True)
    deadline = time.monotonic() + float(cfg.get("max_s", 120))
    while not stop.is_set() and time.monotonic() < deadline:
        bus.poll(timeout=0.05)
    print(json.dumps(bus.totals()), flush=True)
    bus.close()
    return 0


def measure(quick: bool, rate_hz: float = 100.0) -> dict[str, float]:
    """Run the two-process measurement; returns p50/p99/max [ms] and counts."""
    if quick in _CACHE:
        return _CACHE[quick]
    from .. import messages as m
    from ..stack.zenoh_bus import ZenohBus
    from ..stack.zenoh_config import SessionSettings, endpoint, free_port

    n = 60 if quick else 2000
    old_switch = sys.getswitchinterval()
    sys.setswitchinterval(SWITCH_INTERVAL_S)
    pa, pb = free_port(), free_port()
    ea, eb = endpoint(pa), endpoint(pb)
    peer_cfg = {"listen": [eb], "connect": [ea], "max_s": 30 if quick else 120}
    env = dict(os.environ)
    proc = subprocess.Popen([sys.executable, "-c", "import sys; from seatandem.bench.transport import _peer_main; "
                             "sys.exit(_peer_main())", json.dumps(peer_cfg)],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env)
    bus = None
    try:
        line = proc.stdout.readline()
        if line.strip() != "ready":
            raise RuntimeError(f"benchmark peer did not start: {line!r}")
        bus = ZenohBus("auv", _routes(), settings=SessionSettings(listen=(ea,), connect=(eb,), lease_s=5.0),
                       clock=time.monotonic)
        lat: dict[int, float] = {}
        bus.subscribe("/target_ack", m.TargetAck, lambda t, a: lat.__setitem__(a.target_id, a.stamp - a.target_stamp))
        if not bus.wait_for_peers(["usv"], 20):
            raise RuntimeError("benchmark peer never joined")
        # warm up until the peer's subscriber is known (the first acks come back)
        deadline = time.monotonic() + 20
        k = _WARMUP_ID
        while not lat and time.monotonic() < deadline:
            k += 1
            bus.publish("/target", m.Target(time.monotonic(), "ned", 1.0, 2.0, target_id=k))
            bus.poll(timeout=0.05)
        if not lat:
            raise RuntimeError("no /target_ack from the benchmark peer")
        lat.clear()
        rng = np.random.default_rng(0)
        ranges = rng.uniform(1, 60, (1, 275))
        period = 1.0 / rate_hz
        t_next = time.monotonic()
        for i in range(1, n + 1):
            now = time.monotonic()
            bus.publish("/lidar", m.LidarScan(now, "usv/lidar", i % 4, 0.0, -2.4, 0.0175, ranges, ranges))
            bus.publish("/sonar", m.SonarBeam(now, "auv/sonar", 0.01 * i, np.linspace(0.1, 20, 200),
                                              rng.integers(0, 255, 200).astype(np.uint8)))
            bus.publish("/target", m.Target(time.monotonic(), "ned", 1.0, 2.0, target_id=i))
            t_next += period
            while True:
                left = t_next - time.monotonic()
                if left <= 0:
                    break
                bus.poll(timeout=min(left, 0.005))
        deadline = time.monotonic() + 5
        while len([k for k in lat if k < _WARMUP_ID]) < n and time.monotonic() < deadline:
            bus.poll(timeout=0.05)
        v = np.array([lat[k] for k in lat if k < _WARMUP_ID]) * 1e3
        if v.size == 0:
            raise RuntimeError("no latency samples")
        out = {"p50_ms": float(np.median(v)), "p99_ms": float(np.percentile(v, 99)), "max_ms": float(v.max()),
               "samples": int(v.size), "sent": n}
    finally:
        sys.setswitchinterval(old_switch)
        if bus is not None:
            bus.close()
        try:
            proc.stdin.close()
            proc.wait(10)
        except Exception:
            pass
        if proc.poll() is None:
            proc.kill()
            proc.wait(5)
    _CACHE[quick] = out
    return out


@benchmark("transport_latency_p50_ms", "ms", 1.0, "lower",
           "median /target latency between two processes over Zenoh on loopback, 100 Hz sensor traffic alongside")
def transport_latency_p50_ms(quick: bool) -> float:
    return measure(quick)["p50_ms"]


@benchmark("transport_latency_p99_ms", "ms", 5.0, "lower",
           "99th percentile of the same /target latency samples")
def transport_latency_p99_ms(quick: bool) -> float:
    return measure(quick)["p99_ms"]


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(measure("--quick" in sys.argv)))
