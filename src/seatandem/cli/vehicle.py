"""`seatandem vehicle usv|auv`: one vehicle's stack in real time, joined to the others over Zenoh."""

from __future__ import annotations

import argparse
import json
import sys

from ._common import add_json, to_jsonable


def add_network_options(p: argparse.ArgumentParser, default_lease_s: float = 10.0) -> None:
    """--listen/--connect/--tls-dir/--lease-s, shared by `vehicle`, `world` and `gcs`."""
    p.add_argument("--listen", metavar="ENDPOINT", action="append", default=[],
                   help="Zenoh endpoint to listen on, e.g. tcp/127.0.0.1:7447 or tls/127.0.0.1:7447 (repeatable)")
    p.add_argument("--connect", metavar="ENDPOINT", action="append", default=[],
                   help="a peer's endpoint to connect to (repeatable); retried until it answers")
    p.add_argument("--tls-dir", metavar="DIR",
                   help="fleet certificates (ca.pem, NAME.pem, NAME-key.pem): mutual TLS and access control "
                        "by certificate name; endpoints must then be tls/...")
    p.add_argument("--lease-s", type=float, default=default_lease_s,
                   help="Zenoh link lease [s]: a silent peer is declared lost after it (default %(default)s)")
    p.add_argument("--rmw-zenoh", action="store_true",
                   help="rmw_zenoh key expressions (<domain>/<vehicle>/<topic>/<type>/<RIHS01 hash>) and ROS graph "
                        "liveliness tokens, so ROS 2 nodes on rmw_zenoh see the topics (default: seatandem/<vehicle>/<topic>)")
    p.add_argument("--ros-domain-id", type=int, default=None,
                   help="ROS_DOMAIN_ID for --rmw-zenoh (default: $ROS_DOMAIN_ID or 0)")


def key_scheme(args: argparse.Namespace):
    """The key scheme the options ask for (`stack.rmw_zenoh.NativeScheme` or `RmwZenohScheme`)."""
    import os

    from ..errors import ConfigError
    from ..stack.rmw_zenoh import NativeScheme, RmwZenohScheme

    if not getattr(args, "rmw_zenoh", False):
        return NativeScheme()
    dom = args.ros_domain_id
    if dom is None:
        try:
            dom = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
        except ValueError:
            raise ConfigError(f"ROS_DOMAIN_ID must be a number, got {os.environ.get('ROS_DOMAIN_ID')!r}") from None
    try:
        return RmwZenohScheme(dom)
    except ValueError as exc:
        raise ConfigError(f"--ros-domain-id: {exc}") from None


def network_settings(name: str, args: argparse.Namespace):
    from ..errors import ConfigError
    from ..sim.distributed import session_settings
    from ..stack.zenoh_config import check_endpoint

    for e in args.listen:
        check_endpoint(e, "--listen")
    for e in args.connect:
        check_endpoint(e, "--connect")
    if not args.listen and not args.connect:
        raise ConfigError("give at least one --listen or --connect endpoint (multicast scouting is off)")
    if not args.lease_s > 0:
        raise ConfigError(f"--lease-s must be > 0, got {args.lease_s}")
    return session_settings(name, args.listen, args.connect, args.tls_dir, args.lease_s, scheme=key_scheme(args))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("vehicle", help="run one vehicle's stack over Zenoh (software in the loop or on board)",
                       description="Run the USV's or the AUV's node graph (paper Fig 13) in real time on a Zenoh "
                       "bus, stepped by the world's /clock. Only the exchange topics cross to the other vehicle. "
                       "Ends when the world publishes ENDED (or after --max-wall-s).")
    p.add_argument("name", choices=("usv", "auv"), help="which vehicle")
    p.add_argument("--scenario", default="pyhajarvi", help="built-in scenario name or YAML file (default %(default)s)")
    add_network_options(p)
    p.add_argument("--clock", choices=("world", "utc"), default="world",
                   help="world: step at the simulated world's /clock (software in the loop); utc: step at 100 Hz "
                        "in UTC, on board with real drivers (default %(default)s)")
    p.add_argument("--max-wall-s", type=float, default=None, help="stop after this many seconds of wall time")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..sim.distributed import run_vehicle
    from ..sim.scenario import load_scenario

    sc = load_scenario(args.scenario)
    settings = network_settings(args.name, args)

    def on_event(e: dict) -> None:
        print(json.dumps(to_jsonable(e)) if args.json else f"{args.name}: " + " ".join(f"{k}={v}" for k, v in e.items()))
        sys.stdout.flush()

    if args.max_wall_s is not None and not args.max_wall_s > 0:
        from ..errors import ConfigError

        raise ConfigError(f"--max-wall-s must be > 0, got {args.max_wall_s}")
    rep = run_vehicle(args.name, sc, settings, max_wall_s=args.max_wall_s, on_event=on_event, scheme=key_scheme(args),
                      clock_source=args.clock)
    final = {"vehicle": args.name, "end_reason": rep["end_reason"], "sim_time_s": rep["sim_time_s"],
             "state": rep["mission"].get("state"), "transport": rep["transport"]}
    print(json.dumps(to_jsonable(final)) if args.json else " ".join(f"{k}={v}" for k, v in final.items()))
    return 0 if rep["end_reason"] != "world lost" else 1
