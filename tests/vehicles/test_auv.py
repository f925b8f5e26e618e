"""The 6-DOF BlueROV2 model (vehicles/auv.py, vehicles/thrusters.py).

References: Fossen 2011 (Handbook of Marine Craft Hydrodynamics and Motion Control) for the
equations and the passivity of C and D; C.-J. Wu 2018 (BlueROV2 parameters, PAPER_NOTES.md);
ArduPilot AP_Motors6DOF.cpp (SUB_FRAME_VECTORED mixing); Blue Robotics T200 12 V data
(PAPER_NOTES: 1100-1900 us, +-36 us dead band, ~36 N / ~29 N).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.integrate import rk4_step
from seatandem.vehicles.auv import (
    NU, NX, Auv, AuvParams, ardusub_mix, auv_dynamics, generalized_forces, hover_ch3_us, kinetic_energy,
)
from seatandem.vehicles.environment import Current
from seatandem.vehicles.thrusters import T200Params

HYDRO = ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot", "X_u", "Y_v", "Z_w", "K_p", "M_q", "N_r",
         "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr")


# --------------------------------------------------------------------------- parameters
def test_bluerov2_parameters_are_wu_2018_in_fossen_sign():
    p = AuvParams.bluerov2()
    # PAPER_NOTES "AUV" (Wu 2018): m, inertia, added mass, linear and quadratic damping
    assert (p.m, p.I_x, p.I_y, p.I_z) == (11.5, 0.16, 0.16, 0.16)
    assert (p.X_udot, p.Y_vdot, p.Z_wdot, p.N_rdot) == (-5.5, -12.7, -14.57, -0.12)
    assert (p.X_u, p.Y_v, p.Z_w, p.N_r) == (-4.03, -6.22, -5.18, -0.07)
    assert (p.X_uu, p.Y_vv, p.Z_ww, p.N_rr) == (-18.18, -21.66, -36.99, -1.55)
    assert all(getattr(p, k) <= 0 for k in HYDRO)
    assert np.allclose(np.diag(p.mass_matrix), [17.0, 24.2, 26.07, 0.28, 0.28, 0.28])
    assert p.buoyancy_n - p.weight_n == pytest.approx(2.0)  # slightly positive, as a real BlueROV2


@pytest.mark.parametrize("name", HYDRO)
def test_positive_hydrodynamic_derivative_is_rejected_with_its_value(name):
    with pytest.raises(ConfigError, match=rf"{name}.*0\.75"):
        AuvParams.bluerov2().with_(**{name: 0.75})


def test_bad_mass_and_thruster_geometry_are_rejected():
    with pytest.raises(ConfigError, match="m must be > 0, got -1"):
        AuvParams(m=-1.0)
    with pytest.raises(ConfigError, match="unit vectors"):
        AuvParams(thruster_directions=((1.0, 1.0, 0.0),) * 6)
    with pytest.raises(ConfigError, match="dead_band_us"):
        T200Params(dead_band_us=500.0)


# --------------------------------------------------------------------------- allocation
def test_allocation_matrix_columns_and_rank():
    p = AuvParams.bluerov2()
    B = p.allocation_matrix
    assert B.shape == (6, 6)
    # rank 5: pitch is not actuated (PAPER_NOTES "AUV")
    assert np.linalg.matrix_rank(B) == 5
    # T1 front-right at (0.156, 0.111, 0.085) from the frame centre, CG 0.06 below it; d = (-1, 1, 0)/sqrt 2
    r = np.array([0.156, 0.111, 0.085 - 0.06])
    d = np.array([-1.0, 1.0, 0.0]) / math.sqrt(2)
    assert np.allclose(B[:, 0], np.concatenate([d, np.cross(r, d)]))
    # yaw lever of every horizontal thruster: (0.156 + 0.111)/sqrt 2 = 0.1888 m
    assert np.allclose(np.abs(B[5, :4]), (0.156 + 0.111) / math.sqrt(2))
    # the pitch row is a multiple of the surge row: the horizontal thrusters' height times X
    assert np.allclose(B[4], (0.085 - 0.06) * B[0])


def test_t200_curve_dead_band_and_end_points():
    t = T200Params.at_12v()
    assert t.thrust(1500.0) == 0.0
    assert t.thrust(1536.0) == 0.0 and t.thrust(1464.0) == 0.0  # the +-36 us dead band
    assert t.thrust(1900.0) == pytest.approx(36.0)  # ~36 N forward at 12 V
    assert t.thrust(1100.0) == pytest.approx(-29.0)  # ~29 N reverse
    assert t.thrust(2100.0) == pytest.approx(36.0) and t.thrust(900.0) == pytest.approx(-29.0)  # clamped
    pwm = np.linspace(1100, 1900, 801)
    f = t.thrust(pwm)
    assert np.all(np.diff(f) >= 0)
    # slope just past the dead band: c F_max / 364 us = 0.0574 N/us (published 12 V data: ~0.058)
    assert (t.thrust(1537.0) - t.thrust(1536.0)) == pytest.approx(0.58 * 36 / 364, rel=0.01)
    for thrust in (-25.0, -3.0, -0.2, 0.2, 1.0, 12.0, 35.0):
        assert t.thrust(t.pwm_for_thrust(thrust)) == pytest.approx(thrust, abs=1e-9)
    # the kernels' scalar curve agrees with the public one
    from seatandem.vehicles.thrusters import _thrust

    wide = np.linspace(1000, 2000, 1001)
    assert np.allclose([_thrust(v, t.as_array()) for v in wide], t.thrust(wide), rtol=0, atol=1e-12)


def test_ardusub_mixing_worked_examples():
    # AP_Motors6DOF SUB_FRAME_VECTORED: forward factors (-1, -1, 1, 1), yaw (1, -1, -1, 1),
    # throttle -1 on T5, T6, lateral (1, -1, 1, -1); 1500 + 400 * factor * normalised input
    assert np.allclose(ardusub_mix(1500, 1500, 1500, 1500), 1500)
    assert np.allclose(ardusub_mix(1500, 1500, 1600, 1500), [1400, 1400, 1600, 1600, 1500, 1500])
    assert np.allclose(ardusub_mix(1500, 1600, 1500, 1500), [1600, 1400, 1400, 1600, 1500, 1500])
    assert np.allclose(ardusub_mix(1600, 1500, 1500, 1500), [1500, 1500, 1500, 1500, 1400, 1400])
    assert np.allclose(ardusub_mix(1500, 1500, 1500, 1600), [1600, 1400, 1600, 1400, 1500, 1500])
    # saturation per motor, and the forward/vertical decoupling (FV_CPLNG_K = 1: full throttle
    # leaves the "rear" thrusters T3, T4 no forward share)
    assert np.allclose(ardusub_mix(1500, 1900, 1900, 1500)[:4], [1500, 1100, 1500, 1900])
    assert np.allclose(ardusub_mix(1900, 1500, 1700, 1500), [1300, 1300, 1500, 1500, 1100, 1100])
    # batch shape
    assert ardusub_mix(np.full(5, 1500.0), 1500, np.linspace(1100, 1900, 5)).shape == (5, 6)


def test_channel_directions_match_ardusub():
    """ch5 > 1500 pushes forward, ch4 > 1500 turns to starboard, ch3 > 1500 ascends, ch6 > 1500 to starboard."""
    p = AuvParams.bluerov2()
    fwd = generalized_forces(ardusub_mix(1500, 1500, 1700), p)
    yaw = generalized_forces(ardusub_mix(1500, 1700, 1500), p)
    up = generalized_forces(ardusub_mix(1700, 1500, 1500), p)
    lat = generalized_forces(ardusub_mix(1500, 1500, 1500, 1700), p)
    assert fwd[0] > 0 and abs(fwd[1]) < 1e-12 and abs(fwd[5]) < 1e-12
    assert yaw[5] > 0 and abs(yaw[0]) < 1e-12 and abs(yaw[1]) < 1e-12
    assert up[2] < 0 and abs(up[3]) < 1e-12  # negative z is up (NED/FRD)
    assert lat[1] > 0 and abs(lat[5]) < 1e-12
    # forward thrust of the four vectored T200s at 1700/1300 us: sqrt(1/2) (2 F(1700) + 2 |F(1300)|)
    t = p.t200
    assert fwd[0] == pytest.approx(math.sqrt(0.5) * 2 * (t.thrust(1700.0) - t.thrust(1300.0)))


def test_hover_trim_cancels_net_buoyancy():
    p = AuvParams.bluerov2()
    ch3 = hover_ch3_us(p)
    assert 1430 < ch3 < 1464  # below the dead band: pushes down, 2 x 1 N
    x = np.zeros(NX)
    x[2] = 2.0  # submerged
    u = np.concatenate([ardusub_mix(ch3, 1500, 1500), np.zeros(3)])
    xd = auv_dynamics(0.0, x, u, p)
    assert abs(xd[8]) < 1e-9  # w' = 0: thrust balances B - W
    u0 = np.concatenate([np.full(6, 1500.0), np.zeros(3)])
    assert auv_dynamics(0.0, x, u0, p)[8] < 0  # thrusters off: it rises


# --------------------------------------------------------------------------- dynamics
def _random_states(rng, n):
    x = np.zeros((n, NX))
    x[:, 0:3] = rng.normal(0, 5, (n, 3))
    x[:, 2] = 5.0 + np.abs(x[:, 2])  # submerged: clear of the free surface band
    x[:, 3:5] = rng.uniform(-0.4, 0.4, (n, 2))
    x[:, 5] = rng.uniform(-math.pi, math.pi, n)
    x[:, 6:9] = rng.normal(0, 0.5, (n, 3))
    x[:, 9:12] = rng.normal(0, 0.5, (n, 3))
    u = np.concatenate([rng.uniform(1100, 1900, (n, 6)), rng.normal(0, 0.3, (n, 3))], axis=1)
    return x, u


def test_batch_and_single_agree():
    rng = np.random.default_rng(7)
    x, u = _random_states(rng, 16)
    p = AuvParams.bluerov2()
    batch = auv_dynamics(0.0, x, u, p)
    single = np.array([auv_dynamics(0.0, x[i], u[i], p) for i in range(16)])
    assert batch.shape == (16, NX)
    assert np.array_equal(batch, single)
    # the stateful batch simulator agrees with 16 single simulators
    sim = Auv(p, dt=0.05, batch=16)
    sim.reset(*(x[:, k] for k in range(6)), nu_r=x[:, 6:])
    for _ in range(20):
        sim.step_pwm(u[:, :6])
    for i in range(16):
        one = Auv(p, dt=0.05)
        one.reset(*x[i, :6], nu_r=x[i, 6:])
        for _ in range(20):
            one.step_pwm(u[i, :6])
        assert np.allclose(one.state, sim.state[i], rtol=0, atol=1e-12)


def test_fused_rk4_matches_integrate_rk4_step():
    rng = np.random.default_rng(3)
    x, u = _random_states(rng, 4)
    u[:, 6:] = 0.0
    p = AuvParams.bluerov2()
    cur = Current(0.3, 200.0)
    u[:, 6:] = cur.ned
    sim = Auv(p, dt=0.05, batch=4, current=cur)
    sim.reset(*(x[:, k] for k in range(6)), nu_r=x[:, 6:])
    ref = x.copy()
    for _ in range(10):
        sim.step_pwm(u[:, :6])
        ref = rk4_step(auv_dynamics, 0.0, ref, u, p, 0.05)
    assert np.allclose(sim.state, ref, rtol=0, atol=1e-10)
    # and through the RC path: step_rc == ardusub_mix + step_pwm
    a, b = Auv(p), Auv(p)
    for k in range(30):
        chans = (1450 + k, 1520 - k, 1600, 1480)
        a.step_rc(*chans)
        b.step_pwm(ardusub_mix(*chans))
    assert np.array_equal(a.state, b.state)
    assert np.array_equal(a.thruster_pwm, ardusub_mix(1479, 1491, 1600, 1480))


def test_shapes_are_checked():
    with pytest.raises(ConfigError, match="needs x"):
        auv_dynamics(0.0, np.zeros(6), np.zeros(NU), AuvParams.bluerov2())


def test_zero_input_never_gains_kinetic_energy():
    """Neutral buoyancy, CB at CG, thrusters at 1500: d/dt (1/2 nu^T M nu) = -nu^T D nu <= 0
    (C skew-symmetric, D dissipative; Fossen 2011 Sec 7.5). Catches a doubled minus sign."""
    p = AuvParams.bluerov2().neutral()
    rng = np.random.default_rng(11)
    x, _ = _random_states(rng, 64)
    x[:, 6:] = rng.normal(0, 0.8, (64, 6))
    sim = Auv(p, dt=0.05, batch=64)
    sim.reset(*(x[:, k] for k in range(6)), nu_r=x[:, 6:])
    e_prev = kinetic_energy(sim.state, p)
    for _ in range(400):
        sim.step_pwm(np.full(6, 1500.0))
        e = kinetic_energy(sim.state, p)
        assert np.all(e <= e_prev + 1e-12)
        e_prev = e
    assert np.all(e_prev < 0.05 * kinetic_energy(x, p))  # and it decays


def test_zero_input_mechanical_energy_decays_with_restoring_moment():
    """B = W with the CB above the CG: E = T + B h (1 - cos phi cos theta) never increases (g(eta) of
    Fossen 2011 Sec 4.1 is the gradient of that potential through the Euler-rate map)."""
    p = AuvParams.bluerov2().with_(net_buoyancy_n=0.0)
    h = -p.r_b[2]
    assert h > 0
    sim = Auv(p, dt=0.02)
    sim.reset(down=5.0, phi=0.5, theta=-0.4, nu_r=(0.3, -0.2, 0.1, 0.5, -0.4, 0.3))

    def energy(s):
        return kinetic_energy(s, p) + p.buoyancy_n * h * (1 - math.cos(s[3]) * math.cos(s[4]))

    e_prev = energy(sim.state)
    e0 = e_prev
    for _ in range(1500):
        s = sim.step_pwm(np.full(6, 1500.0))
        e = energy(s)
        assert e <= e_prev + 1e-9
        e_prev = e
    assert e_prev < 0.02 * e0
    assert abs(sim.state[3]) < 0.01 and abs(sim.state[4]) < 0.01  # back to level


def test_slightly_positive_vehicle_floats_up_slowly():
    sim = Auv(AuvParams.bluerov2(), dt=0.05)
    sim.reset(down=10.0)
    for _ in range(600):
        sim.step_pwm(np.full(6, 1500.0))
    s = sim.state
    assert s[2] < 10.0
    # terminal rise speed where 2 N = 5.18 w + 36.99 w^2 -> w = 0.171 m/s
    w_term = (-5.18 + math.sqrt(5.18**2 + 4 * 36.99 * 2.0)) / (2 * 36.99)
    assert -sim.velocity_ned[2] == pytest.approx(w_term, rel=1e-3)


def test_current_carries_a_vehicle_at_rest_in_the_water():
    cur = Current(0.25, 180.0)  # toward the south
    sim = Auv(AuvParams.bluerov2().neutral(), dt=0.05, current=cur)
    sim.reset(down=3.0, psi=1.0)
    for _ in range(200):
        sim.step_pwm(np.full(6, 1500.0))
    assert sim.state[0] == pytest.approx(-0.25 * 10.0, abs=1e-9)
    assert abs(sim.state[1]) < 1e-9 and np.allclose(sim.state[6:], 0.0)


def test_rc_directions_in_motion():
    """Open-loop: ch5 > 1500 moves the vehicle ahead along its heading, ch4 > 1500 turns it clockwise."""
    p = AuvParams.bluerov2().neutral()
    sim = Auv(p, dt=0.05)
    sim.reset(psi=math.radians(90))
    for _ in range(100):
        sim.step_rc(1500, 1500, 1600)
    assert sim.state[1] > 0.5 and abs(sim.state[0]) < 0.05  # heading east: moved east
    sim.reset()
    for _ in range(20):
        sim.step_rc(1500, 1600, 1500)
    assert sim.state[11] > 0 and sim.state[5] > 0


def test_benchmarks_run():
    """`seatandem bench -k auv*` keeps working (the figure itself is measured by the bench, not here)."""
    from seatandem.bench.auv import bench_auv_batch, bench_auv_step

    assert math.isfinite(bench_auv_step(True)) and bench_auv_step(True) > 0
    assert math.isfinite(bench_auv_batch(True)) and bench_auv_batch(True) > 0


def test_stopped_vehicle_floats_awash_at_the_free_surface():
    # thrusters off, B - W = +2 N: the BlueROV2 rises and floats with its CG just below the surface
    # (displaced volume within height_m of it: B f = W at f = W / B), never above the water
    import numpy as np

    from seatandem.vehicles.auv import IX_D, Auv, AuvParams

    p = AuvParams.bluerov2()
    a = Auv(p, dt=0.05)
    a.reset(down=1.5)
    depths = []
    for _ in range(int(120 / 0.05)):
        a.step_pwm(np.full(6, 1500.0))
        depths.append(float(np.asarray(a.state).reshape(-1, 12)[0][IX_D]))
    f = p.weight_n / p.buoyancy_n
    assert min(depths) > -0.5 * p.height_m
    assert abs(depths[-1] - p.height_m * (f - 0.5)) < 0.01
