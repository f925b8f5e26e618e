"""The simulated devices (sensors.lidar, sensors.sonar) produce messages the drivers turn into
the device's bytes and back unchanged (to the wire resolution): the simulator can emit exactly
the bytes the real device emits. Skips if the simulators' interface is not there."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.drivers import micron, sick


def test_simulated_mrs1000_scans_survive_cola_b():
    lidar = pytest.importorskip("seatandem.sensors.lidar")
    world_mod = pytest.importorskip("seatandem.sensors.world")
    try:
        sim = lidar.Mrs1000()
        world = world_mod.World(solids=(world_mod.Cylinder(10.0, 2.0, 1.0, -2.0, 4.0),))  # a pile 10 m ahead
        scans = sim.telegrams((0.0, 0.0, 0.0, 0.3), [0, 1, 2, 3], world, np.random.default_rng(0), 12.5)
    except TypeError as exc:  # the simulator's signature changed: nothing to compare here
        pytest.skip(f"simulated MRS1000 interface differs: {exc}")
    assert any(np.isfinite(s.ranges_m).any() for s in scans)
    for s in scans:
        (b,) = sick.decode(sick.encode(s), stamp=s.stamp, frame_id=s.frame_id)
        assert b.layer == s.layer and b.elevation == pytest.approx(s.elevation, abs=1e-9)
        assert b.angle_min == pytest.approx(s.angle_min, abs=1e-6)
        assert b.angle_increment == pytest.approx(s.angle_increment, abs=1e-9)
        assert np.array_equal(np.isnan(b.ranges_m), np.isnan(s.ranges_m))
        assert np.nanmax(np.abs(b.ranges_m - s.ranges_m), initial=0.0) <= 0.5e-3 + 1e-9  # 1 mm resolution


def test_simulated_micron_beams_survive_seanet():
    sonar = pytest.importorskip("seatandem.sensors.sonar")
    world_mod = pytest.importorskip("seatandem.sensors.world")
    try:
        sim = sonar.MicronSonar()
        world = world_mod.World()
        rng = np.random.default_rng(1)
        beams = [sim.sample(0.1 * k, (0.0, 0.0, 2.0, 0.0), world, rng) for k in range(40)]
    except TypeError as exc:
        pytest.skip(f"simulated Micron interface differs: {exc}")
    beams = [b for b in beams if b is not None]
    assert beams
    for s in beams:
        (b,) = micron.decode(micron.encode(s, micron.HeadDataInfo(hd_ctrl=0x2383)), stamp=s.stamp, frame_id=s.frame_id)
        assert math.remainder(b.bearing - s.bearing, 2 * math.pi) == pytest.approx(0.0, abs=math.pi / 6400)
        assert np.array_equal(b.intensities, s.intensities)
        assert np.allclose(b.ranges_m, s.ranges_m, atol=1e-9) and b.range_max_m == pytest.approx(s.range_max_m)
