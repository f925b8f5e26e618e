"""Campaign machinery on its own: distributions, --vary validation, resume, failed runs.

The mission itself is exercised in test_campaign.py; here a small deterministic function of the
scenario and the seed stands in for it, so these tests check the bookkeeping alone.
"""

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.report.campaign import campaign_stats, wilson_interval, write_campaign_report
from seatandem.sim.campaign import (CampaignSpec, parse_distribution, parse_vary, read_results, run_campaign,
                                    set_path, validate_spec)

BASE = {"current": {"speed_mps": 0.1, "toward_deg": 180.0}, "targets": [{"north_m": 30.0, "east_m": 5.0}],
        "link": {"loss": 0.0}}


def toy_mission(scenario: dict, seed: int) -> dict:
    """Deterministic in (scenario, seed); fails on purpose for a marked seed."""
    if scenario["link"]["loss"] > 0.9:
        raise RuntimeError("link lost")
    rng = np.random.default_rng(seed)
    err = abs(rng.normal(0.2, 0.1)) + scenario["current"]["speed_mps"]
    return {"outcome": "target_reached" if err < 0.5 else "timeout", "target_detected": True,
            "target_error_m": err, "usv_arrival_time_s": 100 + seed, "target_true_ned": [1.0, 2.0, 0.0]}


@pytest.mark.parametrize("text,kind", [("0.3", "const"), ("uniform(0, 0.3)", "uniform"), ("normal(1,0.2)", "normal"),
                                       ("randint(1,5)", "randint"), ("choice(a, b, 3)", "choice"),
                                       ("lognormal(0,0.5)", "lognormal")])
def test_distributions_parse_and_sample_in_range(text, kind):
    d = parse_distribution(text)
    assert d.kind == kind
    rng = np.random.default_rng(0)
    vals = [d.sample(rng) for _ in range(200)]
    if kind == "uniform":
        assert all(0 <= v < 0.3 for v in vals)
    if kind == "randint":
        assert set(vals) <= {1, 2, 3, 4, 5} and len(set(vals)) == 5
    if kind == "choice":
        assert set(vals) == {"a", "b", 3}


@pytest.mark.parametrize("text,needle", [("uniform(1, 0)", "LOW < HIGH"), ("normal(0, -1)", "SIGMA > 0"),
                                         ("gamma(1, 2)", "unknown distribution"), ("uniform(0)", "takes 2"),
                                         ("randint(0.5, 2)", "integers"), ("uniform(0, nan)", "finite")])
def test_impossible_distributions_are_config_errors(text, needle):
    with pytest.raises(ConfigError, match=needle.replace("(", r"\(")):
        parse_distribution(text)


def test_unknown_vary_key_names_the_path():
    spec = CampaignSpec("toy", BASE, 3, parse_vary(["current.sped_mps=uniform(0,1)"]))
    with pytest.raises(ConfigError, match="unknown scenario key 'current.sped_mps'"):
        validate_spec(spec, lambda s: None)
    with pytest.raises(ConfigError, match="not an index"):
        set_path({"targets": [{}]}, "targets.3.north_m", 1.0)
    with pytest.raises(ConfigError, match="KEY=DIST"):
        parse_vary(["current.speed_mps"])


def test_tasks_are_reproducible_per_run():
    spec = CampaignSpec("toy", BASE, 10, parse_vary(["current.speed_mps=uniform(0,0.3)"]), seed=7)
    a, b = spec.task(4), spec.task(4)
    assert a == b and a["seed"] == 11
    assert spec.task(3)["values"] != a["values"]
    assert BASE["current"]["speed_mps"] == 0.1  # the base is not modified


def test_resume_runs_only_the_missing_runs_and_records_failures(tmp_path):
    spec = CampaignSpec("toy", BASE, 8, parse_vary(["current.speed_mps=uniform(0,0.3)", "link.loss=choice(0, 0.95)"]))
    first = run_campaign(spec, tmp_path, workers=1, runner=toy_mission, progress=False)
    assert first.ran == 8 and first.skipped == 0
    rows = read_results(tmp_path)
    assert [r["run"] for r in rows] == list(range(8))
    failed = [r for r in rows if r["error"]]
    assert failed and all("link lost" in r["error"] for r in failed)  # recorded, campaign went on
    for p in list((tmp_path / "runs").glob("run_0000[3-6].parquet")):
        p.unlink()  # as if the campaign had been killed before these finished
    second = run_campaign(spec, tmp_path, workers=1, runner=toy_mission, progress=False)
    assert second.ran == 4 and second.skipped == 4
    assert read_results(tmp_path) == rows or [
        {k: v for k, v in r.items() if k != "run_wall_time_s"} for r in read_results(tmp_path)] == [
        {k: v for k, v in r.items() if k != "run_wall_time_s"} for r in rows]
    other = CampaignSpec("toy", BASE, 9, spec.vary)
    with pytest.raises(ConfigError, match="different campaign"):
        run_campaign(other, tmp_path, workers=1, runner=toy_mission, progress=False)


def test_wilson_interval_reference_values():
    # Brown, Cai & DasGupta (2001): for 0 of 10 the 95 % Wilson interval is [0, 0.2775].
    lo, hi = wilson_interval(0, 10)
    assert lo == 0.0 and math.isclose(hi, 0.2775, abs_tol=1e-4)
    lo, hi = wilson_interval(50, 100)
    assert math.isclose(lo, 0.4038, abs_tol=1e-4) and math.isclose(hi, 0.5962, abs_tol=1e-4)


def test_report_writes_figures_and_page(tmp_path):
    spec = CampaignSpec("toy", BASE, 6, parse_vary(["current.speed_mps=uniform(0,0.3)"]))
    res = run_campaign(spec, tmp_path, workers=1, runner=toy_mission, progress=False)
    stats = campaign_stats(res.rows)
    assert stats["runs"] == 6 and 0 <= stats["success_rate"] <= 1
    page = write_campaign_report(res.rows, tmp_path)
    text = page.read_text()
    assert "success rate" in text and "detection_vs_range.png" in text
    assert (tmp_path / "target_error_hist.png").stat().st_size > 1000
