"""The AJ245 waterjet model against the paper's Tables 1-2 and Eqs 9-13 (PAPER_NOTES.md values)."""

import math

import numpy as np
import pytest
from scipy import signal

from seatandem.errors import ConfigError
from seatandem.integrate import simulate
from seatandem.vehicles.waterjet import (KNOT, NOZZLE_ANGLE_PER_P, NOZZLE_SIGN, WaterjetParams, jet_forces,
                                         nozzle_efficiency, thrust_force, validate_joystick)

WJ = WaterjetParams.paper()


def test_table1_fit_is_exact():
    # Table 1: 2, 4, 6 kt -> 2.00, 1.85, 1.70 kN at 1800 rpm: F = 2150 - 145.788 u (PAPER_NOTES).
    assert math.isclose(WJ.thrust_f0_n, 2150.0, rel_tol=1e-9)
    assert math.isclose(WJ.thrust_f1_ns_per_m, 145.788, rel_tol=1e-5)
    for kt, f in ((2, 2000), (4, 1850), (6, 1700)):
        assert math.isclose(thrust_force(1800.0, kt * KNOT, WJ.thrust_f0_n, WJ.thrust_f1_ns_per_m, 1800.0), f, rel_tol=1e-9)


def test_affinity_law_eq9():
    f1 = thrust_force(1200.0, 1.0, 2150.0, 145.788, 1800.0)
    f2 = thrust_force(2400.0, 1.0, 2150.0, 145.788, 1800.0)
    assert math.isclose(f2 / f1, (2400 / 1200) ** 2)


def test_table2_lookups_interpolate_and_clamp():
    np.testing.assert_allclose(WJ.rpm_command([400, 450, 1000, 0, 1200]), [690, 805, 1820, 690, 1820])
    np.testing.assert_allclose(WJ.nozzle_command([0, 50, 100, 400, -400, 1000]), [0, 1175, 2337.5, 9325, -9325, 9325])
    np.testing.assert_allclose(WJ.joy_u_for_rpm(WJ.rpm_command([450, 733])), [450, 733])
    np.testing.assert_allclose(WJ.joy_r_for_nozzle(WJ.nozzle_command([-170, 330])), [-170, 330])


def test_eq10_step_response():
    # Eq 10: DC gain 1, poles -0.639, -2.860, 31.7 % at once; y(0.5) = 0.777, y(1) = 0.904, y(2) = 0.964.
    num, (a1, a0) = WJ.rpm_num, WJ.rpm_den
    poles = np.sort(np.roots([1.0, a1, a0]).real)
    np.testing.assert_allclose(poles, [-2.860, -0.639], atol=1e-3)
    A, B, C, D = WJ.rpm_state_space
    assert math.isclose(D, 0.317)
    assert math.isclose(-C @ np.linalg.solve(A, B) + D, 1.0, rel_tol=1e-12)

    def f(t, x, u, p):
        return A @ x + B * u

    t, xs = simulate(f, np.zeros(2), lambda t: 1.0, None, dt=0.001, t_end=2.0)
    y = xs @ C + D
    for tq, yq in ((0.5, 0.777), (1.0, 0.904), (2.0, 0.964)):
        assert abs(np.interp(tq, t, y) - yq) < 0.005
    # and scipy's own step response of the same transfer function
    ts, ys = signal.step(signal.TransferFunction(list(num), [1.0, a1, a0]), T=[0.0, 1.0])
    assert abs(ys[-1] - 0.904) < 0.005


def test_eq11_efficiency_uses_abs_p():
    assert nozzle_efficiency(0.0, 1.0, WJ.eff_b) == 1.0
    assert math.isclose(nozzle_efficiency(10000.0, 1.0, WJ.eff_b), 0.40, abs_tol=0.001)
    assert nozzle_efficiency(-10000.0, 1.0, WJ.eff_b) == nozzle_efficiency(10000.0, 1.0, WJ.eff_b) <= 1.0


def test_eq13_forces_and_turn_direction_convention():
    # A starboard command gives P < 0 (Eq 12's gain -1); alpha = -25 deg P / 10000 > 0: tau_r > 0.
    assert NOZZLE_SIGN == -1.0
    p = NOZZLE_SIGN * WJ.nozzle_command(400.0)
    assert p == -9325.0
    assert math.isclose(math.degrees(NOZZLE_ANGLE_PER_P * p), 23.3125)
    tau_u, tau_r = jet_forces(1000.0, 1000.0, p, p, 1.0, WJ.eff_b, NOZZLE_ANGLE_PER_P, 2.4)
    eta = math.exp(WJ.eff_b * 9325)
    assert math.isclose(tau_u, 2000 * eta)
    assert math.isclose(tau_r, 2.4 * math.sin(math.radians(23.3125)) * 2000 * eta)
    assert tau_r > 0


def test_validation():
    with pytest.raises(ConfigError, match="joy_u"):
        validate_joystick(1200.0, 0.0)
    with pytest.raises(ConfigError, match="finite"):
        validate_joystick(float("nan"), 0.0)
    with pytest.raises(ConfigError, match="rpm_den"):
        WaterjetParams(rpm_den=(-1.0, 1.0))
    with pytest.raises(ConfigError, match="joy_u_table"):
        WaterjetParams(joy_u_table=(400.0, 300.0, 500.0, 600.0, 700.0, 800.0, 900.0))
