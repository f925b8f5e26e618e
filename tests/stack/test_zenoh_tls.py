"""Mutual TLS with a fleet CA and access control by certificate name, on loopback.

Certificates are generated at test time (`certs.make_fleet`); nothing secret is in the repo.
Shows: a peer without a fleet certificate cannot connect; a peer with a valid fleet
certificate but the wrong name (the ground station, or an unknown CN) cannot inject /target;
the AUV can.
"""

from __future__ import annotations

import time

import pytest

zenoh = pytest.importorskip("zenoh")

from seatandem import messages as m  # noqa: E402
from seatandem.errors import ConfigError  # noqa: E402
from seatandem.io import ros2  # noqa: E402
from seatandem.stack.certs import make_fleet  # noqa: E402
from seatandem.stack.rmw_zenoh import NativeScheme, encode_attachment  # noqa: E402
from seatandem.stack.zenoh_bus import EXCHANGE_ROUTES, ZenohBus, open_session  # noqa: E402
from seatandem.stack.zenoh_config import (SessionSettings, TlsFiles, endpoint, fleet_acl, free_port,  # noqa: E402
                                          loopback_mesh, session_config, to_zenoh)

NAMES = ["usv", "auv", "gcs"]


def wait_until(pred, timeout=5.0, poll=()):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for b in poll:
            b.poll()
        if pred():
            return True
        time.sleep(0.02)
    return pred()


@pytest.fixture
def fleet_mesh(tmp_path):
    fleet = make_fleet(tmp_path / "fleet", NAMES + ["intruder"])
    mesh = loopback_mesh(NAMES, fleet=fleet, acl_routes=EXCHANGE_ROUTES, lease_s=2.0)
    return fleet, mesh


def target(stamp, north=10.0):
    return m.Target(stamp, "ned", north, 20.0, target_id=1)


def test_tls_config_uses_the_zenoh_1x_keys(fleet_mesh):
    fleet, mesh = fleet_mesh
    cfg = session_config(mesh["usv"])
    tls = cfg["transport"]["link"]["tls"]
    assert set(tls) == {"root_ca_certificate", "listen_private_key", "listen_certificate", "enable_mtls",
                        "connect_private_key", "connect_certificate", "verify_name_on_connect"}
    assert tls["enable_mtls"] and tls["verify_name_on_connect"]
    assert all(e.startswith("tls/127.0.0.1:") for e in cfg["listen"]["endpoints"] + cfg["connect"]["endpoints"])
    assert cfg["scouting"] == {"multicast": {"enabled": False}, "gossip": {"enabled": False}}
    to_zenoh(cfg)  # Zenoh accepts every key
    with pytest.raises(ConfigError):
        SessionSettings(listen=("tcp/127.0.0.1:1",), tls=TlsFiles.from_fleet(fleet, "usv"))


def test_acl_only_the_auv_may_put_target(fleet_mesh):
    _, mesh = fleet_mesh
    acl = mesh["usv"].acl
    assert acl["default_permission"] == "deny"
    ingress = {r["id"]: r for r in acl["rules"] if r["messages"] == ["put"] and r["flows"] == ["ingress"]}
    assert ingress["auv-put-in"]["key_exprs"] == ["seatandem/auv/mission_state", "seatandem/auv/target"]
    assert ingress["gcs-put-in"]["key_exprs"] == ["seatandem/gcs/command"]
    assert {s["id"]: s["cert_common_names"] for s in acl["subjects"]} == {"auv": ["auv"], "gcs": ["gcs"]}
    auv_acl = fleet_acl("auv", EXCHANGE_ROUTES, NativeScheme(), NAMES)
    ing = {r["id"]: r["key_exprs"] for r in auv_acl["rules"] if r["flows"] == ["ingress"] and r["messages"] == ["put"]}
    assert "seatandem/usv/target_ack" in ing["usv-put-in"] and not any("target_ack" in k for k in ing["gcs-put-in"])


def test_fleet_peers_connect_and_exchange(fleet_mesh):
    _, mesh = fleet_mesh
    usv = ZenohBus("usv", EXCHANGE_ROUTES, settings=mesh["usv"])
    auv = ZenohBus("auv", EXCHANGE_ROUTES, settings=mesh["auv"])
    try:
        got = []
        usv.subscribe("/target", m.Target, lambda t, x: got.append(x))
        acks = []
        auv.subscribe("/target_ack", m.TargetAck, lambda t, x: acks.append(x))
        assert usv.wait_for_peers(["auv"], 10) and auv.wait_for_peers(["usv"], 10)
        time.sleep(0.3)
        auv.publish("/target", target(time.time()))
        assert wait_until(lambda: got, poll=(usv,))
        usv.publish("/target_ack", m.TargetAck(time.time(), "", 1, got[0].stamp))
        assert wait_until(lambda: acks, poll=(auv,))
    finally:
        auv.close()
        usv.close()


def test_peer_without_fleet_certificate_cannot_connect(fleet_mesh, tmp_path):
    _, mesh = fleet_mesh
    usv = ZenohBus("usv", EXCHANGE_ROUTES, settings=mesh["usv"])
    rogue_fleet = make_fleet(tmp_path / "rogue", ["auv"])  # right name, wrong CA
    port = free_port()
    rogue_settings = SessionSettings(listen=(endpoint(port, tls=True),), connect=mesh["usv"].listen,
                                     tls=TlsFiles.from_fleet(rogue_fleet, "auv"), lease_s=2.0)
    # and a peer with no certificate at all, on plain TCP to the TLS port
    plain = SessionSettings(listen=(endpoint(free_port()),), connect=("tcp/" + mesh["usv"].listen[0][4:],),
                            lease_s=2.0)
    rogue = ZenohBus("auv", EXCHANGE_ROUTES, settings=rogue_settings)
    plain_bus = ZenohBus("auv", EXCHANGE_ROUTES, settings=plain)
    try:
        got = []
        usv.subscribe("/target", m.Target, lambda t, x: got.append(x))
        time.sleep(2.0)
        for b in (rogue, plain_bus):
            b.publish("/target", target(time.time()))
            b.flush()
        time.sleep(0.5)
        usv.poll()
        assert got == []
        assert list(usv.session.info.peers_zid()) == []
        assert usv.peers == {}
    finally:
        plain_bus.close()
        rogue.close()
        usv.close()


def test_valid_certificate_with_wrong_name_cannot_inject_target(fleet_mesh, tmp_path):
    fleet, mesh = fleet_mesh
    usv = ZenohBus("usv", EXCHANGE_ROUTES, settings=mesh["usv"])
    # the ground station (a fleet member, CN gcs) and an intruder (fleet CA, CN intruder)
    gcs_session = open_session(mesh["gcs"])
    intruder = SessionSettings(listen=(endpoint(free_port(), tls=True),), connect=mesh["usv"].listen,
                               tls=TlsFiles.from_fleet(fleet, "intruder"), lease_s=2.0)
    intruder_session = open_session(intruder)
    auv = ZenohBus("auv", EXCHANGE_ROUTES, settings=mesh["auv"])
    try:
        got = []
        usv.subscribe("/target", m.Target, lambda t, x: got.append(x))
        assert wait_until(lambda: len(list(usv.session.info.peers_zid())) == 3, timeout=10)
        assert usv.wait_for_peers(["auv"], 10)
        time.sleep(0.3)
        name, data = ros2.encode(target(time.time(), north=666.0))
        enc = zenoh.Encoding.APPLICATION_CDR.with_schema(name)
        att = encode_attachment(1, time.time_ns(), b"\x09" * 16)
        for s in (gcs_session, intruder_session):  # spoofing the AUV's key
            s.put("seatandem/auv/target", data, encoding=enc, attachment=att)
        time.sleep(0.5)
        usv.poll()
        assert got == []
        auv.publish("/target", target(time.time(), north=10.0))
        assert wait_until(lambda: got, poll=(usv,))
        assert [t.north for t in got] == [10.0]
        # the ground station may send what it needs: commands
        cmds = []
        usv.subscribe("/command", m.Command, lambda t, x: cmds.append(x))
        time.sleep(0.3)
        name, data = ros2.encode(m.Command(time.time(), "", "usv", "hold"))
        gcs_session.put("seatandem/gcs/command", data, encoding=zenoh.Encoding.APPLICATION_CDR.with_schema(name),
                        attachment=att)
        assert wait_until(lambda: cmds, poll=(usv,))
    finally:
        auv.close()
        intruder_session.close()
        gcs_session.close()
        usv.close()


def test_acl_holds_with_rmw_zenoh_keys(tmp_path):
    """The same protection with rmw_zenoh's keys (<domain>/<source>/<topic>/<type>/<hash>)."""
    from seatandem.stack.rmw_zenoh import RmwZenohScheme, topic_key

    scheme = RmwZenohScheme(0)
    fleet = make_fleet(tmp_path / "fleet", NAMES)
    mesh = loopback_mesh(NAMES, fleet=fleet, acl_routes=EXCHANGE_ROUTES, scheme=scheme, lease_s=2.0)
    usv = ZenohBus("usv", EXCHANGE_ROUTES, settings=mesh["usv"], scheme=scheme)
    auv = ZenohBus("auv", EXCHANGE_ROUTES, settings=mesh["auv"], scheme=scheme)
    gcs_session = open_session(mesh["gcs"])
    try:
        got = []
        usv.subscribe("/target", m.Target, lambda t, x: got.append(x))
        assert usv.wait_for_peers(["auv"], 10)
        assert wait_until(lambda: len(list(usv.session.info.peers_zid())) == 2, timeout=10)
        time.sleep(0.3)
        name, data = ros2.encode(target(time.time(), north=666.0))
        gcs_session.put(topic_key(0, "/auv/target", name), data,
                        attachment=encode_attachment(1, time.time_ns(), b"\x09" * 16))
        time.sleep(0.5)
        usv.poll()
        assert got == []
        auv.publish("/target", target(time.time(), north=10.0))
        assert wait_until(lambda: got, poll=(usv,))
        assert [t.north for t in got] == [10.0]
    finally:
        gcs_session.close()
        auv.close()
        usv.close()
