"""Simulated SICK MRS1000 (sensors/lidar.py): geometry, timing, echoes, water, clutter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.sensors.lidar import CLUTTER_MAX_M, Mrs1000, Mrs1000Params
from seatandem.sensors.world import Box, World

POSE = (0.0, 0.0, 0.0, 0.0)  # USV at the origin heading north


def _boat(n=20.0, e=0.0, yaw=0.0):
    return Box(n, e, -0.5, 3.0, 1.2, 1.0, yaw=yaw, optical=0.8)  # 6 x 2.4 m, 1.5 m above the water


def test_datasheet_geometry_1101_points_275_deg_four_layers():
    p = Mrs1000Params()
    assert p.n_points == 1101
    scans = Mrs1000(p).frame(POSE, World(), np.random.default_rng(0))
    assert [s.layer for s in scans] == [0, 1, 2, 3]
    np.testing.assert_allclose(np.degrees([s.elevation for s in scans]), [-2.5, 0, 2.5, 5.0])
    s = scans[0]
    assert s.ranges_m.shape == (3, 1101) and s.rssi.shape == (3, 1101)
    assert math.degrees(s.angle_min) == pytest.approx(-137.5)
    assert math.degrees(s.azimuths[-1]) == pytest.approx(137.5)
    assert (s.range_min_m, s.range_max_m, s.frame_id) == (0.2, 64.0, "usv/lidar")


def test_50_hz_telegrams_each_one_layer_so_each_layer_at_12p5_hz():
    lidar = Mrs1000()
    rng = np.random.default_rng(1)
    got = [lidar.sample(t, POSE, World(), rng) for t in np.arange(0, 1.0, 0.001)]
    tel = [g for g in got if g is not None]
    assert len(tel) == 50
    layer0 = [g.stamp for g in tel if g.layer == 0]
    assert len(layer0) == 13 and np.diff(layer0).mean() == pytest.approx(0.08, abs=1e-3)


def test_a_boat_ahead_at_its_range_and_to_port_is_positive_azimuth():
    w = World(solids=(_boat(20.0, -10.0),))  # north 20, WEST 10: to port, heading north
    lidar = Mrs1000(Mrs1000Params(range_noise_m=0.0))
    s = lidar.frame(POSE, w, np.random.default_rng(2))[1]  # the 0 deg layer
    hit = np.flatnonzero(np.isfinite(s.ranges_m[0]))
    assert hit.size > 10
    az = s.azimuths[hit]
    assert np.all(az > 0)  # FLU: counter-clockwise = to the left
    # points in the world: sensor 1 m forward of the reference, 1.2 m up
    x = s.ranges_m[0, hit] * math.cos(s.elevation) * np.cos(az) + 1.0
    y = s.ranges_m[0, hit] * math.cos(s.elevation) * np.sin(az)
    north, east = x, -y
    assert np.all((north > 16.9) & (north < 23.1) & (east > -11.3) & (east < -8.7))


def test_calm_water_gives_no_return_rough_water_does():
    lidar = Mrs1000()
    rng = np.random.default_rng(3)
    s = lidar.frame(POSE, World(), rng)[0]  # -2.5 deg layer meets the water at 1.2 / tan(2.5 deg) = 27.5 m
    assert np.isnan(s.ranges_m).all()
    rough = Mrs1000(Mrs1000Params(water_return_prob=0.2)).frame(POSE, World(), rng)[0]
    r = rough.ranges_m[0][np.isfinite(rough.ranges_m[0])]
    assert r.size > 50 and np.all(np.abs(r - 1.2 / math.sin(math.radians(2.5))) < 0.2)


def test_rain_gives_near_first_echoes_in_front_of_the_solid_last_echo():
    w = World(solids=(_boat(),))
    lidar = Mrs1000(Mrs1000Params(rain_prob=0.5, fog_prob=0.3))
    s = lidar.frame(POSE, w, np.random.default_rng(4))[1]
    r = s.ranges_m
    boat = np.abs(s.azimuths) < math.radians(3)  # the boat spans +-4.3 deg at 16 m
    last = np.array([c[np.isfinite(c)][-1] for c in r.T[boat]])
    assert np.all(np.abs(last - 16.0) < 0.2)  # the face at 17 m north, 16 m from the sensor 1 m forward
    first = r[0][boat]
    assert np.mean(first < CLUTTER_MAX_M) > 0.4
    multi = np.isfinite(r).sum(axis=0)
    assert multi.max() == 3
    # echoes sorted by range, clutter weak
    fin = np.isfinite(r[1])
    assert np.all(r[0][fin] <= r[1][fin])
    assert np.nanmax(s.rssi[0][r[0] < CLUTTER_MAX_M]) <= 20


def test_dark_or_far_targets_fade_out_lidar_equation():
    # datasheet: 64 m at 90 % remission -> a 10 % target is seen to 64 sqrt(0.1/0.9) = 21 m
    lidar = Mrs1000(Mrs1000Params(range_noise_m=0.0))
    rng = np.random.default_rng(5)
    for dist, seen in ((15.0, True), (30.0, False)):
        w = World(solids=(Box(dist + 1.0, 0, -0.5, 1.0, 3.0, 1.0, optical=0.1),))
        s = lidar.frame(POSE, w, rng)[1]
        assert bool(np.isfinite(s.ranges_m[0, 548:553]).all()) is seen


@pytest.mark.parametrize("field, value", [
    ("rain_prob", 1.5), ("range_min_m", 70.0), ("max_echoes", 4), ("aperture_deg", 400.0),
    ("layers_deg", ()), ("range_noise_m", -0.1),
])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        Mrs1000Params(**{field: value})
