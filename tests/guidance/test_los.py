"""LineOfSight: the published formulas on worked examples, switching, final stop, bad set-ups."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem.errors import ConfigError
from seatandem.guidance.los import (AUV_ACCEPTANCE_RADIUS_M, MAX_CRAB, USV_ACCEPTANCE_RADIUS_M,
                                    LineOfSight)

NORTH_LEG = [(0.0, 0.0), (100.0, 0.0)]


# ----------------------------------------------------------------------------- Eqs 20, 22
def test_path_angle_and_cross_track_eq20_eq22():
    # Leg to the north-east at 45 deg: chi_p = atan2(10, 10) (Eq 20).
    los = LineOfSight([(0, 0), (10, 10)], 3.0, 1.0)
    out = los.update((0.0, 2.0), 0.1)
    assert out.path_angle == pytest.approx(math.pi / 4)
    # Eq 22: e = -(N - Nk) sin chi + (E - Ek) cos chi = 2 cos 45 = 1.41421 (to starboard).
    assert out.cross_track_error == pytest.approx(2.0 * math.cos(math.pi / 4))
    assert out.along_track == pytest.approx(2.0 * math.sin(math.pi / 4))
    assert out.leg == 0 and not out.finished


def test_proportional_worked_example_eq19_eq21():
    # Breivik & Fossen lookahead law (paper Eqs 19, 21, Ki = 0, Kp = 1/Delta): path north,
    # vehicle 3 m to starboard, Delta = 3 m: psi_d = atan(-3/3) = -45 deg (steer to port).
    los = LineOfSight(NORTH_LEG, 3.0, 5.0)
    out = los.update((10.0, 3.0), 0.1)
    assert out.heading == pytest.approx(-math.pi / 4)
    # Path to the west (chi_p = -90 deg), vehicle 1 m north of it (its starboard side):
    # Eq 22 gives e = -(1) sin(-90 deg) + (-10) cos(-90 deg) = +1.
    los = LineOfSight([(0, 0), (0, -100)], 2.0, 5.0)
    out = los.update((1.0, -10.0), 0.1)
    chi = math.atan2(-100, 0)  # -90 deg
    e = -(1.0) * math.sin(chi) + (-10.0) * math.cos(chi)
    assert out.cross_track_error == pytest.approx(e) == pytest.approx(1.0)
    assert out.heading == pytest.approx(chi + math.atan(-e / 2.0))


def test_integral_worked_example_eq21():
    # Eq 21 with a plain integral: chi_r = atan(-Kp e - Ki int e), Euler after the output.
    los = LineOfSight(NORTH_LEG, 4.0, 5.0, law="integral", ki=0.05)
    dt, e = 0.5, 2.0
    for k in range(5):
        out = los.update((10.0 + k * 0.0, e), dt)
        z = k * e * dt
        assert out.heading == pytest.approx(math.atan(-e / 4.0 - 0.05 * z))


def test_integral_anti_windup_clamp():
    los = LineOfSight(NORTH_LEG, 4.0, 5.0, law="integral", ki=0.05)
    for _ in range(10000):
        out = los.update((10.0, 2.0), 1.0)
    assert 0.05 * los.z == pytest.approx(math.tan(MAX_CRAB))
    assert out.heading == pytest.approx(math.atan(-0.5 - math.tan(MAX_CRAB)))


def test_ilos_worked_example_borhaug2008():
    # Borhaug, Pavlov & Pettersen 2008 (IEEE CDC), Eqs 14-15:
    # psi_d = chi_p - atan(Kp (e + kappa y_int)), y_int' = Delta e / (Delta^2 + (e + kappa y_int)^2).
    D, kappa, dt, e = 3.0, 0.5, 0.1, 1.0
    los = LineOfSight(NORTH_LEG, D, 5.0, law="ilos", kappa=kappa)
    out0 = los.update((10.0, e), dt)
    assert out0.heading == pytest.approx(-math.atan(1.0 / 3.0))
    y_int = dt * D * e / (D**2 + e**2)  # 0.03
    assert los.y_int == pytest.approx(0.03)
    out1 = los.update((10.0, e), dt)
    assert out1.heading == pytest.approx(-math.atan((e + kappa * y_int) / D))
    assert los.y_int == pytest.approx(y_int + dt * D * e / (D**2 + (e + kappa * y_int) ** 2))


def test_alos_worked_example_fossen2023():
    # Fossen 2023 (IEEE TCST 31(6):2887), Eqs 22-23: psi_d = chi_p - beta_hat - atan(e/Delta),
    # beta_hat' = gamma Delta e / sqrt(Delta^2 + e^2). e = 4, Delta = 3 -> sqrt = 5.
    los = LineOfSight([(0, 0), (0, 100)], 3.0, 5.0, law="alos", gamma=0.01)  # path east
    out0 = los.update((4.0, 10.0), 1.0)  # 4 m north of an eastward path = to its port: e = -4
    assert out0.cross_track_error == pytest.approx(-4.0)
    assert out0.heading == pytest.approx(math.pi / 2 + math.atan(4.0 / 3.0))
    assert los.beta_hat == pytest.approx(0.01 * 3.0 * -4.0 / 5.0)  # -0.024
    out1 = los.update((4.0, 10.0), 1.0)
    assert out1.heading == pytest.approx(math.pi / 2 + 0.024 + math.atan(4.0 / 3.0))


# ----------------------------------------------------------------------------- crab angle
def _crab_run(law, beta, D=3.0, U=1.5, dt=0.05, t_end=400.0, **gains):
    """Perfect heading control, course = heading + beta (a constant crab angle; NED kinematics)."""
    los = LineOfSight([(0, 0), (10000, 0)], D, 5.0, law=law, **gains)
    n, e = 0.0, 0.0
    out = None
    for _ in range(int(t_end / dt)):
        out = los.update((n, e), dt)
        course = out.heading + beta
        n += dt * U * math.cos(course)
        e += dt * U * math.sin(course)
    return out


@pytest.mark.parametrize("beta_deg, D", [(10.0, 3.0), (10.0, 8.0), (-5.0, 3.0)])
def test_proportional_steady_offset_is_lookahead_tan_crab(beta_deg, D):
    # PAPER_NOTES "Guidance": proportional LOS settles where atan(-e/D) = -beta -> e = D tan(beta)
    # (0.529 m for 10 deg and D = 3 m, the drift seen in the paper's Figs 15, 19).
    beta = math.radians(beta_deg)
    out = _crab_run("proportional", beta, D=D)
    assert out.cross_track_error == pytest.approx(D * math.tan(beta), abs=1e-4)
    if beta_deg == 10.0 and D == 3.0:
        assert out.cross_track_error == pytest.approx(0.529, abs=1e-3)


@pytest.mark.parametrize("law, gains", [("ilos", {"kappa": 0.5}), ("alos", {"gamma": 0.02}),
                                        ("integral", {"ki": 0.02})])
def test_drift_compensating_laws_remove_the_offset(law, gains):
    beta = math.radians(10.0)
    out = _crab_run(law, beta, t_end=800.0, **gains)
    assert abs(out.cross_track_error) < 0.01


def test_alos_estimate_converges_to_crab_angle():
    beta = math.radians(10.0)
    los = LineOfSight([(0, 0), (10000, 0)], 3.0, 5.0, law="alos", gamma=0.02)
    n = e = 0.0
    for _ in range(16000):
        out = los.update((n, e), 0.05)
        n += 0.05 * 1.5 * math.cos(out.heading + beta)
        e += 0.05 * 1.5 * math.sin(out.heading + beta)
    assert los.beta_hat == pytest.approx(beta, abs=1e-3)


# ----------------------------------------------------------------------------- switching
def test_circle_of_acceptance_eq24_switches_and_finishes():
    wps = [(0, 0), (10, 0), (20, 0), (30, 0)]
    los = LineOfSight(wps, 3.0, USV_ACCEPTANCE_RADIUS_M)
    assert los.update((4.0, 0.0), 0.1).leg == 0
    out = los.update((5.5, 1.0), 0.1)  # dist to (10, 0) = 4.6 <= 5: switch (Eq 24)
    assert out.leg == 1 and out.along_track == pytest.approx(5.5)
    out = los.update((25.1, 0.0), 0.1)  # inside circles of wp 2 and 3: finished at the last
    assert out.finished and out.leg == 2
    assert los.update((0.0, 0.0), 0.1).finished  # latches


def test_passing_the_last_normal_finishes():
    los = LineOfSight([(0, 0), (10, 0)], 3.0, 2.0)
    out = los.update((10.5, 6.0), 0.1)  # 6 m abeam, beyond the last waypoint's normal
    assert out.finished


def test_sphere_of_acceptance_eq23():
    wps = [(0, 0, 1.5), (10, 0, 1.5), (20, 0, 1.5)]
    los = LineOfSight(wps, 3.0, AUV_ACCEPTANCE_RADIUS_M)
    # horizontally inside R but 2 m too deep: outside the sphere
    assert los.update((9.5, 0.0, 3.5), 0.1).leg == 0
    assert los.update((9.5, 0.0, 1.6), 0.1).leg == 1
    # 2-D position on 3-column waypoints uses the circle (Eq 24)
    los2 = LineOfSight(wps, 3.0, AUV_ACCEPTANCE_RADIUS_M)
    assert los2.update((9.5, 0.0), 0.1).leg == 1


def test_collinear_switch_keeps_integral_turn_resets():
    los = LineOfSight([(0, 0), (10, 0), (20, 0), (20, 10)], 3.0, 2.0, law="alos", gamma=0.05)
    los.update((5.0, 1.0), 1.0)
    b = los.beta_hat
    assert b != 0
    los.update((8.5, 1.0), 1.0)  # switch to the collinear leg 1: kept
    assert los.leg == 1 and los.beta_hat != 0
    out = los.update((19.0, 0.5), 1.0)  # switch to leg 2 (turn 90 deg): reset, then one Euler step
    assert los.leg == 2
    y = out.cross_track_error
    assert los.beta_hat == pytest.approx(1.0 * 0.05 * 3.0 * y / math.sqrt(9.0 + y * y))


# ----------------------------------------------------------------------------- bad set-ups
@pytest.mark.parametrize("kwargs, words", [
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=0.0, acceptance_radius_m=2), ["lookahead_m", "0.0"]),
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=-1, acceptance_radius_m=2), ["lookahead_m", "-1"]),
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=float("nan"), acceptance_radius_m=2), ["lookahead_m", "nan"]),
    (dict(waypoints=[(0, 0), (10, 0), (20, 0)], lookahead_m=8, acceptance_radius_m=16), ["16", "10.000"]),
    (dict(waypoints=[(0, 0), (0, 0), (20, 0)], lookahead_m=3, acceptance_radius_m=2), ["repeated", "0 and 1"]),
    (dict(waypoints=[(0, 0), (5, 5), (5, 5)], lookahead_m=3, acceptance_radius_m=2), ["repeated", "1 and 2"]),
    (dict(waypoints=[(0, 0), (float("nan"), 5)], lookahead_m=3, acceptance_radius_m=2), ["waypoint 1", "nan"]),
    (dict(waypoints=[(0, 0)], lookahead_m=3, acceptance_radius_m=2), ["two waypoints", "1"]),
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=3, acceptance_radius_m=2, law="integral", ki=-0.1),
     ["ki", "-0.1"]),
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=3, acceptance_radius_m=2, law="ilos", kappa=-1.0),
     ["kappa", "-1.0"]),
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=3, acceptance_radius_m=2, law="alos", gamma=0.0),
     ["gamma", "0.0"]),
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=3, acceptance_radius_m=2, law="pure"), ["pure"]),
    (dict(waypoints=[(0, 0), (10, 0)], lookahead_m=3, acceptance_radius_m=0), ["acceptance_radius_m", "0"]),
    (dict(waypoints=[(0, 0, 0), (0, 0, 5)], lookahead_m=3, acceptance_radius_m=2), ["horizontal"]),
])
def test_bad_setups_raise_config_error_naming_the_value(kwargs, words):
    with pytest.raises(ConfigError) as exc:
        LineOfSight(**kwargs)
    for w in words:
        assert w in str(exc.value)


def test_paper_usv_radius_with_10m_spacing_is_rejected():
    # PAPER_NOTES: R = 2 L_USV = 16 m (Section 3.2.2) with the 10 m spacing of Section 3.2.3.
    with pytest.raises(ConfigError, match=r"16.0 m must be smaller.*10\.000 m"):
        LineOfSight([(0, 0), (10, 0), (20, 0)], 3.0, 16.0)


def test_nan_position_and_3d_position_on_2d_path_rejected():
    los = LineOfSight(NORTH_LEG, 3.0, 2.0)
    with pytest.raises(ConfigError, match="finite"):
        los.update((float("nan"), 0.0), 0.1)
    with pytest.raises(ConfigError, match="3-column"):
        los.update((0.0, 0.0, 1.0), 0.1)


@settings(max_examples=200, deadline=None)
@given(st.floats(-1e4, 1e4), st.floats(-1e4, 1e4), st.sampled_from(["proportional", "integral", "ilos", "alos"]))
def test_heading_always_wrapped_and_finite(n, e, law):
    gains = {"integral": {"ki": 0.1}, "ilos": {"kappa": 1.0}, "alos": {"gamma": 0.1}}.get(law, {})
    los = LineOfSight([(0, 0), (50, 20), (80, -30)], 3.0, 5.0, law=law, **gains)
    for _ in range(3):
        out = los.update(np.array([n, e]), 0.5)
        assert -math.pi <= out.heading < math.pi
        assert math.isfinite(out.cross_track_error)
