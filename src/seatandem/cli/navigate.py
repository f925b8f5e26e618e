"""`seatandem navigate`: the paper's AUV test with the USBL chain and the AUV position filter (issue 5).

Runs `sim.nav_scenario` (USV moored at the harbour, AUV on its three-waypoint path at 1.5 m,
paper Section 4.3) for one seed or several, and writes to --out DIR (atomically):

- ``navigate.json``: per seed and pooled over the seeds: ``usbl_rmse_m`` (horizontal RMSE of
  the raw chain, every fix it produced, outliers included: what the paper navigated on),
  ``usbl_rmse_inliers_m`` (the same without the simulator's multipath outliers), ``ekf_rmse_m``
  (the filter's 10 Hz output against the truth), ``ratio`` = ekf / usbl and ``ratio_inliers``,
  ``outliers_rejected`` (gated out by the filter), ``fixes_used`` (fused), ``outliers_injected``,
  ``outliers_fused``, ``outlier_max_effect_m`` (the largest difference one outlier makes to the
  estimate, from a rerun without it), ``invalid_rejected``, ``max_jump_m``; pooled RMSEs are
  over all samples of all seeds, ``ratio_max`` is the worst seed's ratio;
- ``navigation.png``: raw fixes vs filtered vs truth for the first seed (`report.navigation`);
- ``track_seed<N>.csv`` (t, truth n/e/d, estimate n/e/d, sqrt(P_nn + P_ee)) and
  ``usbl_seed<N>.csv`` (AUV epoch, raw n/e/d, outlier, fused) per seed.

``--json`` prints the metrics of the one seed, or with ``--seeds`` the whole ``navigate.json``
(``summary`` pooled over the seeds, ``runs`` per seed).

Scenario file keys: `sim.nav_scenario` docstring; ``seatandem navigate --show-scenario`` prints the
built-in scenario with every key, a starting point for a file.
"""

from __future__ import annotations

import argparse
import json
import math

from ._common import add_json, dumps, emit


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("navigate", help="AUV navigation test: raw USBL chain vs the position filter (issue 5)",
                       description="Simulate the paper's AUV test (USV moored, AUV on three waypoints at "
                       "1.5 m), run the paper's USBL chain and the AUV position filter, and write the "
                       "figure (raw fixes vs filtered vs truth), CSV tracks and a JSON of the errors.")
    p.add_argument("--scenario", metavar="FILE.yaml", help="scenario file (default: the built-in paper AUV test)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--seed", type=int, default=None, help="random seed (default 0)")
    g.add_argument("--seeds", metavar="LIST", help="several seeds: '0-9' or '0,3,7'; pooled metrics are printed")
    p.add_argument("--out", metavar="DIR", help="output directory (written only on success; required to run)")
    p.add_argument("--show-scenario", action="store_true",
                   help="print the scenario (the built-in one, or --scenario's, every key resolved) as YAML and exit")
    p.add_argument("--no-figure", action="store_true", help="skip the PNG figure")
    p.add_argument("--no-effects", action="store_true",
                   help="skip the outlier counterfactual reruns (outlier_max_effect_m)")
    add_json(p)
    p.set_defaults(func=_run)


def parse_seeds(text: str) -> list[int]:
    from ..errors import ConfigError

    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        lo_hi = part.split("-", 1) if "-" in part[1:] else [part]
        try:
            nums = [int(a) for a in lo_hi]
        except ValueError:
            raise ConfigError(f"--seeds takes '0-9' or '0,3,7' (non-negative integers), got {text!r}") from None
        if len(nums) == 2:
            if nums[1] < nums[0]:
                raise ConfigError(f"--seeds range {part!r} goes backwards")
            seeds.extend(range(nums[0], nums[1] + 1))
        else:
            seeds.append(nums[0])
    if not seeds or any(s < 0 for s in seeds):
        raise ConfigError(f"--seeds takes non-negative integers, got {text!r}")
    if len(seeds) > 1000:
        raise ConfigError(f"--seeds: at most 1000 seeds, got {len(seeds)}")
    return seeds


def pooled(runs) -> dict:
    """Pooled metrics over runs (RMSEs over all samples), sums of the counts, worst ratios."""
    import numpy as np

    def pool(key_n, key_rmse):
        n = sum(r.metrics[key_n] for r in runs)
        if n == 0:
            return math.nan
        return math.sqrt(sum(r.metrics[key_n] * r.metrics[key_rmse] ** 2 for r in runs
                             if math.isfinite(r.metrics[key_rmse])) / n)

    out = {"seeds": [r.seed for r in runs],
           "usbl_rmse_m": pool("n_raw", "usbl_rmse_m"),
           "usbl_rmse_inliers_m": pool("n_raw_inliers", "usbl_rmse_inliers_m"),
           "ekf_rmse_m": pool("n_est", "ekf_rmse_m")}
    out["ratio"] = out["ekf_rmse_m"] / out["usbl_rmse_m"] if out["usbl_rmse_m"] else math.nan
    out["ratio_inliers"] = out["ekf_rmse_m"] / out["usbl_rmse_inliers_m"] if out["usbl_rmse_inliers_m"] else math.nan
    out["ratio_max"] = max(r.metrics["ratio"] for r in runs)
    out["ratio_inliers_max"] = max(r.metrics["ratio_inliers"] for r in runs)
    for k in ("fixes_used", "outliers_rejected", "outliers_injected", "outliers_fused", "invalid_rejected",
              "fixes_received", "pings"):
        out[k] = int(sum(r.metrics[k] for r in runs))
    for k in ("outlier_max_effect_m", "max_jump_m"):
        vals = [r.metrics[k] for r in runs if k in r.metrics]
        if vals:
            out[k] = float(np.max(vals))
    return out


def _run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import numpy as np

    from ..errors import ConfigError
    from ..io.atomic import atomic_dir
    from ..sim.nav_scenario import load_scenario, run_scenario

    cfg = load_scenario(args.scenario)
    if args.show_scenario:
        from ..sim.nav_scenario import scenario_yaml

        print(scenario_yaml(cfg), end="")
        return 0
    if not args.out:
        raise ConfigError("navigate: --out DIR is required (or --show-scenario)")
    seeds = parse_seeds(args.seeds) if args.seeds else [0 if args.seed is None else args.seed]
    if any(s < 0 for s in seeds):
        raise ConfigError(f"--seed must be >= 0, got {seeds[0]}")
    out_dir = Path(args.out)
    if out_dir.exists() and not out_dir.is_dir():
        raise ConfigError(f"--out {out_dir} exists and is not a directory")
    runs = [run_scenario(cfg, s, effects=not args.no_effects) for s in seeds]
    summary = pooled(runs) if len(runs) > 1 else {k: v for k, v in runs[0].metrics.items()}
    summary = {"scenario": cfg.name, **summary}
    data = {"scenario": cfg.name, "summary": summary,
            "runs": [{"seed": r.seed, **r.metrics, "nav_rejected": r.nav_rejected, "filter_stats": r.filter_stats}
                     for r in runs]}
    with atomic_dir(out_dir) as tmp:
        (tmp / "navigate.json").write_text(dumps(data) + "\n")
        for r in runs:
            tn = np.stack([np.interp(r.est_t, r.t_truth, r.truth[:, k]) for k in range(3)], -1) if len(r.est_t) \
                else np.zeros((0, 3))
            track = np.column_stack([r.est_t, tn, r.est, r.est_std]) if len(r.est_t) else np.zeros((0, 8))
            np.savetxt(tmp / f"track_seed{r.seed}.csv", track, delimiter=",", fmt="%.4f",
                       header="t_s,truth_north_m,truth_east_m,truth_down_m,est_north_m,est_east_m,est_down_m,"
                       "est_std_m", comments="")
            raw = np.column_stack([r.raw_t, r.raw, r.raw_outlier, r.raw_fused]) if len(r.raw_t) else np.zeros((0, 6))
            np.savetxt(tmp / f"usbl_seed{r.seed}.csv", raw, delimiter=",", fmt="%.4f",
                       header="t_s,north_m,east_m,down_m,outlier,fused", comments="")
        if not args.no_figure:
            from ..report.navigation import plot_navigation

            r = runs[0]
            wps = np.array([[w[0] + cfg.usv.north_m, w[1] + cfg.usv.east_m] for w in cfg.auv.waypoints_m])
            outages = list(cfg.usbl_params().outages)
            m = r.metrics
            plot_navigation(tmp / "navigation.png", r.t_truth, r.truth, r.raw_t, r.raw, r.raw_outlier, r.raw_fused,
                            r.est_t, r.est, r.est_std, wps, (cfg.usv.north_m, cfg.usv.east_m), outages,
                            title=f"{cfg.name}, seed {r.seed}: raw USBL RMSE {m['usbl_rmse_m']:.2f} m "
                            f"(inliers {m['usbl_rmse_inliers_m']:.2f} m), filter {m['ekf_rmse_m']:.2f} m")
    if args.json:
        print(dumps(summary if len(runs) == 1 else data))
        return 0
    lines = []
    if len(runs) > 1:
        lines.append(f"{'seed':>4s} {'usbl_rmse_m':>12s} {'inliers_m':>10s} {'ekf_rmse_m':>11s} {'ratio':>6s} "
                     f"{'used':>5s} {'gated':>5s} {'outl':>5s}")
        for r in runs:
            m = r.metrics
            lines.append(f"{r.seed:4d} {m['usbl_rmse_m']:12.3f} {m['usbl_rmse_inliers_m']:10.3f} "
                         f"{m['ekf_rmse_m']:11.3f} {m['ratio']:6.3f} {m['fixes_used']:5d} "
                         f"{m['outliers_rejected']:5d} {m['outliers_injected']:5d}")
        lines.append("pooled:")
    for k, v in summary.items():
        if k == "seeds":
            continue
        lines.append(f"{k:32s} {v if isinstance(v, str) else (f'{v:.4f}' if isinstance(v, float) else json.dumps(v))}")
    lines.append(f"written to {out_dir}")
    emit(args, summary, "\n".join(lines))
    return 0
