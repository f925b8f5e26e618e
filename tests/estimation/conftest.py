"""Shared logs for the estimation tests (module-level caches keep the default suite short)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from seatandem.estimation.fieldtest import FieldTestConfig, make_fieldtest_log
from seatandem.estimation.hull import estimate_hull


@functools.lru_cache(maxsize=None)
def calm_log(seed: int, minutes: float = 10.0, rate_hz: float = 20.0):
    """Issue 9's "Must show" log: the paper's model, u noise 0.05 m/s, r noise 0.005 rad/s, 20 Hz, 10 min."""
    return make_fieldtest_log(FieldTestConfig.calm(minutes=minutes, rate_hz=rate_hz, truth=True),
                              np.random.default_rng(seed))


@functools.lru_cache(maxsize=None)
def calm_fit(seed: int):
    return estimate_hull(calm_log(seed), rng=np.random.default_rng(100 + seed))


@pytest.fixture(scope="session")
def must_show_log():
    return calm_log(1)


@pytest.fixture(scope="session")
def must_show_fit():
    return calm_fit(1)
