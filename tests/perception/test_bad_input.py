"""Bad input never escapes as a numpy exception: a clear InputError, or skipped and counted (stream)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from seatandem.errors import InputError
from seatandem.messages import LidarScan, SonarBeam
from seatandem.perception.config import DetectionConfig
from seatandem.perception.detection import beam_peak, localize_targets, sweep_peaks
from seatandem.perception.lidar import LidarDetector, lidar_targets
from seatandem.perception.sonar import SonarDetector

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
arrays = hnp.arrays(np.float64, st.integers(0, 40), elements=floats)


@given(arrays, arrays)
def test_beam_peak_returns_a_range_or_nan_or_raises_input_error(r, i):
    try:
        v = beam_peak(r, i)
    except InputError:
        return
    assert math.isnan(v) or v in set(r.tolist())


@given(hnp.arrays(np.float64, st.tuples(st.integers(0, 5), st.integers(0, 30)), elements=floats),
       hnp.arrays(np.float64, st.integers(0, 30), elements=floats))
def test_sweep_peaks_only_input_errors(i, r):
    try:
        out = sweep_peaks(r, i)
    except InputError:
        return
    assert out.shape == (i.shape[0],)


@given(hnp.arrays(np.float64, st.tuples(st.integers(0, 30), st.integers(1, 3)), elements=floats),
       hnp.arrays(np.float64, st.integers(0, 4), elements=floats))
def test_localize_only_input_errors(p, pose):
    for fast in (True, False):
        try:
            out = localize_targets(p, pose, 1.0, fast=fast)
        except InputError:
            continue
        assert all(math.isfinite(t.north) and math.isfinite(t.east) for t in out)


@given(arrays, hnp.arrays(np.float64, st.integers(0, 40), elements=st.floats(-10, 300)), floats)
def test_sonar_detector_never_raises_on_bad_beams(r, i, bearing):
    det = SonarDetector(DetectionConfig(confirm=False))
    det.add(SonarBeam(0.0, "s", bearing, r, i), (0.0, 0.0, 0.0))
    sw = det.flush()
    assert det.skipped + (0 if sw is None else len(sw.bearings)) == 1


@given(hnp.arrays(np.float64, st.tuples(st.integers(1, 3), st.integers(0, 20)), elements=floats),
       hnp.arrays(np.float64, st.tuples(st.integers(1, 3), st.integers(0, 20)), elements=floats))
def test_lidar_only_input_errors_and_the_detector_skips(r, q):
    scan = LidarScan(0.0, "l", 0, 0.0, -1.0, 0.01, r, q)
    try:
        lidar_targets([scan], [(0.0, 0.0, 0.0)])
    except InputError:
        pass
    det = LidarDetector(DetectionConfig(confirm=False))
    det.add(scan, (0.0, 0.0, 0.0))
    fr = det.flush()
    assert det.skipped + (0 if fr is None else len(fr.scans)) == 1
