"""`seatandem world`: the simulated world (dynamics and sensors of both vehicles) over Zenoh."""

from __future__ import annotations

import argparse
import sys

from ._common import add_json, dumps
from .vehicle import add_network_options, key_scheme, network_settings


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("world", help="run the simulated world for vehicle processes over Zenoh",
                       description="Run both vehicles' dynamics and sensors in real time (x --speed) and exchange "
                       "sensor data and actuator commands with `seatandem vehicle usv|auv` over Zenoh (software "
                       "in the loop). Waits for both vehicles, ends as the in-process run does, writes "
                       "summary.json to --out.")
    p.add_argument("--scenario", default="pyhajarvi", help="built-in scenario name or YAML file (default %(default)s)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: the scenario's)")
    p.add_argument("--speed", type=float, default=1.0, help="simulation speed / real time (default %(default)s)")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="write DIR/summary.json, mission.csv, report.html and figures (all or nothing)")
    p.add_argument("--log", action="store_true", help="also write DIR/mission.mcap (what the world's buses carry)")
    p.add_argument("--no-figures", action="store_true", help="report.html without figures (faster)")
    p.add_argument("--wait-peers-s", type=float, default=60.0, help="how long to wait for both vehicles")
    p.add_argument("--max-wall-s", type=float, default=None, help="give up after this many seconds of wall time")
    add_network_options(p)
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..sim.distributed import run_world
    from ..sim.scenario import load_scenario
    from ._common import to_jsonable

    sc = load_scenario(args.scenario)
    settings = network_settings("world", args)

    def progress(p: dict) -> None:
        if not args.json:
            print(f"t={p['t']:7.1f} s  usv={p['usv']:<12s} auv={p['auv']:<12s} peers={','.join(p['peers'])}",
                  file=sys.stderr)

    if args.log and not args.out:
        from ..errors import ConfigError

        raise ConfigError("--log needs --out DIR")
    if args.out:
        from pathlib import Path

        from ..io.atomic import atomic_dir
        from ..sim.distributed import write_outputs

        with atomic_dir(Path(args.out)) as tmp:
            logger = None
            if args.log:
                from ..io.mcap_log import McapLogger

                logger = McapLogger(tmp / "mission.mcap")
            try:
                summary, result = run_world(sc, args.seed, settings, speed=args.speed, wait_peers_s=args.wait_peers_s,
                                            max_wall_s=args.max_wall_s, progress=progress, logger=logger,
                                            scheme=key_scheme(args))
            finally:
                if logger is not None:
                    logger.close()
            write_outputs(summary, result, tmp, figures=not args.no_figures)
    else:
        summary, _ = run_world(sc, args.seed, settings, speed=args.speed, wait_peers_s=args.wait_peers_s,
                               max_wall_s=args.max_wall_s, progress=progress, scheme=key_scheme(args))
    if args.json:
        print(dumps(summary))
    else:
        for k in ("scenario", "seed", "outcome", "target_error_m", "auv_detect_time_s", "usv_arrival_time_s",
                  "usv_final_distance_m", "messages_lost", "sim_time_s", "wall_time_s"):
            print(f"{k:28s} {to_jsonable(summary.get(k))}")
    return 0
