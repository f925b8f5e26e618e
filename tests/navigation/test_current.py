"""navigation.current: the current from the lateral GNSS velocity of a hull without sway."""

from __future__ import annotations

import math

import numpy as np

from seatandem.navigation.current import CurrentEstimator


def test_recovers_the_current_once_the_heading_has_changed():
    # a 0.2 m/s current toward the south-east seen across a hull that turns through 90 deg:
    # v_lateral = (-sin psi, cos psi) . V_c, plus 0.02 m/s of noise (10 Hz for 60 s)
    rng = np.random.default_rng(3)
    vc = 0.2 * np.array([math.cos(math.radians(135)), math.sin(math.radians(135))])
    est = CurrentEstimator()
    for k in range(600):
        psi = math.radians(1.5 * 0.1 * k)
        v_lat = -math.sin(psi) * vc[0] + math.cos(psi) * vc[1] + 0.02 * rng.standard_normal()
        est.update(psi, v_lat, 0.1)
    assert np.allclose(est.current_ne, vc, atol=0.02)
    # water-relative surge: ground surge minus the current along the bow
    psi = math.radians(90.0)
    assert abs(est.water_surge(psi, 1.0) - (1.0 - vc[1])) < 0.02


def test_steady_heading_tracks_the_lateral_component_and_skips_bad_inputs():
    est = CurrentEstimator()
    for _ in range(300):  # heading north, the current 0.1 m/s toward the east: all of it across
        est.update(0.0, 0.1, 0.1)
    est.update(0.0, math.nan, 0.1)
    est.update(0.0, 50.0, 0.1)  # a GNSS glitch, not a current
    est.update(0.0, 0.1, -1.0)
    cn, ce = est.current_ne
    assert abs(ce - 0.1) < 0.005 and all(math.isfinite(v) for v in (cn, ce))
