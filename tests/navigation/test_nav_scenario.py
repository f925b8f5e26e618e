"""Issue 5 "Must show" on the paper's AUV test (Section 4.3) simulated by `sim.nav_scenario`.

The built-in scenario is the issue's setting: 1 deg azimuth noise, 0.1 m range noise, 10 %
dropouts, 2 % multipath outliers, the AUV 20-60 m from the moored USV.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.sim.nav_scenario import (load_scenario, navigate_log, outage_metrics, outlier_effects, parse_scenario,
                                        run_scenario, scenario_yaml, simulate)

SEEDS = range(10)


@pytest.fixture(scope="module")
def cfg():
    return load_scenario(None)


@pytest.fixture(scope="module")
def runs(cfg):
    return [run_scenario(cfg, s, effects=True) for s in SEEDS]


def test_the_scenario_is_the_issue_setting(cfg):
    u = cfg.usbl_params()
    assert (u.azimuth_noise_deg, u.range_noise_m, u.dropout_prob, u.outlier_prob) == (1.0, 0.1, 0.1, 0.02)
    assert u.fit_error_mean == 0.0  # the angle noise is exactly 1 deg
    assert cfg.auv.depth_m == 1.5 and len(cfg.auv.waypoints_m) == 3  # paper Section 4.3


def test_the_auv_stays_20_to_60_m_from_the_usv(cfg):
    for s in (0, 5):
        log = simulate(cfg, s)
        r = np.hypot(log.truth[:, 0] - cfg.usv.north_m, log.truth[:, 1] - cfg.usv.east_m)
        assert r.min() >= 20.0 and r.max() <= 60.0


def test_filter_rmse_is_at_most_half_the_raw_usbl_rmse_on_seeds_0_to_9(runs):
    """Issue 5 Must show (the numbers `seatandem navigate --seeds 0-9` prints)."""
    from seatandem.cli.navigate import pooled

    for r in runs:
        m = r.metrics
        assert m["ekf_rmse_m"] <= 0.5 * m["usbl_rmse_m"], (r.seed, m)
        assert m["fixes_used"] >= 0.8 * m["fixes_received"]
    p = pooled(runs)
    assert p["ratio"] <= 0.5
    # stricter than the issue: also against the raw chain without its multipath outliers
    assert p["ratio_inliers"] <= 0.5
    assert p["usbl_rmse_inliers_m"] == pytest.approx(0.84, abs=0.15)  # 1 deg at 40-55 m: 0.7-0.96 m


def test_every_injected_outlier_is_gated_or_harmless(runs):
    """Issue 5 Must show: an outlier never moves the estimate by more than 1 m (the largest
    difference it makes over the rest of the run, against the run where it never arrived)."""
    injected = sum(r.metrics["outliers_injected"] for r in runs)
    assert injected >= 15
    for r in runs:
        assert r.metrics["outlier_max_effect_m"] <= 1.0
        assert r.metrics["outliers_rejected"] >= r.metrics["outliers_injected"] - r.metrics["outliers_fused"]


def test_small_outliers_that_pass_the_gate_move_the_estimate_less_than_1_m(cfg):
    """Reflections only slightly longer and off-axis (0.1-1 m, +-3 deg) can pass the gate: they
    still move the estimate by less than 1 m."""
    c = cfg.with_(usbl=dict(outlier_prob=0.08, outlier_extra_min_m=0.1, outlier_extra_max_m=1.0,
                            outlier_azimuth_deg=3.0), duration_s=100.0)
    log = simulate(c, 4)
    base = navigate_log(log)
    eff = outlier_effects(log, base)
    assert len(eff) >= 3 and base.metrics["outliers_fused"] >= 1
    assert max(e for _, e in eff) <= 1.0


OUTAGE = (100.0, 130.0)  # 30 s on the second (longest) leg


@pytest.fixture(scope="module")
def outage_runs(cfg):
    c = cfg.with_(usbl={"outages": [list(OUTAGE)]})
    return [run_scenario(c, s, effects=False) for s in SEEDS]


def test_after_a_30_s_outage_uncertainty_grew_and_first_fixes_jump_at_most_2_m(outage_runs):
    """Issue 5 Must show, on the straight leg: sqrt(P_nn + P_ee) grows during the outage and the
    first three fixes after it move the estimate by at most 2 m."""
    for r in outage_runs:
        om = outage_metrics(r, *OUTAGE)
        assert om["std_end_m"] > 2.0 * om["std_start_m"], (r.seed, om)
        assert len(om["first_jumps_m"]) == 3
        assert om["max_first_jump_m"] <= 2.0, (r.seed, om)
        # no fix inside the outage
        assert not np.any((r.raw_t > OUTAGE[0] + 0.1) & (r.raw_t < OUTAGE[1] - 0.1))


def test_outage_through_a_turn_is_consistent_with_the_filter_uncertainty(cfg):
    """Through the first turn the speed-map error and the current are not yet separable (one
    heading seen), so the first fixes jump more (up to ~2.8 m, see the report); the jumps stay
    within 3 times the filter's own 1-sigma radius: it knows it is uncertain."""
    c = cfg.with_(usbl={"outages": [[70.0, 100.0]]})
    for s in (0, 3):
        r = run_scenario(c, s, effects=False)
        om = outage_metrics(r, 70.0, 100.0)
        assert om["std_end_m"] > 2.0 * om["std_start_m"]
        assert om["max_first_jump_m"] <= 3.0 * om["std_end_m"]


def test_bad_fixes_in_the_stream_are_rejected_counted_and_never_fused(cfg):
    """Issue 5 Must show: NaN fixes, negative ranges, elevations beyond +-90 deg and out-of-order
    timestamps arrive among the real fixes; each is counted and the estimate is unchanged."""
    log = simulate(cfg.with_(duration_s=80.0), 1)
    clean = navigate_log(log)
    fixes = [ev for ev in log.events if ev[2] == "usbl"]
    bad = []
    for k, (t_del, seq, kind, f) in enumerate(fixes[5:45:4]):
        variants = [dataclasses.replace(f, range_m=float("nan")), dataclasses.replace(f, range_m=-f.range_m),
                    dataclasses.replace(f, elevation=math.radians(91.0 + k)),
                    dataclasses.replace(f, measurement_time=f.measurement_time - 5.0, stamp=f.stamp - 5.0)]
        for j, v in enumerate(variants):
            bad.append((t_del + 0.01 * (j + 1), 10_000_000 + 10 * k + j, "usbl", v))
    log.events = sorted(log.events + bad, key=lambda ev: (ev[0], ev[1]))
    dirty = navigate_log(log)
    n = len(bad) // 4
    assert dirty.nav_rejected == {"nan": n, "negative_range": n, "elevation": n, "out_of_order": n}
    assert dirty.metrics["invalid_rejected"] == 4 * n
    np.testing.assert_array_equal(dirty.est, clean.est)
    assert dirty.metrics["fixes_used"] == clean.metrics["fixes_used"]


def test_runs_are_reproducible_from_the_seed(cfg):
    a = navigate_log(simulate(cfg.with_(duration_s=30.0), 7))
    b = navigate_log(simulate(cfg.with_(duration_s=30.0), 7))
    np.testing.assert_array_equal(a.est, b.est)
    np.testing.assert_array_equal(a.raw, b.raw)


# ------------------------------------------------------------------------------ the YAML format
def test_yaml_round_trip(tmp_path, cfg):
    p = tmp_path / "s.yaml"
    p.write_text(scenario_yaml(cfg))
    c2 = load_scenario(p)
    assert c2.usbl_params() == cfg.usbl_params() and c2.filter_params() == cfg.filter_params()
    assert c2.auv == cfg.auv and c2.usv == cfg.usv


@pytest.mark.parametrize("data, path", [
    ({"bogus": 1}, "bogus"),
    ({"auv": {"speed": 1}}, "auv.speed"),
    ({"usbl": {"azimuth_noise": 1}}, "usbl.azimuth_noise"),
    ({"filter": {"q_x": 1}}, "filter.q_x"),
    ({"usbl_nav": {"nope": 1}}, "usbl_nav.nope"),
])
def test_unknown_keys_name_the_key_path(data, path):
    with pytest.raises(ConfigError, match=f"unknown key {path}"):
        parse_scenario(data)


@pytest.mark.parametrize("data, word", [
    ({"auv": {"depth_m": -1}}, "auv.depth_m"),
    ({"usbl": {"dropout_prob": 2.0}}, "usbl.dropout_prob"),
    ({"filter": {"rate_hz": 0}}, "filter.rate_hz"),
    ({"auv": {"waypoints_m": [[0, 0]]}}, "auv.waypoints_m"),
    ({"duration_s": "long"}, "duration_s"),
])
def test_bad_values_name_the_key(data, word):
    with pytest.raises(ConfigError, match=word.replace(".", r"\.")):
        parse_scenario(data)


def test_unreadable_or_non_mapping_files(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load_scenario(tmp_path / "missing.yaml")
    p = tmp_path / "list.yaml"
    p.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="mapping"):
        load_scenario(p)
    p.write_text("a: [1,\n")
    with pytest.raises(ConfigError, match="YAML"):
        load_scenario(p)
