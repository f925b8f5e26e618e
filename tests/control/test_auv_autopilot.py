"""The paper's AUV controller (Section 3.2.1, Table 5) -> ArduSub RC PWMs (control/auv_autopilot.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem.control.auv_autopilot import AuvAutopilot, AuvAutopilotParams
from seatandem.errors import ConfigError
from seatandem.messages import Attitude, Depth, HeadingCommand, RcCommand

DEG = math.pi / 180.0


def test_table5_gains_and_their_mapping_to_radians():
    p = AuvAutopilotParams.paper()
    # Table 5: yaw 0.580 / 0.276 / 0.812 (us per deg, deg s, deg/s), heave 300 us/m, LOS 0.333
    assert (p.yaw_kp_us_per_deg, p.yaw_ki_us_per_deg_s, p.yaw_kd_us_s_per_deg) == (0.580, 0.276, 0.812)
    assert p.heave_kp_us_per_m == 300.0
    assert p.lookahead_m == pytest.approx(3.003, abs=1e-3)  # Eq 21: Kp = 1/Delta
    assert p.acceptance_radius_m == pytest.approx(3 * 0.457)  # Eq 23: R = 3 L_AUV
    g = p.yaw_gains
    assert g.kp == pytest.approx(0.580 * 180 / math.pi) and g.angular
    assert g.ki == pytest.approx(0.276 * 180 / math.pi)
    assert g.kd == pytest.approx(0.812 * 180 / math.pi)
    assert (g.out_min, g.out_max) == (-400.0, 400.0)


def test_zero_error_gives_neutral_yaw_trimmed_heave_and_the_surge_pwm():
    ap = AuvAutopilot(AuvAutopilotParams.paper(surge_pwm_us=1570, heave_trim_us=-53))
    cmd = ap.update(1.0, 0.3, 0.3, 1.5, 1.5, 0.05)
    assert isinstance(cmd, RcCommand)
    assert (cmd.ch3_pwm_us, cmd.ch4_pwm_us, cmd.ch5_pwm_us, cmd.ch6_pwm_us) == (1447, 1500, 1570, 1500)
    assert cmd.stamp == 1.0 and cmd.frame_id == "auv/base_link"


def test_yaw_error_in_degrees_to_microseconds():
    ap = AuvAutopilot()
    # 10 deg to starboard: Kp e + Ki e dt = 0.58 * 10 + 0.276 * 10 * 0.05 = 5.94 us -> ch4 1506
    # (no derivative kick: the derivative acts on the measured heading)
    assert ap.update(0.0, 10 * DEG, 0.0, 1.5, 1.5, 0.05).ch4_pwm_us == 1506
    # the heading turning toward the set point at 2 deg per step (40 deg/s) brakes with Kd:
    # 0.58 * 8 + 0.276 * (10 + 8) * 0.05 - 0.812 * 40 = -27.6 us -> 1472
    assert ap.update(0.05, 10 * DEG, 2 * DEG, 1.5, 1.5, 0.05).ch4_pwm_us == 1472


def test_heading_error_wraps_across_north():
    ap = AuvAutopilot()
    # desired 179 deg, heading -179 deg: the error is -2 deg (turn to port), not +358
    cmd = ap.update(0.0, 179 * DEG, -179 * DEG, 1.5, 1.5, 0.1)
    assert cmd.ch4_pwm_us == 1500 + round(-(0.58 * 2 + 0.276 * 2 * 0.1))
    assert cmd.ch4_pwm_us < 1500


def test_heave_p_300_us_per_m_with_ardusub_sign():
    ap = AuvAutopilot()
    # 0.1 m too shallow: 300 * 0.1 = 30 us below neutral (ArduSub: ch3 < 1500 descends)
    assert ap.update(0.0, 0.0, 0.0, 1.5, 1.4, 0.05).ch3_pwm_us == 1470
    assert ap.update(0.0, 0.0, 0.0, 1.5, 1.7, 0.05).ch3_pwm_us == 1560
    # large errors saturate at the channel limits
    assert ap.update(0.0, 0.0, 0.0, 1.5, 0.0, 0.05).ch3_pwm_us == 1100
    assert ap.update(0.0, 0.0, 0.0, 1.5, 9.0, 0.05).ch3_pwm_us == 1900


def test_stop_sets_every_channel_neutral_and_latches():
    ap = AuvAutopilot(AuvAutopilotParams.paper(surge_pwm_us=1650, heave_trim_us=-50))
    ap.update(0.0, 1.0, 0.0, 1.5, 0.5, 0.05)
    cmd = ap.stop(3.0)
    assert (cmd.ch3_pwm_us, cmd.ch4_pwm_us, cmd.ch5_pwm_us, cmd.ch6_pwm_us) == (1500,) * 4
    later = ap.update(3.1, 1.0, 0.0, 1.5, 0.5, 0.05)
    assert (later.ch3_pwm_us, later.ch4_pwm_us, later.ch5_pwm_us) == (1500, 1500, 1500)
    ap.resume()
    assert ap.update(3.2, 0.0, 0.0, 1.5, 1.5, 0.05).ch5_pwm_us == 1650


def test_message_form():
    ap = AuvAutopilot()
    cmd = ap.update_msgs(HeadingCommand(2.0, "ned", heading=0.5, depth_m=1.5),
                         Attitude(2.0, "auv/base_link", 0.0, 0.0, 0.5), Depth(2.0, "auv/depth", 1.5), 0.05)
    assert (cmd.ch3_pwm_us, cmd.ch4_pwm_us) == (1500, 1500)
    cmd = ap.update_msgs(HeadingCommand(2.1, "ned", heading=0.5), Attitude(2.1, "auv", 0.0, 0.0, 0.5),
                         Depth(2.1, "auv/depth", 1.4), 0.05, depth_cmd=1.5)
    assert cmd.ch3_pwm_us == 1470


@pytest.mark.parametrize("field,value", [
    ("yaw_kp_us_per_deg", -0.58), ("yaw_ki_us_per_deg_s", -0.276), ("yaw_kd_us_s_per_deg", -0.812),
    ("heave_kp_us_per_m", -300.0), ("los_kp_per_m", -0.333), ("yaw_kp_us_per_deg", 0.0),
    ("heave_kp_us_per_m", 0.0), ("yaw_i_limit_us", -1.0), ("acceptance_radius_m", -1.371),
])
def test_gains_of_the_wrong_sign_raise_config_error_naming_the_value(field, value):
    with pytest.raises(ConfigError, match=rf"{field}.*{value}"):
        AuvAutopilotParams.paper(**{field: value})


def test_other_bad_configuration():
    with pytest.raises(ConfigError, match="surge_pwm_us.*2000"):
        AuvAutopilotParams.paper(surge_pwm_us=2000)
    with pytest.raises(ConfigError, match="heave_trim_us.*450"):
        AuvAutopilotParams.paper(heave_trim_us=450)
    with pytest.raises(ConfigError, match="yaw_kp_us_per_deg.*nan"):
        AuvAutopilotParams.paper(yaw_kp_us_per_deg=float("nan"))
    with pytest.raises(ConfigError, match="heading must be finite"):
        AuvAutopilot().update(0.0, 0.0, float("nan"), 1.5, 1.5, 0.05)


angles = st.floats(-50.0, 50.0, allow_nan=False)
depths = st.floats(-100.0, 1000.0, allow_nan=False)


@settings(max_examples=200)
@given(steps=st.lists(st.tuples(angles, angles, depths, depths, st.floats(1e-3, 2.0)), min_size=1, max_size=40),
       kp=st.floats(1e-3, 1e4), ki=st.floats(0.0, 1e4), kd=st.floats(0.0, 1e4), kh=st.floats(1e-3, 1e5),
       surge=st.floats(1100.0, 1900.0), trim=st.floats(-399.0, 399.0))
def test_outputs_never_leave_1100_1900(steps, kp, ki, kd, kh, surge, trim):
    """No controller output outside the ArduSub RC range, whatever the inputs and valid gains."""
    ap = AuvAutopilot(AuvAutopilotParams.paper(yaw_kp_us_per_deg=kp, yaw_ki_us_per_deg_s=ki,
                                               yaw_kd_us_s_per_deg=kd, heave_kp_us_per_m=kh,
                                               surge_pwm_us=surge, heave_trim_us=trim))
    for i, (psi_d, psi, z_d, z, dt) in enumerate(steps):
        cmd = ap.update(float(i), psi_d, psi, z_d, z, dt) if i % 7 != 6 else ap.stop(float(i))
        for ch in (cmd.ch3_pwm_us, cmd.ch4_pwm_us, cmd.ch5_pwm_us, cmd.ch6_pwm_us):
            assert isinstance(ch, int) and 1100 <= ch <= 1900
        if i % 7 == 6:
            ap.resume()


def test_closed_loop_heading_step_on_the_bluerov2_model():
    """Table 5 in deg -> us on the 6-DOF model at the default surge: a 45 deg step settles within 1 deg."""
    from seatandem.vehicles.auv import Auv, AuvParams, hover_ch3_us

    p = AuvParams.bluerov2()
    ap = AuvAutopilot(AuvAutopilotParams.paper(surge_pwm_us=1570, heave_trim_us=hover_ch3_us(p) - 1500))
    auv = Auv(p, dt=0.05)
    auv.reset(down=1.5)
    for k in range(400):  # run up on a steady heading of 0
        auv.step_command(ap.update(k * 0.05, 0.0, auv.state[5], 1.5, auv.state[2], 0.05))
    err = []
    for k in range(800):
        auv.step_command(ap.update(20 + k * 0.05, 45 * DEG, auv.state[5], 1.5, auv.state[2], 0.05))
        err.append(auv.state[5] / DEG - 45)
    err = np.array(err)
    assert np.argmax(np.abs(err) < 4.5) * 0.05 < 3.0  # 90 % of the step within 3 s
    assert err.max() < 30.0  # overshoot (the Munk yaw moment against small gains), bounded
    assert np.abs(err[-200:]).max() < 1.0  # settled within 1 deg after 30 s


def test_autopilot_keeps_the_one_rule():
    """GNC code never imports sim, sensors, vehicles, drivers or stack (DESIGN.md)."""
    import ast
    import inspect

    import seatandem.control.auv_autopilot as mod

    tree = ast.parse(inspect.getsource(mod))
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            names.append(("." * node.level) + (node.module or ""))
        elif isinstance(node, ast.Import):
            names.extend(a.name for a in node.names)
    assert names
    for n in names:
        parts = n.lstrip(".").split(".")
        assert not ({"sim", "sensors", "vehicles", "drivers", "stack"} & set(parts)), n
