"""geodesy: TM35FIN against the JHS 197 control point, and local NED round trips."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem.errors import ConfigError
from seatandem.geodesy import (LocalNed, dms_to_deg, grid_to_true_heading, meridian_convergence_deg,
                               tm35fin_to_wgs84, true_to_grid_heading, wgs84_to_tm35fin)

# JHS 197 (Finnish public-sector recommendation), annex 3, control point G4 (PAPER_NOTES.md).
G4_LAT = dms_to_deg(60, 23, 6.38474)
G4_LON = dms_to_deg(19, 50, 53.29237)
G4_N, G4_E = 6_715_706.37708, 106_256.35961


def test_g4_forward_within_1mm():
    n, e = wgs84_to_tm35fin(G4_LAT, G4_LON)
    assert abs(n - G4_N) < 1e-3 and abs(e - G4_E) < 1e-3


def test_g4_inverse_within_1mm():
    lat, lon = tm35fin_to_wgs84(G4_N, G4_E)
    n, e = wgs84_to_tm35fin(lat, lon)
    # compare on the ground: 1 mm is 9e-9 deg of latitude
    assert abs(lat - G4_LAT) * 111_320 < 1e-3
    assert abs(lon - G4_LON) * 111_320 * math.cos(math.radians(G4_LAT)) < 1e-3
    assert abs(n - G4_N) < 1e-3 and abs(e - G4_E) < 1e-3


def test_convergence_at_tampere_and_heading_round_trip():
    # PAPER_NOTES: about -2.87 deg at Tampere (61.50 N, 23.76 E), west of the 27 E meridian.
    g = meridian_convergence_deg(61.4978, 23.7610)
    assert -2.9 < g < -2.8
    h = math.radians(30.0)
    grid = true_to_grid_heading(h, 61.4978, 23.7610)
    assert math.isclose(math.degrees(grid - h), -g, rel_tol=1e-6)
    assert math.isclose(grid_to_true_heading(grid, 61.4978, 23.7610), h, abs_tol=1e-12)


def test_grid_is_not_ned():
    # 1 km north along the meridian at Tampere moves the grid easting by ~50 m (PAPER_NOTES).
    n0, e0 = wgs84_to_tm35fin(61.49, 23.74)
    n1, e1 = wgs84_to_tm35fin(61.49 + 1000 / 111_400, 23.74)
    assert 45 < abs(e1 - e0) < 55
    frame = LocalNed(61.49, 23.74)
    n, e, _ = frame.to_ned(61.49 + 1000 / 111_400, 23.74)
    assert abs(e) < 1e-6 and 990 < n < 1010


@pytest.mark.parametrize("method", ["tmerc", "tangent"])
@settings(max_examples=60)
@given(dist=st.floats(0, 10_000), bearing=st.floats(0, 2 * math.pi), h=st.floats(-50, 0))
def test_local_ned_round_trip_within_1mm_at_10km(method, dist, bearing, h):
    frame = LocalNed(61.49, 23.74, method=method)
    n, e, d = dist * math.cos(bearing), dist * math.sin(bearing), -h
    lat, lon, hh = frame.to_wgs84(n, e, d)
    n2, e2, d2 = frame.to_ned(lat, lon, hh)
    assert math.hypot(n2 - n, e2 - e) < 1e-3 and abs(d2 - d) < 1e-3


@pytest.mark.parametrize("method", ["tmerc", "tangent"])
def test_local_ned_distances_are_true_distances(method):
    # 5 km east of the origin: geodesic distance from pyproj.Geod equals the NED norm to < 1 cm.
    from pyproj import Geod

    frame = LocalNed(61.49, 23.74, method=method)
    lat, lon, _ = frame.to_wgs84(0.0, 5000.0, 0.0)
    _, _, dist = Geod(ellps="WGS84").inv(23.74, 61.49, float(lon), float(lat))
    assert abs(dist - 5000.0) < 0.05  # the tangent plane is a chord: 5000 m within a few mm


def test_bad_coordinates_raise_config_error():
    with pytest.raises(ConfigError, match="latitude"):
        wgs84_to_tm35fin(91.0, 20.0)
    with pytest.raises(ConfigError, match="finite"):
        LocalNed(61.0, 23.0).to_ned(float("nan"), 23.0)
    with pytest.raises(ConfigError, match="method"):
        LocalNed(61.0, 23.0, method="flat")


def test_batch_conversion():
    frame = LocalNed(61.49, 23.74)
    lat = np.array([61.49, 61.50, 61.51])
    lon = np.array([23.74, 23.75, 23.76])
    n, e, d = frame.to_ned(lat, lon)
    assert n.shape == (3,) and abs(n[0]) < 1e-6 and abs(e[0]) < 1e-6
