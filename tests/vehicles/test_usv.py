"""The paper's USV model: Eqs 1-13, Tables 1-4, with the PAPER_NOTES.md reference values."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem.errors import ConfigError
from seatandem.integrate import rk4_step
from seatandem.vehicles.environment import Current, Wind
from seatandem.vehicles.usv import (IX_NOZ_P, IX_PSI, IX_R, IX_U, NU, NX, Usv, UsvParams, steady_surge,
                                    steady_yaw_rate, usv_dynamics)
from seatandem.vehicles.usv_card import model_card, surge_step_times

P = UsvParams.paper()


def test_iz_from_eqs_3_to_5():
    # Eq 3: 1100*2.16^2 + (2400*0.3/3)*2.4^2 = 6514.56; Eq 4: 12293.12; Eq 5: x 0.6.
    assert math.isclose(P.I_z_rear, 6514.56, abs_tol=1e-9)
    assert math.isclose(P.I_z_front, 12293.12, abs_tol=1e-9)
    assert abs(P.I_z - 11284.608) <= 0.01


def test_steady_surge_full_joystick():
    assert abs(steady_surge(P, 1000.0) / 3.276 - 1) <= 0.01


def test_steady_yaw_full_joystick_full_nozzle():
    assert abs(steady_surge(P, 1000.0, 400.0) - 2.227) < 0.005
    assert abs(steady_yaw_rate(P, 1000.0, 400.0) / 0.304 - 1) <= 0.02


def test_simulation_reaches_the_analytic_steady_state():
    boat = Usv(dt=0.05)
    boat.reset(joy_u=1000.0)
    for _ in range(1200):  # 60 s
        x = boat.step(1000.0, 400.0)
    assert abs(x[IX_U] - steady_surge(P, 1000.0, 400.0)) < 1e-4
    assert abs(x[IX_R] - steady_yaw_rate(P, 1000.0, 400.0)) < 1e-4
    np.testing.assert_allclose(boat.rpm, [1820.0, 1820.0], atol=1e-3)
    np.testing.assert_allclose(boat.nozzle, [-9325.0, -9325.0], atol=1e-3)


def test_positive_yaw_command_turns_to_starboard():
    boat = Usv(dt=0.05)
    boat.reset(u=2.0, joy_u=800.0)
    for _ in range(100):
        x = boat.step(800.0, 200.0)
    assert x[IX_R] > 0.05 and x[IX_PSI] > 0.2  # heading increases: clockwise, to starboard
    boat.reset(u=2.0, joy_u=800.0)
    for _ in range(100):
        x = boat.step(800.0, -200.0)
    assert x[IX_R] < -0.05


def test_nozzle_dead_time_is_exact():
    # Eq 12: nothing moves for 0.25 s after a step, then first order with tau = 0.1 s.
    boat = Usv(dt=0.01)
    boat.reset(u=1.0, joy_u=600.0)
    p = []
    for _ in range(60):
        boat.step(600.0, 400.0)
        p.append(boat.nozzle[0])
    p = np.array(p)
    assert np.all(p[:25] == 0.0)  # steps ending at 0.01 .. 0.25 s
    assert p[25] < -100  # moving after 0.26 s
    # at 0.25 + 0.1 s the first-order lag is at 63 %
    assert abs(p[34] / -9325 - (1 - math.exp(-1))) < 0.01


@settings(max_examples=25)
@given(u0=st.floats(-3.0, 5.0), r0=st.floats(-0.8, 0.8), psi0=st.floats(-3.0, 3.0),
       cur=st.floats(0.0, 0.5), cdir=st.floats(0, 360))
def test_zero_input_loses_kinetic_energy_monotonically(u0, r0, psi0, cur, cdir):
    # The Table 4 sign trap (PAPER_NOTES): with tau = 0 the hull must only lose energy.
    x = np.zeros(NX)
    x[IX_U], x[IX_R], x[IX_PSI] = u0, r0, psi0
    u = np.zeros(NU)
    u[4:6] = Current(cur, cdir).ned[:2]
    ke_prev = math.inf
    for k in range(400):
        ke = 0.5 * P.mass_surge * x[IX_U] ** 2 + 0.5 * P.inertia_yaw * x[IX_R] ** 2
        assert ke <= ke_prev + 1e-12
        ke_prev = ke
        x = rk4_step(usv_dynamics, 0.0, x, u, P, 0.05)  # rpm and nozzle at zero: no thrust


def test_batch_and_single_agree():
    rng = np.random.default_rng(3)
    n = 16
    boats = Usv(dt=0.05, batch=n, current=Current(0.3, 200.0), wind=Wind(6.0, 225.0))
    ju = rng.uniform(400, 1000, n)
    jr = rng.uniform(-400, 400, n)
    boats.reset(u=1.0, joy_u=500.0)
    singles = []
    for i in range(n):
        b = Usv(dt=0.05, current=Current(0.3, 200.0), wind=Wind(6.0, 225.0))
        b.reset(u=1.0, joy_u=500.0)
        singles.append(b)
    for _ in range(200):
        boats.step(ju, jr)
        for i, b in enumerate(singles):
            b.step(ju[i], jr[i])
    np.testing.assert_allclose(boats.state, np.array([b.state for b in singles]), rtol=0, atol=1e-12)


def test_fused_fast_path_matches_public_dynamics_with_generic_rk4():
    # The numba fused RK4 (with its series for sin/cos/exp) against integrate.rk4_step on the
    # public f(t, x, u, p) with libm functions: same trajectory to 1e-9.
    boat = Usv(dt=0.05, current=Current(0.2, 90.0), wind=Wind(8.0, 300.0))
    boat.reset(u=2.0, r=0.1, joy_u=900.0)
    x = boat.state.copy()
    for k in range(300):
        jr = 300.0 if (k // 50) % 2 else -250.0
        boat.step(900.0, jr)
        u = boat._u[0].copy()
        x = rk4_step(_reference_f, 0.0, x, u, P, 0.05)
        np.testing.assert_allclose(boat.state, x, rtol=1e-9, atol=1e-9)


def _reference_f(t, x, u, p):
    """An independent numpy transcription of Eqs 1, 9-13 with libm sin/cos/exp (test oracle)."""
    wj = p.waterjet
    A, B, C, D = wj.rpm_state_space
    psi, ur, vr, r = x[2], x[3], x[4], x[5]
    n_p = max(C @ x[6:8] + D * u[0], 0.0)
    n_s = max(C @ x[8:10] + D * u[1], 0.0)
    f = max(wj.thrust_f0_n - wj.thrust_f1_ns_per_m * ur, 0.0) / wj.thrust_n_ref_rpm**2
    pp, ps = np.clip(x[10:12], -1e4, 1e4)
    eta_p, eta_s = math.exp(wj.eff_b * abs(pp)), math.exp(wj.eff_b * abs(ps))
    a = -math.radians(25) / 1e4
    tp, ts = f * n_p**2 * eta_p, f * n_s**2 * eta_s
    tau_u = tp + ts
    tau_r = p.l_pivot * (math.sin(a * pp) * tp + math.sin(a * ps) * ts)
    c, s = math.cos(psi), math.sin(psi)
    uw, vw = c * u[6] + s * u[7], -s * u[6] + c * u[7]
    urw, vrw = -uw, -vw
    vrel = math.hypot(urw, vrw)
    gam = -math.atan2(vrw, urw)
    xw = -p.windage.kx * vrel**2 * math.cos(gam)
    nw = p.windage.kn * vrel**2 * math.sin(2 * gam)
    dx = np.zeros(12)
    dx[0] = c * ur - s * vr + u[4]
    dx[1] = s * ur + c * vr + u[5]
    dx[2] = r
    dx[3] = (tau_u + xw - float(p.surge_damping(ur))) / p.mass_surge
    dx[5] = (tau_r + nw - float(p.yaw_damping(r))) / p.inertia_yaw
    dx[6:8] = A @ x[6:8] + B * u[0]
    dx[8:10] = A @ x[8:10] + B * u[1]
    dx[10:12] = (-np.array(u[2:4]) - x[10:12]) / wj.nozzle_tau_s
    return dx


def test_current_makes_the_boat_drift():
    boat = Usv(dt=0.05, current=Current(0.5, 90.0))
    boat.reset()
    for _ in range(200):
        x = boat.step(0.0, 0.0)
    # engines at idle push north (psi = 0) while the current carries the boat east at 0.5 m/s
    assert abs(x[1] - 0.5 * 10.0) < 1e-6


def test_jet_failure_halves_the_thrust_and_keeps_the_other_jet():
    boat = Usv(dt=0.05)
    boat.reset(joy_u=800.0)
    boat.fail_jet("port")
    for _ in range(600):
        boat.step(800.0, 0.0)
    assert boat.rpm[0] < 1.0 and abs(boat.rpm[1] - 1480.0) < 1e-3
    assert boat.state[IX_U] < steady_surge(P, 800.0) * 0.8


def test_parameter_validation_names_the_field():
    with pytest.raises(ConfigError, match="X_uu"):
        UsvParams(X_uu=315.45)  # Table 4's printed sign: negative damping is rejected
    with pytest.raises(ConfigError, match="dt"):
        Usv(dt=0.03)  # does not divide the 0.25 s dead time


def test_model_card_keys_and_step_times():
    card = model_card()
    for k in ("I_z", "u_ss_full_mps", "r_ss_full_nozzle_radps", "surge_t63_s", "surge_t95_s"):
        assert k in card
    # Surge step Joy_u 400 -> 1000 (PAPER_NOTES: 63 % at 3.97 s, 95 % at 9.98 s; an independent
    # scipy solve_ivp of the same equations gives 3.945 s and 9.977 s).
    t63, t95 = surge_step_times(P)
    assert abs(t63 - 3.95) < 0.05 and abs(t95 - 9.98) < 0.05


def test_outputs_right_after_reset_are_the_steady_state():
    # Reported by the estimation work: before the first step the rpm output read 471, not 690.
    boat = Usv(dt=0.05)
    boat.reset(joy_u=0.0)
    np.testing.assert_allclose(boat.rpm, [690.0, 690.0])
    boat.reset(u=2.0, joy_u=800.0, joy_r=-200.0)
    np.testing.assert_allclose(boat.rpm, [1480.0, 1480.0])
    np.testing.assert_allclose(boat.nozzle, [4665.0, 4665.0])


def test_reversing_bucket_astern_neutral_and_pivot_turn():
    # beyond the paper (WaterjetParams.with_bucket): Joy_u 0..400 works the bucket at the 690 rpm idle
    pb = P.with_(waterjet=P.waterjet.with_bucket(0.5))
    assert steady_surge(P, 200.0) == pytest.approx(steady_surge(P, 400.0))  # paper: bucket up throughout
    assert steady_surge(pb, 400.0) == pytest.approx(steady_surge(P, 400.0))
    assert steady_surge(pb, 400.0 * 0.5 / 1.5) == pytest.approx(0.0, abs=1e-12)  # neutral: no net thrust
    assert steady_surge(pb, 0.0) < -0.5  # astern
    boat = Usv(params=pb, dt=0.05)
    boat.reset(joy_u=400.0 * 0.5 / 1.5)
    for _ in range(int(60 / 0.05)):
        x = boat.step(400.0 * 0.5 / 1.5, 400.0)  # neutral bucket, full starboard nozzle
    assert abs(x[IX_U]) < 1e-9 and x[IX_R] > 0.03  # turns on the spot, to starboard
    assert boat.rpm[0] == pytest.approx(690.0, rel=1e-6)
