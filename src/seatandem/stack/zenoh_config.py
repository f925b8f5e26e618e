"""Zenoh 1.x session configuration for the fleet: endpoints, scouting, lease, mutual TLS, ACL.

Every participant (``usv``, ``auv``, ``world``, ``gcs``) is a Zenoh *peer* that both listens on
its own endpoint and connects to the others' (explicit endpoints; multicast and gossip scouting
off, so nothing is discovered behind the configuration's back and no traffic bypasses a
configured link). Because each side listens *and* connects, a restarted process is reached at
once by its peers' retrying connects and reaches them itself (``connect.retry``).

Keys used (Zenoh ``DEFAULT_CONFIG.json5``, 1.x):

- ``mode``, ``listen.endpoints``, ``connect.endpoints``, ``connect.timeout_ms`` (-1: retry
  forever), ``connect.exit_on_failure``, ``connect.retry.{period_init_ms, period_max_ms,
  period_increase_factor}``, ``scouting.multicast.enabled``, ``scouting.gossip.enabled``;
- ``transport.link.tx.lease`` / ``keep_alive``: the link lease. A peer that sends nothing,
  not even a keep-alive, for a lease (a frozen process, a dead radio) is closed and its
  liveliness tokens vanish: this is how a frozen peer is detected;
- ``transport.link.tls.{root_ca_certificate, listen_private_key, listen_certificate,
  enable_mtls, connect_private_key, connect_certificate, verify_name_on_connect}``: mutual TLS
  with the fleet CA (`seatandem.stack.certs`);
- ``access_control.{enabled, default_permission, rules, subjects, policies}`` with subjects by
  ``cert_common_names`` (Zenoh manual, "Access Control"): `fleet_acl` builds deny-by-default
  rules from the route table so that a participant may *put* only the keys of the routes it is
  the source of. Hence only the AUV may publish /target, only the USV /target_ack, the ground
  station only its commands; a peer with a valid fleet certificate but another name can put
  nothing (it matches no subject).
"""

from __future__ import annotations

import ipaddress
import json
import socket
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import ConfigError

__all__ = ["TlsFiles", "SessionSettings", "session_config", "to_zenoh", "fleet_acl", "free_port",
           "endpoint", "check_endpoint", "DECLARATION_MESSAGES", "LIVELINESS_MESSAGES"]

#: ACL message kinds for declarations (Zenoh 1.x access-control ``messages``).
DECLARATION_MESSAGES = ("declare_subscriber", "declare_queryable", "query", "reply")
#: ACL message kinds of the liveliness protocol (tokens, their subscribers, history queries).
LIVELINESS_MESSAGES = ("liveliness_token", "declare_liveliness_subscriber", "liveliness_query")

_PROTOCOLS = ("tcp", "tls", "udp", "quic")


@dataclass(frozen=True)
class TlsFiles:
    """A participant's TLS material: the fleet CA, its own certificate and private key (PEM paths)."""

    ca_certificate: str
    certificate: str
    private_key: str

    @classmethod
    def from_fleet(cls, fleet, name: str) -> "TlsFiles":
        peer = fleet[name]
        return cls(str(fleet.ca_certificate), str(peer.certificate), str(peer.private_key))


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port free on `host` now (the OS picks it; a small race remains, as with any such helper)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def endpoint(port: int, host: str = "127.0.0.1", tls: bool = False) -> str:
    return f"{'tls' if tls else 'tcp'}/{host}:{int(port)}"


def check_endpoint(text: str, option: str = "endpoint", loopback_only: bool = False) -> str:
    """Validate a Zenoh endpoint ``proto/host:port``; with `loopback_only`, only 127.0.0.1/localhost."""
    proto, sep, rest = text.partition("/")
    host, colon, port = rest.rpartition(":")
    if not sep or proto not in _PROTOCOLS or not colon or not host:
        raise ConfigError(f"{option}: expected PROTO/HOST:PORT with PROTO in {_PROTOCOLS}, got {text!r}")
    try:
        p = int(port)
    except ValueError:
        raise ConfigError(f"{option}: port must be a number, got {text!r}") from None
    if not 0 <= p <= 65535:
        raise ConfigError(f"{option}: port out of range in {text!r}")
    if loopback_only:
        h = host.strip("[]")
        ok = h == "localhost"
        if not ok:
            try:
                ok = ipaddress.ip_address(h).is_loopback
            except ValueError:
                ok = False
        if not ok:
            raise ConfigError(f"{option}: only loopback endpoints are allowed here, got {text!r}")
    return text


@dataclass(frozen=True)
class SessionSettings:
    """What differs between participants' sessions; `session_config` turns it into Zenoh JSON."""

    listen: Sequence[str] = ()
    connect: Sequence[str] = ()
    tls: TlsFiles | None = None
    acl: dict | None = None
    lease_s: float = 10.0  # Zenoh default 10 s
    keep_alive: int = 4  # keep-alives per lease (Zenoh default)
    retry_init_s: float = 0.1
    retry_max_s: float = 1.0
    multicast: bool = False
    gossip: bool = False
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.lease_s > 0:
            raise ConfigError(f"lease_s must be > 0, got {self.lease_s}")
        if self.keep_alive < 1:
            raise ConfigError(f"keep_alive must be >= 1, got {self.keep_alive}")
        if not 0 < self.retry_init_s <= self.retry_max_s:
            raise ConfigError(f"need 0 < retry_init_s <= retry_max_s, got {self.retry_init_s}, {self.retry_max_s}")
        for e in (*self.listen, *self.connect):
            check_endpoint(e)
            if self.tls is not None and not e.startswith("tls/"):
                raise ConfigError(f"TLS is configured but endpoint {e!r} is not tls/...")


def _merge(dst: dict, src: dict) -> dict:
    for k, v in src.items():
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _merge(dst[k], v)
        else:
            dst[k] = v
    return dst


def session_config(s: SessionSettings) -> dict[str, Any]:
    """The Zenoh 1.x configuration (a JSON-able dict) of one peer."""
    lease_ms = max(1, int(round(s.lease_s * 1000)))
    cfg: dict[str, Any] = {
        "mode": "peer",
        "listen": {"endpoints": list(s.listen), "exit_on_failure": True},
        "connect": {
            "endpoints": list(s.connect),
            "timeout_ms": -1,
            "exit_on_failure": False,
            "retry": {"period_init_ms": int(s.retry_init_s * 1000), "period_max_ms": int(s.retry_max_s * 1000),
                      "period_increase_factor": 2},
        },
        "scouting": {"multicast": {"enabled": bool(s.multicast)}, "gossip": {"enabled": bool(s.gossip)}},
        "transport": {
            "link": {"tx": {"lease": lease_ms, "keep_alive": int(s.keep_alive)}},
        },
    }
    if s.tls is not None:
        cfg["transport"]["link"]["tls"] = {
            "root_ca_certificate": s.tls.ca_certificate,
            "listen_private_key": s.tls.private_key,
            "listen_certificate": s.tls.certificate,
            "enable_mtls": True,
            "connect_private_key": s.tls.private_key,
            "connect_certificate": s.tls.certificate,
            "verify_name_on_connect": True,
        }
    if s.acl is not None:
        cfg["access_control"] = s.acl
    if s.extra:
        _merge(cfg, json.loads(json.dumps(s.extra)))
    return cfg


def to_zenoh(cfg: dict[str, Any]):
    """A `zenoh.Config` from the dict; a key Zenoh rejects becomes a `ConfigError`."""
    import zenoh

    try:
        return zenoh.Config.from_json5(json.dumps(cfg))
    except Exception as exc:  # zenoh.ZError
        raise ConfigError(f"invalid Zenoh configuration: {exc}") from None


def fleet_acl(me: str, routes: Iterable, scheme, participants: Iterable[str],
              liveliness_prefix: str = "seatandem/alive") -> dict[str, Any]:
    """Deny-by-default access control for participant `me`, from the route table.

    For every other participant P (certificate CN = P):
    - ingress ``put`` allowed only on the keys of routes whose source is P and that `me` receives;
    - egress ``put`` allowed only on the keys of `me`'s routes that P receives;
    - declarations (subscribers, queries) both ways within the fleet's key space, liveliness
      tokens only under ``<liveliness_prefix>/P/**`` from P and ``.../me/**`` to P.
    A peer whose certificate names no participant matches no subject: everything is denied.
    """
    routes = list(routes)
    participants = [p for p in dict.fromkeys(participants) if p != me]
    rules: list[dict] = []
    subjects: list[dict] = []
    policies: list[dict] = []
    space = scheme.space_patterns()
    for p in participants:
        ingress = sorted({scheme.pattern(r) for r in routes if r.source == p and r.delivers_to(me)})
        egress = sorted({scheme.pattern(r) for r in routes if r.source == me and r.delivers_to(p)})
        ids = []
        if ingress:
            rules.append({"id": f"{p}-put-in", "messages": ["put"], "flows": ["ingress"], "permission": "allow",
                          "key_exprs": ingress})
            ids.append(f"{p}-put-in")
        if egress:
            rules.append({"id": f"{p}-put-out", "messages": ["put"], "flows": ["egress"], "permission": "allow",
                          "key_exprs": egress})
            ids.append(f"{p}-put-out")
        rules.append({"id": f"{p}-decl", "messages": list(DECLARATION_MESSAGES), "flows": ["ingress", "egress"],
                      "permission": "allow", "key_exprs": list(space)})
        rules.append({"id": f"{p}-lv-in", "messages": list(LIVELINESS_MESSAGES), "flows": ["ingress"],
                      "permission": "allow", "key_exprs": [f"{liveliness_prefix}/{p}/**"]})
        rules.append({"id": f"{p}-lv-sub", "messages": ["declare_liveliness_subscriber", "liveliness_query"],
                      "flows": ["ingress", "egress"], "permission": "allow",
                      "key_exprs": [f"{liveliness_prefix}/**", *scheme.liveliness_patterns()]})
        rules.append({"id": f"{p}-lv-out", "messages": ["liveliness_token"], "flows": ["egress"],
                      "permission": "allow", "key_exprs": [f"{liveliness_prefix}/{me}/**"]})
        ids += [f"{p}-decl", f"{p}-lv-in", f"{p}-lv-sub", f"{p}-lv-out"]
        extra_lv = scheme.liveliness_patterns()
        if extra_lv:  # rmw_zenoh graph tokens (@ros2_lv/...) both ways
            rules.append({"id": f"{p}-ros-lv", "messages": ["liveliness_token"], "flows": ["ingress", "egress"],
                          "permission": "allow", "key_exprs": list(extra_lv)})
            ids.append(f"{p}-ros-lv")
        subjects.append({"id": p, "cert_common_names": [p]})
        policies.append({"id": f"policy-{p}", "rules": ids, "subjects": [p]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}


def loopback_mesh(names: Sequence[str], fleet=None, lease_s: float = 10.0, acl_routes=None, scheme=None,
                  ports: dict[str, int] | None = None, **kw) -> dict[str, SessionSettings]:
    """Settings for a full mesh of peers on 127.0.0.1: each listens on its own free port and
    connects to every other's. With `fleet` (`certs.FleetCerts`) the links are mutual TLS and,
    with `acl_routes`, each peer gets `fleet_acl` for the route table."""
    ports = dict(ports or {})
    for n in names:
        ports.setdefault(n, free_port())
    tls = fleet is not None
    out = {}
    for n in names:
        acl = None
        if fleet is not None and acl_routes is not None:
            from .rmw_zenoh import NativeScheme

            acl = fleet_acl(n, acl_routes, scheme or NativeScheme(), names)
        out[n] = SessionSettings(
            listen=(endpoint(ports[n], tls=tls),),
            connect=tuple(endpoint(ports[m], tls=tls) for m in names if m != n),
            tls=TlsFiles.from_fleet(fleet, n) if fleet is not None else None,
            acl=acl, lease_s=lease_s, **kw)
    return out
