"""Benchmark of the Monte Carlo campaign (issue 10): missions per minute on 2 worker processes.

``campaign_runs_per_min``: a campaign of ``RUNS`` missions of the default scenario (pyhajarvi,
whole missions: detection, transit, 30 s hold) with the target position, the current and the
link loss varied as in the issue's 200-run campaign, through the campaign's real path
(`sim.campaign.run_campaign`: validation, a spawn process pool of 2 workers, the mission runner
without MCAP log, recording or figures, one Parquet file per finished run).

The value is the steady rate of a long campaign: the runs finished after the second one divided
by the time from the second to the last completion (file times of ``runs/*.parquet``). The
start of the 2 workers (interpreter, imports, numba cache loading: a few seconds once per
campaign) is left out, as it is negligible over 200 runs and dominates a 10-run sample.
``--quick``: 2 runs cut at 2 s of simulated time, end to end, only to check that the path works.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from . import benchmark

WORKERS = 2
RUNS = 10
VARY = (
    "targets.0.north_m=uniform(32, 44)",
    "targets.0.east_m=uniform(16, 21)",
    "environment.current.speed_mps=uniform(0, 0.3)",
    "link.loss=uniform(0, 0.3)",
)


def _campaign(runs: int, vary: tuple[str, ...]) -> tuple[list[int], float]:
    """Run a campaign into a temporary directory: (completion times [ns] sorted, wall time [s])."""
    from ..sim.campaign import CampaignSpec, parse_vary, run_campaign
    from ..sim.scenario import DEFAULT_SCENARIO, load_scenario, parse_scenario

    base = load_scenario(DEFAULT_SCENARIO).model_dump(mode="json")
    spec = CampaignSpec(DEFAULT_SCENARIO, base, runs, parse_vary(vary), seed=0)
    with tempfile.TemporaryDirectory(prefix="seatandem-bench-campaign-") as d:
        t0 = time.perf_counter()
        res = run_campaign(spec, d, workers=WORKERS, progress=False, validate=parse_scenario)
        wall = time.perf_counter() - t0
        failed = [r for r in res.rows if r.get("error")]
        if res.ran != runs or failed:
            raise RuntimeError(f"campaign benchmark: {len(failed)} of {runs} runs failed: "
                               f"{failed[0]['error'] if failed else 'runs missing'}")
        done = sorted(p.stat().st_mtime_ns for p in (Path(d) / "runs").glob("run_*.parquet"))
    return done, wall


@benchmark("campaign_runs_per_min", "runs/min", 30.0, better="higher",
           description=f"default-scenario missions per minute, campaign on {WORKERS} worker processes "
                       f"(steady rate over {RUNS} varied runs, worker start excluded)")
def campaign_runs_per_min(quick: bool) -> float:
    if quick:
        _, wall = _campaign(2, VARY + ("time.max_duration_s=2",))
        return 60.0 * 2 / wall
    done, _ = _campaign(RUNS, VARY)
    span_s = (done[-1] - done[1]) / 1e9
    return 60.0 * (len(done) - 2) / span_s if span_s > 0 else float("nan")
