"""k-of-n sweep-to-sweep confirmation (beyond the paper) and the sonar stream detector."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.messages import Odometry, SonarBeam, Target
from seatandem.perception.config import DetectionConfig
from seatandem.perception.confirmation import TargetConfirmer
from seatandem.perception.sonar import SonarDetector


def T(n, e, hits=3):
    return Target(0.0, "ned", n, e, hits=hits)


def test_k_of_n_confirms_a_steady_target_and_not_a_random_one():
    c = TargetConfirmer(k=3, n=4, gate_m=0.5)
    assert c.update([T(5, 5), T(1, 1)], 1) == []
    assert c.update([T(5.1, 5), T(3, -2)], 2) == []
    out = c.update([T(4.9, 5.1), T(-2, 4)], 3)
    assert len(out) == 1 and out[0].confirmations == 3
    assert (out[0].north, out[0].east) == pytest.approx((5.0, 5.033), abs=1e-2)
    # missed once: still 3 of the last 4
    assert len(c.update([], 4)) == 1
    # missed twice: 2 of the last 4 -> no longer reported
    assert c.update([], 5) == []
    ids = {t.target_id for t in c.update([T(5, 5)], 6)}
    assert len(ids) <= 1


def test_gate_separates_two_targets():
    c = TargetConfirmer(k=2, n=2, gate_m=0.5)
    c.update([T(0, 0), T(0, 1.0)], 1)
    out = c.update([T(0.1, 0), T(0, 1.1)], 2)
    assert len(out) == 2 and len({t.target_id for t in out}) == 2


@pytest.mark.parametrize("kw", [dict(k=0), dict(k=5, n=4), dict(n=0), dict(gate_m=0.0), dict(gate_m=math.inf)])
def test_confirmer_validates(kw):
    with pytest.raises(ConfigError):
        TargetConfirmer(**kw)


R = (np.arange(200) + 0.5) * 10.0 / 200


def _beam(t, bearing, peak_m=None):
    i = np.zeros(200, np.uint8)
    if peak_m is not None:
        i[int(peak_m / 0.05)] = 200
    return SonarBeam(t, "auv/sonar", bearing, R, i, 10.0)


def test_sonar_detector_splits_sweeps_at_the_sector_reversal_and_uses_each_pings_pose():
    det = SonarDetector(DetectionConfig(confirm=False))
    bearings = np.radians(np.arange(-45, 45.01, 1.8))
    sweeps = []
    t = 0.0
    for b in list(bearings) + list(bearings[-2::-1]):
        # the target at (5, 0) NED; the vehicle drifts north 0.01 m per ping, heading north
        pose = Odometry(t, "ned", north=0.01 * t * 100, east=0.0, yaw=0.0)
        peak = 5.0 - pose.north if abs(b) < 0.02 else None
        out = det.add(_beam(t, b, peak), pose)
        if out is not None:
            sweeps.append(out)
        t += 0.01
    sweeps.append(det.flush())
    assert [len(s.bearings) for s in sweeps] == [51, 50]
    for s in sweeps:
        assert len(s.targets) == 1
        assert (s.targets[0].north, s.targets[0].east) == pytest.approx((5.0, 0.0), abs=0.06)


def test_sonar_detector_skips_and_counts_bad_beams():
    det = SonarDetector(DetectionConfig(confirm=False))
    good = _beam(0.0, 0.0, 5.0)
    bad = [SonarBeam(0.1, "s", 0.01, R, np.zeros(10, np.uint8)),  # mismatched lengths
           SonarBeam(0.2, "s", 0.02, np.zeros(0), np.zeros(0, np.uint8)),  # empty
           SonarBeam(0.3, "s", 0.03, R, np.full(200, np.nan)),  # NaN intensities
           SonarBeam(0.4, "s", 0.04, R, np.full(200, 999.0)),  # out of range
           SonarBeam(0.5, "s", float("nan"), R, np.zeros(200, np.uint8))]  # NaN bearing
    assert det.add(good, (0, 0, 0)) is None
    for b in bad:
        assert det.add(b, (0, 0, 0)) is None
    assert det.add(_beam(0.6, 0.05), (0, 0, float("nan"))) is None  # NaN pose
    assert det.skipped == 6 and det.last_error
    sw = det.flush()
    assert sw.skipped == 6 and len(sw.bearings) == 1 and len(sw.targets) == 1


def test_continuous_rotation_sweeps_close_after_a_full_turn():
    det = SonarDetector(DetectionConfig(confirm=False))
    step = math.radians(3.6)
    n = 0
    for k in range(250):
        if det.add(_beam(k * 0.01, (k * step + math.pi) % (2 * math.pi) - math.pi), (0, 0, 0)) is not None:
            n += 1
    assert n == 2  # 100 steps per turn
