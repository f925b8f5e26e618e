"""The campaign with the REAL mission runner (issue 10, Must show): Dask == process pool, kill and resume.

Four runs of the default scenario (pyhajarvi) with the target position, the current and the link
loss varied. To keep the suite short, the target is drawn near the AUV's first leg (it is found
after ~15-30 s instead of ~70 s), the hold after arrival is 5 s instead of 30 s and the mission
is cut at 90 s; the missions themselves are the real ones (`default_mission_runner`: both
vehicle models, every sensor, both stacks, the link), only without log, recording or figures.

The process-pool campaign is run once (module fixture) and is the reference of both tests: an
uninterrupted campaign of exactly the spec the CLI builds from the same options.
"""

from __future__ import annotations

import json
import logging
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from seatandem.sim.campaign import CampaignSpec, parse_vary, read_results, run_campaign
from seatandem.sim.scenario import OUTCOMES, load_scenario, parse_scenario

SCENARIO = "pyhajarvi"
RUNS = 4
SEED = 3
WORKERS = 2
VARY = [
    "targets.0.north_m=uniform(17, 25)",
    "targets.0.east_m=uniform(10, 15)",
    "environment.current.speed_mps=uniform(0, 0.25)",
    "environment.current.toward_deg=uniform(150, 210)",
    "link.loss=uniform(0, 0.3)",
    "time.max_duration_s=90",
    "time.hold_s=5",
]
WALL_CLOCK = {"wall_time_s", "realtime_factor", "run_wall_time_s"}


def _spec() -> CampaignSpec:
    """The spec `seatandem campaign SCENARIO --runs RUNS --seed SEED --vary ...` builds."""
    base = load_scenario(SCENARIO).model_dump(mode="json")
    return CampaignSpec(scenario_name=SCENARIO, base=base, runs=RUNS, vary=parse_vary(VARY), seed=SEED)


def _content(rows: list[dict]) -> list[dict]:
    """Rows without wall-clock fields; NaN made comparable (NaN != NaN)."""
    def norm(v):
        return "NaN" if isinstance(v, float) and math.isnan(v) else v

    return [{k: norm(v) for k, v in r.items() if k not in WALL_CLOCK} for r in rows]


@pytest.fixture(scope="module")
def pool_reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("pool")
    res = run_campaign(_spec(), out, workers=WORKERS, progress=False, validate=parse_scenario)
    rows = read_results(out)
    assert res.ran == RUNS and res.skipped == 0
    assert [r["run"] for r in rows] == list(range(RUNS))
    assert all(not r["error"] for r in rows), [r.get("traceback") for r in rows if r["error"]]
    return rows


def test_pool_runs_are_real_varied_missions(pool_reference):
    rows = pool_reference
    for r in rows:
        assert r["seed"] == SEED + r["run"] and r["scenario"] == SCENARIO
        assert r["outcome"] in OUTCOMES
        assert 10.0 < r["sim_time_s"] <= 90.0 + 1e-6  # simulated, and cut at the varied max duration
        assert r["sonar_sweeps"] > 0 and r["messages_sent_link"] > 0 and r["usbl_fixes_used"] > 0
        # the varied target is the one the mission used
        assert r["target_true_ned.0"] == pytest.approx(r["vary.targets.0.north_m"])
        assert r["target_true_ned.1"] == pytest.approx(r["vary.targets.0.east_m"])
        assert r["current_speed_mps"] == pytest.approx(r["vary.environment.current.speed_mps"])
        json.loads(r["transitions_usv"])  # nested summary fields are stored as JSON text
    assert len({r["vary.link.loss"] for r in rows}) == RUNS
    assert any(r["target_detected"] for r in rows)


def test_dask_local_cluster_gives_the_process_pool_results(pool_reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=WORKERS, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  protocol="tcp", dashboard_address=None, worker_dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        res = run_campaign(_spec(), tmp_path, scheduler=cluster.scheduler_address, progress=False,
                           validate=parse_scenario)
    assert res.ran == RUNS
    dask_rows = read_results(tmp_path)
    assert _content(dask_rows) == _content(pool_reference)  # every field of every run, exactly


def _cli(out: Path) -> list[str]:
    cmd = [sys.executable, "-m", "seatandem", "campaign", SCENARIO, "--runs", str(RUNS), "--workers",
           str(WORKERS), "--seed", str(SEED), "--out", str(out), "--no-progress", "--json"]
    for v in VARY:
        cmd += ["--vary", v]
    return cmd


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_killed_campaign_resumes_only_the_missing_runs(pool_reference, tmp_path):
    out = tmp_path / "campaign"
    runs_dir = out / "runs"
    # 1. start the campaign and SIGKILL its main process once a run is written and not all are
    proc = subprocess.Popen(_cli(out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)  # its own process group, to clean up after
    pgid = proc.pid
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            if runs_dir.is_dir() and any(runs_dir.glob("run_*.parquet")):
                break
            time.sleep(0.02)
        assert proc.poll() is None, f"the campaign ended before it could be killed: {proc.stderr.read()!r}"
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        first = {p.name: p.stat().st_mtime_ns for p in runs_dir.glob("run_*.parquet")}
        assert 1 <= len(first) < RUNS, f"{len(first)} runs finished before the kill"
        # the pool workers notice that the campaign is gone and end (no orphans holding the cores)
        deadline = time.monotonic() + 15
        while _group_alive(pgid) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _group_alive(pgid), "pool workers outlived the killed campaign"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if _group_alive(pgid):
            os.killpg(pgid, signal.SIGKILL)
        proc.stderr.close()

    # 2. start it again: it runs the missing runs only
    p = subprocess.run(_cli(out), capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    assert summary["ran_now"] == RUNS - len(first)
    assert summary["skipped_finished"] == len(first)
    assert summary["runs"] == RUNS and summary["failed_runs"] == 0
    assert json.loads((out / "summary.json").read_text())["ran_now"] == RUNS - len(first)
    for name, mtime in first.items():  # the runs of the first attempt were not run (nor written) again
        assert (runs_dir / name).stat().st_mtime_ns == mtime, name
    assert sorted(p.name for p in runs_dir.glob("run_*.parquet")) == [f"run_{i:05d}.parquet" for i in range(RUNS)]
    # 3. the final set is complete and equal to the uninterrupted campaign, run by run
    assert _content(read_results(out)) == _content(pool_reference)
    assert (out / "report.html").is_file()
