"""sim.usv_follow: the paper's USV with LOS, avoidance and the autopilot (the issue's "Must show")."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.sim.usv_follow import (USV_LOOKAHEAD_M, avoidance_layout, default_usv_path,
                                      run_usv_follow)
from seatandem.vehicles.environment import Current, Wind

CROSS = Current(0.2, 90.0)  # 0.2 m/s toward the east, across the 200 m leg north


@pytest.fixture(scope="module")
def cross_runs():
    return {law: run_usv_follow(None, CROSS, None, law, 0).metrics() for law in ("proportional", "ilos", "alos")}


@pytest.mark.parametrize("law", ["ilos", "alos"])
def test_drift_compensating_laws_hold_the_line_in_cross_current(cross_runs, law):
    m = cross_runs[law]
    assert m["reached"]
    assert m["cte_last50m_max_m"] <= 0.2


def test_proportional_shows_its_drift_offset(cross_runs):
    # PAPER_NOTES: proportional LOS settles at e = Delta tan(beta); here the hull moves at u through
    # the water with no sway, so the crab angle is beta = asin(Vc / u) with u ~ 2 m/s:
    # e = 8 m * tan(asin(0.2 / 2.0)) = 0.80 m (the drift of the paper's Figs 15, 19).
    m = cross_runs["proportional"]
    assert m["reached"]
    expected = USV_LOOKAHEAD_M * math.tan(math.asin(0.2 / 2.0))
    assert m["cte_last50m_max_m"] > 0.2
    assert m["cte_last50m_max_m"] == pytest.approx(expected, rel=0.1)


def test_default_path_is_a_200m_leg_with_10m_spacing():
    w = default_usv_path()
    assert w.shape == (21, 2) and w[-1].tolist() == [200.0, 0.0]
    assert np.allclose(np.diff(w[:, 0]), 10.0)


@pytest.mark.parametrize("wind_from_deg", [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0])
def test_stops_at_last_waypoint_and_holds_dp(wind_from_deg):
    # Section 3.2.3: after the last waypoint the USV holds position in DP. 0.2 m/s current to the
    # south (the field test's discharge direction, Section 4.3), 6 m/s wind from every direction
    # (225 deg, the field test's south-west wind, comes from abaft the current-facing bow).
    r = run_usv_follow(default_usv_path(100.0), Current(0.2, 180.0), Wind(6.0, wind_from_deg), "alos", 0,
                       dp_hold_s=120.0)
    m = r.metrics()
    assert m["reached"]
    assert m["dp_time_s"] >= 120.0
    assert m["dp_last60s_max_dist_m"] <= 2.0  # within 2 m of the last waypoint for 60 s
    d = r.extra_series["dp_dist"]
    assert np.all(d[-1200:] <= 2.0)


def test_noise_is_seeded_and_reproducible():
    a = run_usv_follow(default_usv_path(60.0), CROSS, None, "alos", 7, gnss_sigma_m=0.3, heading_sigma_rad=0.01)
    b = run_usv_follow(default_usv_path(60.0), CROSS, None, "alos", 7, gnss_sigma_m=0.3, heading_sigma_rad=0.01)
    c = run_usv_follow(default_usv_path(60.0), CROSS, None, "alos", 8, gnss_sigma_m=0.3, heading_sigma_rad=0.01)
    assert np.array_equal(a.north, b.north) and not np.array_equal(a.north, c.north)
    assert a.reached


@pytest.mark.parametrize("kw, word", [({"speed_mps": 0.0}, "speed_mps"), ({"dp_hold_s": -1.0}, "dp_hold_s"),
                                      ({"lookahead_m": 0.0}, "lookahead_m"),
                                      ({"acceptance_radius_m": 16.0}, "16.0")])
def test_bad_input_raises_config_error(kw, word):
    with pytest.raises(ConfigError, match=word):
        run_usv_follow(None, None, None, "alos", 0, **kw)


def test_unknown_law_raises():
    with pytest.raises(ConfigError, match="bogus"):
        run_usv_follow(None, None, None, "bogus", 0)


# ----------------------------------------------------------------------------- avoidance sweep
AVOID = dict(law="alos", speed_mps=1.5, lidar_range_m=60.0)


def _sweep(seeds):
    failures = []
    clearances = []
    for seed in seeds:
        path, obs, current = avoidance_layout(seed)
        r = run_usv_follow(path, current, None, AVOID["law"], seed, obstacles=obs,
                           speed_mps=AVOID["speed_mps"], lidar_range_m=AVOID["lidar_range_m"])
        m = r.metrics()
        clearances.append(m["min_clearance_m"])
        if not (m["reached"] and m["min_clearance_m"] >= 2.0):
            failures.append((seed, len(obs), round(m["min_clearance_m"], 2), m["reached"]))
    return failures, clearances


def test_avoidance_sweep_default_suite():
    # The issue: >= 100 seeded layouts with 1-5 obstacles between start and target, >= 2 m hull
    # clearance from every obstacle and the target reached in >= 98 %; failures listed by seed.
    # The real Usv model at its 0.05 s step, obstacles seen within a 60 m LiDAR range.
    seeds = range(100)
    failures, clearances = _sweep(seeds)
    print(f"avoidance: {len(seeds) - len(failures)}/{len(seeds)} ok, min hull clearance "
          f"{min(clearances):.2f} m; failures (seed, n_obs, clearance, reached):", failures)
    assert len(failures) <= 0.02 * len(seeds), failures


@pytest.mark.slow
def test_avoidance_sweep_300_layouts():
    seeds = range(100, 400)
    failures, _ = _sweep(seeds)
    print("avoidance slow sweep failures:", failures)
    assert len(failures) <= 0.02 * len(seeds), failures
