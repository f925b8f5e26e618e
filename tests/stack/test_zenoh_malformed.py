"""Bad input on every routed topic, into running vehicle stacks: dropped, counted, nothing crashes.

The USV's and the AUV's real stacks (`stack.nodes`) run on ZenohBus peers in this process; a raw
Zenoh session puts garbage on the key of every route the fleet table delivers to them
(`sim.distributed.fleet_routes`: sensors from the world, the exchange topics, commands, /clock):
random bytes, a truncated CDR payload, a well-formed payload of the wrong type, a payload without
the attachment. Afterwards the stacks still spin and still do the /target hand-shake.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

zenoh = pytest.importorskip("zenoh")

from seatandem import messages as m  # noqa: E402
from seatandem.io import ros2  # noqa: E402
from seatandem.sim.distributed import fleet_routes  # noqa: E402
from seatandem.sim.scenario import load_scenario  # noqa: E402
from seatandem.stack.nodes import build_auv_stack, build_usv_stack  # noqa: E402
from seatandem.stack.rmw_zenoh import encode_attachment  # noqa: E402
from seatandem.stack.zenoh_bus import ZenohBus  # noqa: E402
from seatandem.stack.zenoh_config import loopback_mesh  # noqa: E402


def test_garbage_on_every_route_into_running_stacks():
    sc = load_scenario("pyhajarvi")
    routes = fleet_routes()
    mesh = loopback_mesh(["usv", "auv", "x"], lease_s=2.0)
    clock = {"t": 10.0}
    usv = ZenohBus("usv", routes, settings=mesh["usv"], clock=lambda: clock["t"])
    auv = ZenohBus("auv", routes, settings=mesh["auv"], clock=lambda: clock["t"])
    raw = zenoh.open(__import__("seatandem.stack.zenoh_config", fromlist=["x"]).to_zenoh(
        __import__("seatandem.stack.zenoh_config", fromlist=["x"]).session_config(mesh["x"])))
    try:
        us, as_ = build_usv_stack(sc, usv), build_auv_stack(sc, auv)
        assert usv.wait_for_peers(["auv"], 10) and auv.wait_for_peers(["usv"], 10)
        assert len(list(raw.info.peers_zid())) == 2 or time.sleep(1.0) or len(list(raw.info.peers_zid())) == 2
        time.sleep(0.3)
        rng = np.random.default_rng(0)
        good_name, good = ros2.encode(m.Target(9.0, "ned", 1.0, 2.0, target_id=1))
        wrong_name, wrong = ros2.encode(m.Depth(9.0, "auv/depth", 1.0))
        att = encode_attachment(1, 0, b"\x05" * 16)
        injected = {"usv": 0, "auv": 0}
        for r in routes:
            sinks = [v for v in ("usv", "auv") if r.delivers_to(v)]
            if not sinks:
                continue
            key = usv.scheme.pattern(r)
            cdr = zenoh.Encoding.APPLICATION_CDR
            bad = [(rng.bytes(int(rng.integers(0, 64))), cdr.with_schema(good_name), att),
                   (good[: len(good) // 2], cdr.with_schema(good_name), att),
                   (b"\x00\x01\x00\x00" + rng.bytes(3), cdr.with_schema("sensor_msgs/msg/LaserScan"), att),
                   (good, cdr.with_schema(good_name), None)]
            if r.topic != "/depth":
                bad.append((wrong, cdr.with_schema(wrong_name), att))
            for payload, enc, a in bad:
                raw.put(key, payload, encoding=enc, attachment=a)
            for v in sinks:
                injected[v] += len(bad)

        def malformed(b):
            return sum(s["malformed"] for s in b.stats().values())

        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and (malformed(usv) < injected["usv"] or malformed(auv) < injected["auv"]):
            usv.poll(timeout=0.01)
            auv.poll(timeout=0.01)
        assert malformed(usv) == injected["usv"] and malformed(auv) == injected["auv"]
        assert sum(s["callback_errors"] for s in usv.stats().values()) == 0
        # the stacks still run and still shake hands on /target
        for k in range(20):
            clock["t"] = 10.0 + 0.1 * k
            usv.poll()
            auv.poll()
            us.spin(clock["t"])
            as_.spin(clock["t"])
        acks = []
        auv.subscribe("/target_ack", m.TargetAck, lambda t, a: acks.append(a))
        auv.publish("/target", m.Target(clock["t"], "ned", 38.0, 19.0, target_id=5))
        deadline = time.monotonic() + 10
        while not acks and time.monotonic() < deadline:
            clock["t"] += 0.05
            usv.poll(timeout=0.01)
            auv.poll(timeout=0.01)
            us.spin(clock["t"])
        assert acks and acks[0].target_id == 5
    finally:
        raw.close()
        auv.close()
        usv.close()
