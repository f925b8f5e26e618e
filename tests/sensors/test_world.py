"""The scene: solids, planes and the vectorized ray casting (sensors/world.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.sensors.world import Box, Buoy, Cylinder, Sphere, World


def _dirs(az, el=0.0):
    az = np.atleast_1d(np.asarray(az, float))
    # NED direction: elevation positive up -> negative z
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), -np.sin(el) * np.ones_like(az)], -1)


def test_exact_hits_on_each_primitive():
    w = World(solids=(Cylinder(10, 0, 0.5, -3, 3), Sphere(0, 10, -1, 1.0), Box(-10, 0, -1, 2, 1, 1, yaw=0.0)))
    o = np.array([0.0, 0.0, -1.0])
    h = w.raycast(o, _dirs([0.0, math.pi / 2, math.pi]))
    np.testing.assert_allclose(h.t, [9.5, 9.0, 8.0], atol=1e-9)  # cylinder face, sphere, box face at -8
    np.testing.assert_array_equal(h.solid, [0, 1, 2])
    np.testing.assert_allclose(h.cos_incidence, [1, 1, 1], atol=1e-9)
    assert not h.water.any()


def test_yawed_box_and_oblique_incidence():
    # a box turned 45 deg: its corner points at the sensor, at distance 10 - sqrt(2) along north
    w = World(solids=(Box(10, 0, 0, 1, 1, 1, yaw=math.pi / 4),))
    h = w.raycast(np.zeros(3), _dirs([0.0]))
    assert h.t[0] == pytest.approx(10 - math.sqrt(2))
    assert h.cos_incidence[0] == pytest.approx(math.cos(math.pi / 4))


def test_nearest_solid_wins_and_misses_are_nan():
    w = World(solids=(Cylinder(20, 0, 0.5, -3, 3), Cylinder(10, 0, 0.5, -3, 3)))
    h = w.raycast(np.array([0, 0, -1.0]), _dirs([0.0, 1.0]))
    assert h.t[0] == pytest.approx(9.5) and h.solid[0] == 1
    assert math.isnan(h.t[1]) and h.solid[1] == -1


def test_rays_stop_at_the_calm_water_surface():
    # 1 m above the water, 10 deg down: meets the surface at 1/sin(10 deg) = 5.76 m, before the pile at 20 m
    w = World(solids=(Cylinder(20, 0, 0.5, -3, 3),))
    h = w.raycast(np.array([0, 0, -1.0]), _dirs([0.0, 0.0], el=np.array([-math.radians(10), 0.0])))
    assert h.water[0] and math.isnan(h.t[0])
    assert not h.water[1] and h.t[1] == pytest.approx(19.5)


def test_cull_handles_bearings_across_plus_minus_pi_and_a_sensor_inside_the_bound():
    w = World(solids=(Cylinder(-10, 0, 1.0, -3, 3), Box(0, 0, 0, 5, 5, 5)))
    h = w.raycast(np.array([0, 0, -1.0]), _dirs([math.pi - 0.01, -math.pi + 0.01]))
    # inside the box: the slab method gives no entry; the cylinder at 180 deg is seen both sides of the cut
    assert np.all(h.solid == 0)
    np.testing.assert_allclose(h.t, 9.0, atol=0.01)


def test_vertical_extent_a_ray_above_a_pile_misses():
    w = World(solids=(Cylinder(10, 0, 0.5, -0.5, 3),))  # top 0.5 m above the water
    h = w.raycast(np.array([0, 0, -2.0]), _dirs([0.0]))
    assert math.isnan(h.t[0])
    h = w.raycast(np.array([0, 0, -2.0]), _dirs([0.0], el=-math.atan2(1.6, 9.5)))  # hits the top cap/edge
    assert np.isfinite(h.t[0])


def test_buoy_parts_and_scatterers_stay_between_surface_and_bottom():
    b = Buoy(5, 0)
    w = World(depth_m=4.0, slope_north=0.02, solids=(b,))
    kinds = [k for k, *_ in b.primitives(w)]
    assert kinds == ["cyl", "cyl", "box"]  # float, mooring line, sinker
    sc = w.scatterers
    assert sc.points.shape[0] > 100
    assert np.all(sc.points[:, 2] > 0)
    assert np.all(sc.points[:, 2] <= w.depth_at(sc.points[:, 0], sc.points[:, 1]) + 1e-6)
    assert w.depth_at(10.0, 0.0) == pytest.approx(4.2)


@pytest.mark.parametrize("make, field", [
    (lambda: Cylinder(0, 0, -1, 0, 1), "radius_m"),
    (lambda: Cylinder(0, 0, 1, 2, 1), "z_top_m"),
    (lambda: Box(0, 0, 0, 1, 1, 1, optical=2.0), "optical"),
    (lambda: Sphere(0, float("nan"), 0, 1), "east"),
    (lambda: Buoy(0, 0, acoustic_db=5.0), "acoustic_db"),
    (lambda: World(depth_m=0.0), "depth_m"),
    (lambda: World(slope_east=3.0), "slope_east"),
    (lambda: World(solids=("rock",)), "solids"),
])
def test_bad_scene_values_name_the_field(make, field):
    with pytest.raises(ConfigError, match=field):
        make()


def test_numba_raycast_agrees_with_the_numpy_path():
    rng = np.random.default_rng(12)
    for trial in range(10):
        solids = []
        for k in range(12):
            n, e = rng.uniform(-40, 40, 2)
            kind = k % 4
            if kind == 0:
                solids.append(Box(n, e, rng.uniform(-2, 0), rng.uniform(0.5, 4), rng.uniform(0.5, 2), rng.uniform(0.3, 1.5),
                                  yaw=rng.uniform(-3, 3)))
            elif kind == 1:
                solids.append(Cylinder(n, e, rng.uniform(0.05, 1), rng.uniform(-4, -0.5), rng.uniform(0, 4)))
            elif kind == 2:
                solids.append(Sphere(n, e, rng.uniform(-2, 1), rng.uniform(0.2, 2)))
            else:
                solids.append(Buoy(n, e, float_radius_m=rng.uniform(0.1, 0.6), freeboard_m=rng.uniform(0.2, 1.0)))
        w = World(depth_m=5.0, solids=tuple(solids))
        o = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-2.5, -0.5)])
        d = rng.normal(size=(2000, 3))
        d[:, 2] *= 0.1
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        a, b = w.raycast(o, d, 64.0, fast=True), w.raycast(o, d, 64.0, fast=False)
        np.testing.assert_array_equal(np.isnan(a.t), np.isnan(b.t))
        np.testing.assert_allclose(a.t[~np.isnan(a.t)], b.t[~np.isnan(b.t)], rtol=1e-9)
        np.testing.assert_array_equal(a.solid, b.solid)
        np.testing.assert_allclose(a.cos_incidence, b.cos_incidence, atol=1e-9)
        np.testing.assert_array_equal(a.water, b.water)
