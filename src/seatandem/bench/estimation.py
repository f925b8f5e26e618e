"""Benchmarks of estimation (issue 9): `estimate_usv_s`, the full hull estimate (current check,
equation-error guess, output-error fits with 4 starts per axis, covariances, the two first-order
SI comparison models) of a 10-minute log at 20 Hz, in seconds (median of repeats, one core:
the estimator runs BLAS single-threaded). `estimate_tf_s`: both waterjet transfer functions
(Eq 10 with its delay search and Eq 12) from the same log."""

from __future__ import annotations

import statistics
import time

import numpy as np

from . import benchmark


def _log(minutes: float):
    from ..estimation.fieldtest import FieldTestConfig, make_fieldtest_log

    return make_fieldtest_log(FieldTestConfig.calm(minutes=minutes, rate_hz=20.0), np.random.default_rng(1))


def _median_s(fn, repeat: int) -> float:
    fn()  # warm-up: numba kernels, caches
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


@benchmark("estimate_usv_s", "s", 10.0, "lower")
def estimate_usv_s(quick: bool) -> float:
    """Hull estimate (usv3dof) of a 10-minute, 20 Hz log [s]; quick: a 1.1-minute log, once."""
    from ..estimation.hull import estimate_hull

    log = _log(1.1 if quick else 10.0)
    return _median_s(lambda: estimate_hull(log, rng=np.random.default_rng(0)), 1 if quick else 5)


@benchmark("estimate_tf_s", "s", 10.0, "lower")
def estimate_tf_s(quick: bool) -> float:
    """Eq 10 and Eq 12 transfer functions (delay searched to 1 s) from a 10-minute, 20 Hz log [s]."""
    from ..estimation.transfer import identify_from_log

    log = _log(1.1 if quick else 10.0)
    return _median_s(lambda: [identify_from_log(log, "n_rpm"), identify_from_log(log, "p_nozzle")],
                     1 if quick else 3)
