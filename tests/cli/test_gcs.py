"""The ground station on loopback: Foxglove channels over its WebSocket, commands the vehicles obey.

The vehicles here are the real stacks (`stack.nodes.build_usv_stack` / `build_auv_stack`) on
ZenohBus peers in this process; the Foxglove client is a minimal RFC 6455 client speaking the
Foxglove WebSocket protocol (serverInfo / advertise from the server; a client channel and a
binary client message, opcode 0x01, for the command).
"""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import subprocess
import sys
import time

import pytest

pytest.importorskip("zenoh")
pytest.importorskip("foxglove")

from seatandem import messages as m  # noqa: E402
from seatandem.cli.gcs import GroundStation  # noqa: E402
from seatandem.geodesy import LocalNed  # noqa: E402
from seatandem.sim.distributed import fleet_routes  # noqa: E402
from seatandem.sim.scenario import load_scenario  # noqa: E402
from seatandem.stack.nodes import build_auv_stack, build_usv_stack  # noqa: E402
from seatandem.stack.zenoh_bus import ZenohBus  # noqa: E402
from seatandem.stack.zenoh_config import endpoint, free_port, loopback_mesh  # noqa: E402


class WsClient:
    """Just enough WebSocket (RFC 6455) for the Foxglove protocol."""

    def __init__(self, port: int) -> None:
        self.s = socket.create_connection(("127.0.0.1", port), timeout=5)
        key = base64.b64encode(os.urandom(16)).decode()
        self.s.sendall((f"GET / HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                        f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                        f"Sec-WebSocket-Protocol: foxglove.sdk.v1, foxglove.websocket.v1\r\n\r\n").encode())
        self.buf = b""
        while b"\r\n\r\n" not in self.buf:
            self.buf += self.s.recv(4096)
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        assert b" 101 " in head.split(b"\r\n")[0], head

    def _read(self, n: int) -> bytes:
        while len(self.buf) < n:
            chunk = self.s.recv(65536)
            if not chunk:
                raise ConnectionError("closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self) -> tuple[int, bytes]:
        b0, b1 = self._read(2)
        n = b1 & 0x7F
        if n == 126:
            n = struct.unpack(">H", self._read(2))[0]
        elif n == 127:
            n = struct.unpack(">Q", self._read(8))[0]
        return b0 & 0x0F, self._read(n)

    def send(self, opcode: int, payload: bytes) -> None:
        mask = os.urandom(4)
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            head += bytes([0x80 | 127]) + struct.pack(">Q", n)
        self.s.sendall(head + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(payload)))

    def json_ops(self, want: set[str], timeout: float = 5.0) -> dict[str, list]:
        got: dict[str, list] = {}
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not want <= set(got):
            op, data = self.recv()
            if op == 1:
                d = json.loads(data)
                got.setdefault(d["op"], []).append(d)
        return got

    def close(self) -> None:
        self.s.close()


@pytest.fixture
def fleet():
    mesh = loopback_mesh(["gcs", "usv", "auv"], lease_s=2.0)
    buses = {n: ZenohBus(n, fleet_routes(), settings=mesh[n]) for n in ("usv", "auv", "gcs")}
    try:
        for n, b in buses.items():
            assert b.wait_for_peers({"usv", "auv", "gcs"} - {n}, 10)
        time.sleep(0.3)
        yield buses
    finally:
        for b in buses.values():
            b.close()


def spin_until(stacks, buses, pred, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for b in buses:
            b.poll()
        t = time.time()
        for st in stacks:
            st.spin(t)
        if pred():
            return True
        time.sleep(0.02)
    return pred()


def test_foxglove_channels_and_commands_the_vehicles_obey(fleet):
    sc = load_scenario("pyhajarvi")
    usv_stack = build_usv_stack(sc, fleet["usv"])
    auv_stack = build_auv_stack(sc, fleet["auv"])
    um, am = usv_stack.node("mission").mission, auv_stack.node("mission").mission
    gs = GroundStation(fleet["gcs"], LocalNed(sc.origin.lat_deg, sc.origin.lon_deg), foxglove_port=0)
    ws = None
    try:
        ws = WsClient(gs.port)
        ops = ws.json_ops({"serverInfo", "advertise"})
        assert "clientPublish" in ops["serverInfo"][0]["capabilities"]
        topics = {c["topic"]: c for a in ops["advertise"] for c in a["channels"]}
        assert {"/scene", "/map/usv", "/map/auv", "/map/target", "/plot/states"} <= set(topics)
        assert topics["/scene"]["schemaName"] == "foxglove.SceneUpdate"
        # the vehicles' live data reaches the ground station
        now = time.time()
        fleet["auv"].publish("/odometry", m.Odometry(now, "ned", 10.0, 8.0, 1.5, yaw=0.3))
        fleet["usv"].publish("/usv/odometry", m.Odometry(now, "ned", 14.0, 2.0, yaw=0.5))
        fleet["auv"].publish("/target", m.Target(now, "ned", 38.0, 19.0, target_id=1))
        assert spin_until([], [fleet["gcs"]], lambda: gs.target is not None and len(gs.poses) == 2)
        # subscribe to /plot/states and receive one message
        ws.send(1, json.dumps({"op": "subscribe", "subscriptions": [
            {"id": 7, "channelId": topics["/plot/states"]["id"]}]}).encode())
        time.sleep(0.2)
        gs.publish_foxglove()
        deadline = time.monotonic() + 5
        state = None
        while state is None and time.monotonic() < deadline:
            op, data = ws.recv()
            if op == 2 and data[0] == 0x01 and struct.unpack_from("<I", data, 1)[0] == 7:
                state = json.loads(data[1 + 4 + 8:])
        assert state["target_north"] == 38.0 and state["auv_north"] == 10.0
        # a Foxglove client publishes hold for the AUV, then abort for all
        ws.send(1, json.dumps({"op": "advertise", "channels": [
            {"id": 3, "topic": "/gcs/command", "encoding": "json", "schemaName": "seatandem.Command"}]}).encode())
        time.sleep(0.2)
        ws.send(2, b"\x01" + struct.pack("<I", 3) + json.dumps({"vehicle": "auv", "command": "hold"}).encode())
        assert spin_until([usv_stack, auv_stack], [fleet["usv"], fleet["auv"], fleet["gcs"]],
                          lambda: am.state.value == "HOLD")
        assert um.state.value != "HOLD"
        ws.send(2, b"\x01" + struct.pack("<I", 3) + b"{not json")  # ignored, nothing breaks
        time.sleep(0.05)
        ws.send(2, b"\x01" + struct.pack("<I", 3) + json.dumps({"vehicle": "all", "command": "abort"}).encode())
        assert spin_until([usv_stack, auv_stack], [fleet["usv"], fleet["auv"], fleet["gcs"]],
                          lambda: am.state.value == "ABORTED" and um.state.value == "ABORTED")
        assert [c["command"] for c in gs.commands_sent] == ["hold", "abort"]
    finally:
        if ws is not None:
            ws.close()
        gs.close()


def test_gcs_command_line_sends_a_command(tmp_path):
    pa, pg = free_port(), free_port()
    auv = ZenohBus("auv", fleet_routes(), settings=loopback_mesh(["auv"], ports={"auv": pa})["auv"])
    got = []
    auv.subscribe("/command", m.Command, lambda t, c: got.append(c))
    p = None
    try:
        p = subprocess.run([sys.executable, "-m", "seatandem", "gcs", "--listen", endpoint(pg), "--connect",
                            endpoint(pa), "--send", "hold", "--vehicle", "auv", "--foxglove-port", "-1", "--json"],
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 0, p.stderr
        out = json.loads(p.stdout)
        assert out["sent"]["command"] == "hold"
        deadline = time.monotonic() + 5
        while not got and time.monotonic() < deadline:
            auv.poll(timeout=0.05)
        assert got and got[0].command == "hold" and got[0].vehicle == "auv"
    finally:
        auv.close()


def test_gcs_user_errors_exit_2():
    p = subprocess.run([sys.executable, "-m", "seatandem", "gcs", "--connect", "udp/nowhere", "--foxglove-port", "-1"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "--connect" in p.stderr
    p = subprocess.run([sys.executable, "-m", "seatandem", "gcs", "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0 and "--send" in p.stdout
