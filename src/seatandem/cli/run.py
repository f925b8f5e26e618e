"""`seatandem run [SCENARIO|FILE]`: the co-operative mission end to end (paper Sections 3.2.3, 4.2-4.3).

Runs the mission (default scenario ``pyhajarvi``) in the lock-step co-simulation with a progress
bar (simulation time, both vehicles' mission states) and writes, all or nothing, into DIR
(default ``out/<scenario>``): ``mission.mcap`` (every topic of both vehicles and the ground
truth, ROS 2 CDR), ``summary.json``, ``report.html``, the figures (PNG) and ``mission.csv``;
then prints the summary. A bad scenario file is one line on stderr and exit code 2, before
anything is written. ``--distributed`` runs each vehicle in its own process over the network
transport (`seatandem.sim.distributed`, issue 8).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import UserError
from ._common import add_json, emit, to_jsonable


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run the co-operative AUV + USV mission",
                       description="Run a mission scenario (a built-in name or a YAML file; see `seatandem scenario "
                       "list`): the AUV searches with its sonar, sends /target, the USV drives there with LiDAR "
                       "obstacle avoidance and holds position. Writes DIR/mission.mcap, DIR/summary.json, "
                       "DIR/report.html and the figures, and prints the summary.")
    p.add_argument("scenario", nargs="?", default=None, metavar="SCENARIO|FILE",
                   help="built-in scenario name or YAML file (default: pyhajarvi)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: the scenario's seed)")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: out/<scenario>)")
    p.add_argument("--no-log", action="store_true", help="do not write mission.mcap (faster)")
    p.add_argument("--no-figures", action="store_true", help="do not draw figures (report.html without them)")
    p.add_argument("--distributed", action="store_true",
                   help="run each vehicle in its own process over the network transport (seatandem.sim.distributed)")
    add_json(p)
    p.set_defaults(func=run_cmd)


def _text(s: dict) -> str:
    keys = ("scenario", "seed", "outcome", "target_detected", "target_true_ned", "target_estimated_ned",
            "target_error_m", "auv_detect_time_s", "usv_arrival_time_s", "usv_final_distance_m", "auv_cte_rms_m",
            "usv_cte_rms_m", "min_obstacle_clearance_m", "messages_lost", "sim_time_s", "wall_time_s",
            "realtime_factor")
    j = to_jsonable(s)
    lines = []
    for k in keys:
        v = j.get(k)
        if isinstance(v, float):
            v = f"{v:.3f}"
        elif isinstance(v, list):
            v = "(" + ", ".join(f"{x:.2f}" for x in v) + ")"
        lines.append(f"{k:28s} {v}")
    return "\n".join(lines)


def run_cmd(args: argparse.Namespace) -> int:
    from ..sim.scenario import load_scenario

    sc = load_scenario(args.scenario)  # a ConfigError here: exit 2, nothing written
    if args.seed is not None and args.seed < 0:
        raise UserError(f"--seed must be >= 0, got {args.seed}")
    seed = sc.seed if args.seed is None else args.seed
    out = Path(args.out) if args.out else Path("out") / sc.name
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    if args.distributed:
        try:
            from ..sim.distributed import run_distributed
        except ImportError:
            raise UserError("--distributed needs seatandem.sim.distributed (the network transport, issue 8), "
                            "which this installation does not have") from None
        summary = run_distributed(sc, seed, out, figures=not args.no_figures, mcap=not args.no_log)
        emit(args, summary, _text(summary))
        return 0
    from ..io.atomic import atomic_dir

    with atomic_dir(out) as tmp:
        summary = run_to_dir(sc, seed, tmp, log=not args.no_log, figures=not args.no_figures,
                             progress=not args.json or sys.stderr.isatty())
    emit(args, summary, _text(summary) + f"\n{'outputs':28s} {out}/")
    return 0


def run_to_dir(sc, seed: int, out: Path, *, log: bool = True, figures: bool = True, progress: bool = True) -> dict:
    """Run one mission and write its outputs into `out` (the caller makes it atomic). Returns the summary."""
    from ..io.csv_export import export_series
    from ..report import mission_figures, mission_html
    from ..sim.runner import MissionRunner

    logger = None
    if log:
        from ..io.mcap_log import McapLogger

        logger = McapLogger(out / "mission.mcap")
    bar = None
    cb = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(sc.time.max_duration_s), unit="s", desc=f"{sc.name} seed {seed}", file=sys.stderr,
                   leave=False, disable=None, bar_format="{desc}: {n:.0f}/{total:.0f} s sim [{elapsed}<{remaining}] {postfix}")

        def cb(r):
            bar.n = min(r.t, bar.total)
            bar.set_postfix_str(f"AUV {r.auv_mission.state.value}, USV {r.usv_mission.state.value}", refresh=False)
            bar.refresh()
    try:
        runner = MissionRunner(sc, seed, logger=logger)
        res = runner.run(cb)
    finally:
        if logger is not None:
            logger.close()
        if bar is not None:
            bar.close()
    summary = res.summary
    figs = mission_figures(res, out) if figures else {}
    export_series(res.series, out / "mission.csv")
    (out / "summary.json").write_text(json.dumps(to_jsonable(summary), indent=2) + "\n", encoding="utf-8")
    mission_html(summary, figs, out, out / "report.html")
    return summary
