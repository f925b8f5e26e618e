"""Transfer-function identification (estimation.transfer): exact ZOH discretisation with a dead
time, NRMSE fit, output-error identification of the paper's Eq 10 and Eq 12 (Fig 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

from seatandem.errors import EstimationError
from seatandem.estimation.transfer import (companion, identify_from_log, identify_tf, nrmse_fit, simulate_lti,
                                           zoh_delay_matrices)
from seatandem.vehicles.waterjet import WaterjetParams

from .conftest import calm_log


def test_nrmse_fit_is_matlabs_definition():
    # fit = 100 (1 - ||y - yhat|| / ||y - mean y||) (Ljung 1999; MATLAB compare), worked by hand:
    y = np.array([0.0, 1.0, 2.0, 3.0])
    yhat = np.array([0.0, 1.0, 2.0, 2.0])
    assert nrmse_fit(y, yhat) == pytest.approx(100 * (1 - 1.0 / math.sqrt(5.0)))
    assert nrmse_fit(y, y) == 100.0
    assert nrmse_fit(y, np.full(4, y.mean())) == pytest.approx(0.0)
    with pytest.raises(EstimationError, match="constant"):
        nrmse_fit(np.ones(5), np.ones(5))


def test_zoh_integer_delay_matches_scipy_cont2discrete():
    # Eq 10 in companion form, no delay: Phi, Gamma equal scipy's ZOH discretisation.
    A, B = companion(np.array([3.499, 1.828]))
    phi, g0, g1, d, f = zoh_delay_matrices(A, B, 0.05, 0.0)
    Ad, Bd, *_ = signal.cont2discrete((A, B[:, None], np.eye(2), np.zeros((2, 1))), 0.05, method="zoh")
    assert np.allclose(phi, Ad, atol=1e-14) and np.allclose(g0, Bd[:, 0], atol=1e-14)
    assert d == 0 and f == 0.0 and not np.any(g1)


def test_fractional_delay_is_exact_against_a_fine_grid():
    # A 0.25 s dead time on a 0.1 s grid (2.5 samples) equals the same system simulated on a
    # 0.05 s grid (5 whole samples) with the input held over each 0.1 s (Astrom & Wittenmark Sec 2.3).
    rng = np.random.default_rng(3)
    u = rng.uniform(-9325, 9325, 300)
    A, B, C = np.array([[-10.0]]), np.array([-10.0]), np.array([1.0])
    y_coarse = simulate_lti(A, B, C, 0.0, 0.1, 0.25, u)
    y_fine = simulate_lti(A, B, C, 0.0, 0.05, 0.25, np.repeat(u, 2))
    assert np.allclose(y_coarse, y_fine[::2], atol=1e-8)


@settings(max_examples=25)
@given(quarter_samples=st.integers(0, 12), pole=st.floats(0.5, 20.0), seed=st.integers(0, 1000))
def test_fractional_delay_property(quarter_samples, pole, seed):
    # Any delay of j/4 samples on grid dt equals whole samples on the grid dt/4 (input held 4 sub-steps).
    u = np.random.default_rng(seed).normal(0, 1, 80)
    A, B, C = np.array([[-pole]]), np.array([pole]), np.array([1.0])
    delay = quarter_samples * 0.1 / 4
    y = simulate_lti(A, B, C, 0.3, 0.1, delay, u)
    y4 = simulate_lti(A, B, C, 0.3, 0.025, delay, np.repeat(u, 4))
    assert np.allclose(y, y4[::4], atol=1e-9)


def test_eq10_step_response_matches_paper_notes():
    # PAPER_NOTES: Eq 10 step y(0.5 s) = 0.777, y(1 s) = 0.904, y(2 s) = 0.964 (31.7 % at once).
    wj = WaterjetParams.paper()
    A, B, C, D = wj.rpm_state_space
    u = np.r_[0.0, np.ones(400)]
    y = simulate_lti(A, B, C, D, 0.005, 0.0, u, before=False)
    assert y[1] == pytest.approx(0.317, abs=1e-3)
    assert y[1 + 100] == pytest.approx(0.777, abs=2e-3)
    assert y[1 + 200] == pytest.approx(0.904, abs=2e-3)
    assert y[1 + 400 - 1] == pytest.approx(0.964, abs=3e-3)


def test_must_show_rpm_transfer_function_eq10(must_show_log):
    # Must show: from the 10-minute 20 Hz log, f(Joy_u) -> n_rpm (2 poles, 2 zeros) fits >= 95 %
    # and recovers Eq 10 (numerator 0.317 s^2 + 2.793 s + 1.828, denominator s^2 + 3.499 s + 1.828).
    fit = identify_from_log(must_show_log, "n_rpm")
    assert (fit.n_poles, fit.n_zeros) == (2, 2)
    assert fit.fit_pct >= 95.0
    assert abs(fit.delay_s - 0.0) <= 0.02
    assert fit.dc_gain == pytest.approx(1.0, abs=0.01)  # PAPER_NOTES: DC gain exactly 1
    truth = dict(zip(fit.param_names, (0.317, 2.793, 1.828, 3.499, 1.828)))
    for name, v, hw in zip(fit.param_names, fit.params, fit.ci95):
        if name in truth:
            assert v == pytest.approx(truth[name], rel=0.08), name
            assert abs(v - truth[name]) <= 3.0 * hw, name  # within ~3 sigma: the intervals are honest


def test_must_show_nozzle_transfer_function_eq12(must_show_log):
    # Must show: f(Joy_r) -> p_nozzle, first order: Eq 12 = -exp(-0.25 s) / (0.1 s + 1): fit >= 95 %,
    # the 0.25 s dead time within 0.02 s, and the truth inside the reported 95 % intervals (3 sigma).
    fit = identify_from_log(must_show_log, "p_nozzle")
    assert fit.fit_pct >= 95.0
    assert abs(fit.delay_s - 0.25) <= 0.02
    assert fit.dc_gain == pytest.approx(-1.0, abs=0.01)
    assert 1.0 / fit.den[1] == pytest.approx(0.1, rel=0.05)
    assert abs(fit.delay_s - 0.25) <= 1.5 * max(fit.delay_ci95, 1e-3)
    s = fit.summary()
    assert s["delay_ci95_s"][0] <= fit.delay_s <= s["delay_ci95_s"][1]


def test_nozzle_at_gps_rate_has_fractional_delay():
    # At 10 Hz the 0.25 s dead time is 2.5 samples: the fractional-delay discretisation finds it.
    log = calm_log(2, minutes=5.0, rate_hz=10.0)
    fit = identify_from_log(log, "p_nozzle")
    assert abs(fit.delay_s - 0.25) <= 0.02
    assert fit.fit_pct >= 95.0


def test_raw_joystick_input_option_gives_worse_fit_than_table2(must_show_log):
    # The paper's TFs act on the Table 2 lookup; from the raw joystick the (non-linear) lookup is
    # missing, so a linear TF fits worse. Both are offered.
    table2 = identify_from_log(must_show_log, "p_nozzle")
    raw = identify_from_log(must_show_log, "p_nozzle", input_map="none")
    assert raw.input_map == "none" and table2.input_map == "table2"
    assert raw.fit_pct < table2.fit_pct


def test_order_and_zeros_are_the_users_choice():
    rng = np.random.default_rng(4)
    u = np.repeat(rng.uniform(0, 1, 60), 40)
    A, B = companion(np.array([2.0]))
    y = simulate_lti(A, B, np.array([2.0]), 0.0, 0.05, 0.4, u) + rng.normal(0, 0.005, u.size)
    fit = identify_tf(u, y, 0.05, 1, 0, max_delay_s=1.0)
    assert fit.num[-1] == pytest.approx(2.0, rel=0.02) and fit.den[1] == pytest.approx(2.0, rel=0.02)
    assert abs(fit.delay_s - 0.4) < 0.02
    fit2 = identify_tf(u, y, 0.05, 2, 1, max_delay_s=1.0)  # over-parametrised still fits
    assert fit2.fit_pct >= fit.fit_pct - 0.5
    with pytest.raises(EstimationError, match="zeros"):
        identify_tf(u, y, 0.05, 1, 2)
    with pytest.raises(EstimationError, match="poles"):
        identify_tf(u, y, 0.05, 0, 0)


def test_constant_input_is_no_excitation():
    u = np.full(2000, 1110.0)
    y = np.random.default_rng(0).normal(1110.0, 5.0, 2000)
    with pytest.raises(EstimationError, match="no excitation in f\\(joy_u\\)"):
        identify_tf(u, y, 0.05, 2, 2, input_name="f(joy_u)", output_name="n_rpm")
