"""Algorithms 1-2 (Villa et al. 2020, Section 3.1) and the Eqs 15-18 frame (PAPER_NOTES.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from seatandem import frames
from seatandem.errors import ConfigError, InputError
from seatandem.perception.config import DetectionConfig
from seatandem.perception.detection import (beam_peak, group_points, localize_targets, scan_to_ned,
                                            sonar_points_flu, sweep_peaks)

R = (np.arange(400) + 0.5) * 10.0 / 400  # 10 m range (paper Section 3.1), 400 bins


# ----------------------------------------------------------------------------------- Algorithm 1
def test_beam_peak_blanks_inside_1p5_m_and_thresholds_at_80():
    # Algorithm 1 lines 2-7: bins closer than 1.5 m are removed; line 10: > 80 returns the range
    i = np.zeros(400, np.uint8)
    i[20] = 255  # 0.51 m: the AUV's own structure, blanked
    i[200] = 120  # 5.01 m
    assert beam_peak(R, i) == pytest.approx(R[200])
    i[200] = 80  # not > 80
    assert math.isnan(beam_peak(R, i))
    i[200] = 81
    assert beam_peak(R, i) == pytest.approx(R[200])


def test_beam_peak_takes_the_maximum_and_the_nearest_of_ties():
    i = np.zeros(400)
    i[100], i[300] = 150.0, 200.0
    assert beam_peak(R, i) == pytest.approx(R[300])
    i[100] = 200.0
    assert beam_peak(R, i) == pytest.approx(R[100])


def test_beam_peak_parameters():
    i = np.zeros(400, np.uint8)
    i[40] = 200  # 1.01 m
    assert math.isnan(beam_peak(R, i))
    assert beam_peak(R, i, blanking_m=0.5) == pytest.approx(R[40])
    assert math.isnan(beam_peak(R, i, blanking_m=0.5, threshold=200))


@pytest.mark.parametrize("ranges, inten, msg", [
    (R, np.zeros(399), "lengths must match"),
    (np.zeros(0), np.zeros(0), "empty beam"),
    (R, np.full(400, np.nan), "NaN"),
    (R, np.full(400, 300.0), "0..255"),
    (R, np.full(400, -1.0), "0..255"),
    (np.full(400, np.nan), np.zeros(400), "ranges contain NaN"),
    (R, np.array(["a"] * 400), "numeric"),
    (1.0, 2.0, "scalar"),
])
def test_beam_peak_bad_input_is_a_clear_input_error(ranges, inten, msg):
    with pytest.raises(InputError, match=msg):
        beam_peak(ranges, inten)


def test_sweep_peaks_equals_beam_peak_per_beam():
    rng = np.random.default_rng(3)
    inten = rng.integers(0, 120, (50, 400)).astype(np.uint8)
    batch = sweep_peaks(R, inten)
    one = np.array([beam_peak(R, row) for row in inten])
    np.testing.assert_array_equal(np.isnan(batch), np.isnan(one))
    np.testing.assert_allclose(batch[~np.isnan(one)], one[~np.isnan(one)])
    with pytest.raises(InputError):
        sweep_peaks(R, inten[:, :10])


# ----------------------------------------------------------------------------------- frames
def test_worked_example_heading_east_point_5m_ahead_lands_5m_east():
    # PAPER_NOTES "Eqs 15-18": heading east (psi = 90 deg), x = 5 m dead ahead -> 5 m east
    ned = scan_to_ned(np.array([[5.0, 0.0]]), np.array([100.0, 200.0, math.pi / 2]))
    np.testing.assert_allclose(ned, [[100.0, 205.0]], atol=1e-12)
    t = localize_targets([[5.0, 0.0]], (100.0, 200.0, math.pi / 2), 1.0)
    assert (t[0].north, t[0].east) == pytest.approx((100.0, 205.0))


def test_scan_frame_y_is_left():
    # x forward, y LEFT: heading north, a point 2 m to the left lands 2 m WEST
    np.testing.assert_allclose(scan_to_ned(np.array([[0.0, 2.0]]), np.array([0.0, 0.0, 0.0])), [[0.0, -2.0]],
                               atol=1e-12)


def test_sonar_bearing_frd_to_scan_frame_worked_example():
    # the Micron's bearing is clockwise (head FRD): +90 deg is starboard; range 3 m -> (0, -3) FLU
    np.testing.assert_allclose(sonar_points_flu([math.pi / 2], [3.0]), [[0.0, -3.0]], atol=1e-12)
    # ... and heading north that point is 3 m east of the vehicle (starboard of a north-going boat)
    np.testing.assert_allclose(scan_to_ned(sonar_points_flu([math.pi / 2], [3.0]), np.array([0, 0, 0.0])),
                               [[0.0, 3.0]], atol=1e-12)
    # lever arm: head 0.2 m forward, 0.1 m to starboard (FRD)
    np.testing.assert_allclose(sonar_points_flu([0.0], [1.0], mount_xy_frd=(0.2, 0.1)), [[1.2, -0.1]], atol=1e-12)


@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(-math.pi, math.pi), st.floats(0.1, 50), st.floats(-3, 3))
def test_eqs_15_18_agree_with_frames_body_to_ned(n0, e0, psi, rho, b):
    # Eq 15-18 on FLU points == frames.body_to_ned_2d on the FRD point (one rotation, two writings)
    flu = sonar_points_flu([b], [rho])
    frd = frames.flu_to_frd(flu)
    want = np.array([n0, e0]) + frames.body_to_ned_2d(frd, psi)
    np.testing.assert_allclose(scan_to_ned(flu, np.array([n0, e0, psi])), want, atol=1e-9)


# ----------------------------------------------------------------------------------- Algorithm 2
def _arc(r, b0, b1, step=math.radians(1.8)):
    b = np.arange(b0, b1 + 1e-9, step)
    return sonar_points_flu(b, np.full(b.size, r))


def test_consecutive_points_form_one_obstacle_with_the_eq17_midpoint_origin():
    pts = np.array([[np.nan, np.nan], [4.0, 1.0], [4.0, 0.0], [4.0, -1.0], [np.nan, np.nan], [8.0, 0.0]])
    t = localize_targets(pts, (0.0, 0.0, 0.0), 1.0)
    assert len(t) == 2
    assert (t[0].north, t[0].east, t[0].hits) == pytest.approx((4.0, 0.0, 3))  # midpoint of first and last
    assert t[0].extent_m == pytest.approx(1.0)
    assert (t[1].north, t[1].east, t[1].hits) == pytest.approx((8.0, 0.0, 1))


def test_close_origins_merge_far_ones_do_not():
    pts = np.array([[4.0, 0.0], [np.nan, np.nan], [4.5, 0.0], [np.nan, np.nan], [9.0, 0.0]])
    t = localize_targets(pts, (0.0, 0.0, 0.0), 1.0)
    assert len(t) == 2
    assert t[0].north == pytest.approx(4.25) and t[0].hits == 2
    assert len(localize_targets(pts, (0.0, 0.0, 0.0), 0.4)) == 3


def test_gap_tolerance_split_and_min_points():
    pts = np.array([[4.0, 0.1], [np.nan, np.nan], [4.0, -0.1], [np.nan, np.nan], [np.nan, np.nan], [4.0, -0.3]])
    assert len(group_points(pts, (0, 0, 0.0))) == 3  # paper: consecutive only
    assert len(group_points(pts, (0, 0, 0.0), gap_tolerance=1)) == 2
    jump = np.array([[4.0, 0.0], [8.0, 0.0], [8.0, -0.1]])
    assert len(group_points(jump, (0, 0, 0.0))) == 1
    assert len(group_points(jump, (0, 0, 0.0), split_distance_m=1.0)) == 2
    assert len(localize_targets(jump, (0, 0, 0.0), 0.5, split_distance_m=1.0, min_points=2)) == 1


def test_per_point_poses_for_a_moving_vehicle():
    # each beam with the pose at its ping time: the vehicle moved 1 m north between two beams
    pts = np.array([[5.0, 0.0], [4.0, 0.0]])
    poses = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    t = localize_targets(pts, poses, 1.0)
    assert len(t) == 1 and t[0].north == pytest.approx(5.0) and t[0].extent_m == pytest.approx(0.0)


def test_empty_and_all_nan_scans_give_no_targets():
    assert localize_targets(np.zeros((0, 2)), (0, 0, 0.0), 1.0) == []
    assert localize_targets(np.full((10, 2), np.nan), (0, 0, 0.0), 1.0) == []


@pytest.mark.parametrize("pts, pose, msg", [
    (np.zeros((3, 3)), (0, 0, 0), r"shape \(n, 2\)"),
    (np.zeros((3, 2)), (0, 0), "pose"),
    (np.zeros((3, 2)), np.zeros((2, 3)), "pose"),
    (np.zeros((3, 2)), (0, np.nan, 0), "NaN"),
    (np.array([[np.inf, 0.0]]), (0, 0, 0), "inf"),
])
def test_localize_bad_input(pts, pose, msg):
    with pytest.raises(InputError, match=msg):
        localize_targets(pts, pose, 1.0)
    with pytest.raises(InputError):
        localize_targets(np.zeros((3, 2)), (0, 0, 0), 0.0)


def test_numba_kernel_agrees_with_numpy_path():
    rng = np.random.default_rng(11)
    for trial in range(20):
        n = int(rng.integers(1, 400))
        p = rng.normal(0, 8, (n, 2))
        p[rng.random(n) < rng.uniform(0, 0.8)] = np.nan
        pose = rng.normal(0, 5, 3) if trial % 2 else rng.normal(0, 5, (n, 3))
        kw = dict(gap_tolerance=int(rng.integers(0, 3)), split_distance_m=float(rng.choice([np.inf, 0.8, 2.0])),
                  min_points=int(rng.integers(1, 4)), split_angle=float(rng.choice([0.0, 0.17])),
                  sensor_xy=(float(rng.uniform(-1, 1)), 0.0))
        md = float(rng.uniform(0.3, 3))
        a = localize_targets(p, pose, md, **kw)
        b = localize_targets(p, pose, md, fast=False, **kw)
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert (x.north, x.east, x.extent_m, x.hits) == pytest.approx((y.north, y.east, y.extent_m, y.hits))


# ----------------------------------------------------------------------------------- config
def test_config_defaults_are_the_papers():
    c = DetectionConfig()
    assert (c.blanking_m, c.threshold, c.sonar_max_range_m, c.gap_tolerance) == (1.5, 80.0, 10.0, 0)
    p = DetectionConfig.paper()
    assert not p.confirm and p.split_distance_m == math.inf and p.min_points == 1


@pytest.mark.parametrize("field, value", [
    ("blanking_m", -1.0), ("threshold", 300.0), ("merge_distance_m", 0.0), ("confirm_k", 5),
    ("confirm_n", 0), ("lidar_echo", "middle"), ("gap_tolerance", -1), ("split_distance_m", 0.0),
    ("threshold", float("nan")), ("min_points", 1.5), ("blanking_m", 20.0),
])
def test_config_errors_name_the_field(field, value):
    with pytest.raises(ConfigError, match=field):
        DetectionConfig(**{field: value})
    with pytest.raises(ConfigError, match="nope"):
        DetectionConfig().with_(nope=1)
