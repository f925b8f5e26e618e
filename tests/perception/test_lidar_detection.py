"""LiDAR detection (Section 3.1, Fig 8): echo choice, 3-D -> 2-D, Algorithm 2, obstacle list."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import InputError
from seatandem.messages import LidarScan
from seatandem.perception.config import DetectionConfig
from seatandem.perception.lidar import (LidarDetector, lidar_obstacles, lidar_points_2d, lidar_targets,
                                        select_echo, stack_layers)

INC = math.radians(0.25)
A0 = -math.radians(137.5)


def _scan(ranges, layer=1, elevation=0.0, stamp=0.0):
    r = np.atleast_2d(np.asarray(ranges, float))
    return LidarScan(stamp, "usv/lidar", layer, elevation, A0, INC, r, np.where(np.isnan(r), np.nan, 100.0))


def test_first_and_last_echo():
    r = np.array([[1.0, np.nan, 5.0], [3.0, np.nan, np.nan], [7.0, np.nan, np.nan]])
    q = np.ones_like(r)
    np.testing.assert_array_equal(select_echo(r, q, "first")[0], [1.0, np.nan, 5.0])
    np.testing.assert_array_equal(select_echo(r, q, "last")[0], [7.0, np.nan, 5.0])


def test_dropping_z_keeps_the_horizontal_distance():
    # Section 3.1: 3-D points to 2-D by dropping z: a 10 m echo on the +5 deg layer straight ahead
    r = np.full(1101, np.nan)
    r[550] = 10.0
    xy = lidar_points_2d(_scan(r, layer=3, elevation=math.radians(5)))
    np.testing.assert_allclose(xy[550], [10 * math.cos(math.radians(5)), 0.0], atol=1e-9)
    assert np.isnan(xy[:550]).all()


def test_lever_arm_and_mount_yaw_in_frd():
    r = np.full(1101, np.nan)
    r[550] = 10.0  # straight ahead of the sensor
    xy = lidar_points_2d(_scan(r), mount=(1.0, 0.5, 0.0))  # 1 m forward, 0.5 m starboard (FRD)
    np.testing.assert_allclose(xy[550], [11.0, -0.5], atol=1e-9)
    xy = lidar_points_2d(_scan(r), mount=(0.0, 0.0, math.pi / 2))  # sensor looking to starboard
    np.testing.assert_allclose(xy[550], [0.0, -10.0], atol=1e-9)


def test_worked_example_heading_east_lidar_point_5m_ahead_lands_5m_east():
    r = np.full(1101, np.nan)
    r[549:552] = 5.0
    t = lidar_targets([_scan(r)], [(0.0, 0.0, math.pi / 2)], DetectionConfig(lidar_min_points=1))
    assert len(t) == 1 and t[0].north == pytest.approx(0.0, abs=0.01) and t[0].east == pytest.approx(5.0, abs=1e-3)


def test_layers_of_one_object_merge_and_do_not_join_across_layers():
    r = np.full(1101, np.nan)
    r[540:561] = 20.0
    scans = [_scan(r, layer=k, elevation=math.radians(e)) for k, e in enumerate((-2.5, 0, 2.5, 5.0))]
    t = lidar_targets(scans, [(0, 0, 0)] * 4)
    assert len(t) == 1 and t[0].hits == 84
    pts, pose = stack_layers(scans, [(0, 0, 0)] * 4, DetectionConfig())
    assert pts.shape == (4 * 1102, 2) and pose.shape == (3,)
    assert np.isnan(pts[1101]).all()  # a NaN row between layers


def test_obstacle_list_has_the_extent_of_the_points():
    r = np.full(1101, np.nan)
    az = A0 + INC * np.arange(1101)
    sel = np.abs(az) < math.atan2(3.0, 20.0)
    r[sel] = 20.0 / np.cos(az[sel])  # a 6 m wide wall 20 m ahead (x = 20, y in -3..3)
    obs = lidar_obstacles([_scan(r)], [(0.0, 0.0, 0.0)], DetectionConfig(lidar_obstacle_margin_m=0.5))
    assert len(obs.obstacles) == 1
    o = obs.obstacles[0]
    assert (o.north, o.east) == pytest.approx((20.0, 0.0), abs=0.05)
    assert o.half_east_m == pytest.approx(3.5, abs=0.05) and o.half_north_m == pytest.approx(0.5, abs=0.01)


def test_bad_telegrams_raise_input_error_and_are_skipped_in_stream_use():
    good = _scan(np.full(1101, 10.0))
    bad = [LidarScan(0, "l", 0, 0.0, A0, INC, np.full((3, 1101), 1.0), np.ones((3, 10))),
           LidarScan(0, "l", 0, 0.0, A0, INC, np.full((3, 1101), -1.0), np.ones((3, 1101))),
           LidarScan(0, "l", 0, 0.0, A0, INC, np.full((3, 1101), np.inf), np.ones((3, 1101))),
           LidarScan(0, "l", 0, float("nan"), A0, INC, np.ones((3, 1101)), np.ones((3, 1101))),
           LidarScan(0, "l", 0, 0.0, A0, INC, np.zeros((3, 0)), np.zeros((3, 0)))]
    for b in bad:
        with pytest.raises(InputError):
            lidar_targets([b], [(0, 0, 0)])
    det = LidarDetector(DetectionConfig(confirm=False))
    det.add(good, (0, 0, 0))
    for b in bad:
        assert det.add(b, (0, 0, 0)) is None
    assert det.skipped == len(bad)
    fr = det.flush()
    assert len(fr.scans) == 1 and len(fr.targets) == 1


def test_detector_frames_close_when_a_layer_repeats():
    det = LidarDetector(DetectionConfig(confirm=False))
    r = np.full(1101, np.nan)
    r[500:520] = 12.0
    frames_ = [det.add(_scan(r, layer=k % 4, stamp=0.02 * k), (0, 0, 0)) for k in range(9)]
    done = [f for f in frames_ if f is not None]
    assert len(done) == 2 and all(len(f.scans) == 4 for f in done)
