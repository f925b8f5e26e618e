"""SeaTrac X150/X110 simulator (issue 5; paper Sections 2.4, 4.2; SeaTrac manual UM-140-D00221 6.4.2, 8.1)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from seatandem.errors import ConfigError
from seatandem.frames import ssa
from seatandem.geodesy import LocalNed
from seatandem.messages import Attitude, Depth, GnssFix, Heading, UsblFix
from seatandem.navigation.usbl_nav import UsblMount, UsblNavigator, UsblNavParams
from seatandem.sensors.truth import PairTruth, VehicleTruth
from seatandem.sensors.usbl import SeatracParams, SeatracUsbl

USV = VehicleTruth(0.0, 0.0, 0.0, 0.0)
AUV = VehicleTruth(0.0, 30.0, 40.0, 1.5)


def _run(params, usv=USV, auv=AUV, duration=20.0, dt=0.01, seed=0):
    s = SeatracUsbl(params)
    rng = np.random.default_rng(seed)
    out, flags = [], []
    for k in range(int(round(duration / dt))):
        f = s.sample(k * dt, PairTruth(usv, auv), rng)
        if f is not None:
            out.append((k * dt, f))
            flags.append(s.last_outlier)
    return s, out, flags


def test_noise_free_fix_geometry_and_wire_quantisation():
    """Head 0.5 m below the USV reference (lever arm); AUV 30 m N, 40 m E, 1.5 m deep:
    range sqrt(30^2 + 40^2 + 1^2) = 50.010 m, azimuth atan2(40, 30) = 53.13 deg (clockwise from
    the head's forward mark, the USV heading north), elevation atan(1 / 50) = +1.146 deg (down)."""
    s, out, _ = _run(SeatracParams.ideal(enhanced=False), duration=3.0)
    _, f = out[0]
    assert isinstance(f, UsblFix) and f.range_valid and f.usbl_valid and f.position_valid
    assert f.range_m == pytest.approx(50.0, abs=1e-9)  # 50.010 on the 0.1 m grid of ACOFIX RANGE_DIST
    assert math.degrees(f.azimuth) == pytest.approx(53.1, abs=1e-9)  # 0.1 deg grid
    assert math.degrees(f.elevation) == pytest.approx(1.1, abs=1e-9)
    np.testing.assert_allclose(f.position_xyz, [30.0, 40.0, 1.0], atol=0.06)
    assert f.fit_error == 0.0 and f.beacon_id == 1 and f.frame_id == "usv/usbl"


def test_ping_rate_and_two_way_travel_time():
    """A ping a second; the reply reaches the head 2 r / c after the ping (c = 1500 m/s)."""
    s, out, _ = _run(SeatracParams.ideal(output_delay_s=0.1), duration=10.0)
    assert s.pings == 10 and len(out) == 10
    r = math.sqrt(50.01 ** 2)
    for k, (t_out, f) in enumerate(out):
        assert f.measurement_time == pytest.approx(k * 1.0 + 2 * r / 1500.0, abs=0.011)  # to the 10 ms step
        assert f.stamp == pytest.approx(f.measurement_time + 0.1)
        assert t_out >= f.stamp - 1e-9


def test_wrong_vos_setting_scales_the_range():
    _, out, _ = _run(SeatracParams.ideal(vos_setting_mps=1470.0, sound_speed_mps=1500.0), duration=2.0)
    assert out[0][1].range_m == pytest.approx(50.01 * 1470 / 1500, abs=0.06)


def test_range_and_angle_noise_match_the_figures():
    p = SeatracParams.x150(dropout_prob=0.0, outlier_prob=0.0)
    _, out, _ = _run(p, duration=2000.0, dt=0.05)
    r = np.array([f.range_m for _, f in out])
    az = np.degrees([ssa(f.azimuth - math.atan2(40, 30)) for _, f in out])
    assert np.std(r) == pytest.approx(math.hypot(0.1, 0.1 / math.sqrt(12)), rel=0.1)
    assert np.std(az) == pytest.approx(1.0, rel=0.1)
    assert abs(np.mean(az)) < 0.1


def test_angle_noise_grows_with_the_fit_error():
    """sigma = sigma0 (1 + fit), fit ~ Exp(1): E[(1 + f)^2] = 1 + 2 + 2 = 5 -> 2.24 x."""
    p = SeatracParams.x150(dropout_prob=0.0, outlier_prob=0.0, fit_error_mean=1.0)
    _, out, _ = _run(p, duration=2000.0, dt=0.05)
    az = np.degrees([ssa(f.azimuth - math.atan2(40, 30)) for _, f in out])
    fit = np.array([f.fit_error for _, f in out])
    assert np.std(az) == pytest.approx(math.sqrt(5.0), rel=0.12)
    assert np.mean(fit) == pytest.approx(1.0, rel=0.1)
    assert np.std(az[fit > 2.0]) > 2.0 * np.std(az[fit < 0.5])


def test_dropouts_and_outliers_at_their_rates():
    p = SeatracParams.x150(dropout_prob=0.1, outlier_prob=0.05)
    s, out, flags = _run(p, duration=2000.0, dt=0.05, seed=2)
    assert len(out) / s.pings == pytest.approx(0.9, abs=0.03)
    assert np.mean(flags) == pytest.approx(0.05, abs=0.015)
    r = np.array([f.range_m for _, f in out])
    fl = np.array(flags)
    assert np.all(r[fl] > 50.0 + 2.0 - 0.5)  # a reflection is a longer path
    assert np.all(np.abs(r[~fl] - 50.01) < 0.6)


def test_outages_silence_the_pair():
    _, out, _ = _run(SeatracParams.ideal(outages=((5.0, 15.0),)), duration=20.0)
    t_meas = [f.measurement_time for _, f in out]
    assert len(out) == 10 and not any(5.0 <= t < 15.0 for t in t_meas)


def test_head_attitude_rotates_the_fix():
    """The USV heading 090 and the head mounted 10 deg to starboard: the AUV due north-east...
    azimuth = bearing 53.13 - 90 - 10 = -46.87 deg in the head frame."""
    usv = VehicleTruth(0.0, 0.0, 0.0, 0.0, yaw=math.radians(90.0))
    _, out, _ = _run(SeatracParams.ideal(mount_rpy_deg=(0.0, 0.0, 10.0), enhanced=False), usv=usv, duration=2.0)
    assert math.degrees(out[0][1].azimuth) == pytest.approx(-46.9, abs=0.051)


def test_enhanced_fix_carries_the_remote_depth():
    _, out, _ = _run(SeatracParams.ideal(enhanced=True), duration=2.0)
    f = out[0][1]
    assert f.position_enhanced and f.remote_depth_m == pytest.approx(1.5)
    np.testing.assert_allclose(f.position_xyz, [30.0, 40.0, 1.0], atol=0.06)


def test_simulator_and_chain_agree_on_a_rolling_usv():
    """End to end with noise off: sensors/usbl.py -> navigation/usbl_nav.py recovers the AUV
    within the wire quantisation (0.1 m, 0.1 deg at 50 m: < 0.15 m), USV rolled and pitched."""
    origin = LocalNed(61.4930, 23.7420)
    usv = VehicleTruth(0.0, 5.0, -3.0, 0.0, roll=math.radians(5.0), pitch=math.radians(-3.0), yaw=math.radians(40.0))
    p = SeatracParams.ideal(lever_arm_m=(1.0, 0.5, 0.6), mount_rpy_deg=(0.0, 0.0, -20.0), enhanced=False)
    nav = UsblNavigator(origin, UsblNavParams(mount=UsblMount.from_deg((1.0, 0.5, 0.6), yaw_deg=-20.0),
                                              depth_source="auv"))
    lat, lon, _ = origin.to_wgs84(usv.north, usv.east)
    for k in range(30):
        nav.on_gps(GnssFix(0.1 * k, "g", float(lat), float(lon), 0.0, fix_quality=4))
        nav.on_heading(Heading(0.1 * k, "g", usv.yaw))
    nav.on_usv_attitude(Attitude(0.0, "usv", usv.roll, usv.pitch, usv.yaw))
    _, out, _ = _run(p, usv=usv, duration=2.5)
    assert len(out) == 3
    for _, f in out:
        nav.on_depth(Depth(f.measurement_time, "auv", AUV.down))
        o = nav.on_fix(f)
        assert math.hypot(o.north - AUV.north, o.east - AUV.east) < 0.15
        assert o.down == pytest.approx(AUV.down)


@pytest.mark.parametrize("kw, field", [(dict(ping_period_s=0.0), "ping_period_s"),
                                       (dict(dropout_prob=1.5), "dropout_prob"),
                                       (dict(range_noise_m=-0.1), "range_noise_m"),
                                       (dict(lever_arm_m=(0.0, 1.0)), "lever_arm_m"),
                                       (dict(outlier_extra_min_m=5.0, outlier_extra_max_m=1.0), "outlier_extra_max_m"),
                                       (dict(outages=((3.0, 2.0),)), "outages")])
def test_invalid_parameters_name_the_field(kw, field):
    with pytest.raises(ConfigError, match=field):
        SeatracParams(**kw)
