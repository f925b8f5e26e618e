"""control.pid: P/I/D terms, derivative on measurement, limits, anti-windup, angle wrap, bad gains."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem.control.pid import Pid, PidGains
from seatandem.errors import ConfigError


def test_proportional_integral_derivative_terms():
    pid = Pid(PidGains(kp=2.0, ki=0.5, kd=0.25))
    # first call: u = Kp e + Ki e dt, no derivative (no previous measurement)
    assert pid.update(1.0, 0.0, 0.1) == pytest.approx(2.0 + 0.5 * 0.1)
    # measurement rises 0 -> 0.2 in 0.1 s: d(y)/dt = 2, derivative term -Kd * 2 = -0.5
    u = pid.update(1.0, 0.2, 0.1)
    assert u == pytest.approx(2.0 * 0.8 + 0.5 * (0.1 + 0.08) - 0.25 * 2.0)


def test_no_derivative_kick_on_setpoint_step():
    # derivative on the measurement (Astrom & Hagglund 2006, Sec 3.3): a set-point step gives no spike
    pid = Pid(PidGains(kp=1.0, kd=10.0))
    pid.update(0.0, 0.0, 0.1)
    assert pid.update(5.0, 0.0, 0.1) == pytest.approx(5.0)


def test_output_limits_and_anti_windup():
    pid = Pid(PidGains(kp=1.0, ki=1.0, out_min=-1.0, out_max=1.0))
    for _ in range(100):
        u = pid.update(10.0, 0.0, 0.1)
    assert u == 1.0
    # conditional integration: the integral froze once saturated (Astrom & Hagglund Sec 3.5)
    assert pid.integral == 0.0  # u_unsat = 10 + 0.1 > 1 from the first step: never integrated
    # error reverses: output leaves saturation at once (no wound-up integral to unwind)
    assert pid.update(-0.5, 0.0, 0.1) < 0


def test_integral_limit():
    pid = Pid(PidGains(kp=0.0, ki=2.0, i_limit=0.5))
    for _ in range(100):
        u = pid.update(1.0, 0.0, 0.1)
    assert u == pytest.approx(0.5)


def test_angular_error_wraps_through_north():
    pid = Pid(PidGains(kp=1.0, kd=1.0, angular=True))
    # set-point 179 deg, measurement -179 deg: the error is -2 deg, not +358 deg
    assert pid.update(math.radians(179), math.radians(-179), 0.1) == pytest.approx(math.radians(-2))
    # measurement crosses north from -179 to +179 deg (a 2 deg turn to port): d(y)/dt = -2 deg / 0.1 s
    u = pid.update(math.radians(179), math.radians(179), 0.1)
    assert u == pytest.approx(-1.0 * math.radians(-2) / 0.1)


def test_derivative_filter_smooths():
    raw = Pid(PidGains(kp=0.0, kd=1.0))
    filt = Pid(PidGains(kp=0.0, kd=1.0, d_filter_s=1.0))
    for p in (raw, filt):
        p.update(0.0, 0.0, 0.1)
    assert raw.update(0.0, 1.0, 0.1) == pytest.approx(-10.0)
    assert filt.update(0.0, 1.0, 0.1) == pytest.approx(-10.0 * 0.1 / 1.1)


@pytest.mark.parametrize("kw, word", [({"kp": -1.0}, "kp"), ({"kp": 1.0, "ki": -0.1}, "ki"),
                                      ({"kp": 1.0, "kd": float("nan")}, "kd"),
                                      ({"kp": 1.0, "out_min": 1.0, "out_max": -1.0}, "out_min")])
def test_bad_gains_raise_config_error(kw, word):
    with pytest.raises(ConfigError, match=word):
        PidGains(**kw)


def test_bad_inputs_raise():
    pid = Pid(PidGains(kp=1.0))
    with pytest.raises(ConfigError, match="dt"):
        pid.update(0.0, 0.0, 0.0)
    with pytest.raises(ConfigError, match="finite"):
        pid.update(float("nan"), 0.0, 0.1)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.floats(1e-4, 10.0)), min_size=1, max_size=20))
def test_output_always_within_limits(seq):
    pid = Pid(PidGains(kp=3.0, ki=1.0, kd=2.0, out_min=-5.0, out_max=7.0, d_filter_s=0.1))
    for sp, y, dt in seq:
        u = pid.update(sp, y, dt)
        assert -5.0 <= u <= 7.0
