"""Simulated Tritech Micron (sensors/sonar.py): timing, head motion, echoes, output scale."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.messages import Odometry
from seatandem.sensors.sonar import MicronParams, MicronSonar, run_sonar
from seatandem.sensors.world import Buoy, Cylinder, World

POSE = (0.0, 0.0, 1.5, 0.0)  # AUV at 1.5 m depth heading north (paper Section 4.3)


def test_ping_period_is_two_way_travel_plus_processing():
    p = MicronParams()  # paper: 10 m range
    assert p.ping_period_s == pytest.approx(2 * 10 / 1500 + p.processing_time_s)
    assert MicronParams(range_m=75.0).ping_period_s == pytest.approx(0.1 + p.processing_time_s)


def test_sector_scan_reverses_at_the_edges_and_continuous_wraps():
    s = MicronSonar(MicronParams())  # 90 deg forward sector, 1.8 deg steps
    w = World()
    rng = np.random.default_rng(0)
    pings = run_sonar(s, w, lambda t: POSE, 120 * s.params.ping_period_s, rng)
    b = np.degrees([p[0].bearing for p in pings])
    assert b[0] == pytest.approx(-45) and b[50] == pytest.approx(45) and b[51] == pytest.approx(43.2)
    assert b[100] == pytest.approx(-45) and b[101] == pytest.approx(-43.2)
    assert np.all(np.abs(b) <= 45 + 1e-9)
    c = MicronSonar(MicronParams(continuous=True, step_deg=3.6))
    pings = run_sonar(c, w, lambda t: POSE, 105 * c.params.ping_period_s, rng)
    b = np.degrees([p[0].bearing for p in pings])
    assert b[100] == pytest.approx(0.0) and b[99] == pytest.approx(356.4)


def test_sample_at_its_own_rate_with_one_sonarbeam_per_ping():
    s = MicronSonar(MicronParams(n_bins=300))
    w = World()
    rng = np.random.default_rng(1)
    got = [s.sample(t, Odometry(t, "ned", 0, 0, 1.5, yaw=0.0), w, rng) for t in np.arange(0, 1.0, 0.005)]
    beams = [b for b in got if b is not None]
    assert len(beams) == pytest.approx(1.0 / s.params.ping_period_s, abs=1)
    b = beams[0]
    assert b.intensities.dtype == np.uint8 and b.intensities.shape == (300,) and b.ranges_m.shape == (300,)
    assert b.frame_id == "auv/sonar" and b.range_max_m == 10.0
    assert np.all(np.diff([x.stamp for x in beams]) > 0.9 * s.params.ping_period_s)


def test_near_field_ringing_inside_1p5_m_then_quiet_water():
    s = MicronSonar(MicronParams())
    rng = np.random.default_rng(2)
    w = World(depth_m=30.0)  # deep: no bottom inside 10 m of the vertical beam's main lobe
    v = np.mean([s.ping((0, 0, 15.0, 0), 0.0, w, rng) for _ in range(20)], axis=0)
    r = s.params.bin_ranges_m
    assert v[r < 1.0].mean() > 120  # the AUV's own structure: why Algorithm 1 blanks 0-1.5 m
    assert v[(r > 1.6) & (r < 10)].max() < 40


def test_bottom_and_surface_returns_start_where_the_vertical_beam_meets_them():
    s = MicronSonar(MicronParams())
    w = World(depth_m=4.0)  # 2.5 m below the head
    P, D = s.mean_power(POSE, 0.0, w)
    r = s.params.bin_ranges_m
    assert np.all(D[r < 1.5] == 0)  # neither surface (1.5 m up) nor bottom (2.5 m down) in reach
    assert np.all(D[(r > 1.55) & (r < 2.45)] > 0)  # the surface from r = 1.5 m
    assert D[(r > 6) & (r < 9)].mean() > 3 * D[(r > 1.55) & (r < 2.45)].mean()  # the bottom dominates
    assert np.all(P == 0)


def test_buoy_echo_at_its_slant_range_and_in_the_beam_only():
    s = MicronSonar(MicronParams())
    w = World(depth_m=4.0, solids=(Buoy(6.0, 0.0),))
    P, _ = s.mean_power(POSE, 0.0, w)
    r = s.params.bin_ranges_m
    assert abs(r[np.argmax(P)] - 5.9) < 0.25
    P_off, _ = s.mean_power(POSE, math.radians(10), w)  # 10 deg off: outside the 3 deg beam
    assert P_off.max() < 1e-3 * P.max()
    rng = np.random.default_rng(3)
    v = s.ping(POSE, 0.0, w, rng)
    assert v.max() > 150  # well above the paper's threshold 80


def test_each_ping_uses_the_pose_at_its_own_time():
    s = MicronSonar(MicronParams(sector_deg=3.6, step_deg=3.6))
    w = World(depth_m=4.0, solids=(Cylinder(8.0, 0.0, 0.3, 0.0, 4.0),))
    rng = np.random.default_rng(4)
    # the AUV moves north at 10 m/s (absurd on purpose): the pile's range falls ping by ping
    pings = run_sonar(s, w, lambda t: (10.0 * t, 0.0, 1.5, 0.0), 6 * s.params.ping_period_s, rng)
    P0 = [s.mean_power(p, b.bearing, w)[0] for b, p in pings]
    peaks = [s.params.bin_ranges_m[np.argmax(x)] for x in P0 if x.max() > 0]
    assert len(peaks) >= 3 and np.all(np.diff(peaks) < 0)
    assert [p[1][0] for p in pings] == pytest.approx([10.0 * b.stamp for b, _ in pings])


def test_80_db_dynamic_range_maps_to_0_255_through_adlow_adspan():
    p = MicronParams(ad_low_db=20.0, ad_span_db=40.0)
    s = MicronSonar(p)
    w = World(depth_m=4.0, solids=(Cylinder(5.0, 0.0, 1.0, 0.0, 4.0, acoustic_db=0.0),))
    rng = np.random.default_rng(5)
    v = s.ping(POSE, 0.0, w, rng)
    assert v.max() == 255  # a strong pile saturates
    quiet = World(depth_m=30.0)
    far = s.params.bin_ranges_m > 2
    # noise floor 25 dB, exponential power (median -1.6 dB): 255 (23.4 - 20) / 40 = 22 with ADLow 20 dB ...
    low = np.concatenate([s.ping((0, 0, 15, 0), 0.0, quiet, rng)[far] for _ in range(20)])
    assert np.median(low) == pytest.approx(255 * (25 + 10 * math.log10(math.log(2)) - 20) / 40, abs=3)
    # ... and 0 with the default ADLow 35.5 dB (the window above the noise)
    d = MicronSonar(MicronParams())
    assert np.median(d.ping((0, 0, 15, 0), 0.0, quiet, rng)[far]) == 0


@pytest.mark.parametrize("field, value", [
    ("range_m", 100.0), ("range_m", 0.1), ("step_deg", 1.0), ("n_bins", 5), ("ad_span_db", 70.0),
    ("sector_deg", 0.0), ("sound_speed_mps", -1.0), ("continuous", 1),
])
def test_bad_parameters_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        MicronParams(**{field: value})
