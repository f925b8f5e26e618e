"""Synthetic field-test logs (estimation.fieldtest)."""

from __future__ import annotations

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.estimation.fieldtest import FieldTestConfig, make_fieldtest_log


def test_reproducible_from_the_seed_and_different_across_seeds():
    cfg = FieldTestConfig(minutes=1.0)
    a = make_fieldtest_log(cfg, np.random.default_rng(1))
    b = make_fieldtest_log(cfg, np.random.default_rng(1))
    c = make_fieldtest_log(cfg, np.random.default_rng(2))
    assert np.array_equal(a.u, b.u) and np.array_equal(a.joy_u, b.joy_u)
    assert not np.array_equal(a.joy_u, c.joy_u)


def test_gps_velocities_are_over_ground_with_the_current():
    # Section 4.3: the current flows to the south; the paper's hull has no sway, so the sway over
    # ground is the current in body axes: v = -V_N sin psi + V_E cos psi.
    cfg = FieldTestConfig(minutes=2.0, current_mps=0.2, wind_mps=0.0, truth=True, sigma_u=0.0)
    log = make_fieldtest_log(cfg, np.random.default_rng(4))
    vn, ve = -0.2, 0.0
    psi_true = np.unwrap(log.yaw)  # yaw noise 0.003 rad
    assert np.allclose(log.extra["v_true"], -vn * np.sin(psi_true) + ve * np.cos(psi_true), atol=0.004)  # 0.2 m/s x 0.003 rad yaw noise, 6 sigma
    assert np.allclose(log.u - log.extra["u_water"], vn * np.cos(psi_true) + ve * np.sin(psi_true), atol=0.004)  # 0.2 m/s x 0.003 rad yaw noise, 6 sigma


def test_noise_levels_are_the_configured_ones():
    cfg = FieldTestConfig.calm(minutes=5.0, truth=True)
    log = make_fieldtest_log(cfg, np.random.default_rng(5))
    assert np.std(log.u - log.extra["u_true"]) == pytest.approx(0.05, rel=0.05)
    assert np.std(log.r - log.extra["r_true"]) == pytest.approx(0.005, rel=0.05)
    assert log.dt == pytest.approx(0.05) and log.duration_s == pytest.approx(300.0)


def test_joystick_is_like_fig3_steps_within_range():
    log = make_fieldtest_log(FieldTestConfig(minutes=10.0), np.random.default_rng(6))
    assert log.joy_u.min() >= 400 and log.joy_u.max() <= 1000
    assert np.abs(log.joy_r).max() <= 400
    assert 10 <= np.count_nonzero(np.diff(log.joy_u)) <= 80  # steps held for seconds
    assert np.count_nonzero(np.diff(log.joy_r)) >= 20


def test_config_is_validated():
    with pytest.raises(ConfigError, match="rate_hz must divide"):
        FieldTestConfig(rate_hz=3.0)
    with pytest.raises(ConfigError, match="minutes"):
        FieldTestConfig(minutes=0.1)
    with pytest.raises(ConfigError, match="sigma_u"):
        FieldTestConfig(sigma_u=-1.0)
