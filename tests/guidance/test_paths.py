"""guidance.paths: the straight line of Section 3.2.3 and the lawnmower coverage."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.guidance.los import USV_ACCEPTANCE_RADIUS_M, LineOfSight
from seatandem.guidance.paths import lawnmower, straight_line, swath_width_m, waypoint_path


def test_straight_line_10m_spacing_section_323():
    # "a constant distance between waypoints of 10 m ... the last waypoint is the target itself"
    w = straight_line((0, 0), (200, 0))
    assert w.shape == (21, 2)
    assert np.allclose(np.hypot(*np.diff(w, axis=0).T), 10.0)
    assert w[0].tolist() == [0, 0] and w[-1].tolist() == [200, 0]


def test_straight_line_uneven_length_has_equal_legs_not_longer_than_spacing():
    w = straight_line((5, -3), (5 + 60, -3 + 80))  # 100 m at an angle
    legs = np.hypot(*np.diff(w, axis=0).T)
    assert np.allclose(legs, legs[0]) and legs[0] <= 10.0
    w = straight_line((0, 0), (0, 105))
    legs = np.hypot(*np.diff(w, axis=0).T)
    assert len(legs) == 11 and legs[0] == pytest.approx(105 / 11)
    # usable with the USV's LOS set-up (R = 5 m < every leg)
    LineOfSight(w, 8.0, USV_ACCEPTANCE_RADIUS_M)


def test_straight_line_standoff_and_3d():
    w = straight_line((0, 0), (30, 40), standoff_m=10.0)  # 50 m away, stop 10 m short
    assert np.hypot(*(w[-1] - np.array([30, 40]))) == pytest.approx(10.0)
    assert w[-1].tolist() == pytest.approx([24.0, 32.0])
    w3 = straight_line((0, 0, 0), (0, 20, 2))
    assert w3.shape == (3, 3) and w3[:, 2].tolist() == pytest.approx([0, 1, 2])


@pytest.mark.parametrize("kw, word", [
    (dict(start=(0, 0), target=(3, 4), standoff_m=5.0), "stand-off"),
    (dict(start=(0, float("nan")), target=(3, 4)), "start"),
    (dict(start=(0, 0), target=(30, 40), spacing_m=0.0), "spacing_m"),
    (dict(start=(0, 0), target=(30, 40, 1)), "both"),
])
def test_straight_line_bad_input(kw, word):
    with pytest.raises(ConfigError, match=word):
        straight_line(**kw)


def test_waypoint_path_checks():
    assert waypoint_path([(0, 0, 1.5), (30, 10, 1.5)]).shape == (2, 3)
    with pytest.raises(ConfigError, match="repeated"):
        waypoint_path([(0, 0), (0, 0)])
    with pytest.raises(ConfigError, match="waypoint 1"):
        waypoint_path([(0, 0), (float("nan"), 0)])


def test_swath_from_sonar_range_and_sector():
    # the Micron's 10 m range in a 90 deg forward sector (Section 4.3): 2 * 10 * sin 45 = 14.14 m
    assert swath_width_m(10.0, 90.0) == pytest.approx(14.142, abs=1e-3)
    assert swath_width_m(10.0, 360.0) == pytest.approx(20.0)


def test_lawnmower_covers_a_rectangle():
    poly = [(0, 0), (100, 0), (100, 40), (0, 40)]
    w = lawnmower(poly, sonar_range_m=10.0, overlap=0.2, down_m=1.5)
    # spacing <= 14.14 * 0.8 = 11.3 m -> 4 lines 10 m apart, along the 100 m edges (north)
    assert w.shape == (8, 3) and np.all(w[:, 2] == 1.5)
    east = w[::2, 1]
    assert np.allclose(east, [5, 15, 25, 35])
    assert w[0, 0] == 0 and w[1, 0] == 100 and w[2, 0] == 100 and w[3, 0] == 0  # boustrophedon
    # every point of the area within half a swath of a line
    gn, ge = np.meshgrid(np.linspace(0, 100, 21), np.linspace(0, 40, 41))
    d = np.min(np.abs(ge.ravel()[:, None] - east[None, :]), axis=1)
    assert d.max() <= swath_width_m(10.0) / 2


def test_lawnmower_convex_polygon_stays_inside():
    poly = np.array([(0, 0), (60, 20), (40, 70), (-10, 50)])
    w = lawnmower(poly, 8.0, overlap=0.1)
    assert len(w) >= 4 and len(w) % 2 == 0
    # inside (or on) the convex polygon: same side of every edge
    for p in w:
        for a, b in zip(poly, np.roll(poly, -1, axis=0)):
            cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
            assert cross >= -1e-6 * 100


@pytest.mark.parametrize("kw, word", [(dict(overlap=1.0), "overlap"), (dict(sonar_range_m=0.0), "sonar_range_m"),
                                      (dict(sector_deg=0.0), "sector_deg")])
def test_lawnmower_bad_input(kw, word):
    args = dict(polygon=[(0, 0), (10, 0), (10, 10)], sonar_range_m=5.0)
    args.update(kw)
    with pytest.raises(ConfigError, match=word):
        lawnmower(**args)
    with pytest.raises(ConfigError, match="polygon"):
        lawnmower([(0, 0), (1, 1)], 5.0)
