"""control.usv_autopilot: Table 2 and its inverse, loops on the paper's USV, DP, bounded outputs."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem.control.pid import PidGains
from seatandem.control.usv_autopilot import (STEADY_SPEED_MPS, UsvAutopilot, UsvAutopilotParams,
                                             clamp_joystick)
from seatandem.errors import ConfigError
from seatandem.messages import JoystickCommand
from seatandem.vehicles import waterjet
from seatandem.vehicles.usv import Usv, UsvParams, steady_surge


# ----------------------------------------------------------------------------- Table 2
def test_table2_defaults_equal_the_waterjet_model():
    # paper Table 2: the autopilot keeps its own copy (GNC code does not import vehicles/)
    p = UsvAutopilotParams.paper()
    wj = waterjet.WaterjetParams.paper()
    assert p.joy_u_table == tuple(wj.joy_u_table) == waterjet.TABLE2_JOY_U
    assert p.rpm_table == tuple(wj.rpm_table) == waterjet.TABLE2_RPM
    assert p.joy_r_table == tuple(wj.joy_r_table) == waterjet.TABLE2_JOY_R
    assert p.nozzle_table == tuple(wj.nozzle_table) == waterjet.TABLE2_P_NOZZLE


def test_speed_table_is_the_paper_models_steady_surge():
    # steady states of Tables 1, 3, 4 + Eqs 9-13 (PAPER_NOTES: 3.276 m/s at Joy_u 1000)
    params = UsvParams.paper()
    for joy_u, u_tab in zip(waterjet.TABLE2_JOY_U, STEADY_SPEED_MPS):
        assert steady_surge(params, joy_u) == pytest.approx(u_tab, abs=2e-5)
    assert STEADY_SPEED_MPS[-1] == pytest.approx(3.276, abs=1e-3)


def test_inverse_table2_round_trips_with_the_model():
    p = UsvAutopilotParams.paper()
    wj = waterjet.WaterjetParams.paper()
    for ju in np.linspace(400, 1000, 25):
        assert p.joy_u_for_rpm(float(wj.rpm_command(ju))) == pytest.approx(ju)
        assert p.joy_u_for_rpm(float(wj.rpm_command(ju))) == pytest.approx(float(wj.joy_u_for_rpm(wj.rpm_command(ju))))
    for jr in np.linspace(-400, 400, 33):
        assert p.joy_r_for_nozzle(float(wj.nozzle_command(jr))) == pytest.approx(jr, abs=1e-9)
    assert p.joy_u_for_rpm(100.0) == 400.0  # below idle: clamped to the table (literal Table 2)
    # the bucket range (beyond the paper): the autopilot's signed equivalent rpm gives the plant's
    # net thrust fraction at the idle rpm, k = sign(n_eq) (n_eq / 690)^2
    pb, wb = UsvAutopilotParams.with_neutral(), wj.with_bucket()
    for ju, n_eq in zip(pb.joy_u_table, pb.rpm_table):
        if ju <= 400.0:
            k = math.copysign((n_eq / 690.0) ** 2, n_eq)
            assert float(wb.bucket_thrust_fraction(ju)) == pytest.approx(k, abs=1e-9)
            assert float(wb.rpm_command(ju)) == 690.0  # the engine idles in the bucket range
    assert float(wb.bucket_thrust_fraction(0.0)) == -0.5 and float(wb.bucket_thrust_fraction(400.0)) == 1.0
    assert float(wj.bucket_thrust_fraction(0.0)) == 1.0  # the paper's jets: bucket up


# ----------------------------------------------------------------------------- loops on the model
def _run(ap, usv, steps, fn):
    x = usv.state
    hist = []
    for i in range(steps):
        cmd = fn(ap, i * usv.dt, x)
        assert isinstance(cmd, JoystickCommand)
        x = usv.step(cmd.joy_u, cmd.joy_r)
        hist.append(x.copy())
    return np.array(hist)


def test_heading_sign_positive_error_commands_starboard():
    ap = UsvAutopilot()
    cmd = ap.track(0.0, math.radians(10), 2.0, 0.0, 2.0, 0.05)
    assert cmd.joy_r > 0  # positive Joy_r turns to starboard (paper Section 4.2; waterjet.py)
    ap.reset()
    assert ap.track(0.0, math.radians(-10), 2.0, 0.0, 2.0, 0.05).joy_r < 0


def test_heading_step_on_the_paper_usv():
    usv = Usv(dt=0.05)
    usv.reset(u=2.0, joy_u=575)
    ap = UsvAutopilot()
    hd = math.radians(20.0)
    h = _run(ap, usv, 1200, lambda a, t, x: a.track(t, hd, 2.0, x[2], x[3], 0.05))
    psi = np.degrees(h[:, 2])
    assert psi.max() < 22.0  # overshoot < 10 %
    assert np.all(np.abs(psi[600:] - 20.0) < 1.0)  # within 1 deg after 30 s


def test_heading_through_north_turns_the_short_way():
    usv = Usv(dt=0.05)
    usv.reset(psi=math.radians(170), u=2.0, joy_u=575)
    ap = UsvAutopilot()
    hd = math.radians(-170)
    h = _run(ap, usv, 800, lambda a, t, x: a.track(t, hd, 2.0, x[2], x[3], 0.05))
    err = np.degrees([abs((p - hd + math.pi) % (2 * math.pi) - math.pi) for p in h[:, 2]])
    assert err[-1] < 1.0 and err.max() < 21.0  # never turned the long way (340 deg)


def test_speed_step_on_the_paper_usv():
    usv = Usv(dt=0.05)
    usv.reset(u=2.0, joy_u=575)
    ap = UsvAutopilot()
    h = _run(ap, usv, 1600, lambda a, t, x: a.track(t, 0.0, 2.6, x[2], x[3], 0.05))
    assert np.all(np.abs(h[1000:, 3] - 2.6) < 0.03)


def test_dp_points_into_the_drift_and_holds():
    # 0.2 m/s current to the south, 6 m/s wind across it (from the east), boat 3 m south of the
    # hold point and 17 deg off; the plant has the neutral Table 2 that DP needs.
    from seatandem.sim.usv_follow import neutral_usv_params
    from seatandem.vehicles.environment import Current, Wind
    usv = Usv(params=neutral_usv_params(), dt=0.05, current=Current(0.2, 180.0), wind=Wind(6.0, 90.0))
    usv.reset(north=-3.0, psi=0.3, u=0.2, joy_u=60)
    ap = UsvAutopilot(UsvAutopilotParams.with_neutral())
    h = _run(ap, usv, 4800, lambda a, t, x: a.hold(t, (0.0, 0.0), (x[0], x[1]), x[2], x[3], 0.05))
    d = np.hypot(h[:, 0], h[:, 1])
    assert np.all(d[-1200:] < 1.5)  # the last 60 s within 1.5 m
    assert abs(math.degrees(h[-1, 2])) < 10.0  # bow into the current (weathervaning), heading ~ north


def test_dp_heading_toward_the_required_water_velocity():
    ap = UsvAutopilot(UsvAutopilotParams.with_neutral())
    ap.hold(0.0, (0.0, 0.0), (0.0, 10.0), 0.0, 0.0, 0.05)  # 10 m east of the hold point
    assert ap.last_heading_cmd == pytest.approx(-math.pi / 2, abs=1e-3)  # go west
    assert ap.last_speed_cmd == pytest.approx(0.0)  # facing north: no surge until the bow turns


# ----------------------------------------------------------------------------- config, range
@pytest.mark.parametrize("kw, words", [
    ({"speed_kp": -1.0}, ["speed_kp", "-1.0"]),
    ({"dp_kp": float("nan")}, ["dp_kp", "nan"]),
    ({"rpm_table": (690.0, 920.0, 900.0, 1300.0, 1480.0, 1650.0, 1820.0)}, ["rpm_table", "900.0"]),
    ({"heading": PidGains(kp=1.0)}, ["angular"]),
    ({"dp_speed_max_mps": 0.0}, ["dp_speed_max_mps", "0.0"]),
])
def test_bad_config_raises_naming_the_value(kw, words):
    with pytest.raises(ConfigError) as exc:
        UsvAutopilotParams(**kw)
    for w in words:
        assert w in str(exc.value)


def test_bad_inputs_raise():
    ap = UsvAutopilot()
    with pytest.raises(ConfigError, match="dt"):
        ap.track(0.0, 0.0, 2.0, 0.0, 2.0, 0.0)
    with pytest.raises(ConfigError, match="finite"):
        ap.track(0.0, float("nan"), 2.0, 0.0, 2.0, 0.05)


def test_clamp_joystick():
    assert clamp_joystick(1500.0, -2000.0) == (1000.0, -1000.0)
    assert clamp_joystick(float("nan"), float("nan")) == (0.0, 0.0)


finite = st.floats(-1e6, 1e6)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(finite, st.floats(-100, 100), finite, st.floats(-50, 50), st.floats(1e-3, 2.0),
                          st.booleans(), finite, finite), min_size=1, max_size=15),
       st.booleans())
def test_commands_always_within_device_range(seq, neutral):
    # property: whatever the inputs, Joy_u in [0, 1000] and Joy_r in [-1000, 1000] (Section 4.2)
    ap = UsvAutopilot(UsvAutopilotParams.with_neutral() if neutral else UsvAutopilotParams.paper())
    for hd, sd, h, s, dt, dp, n, e in seq:
        if dp:
            cmd = ap.hold(0.0, (0.0, 0.0), (n, e), h, s, dt)
        else:
            cmd = ap.track(0.0, hd, sd, h, s, dt)
        assert 0.0 <= cmd.joy_u <= 1000.0
        assert -1000.0 <= cmd.joy_r <= 1000.0
