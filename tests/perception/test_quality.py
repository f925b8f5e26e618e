"""Issue 3, "Must show": detection quality over seeded random scenes (bench/perception.py).

Sonar: a moored buoy 2-9 m from the AUV inside the 90 deg sector, in a shallow lake (bottom
3-5 m, AUV at 1.5 m depth: paper Section 4.3), Micron at the paper's settings (10 m, 1.8 deg,
threshold 80, blanking 1.5 m). Per sweep: detected in >= 95 %, median error <= 0.3 m, false
targets <= 0.05 with confirmation on. The paper's algorithm alone is measured on the same
pings: its false alarms come from bottom speckle, which is what the confirmation removes.
"""

from __future__ import annotations

import pytest

from seatandem.bench.perception import evaluate_lidar, evaluate_sonar
from seatandem.perception.config import DetectionConfig


def _sonar_checks(paper, ours):
    assert ours.eligible >= 400  # 200 scenes x 3 scored sweeps, minus sweeps with the buoy outside 2-9 m
    assert ours.detect_rate_pct >= 95.0
    assert ours.median_error_m <= 0.3
    assert ours.false_per_sweep <= 0.05
    # the paper's algorithm alone has the shallow-lake false alarms (the reason for the confirmation)
    assert paper.false_per_sweep > 5 * max(ours.false_per_sweep, 0.01)
    print("paper:", paper.as_dict(), "\nconfirmed:", ours.as_dict())


def test_sonar_buoy_detection_over_200_random_lake_scenes():
    paper, ours = evaluate_sonar(n_scenes=200, seed=7, n_sweeps=5)
    _sonar_checks(paper, ours)


@pytest.mark.slow
def test_sonar_buoy_detection_over_1000_random_lake_scenes():
    paper, ours = evaluate_sonar(n_scenes=1000, seed=8, n_sweeps=5)
    _sonar_checks(paper, ours)


def test_lidar_boat_localized_within_0p5_m_in_95_percent_of_scans():
    paper, ours = evaluate_lidar(n_scenes=100, seed=9, n_frames=4)
    assert ours.detect_rate_pct >= 95.0 and paper.detect_rate_pct >= 95.0
    assert ours.false_per_sweep == 0.0


def test_rain_clutter_makes_no_targets_with_the_last_echo():
    paper, ours = evaluate_lidar(n_scenes=60, seed=10, n_frames=4, rain_prob=0.1)
    assert ours.detect_rate_pct >= 95.0
    assert ours.false_targets == 0
    # the paper's algorithm alone (no split, min points or confirmation) turns the clutter into targets
    assert paper.false_per_sweep > 1.0
    # and the first echo hides the boat behind the clutter
    _, first = evaluate_lidar(n_scenes=60, seed=10, n_frames=4, rain_prob=0.1,
                              cfg=DetectionConfig(lidar_echo="first"))
    assert first.detect_rate_pct < ours.detect_rate_pct


@pytest.mark.slow
def test_lidar_quality_over_500_scenes_with_and_without_rain():
    for rain in (0.0, 0.1):
        _, ours = evaluate_lidar(n_scenes=500, seed=11, n_frames=4, rain_prob=rain)
        assert ours.detect_rate_pct >= 95.0 and ours.false_per_sweep <= 0.01
