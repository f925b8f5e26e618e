"""`seatandem campaign`: Monte Carlo campaigns of missions (process pool or Dask), with a report."""

from __future__ import annotations

import argparse

from ._common import add_json, dumps


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign", help="run N randomized missions in parallel and report the statistics",
        description="Run N missions of SCENARIO (a built-in name or a YAML file) with randomized "
        "parameters, in parallel processes or on a Dask cluster. Each run is written as Parquet "
        "when it finishes; running the same campaign again in the same --out skips finished runs. "
        "DIST: a number, uniform(LOW,HIGH), normal(MEAN,SIGMA), lognormal(MU,SIGMA), "
        "randint(LOW,HIGH) or choice(A,B,...). Run i uses mission seed SEED+i.")
    p.add_argument("scenario", metavar="SCENARIO", help="built-in scenario name or YAML file")
    p.add_argument("--runs", type=int, required=True, metavar="N", help="number of missions")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=DIST",
                   help="randomize a dotted scenario key, e.g. environment.current.speed_mps=uniform(0,0.3) (repeatable)")
    p.add_argument("--vary-file", metavar="FILE", help="YAML mapping KEY: DIST (merged with --vary)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, metavar="K", help="worker processes on this machine (default: CPU count)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="Dask distributed scheduler, e.g. tcp://10.0.0.5:8786")
    p.add_argument("--seed", type=int, default=0, help="campaign seed: run i uses mission seed SEED+i (default 0)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (runs/, report.html, summary.json)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from ..errors import ConfigError
    from ..report.campaign import campaign_stats, write_campaign_report
    from ..sim.campaign import CampaignSpec, load_vary_file, parse_vary, run_campaign
    from ..sim.scenario import load_scenario, parse_scenario

    if args.runs is None or args.runs <= 0:
        raise ConfigError(f"--runs must be a positive integer, got {args.runs}")
    if args.workers is not None and args.workers <= 0:
        raise ConfigError(f"--workers must be a positive integer, got {args.workers}")
    vary = load_vary_file(args.vary_file) if args.vary_file else {}
    vary.update(parse_vary(args.vary))
    scen = load_scenario(args.scenario)
    spec = CampaignSpec(scenario_name=args.scenario, base=scen.model_dump(mode="json"), runs=args.runs,
                        vary=vary, seed=args.seed)
    result = run_campaign(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                          progress=not args.no_progress and not args.json, validate=parse_scenario)
    stats = campaign_stats(result.rows)
    summary = {"scenario": args.scenario, "runs": args.runs, "ran_now": result.ran,
               "skipped_finished": result.skipped, "wall_time_s": result.wall_time_s,
               "runs_per_min": result.runs_per_min,
               "executor": f"dask {args.scheduler}" if args.scheduler else f"processes x{args.workers or 'cpu'}",
               **{k: v for k, v in stats.items() if k != "failures"}, "failures": stats["failures"]}
    report = write_campaign_report(result.rows, args.out, title=f"campaign: {args.scenario}, {args.runs} runs",
                                   extra={"runs per minute (this invocation)": summary["runs_per_min"],
                                          "executor": summary["executor"]})
    summary["report"] = str(report)
    (Path(args.out) / "summary.json").write_text(dumps(summary))
    if args.json:
        print(dumps(summary))
    else:
        lo, hi = stats["success_ci95"]
        rate = f"{summary['runs_per_min']:.1f} runs/min" if result.ran else "nothing left to run"
        print(f"{args.runs} runs of {args.scenario} ({result.ran} now, {result.skipped} already done) in "
              f"{result.wall_time_s:.1f} s: {rate}")
        print(f"success rate {stats['success_rate']:.3f} (95 % CI {lo:.3f}-{hi:.3f}); outcomes "
              f"{json.dumps(stats['outcomes'])}; failed runs {stats['failed_runs']}")
        print(f"report: {report}")
    return 0
