"""The paper's USBL chain (Section 4.2, Figs 12-13) with worked numbers, and its input checks (issue 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pyproj import Geod

from seatandem.errors import ConfigError
from seatandem.geodesy import LocalNed
from seatandem.messages import Depth, GnssFix, Heading, UsblFix
from seatandem.navigation.usbl_nav import (UsblMount, UsblNavigator, UsblNavParams, head_frame_vector, head_pose,
                                           usbl_to_ned)

# Mission origin near the paper's field test (Pyhajarvi, Tampere; PAPER_NOTES "Field-test conditions")
ORIGIN = LocalNed(61.4930, 23.7420)
USV_LAT, USV_LON = 61.49345, 23.74310  # a known USV position about 50 m N, 50 m E of the origin
GEOD = Geod(ellps="WGS84")
S2 = 20.0 / math.sqrt(2.0)  # 14.142 m: 20 m at 45 deg


def _nav(**kw) -> UsblNavigator:
    return UsblNavigator(ORIGIN, UsblNavParams(**kw))


def _feed_usv(nav: UsblNavigator, heading_deg: float, t0: float = 9.0, t1: float = 11.0) -> None:
    for t in np.arange(t0, t1 + 1e-9, 0.1):
        nav.on_gps(GnssFix(float(t), "usv/gnss", USV_LAT, USV_LON, 20.0, fix_quality=4))
        nav.on_heading(Heading(float(t), "usv/gnss", math.radians(heading_deg)))


def _fix(range_m=20.0, az_deg=0.0, el_deg=45.0, t=10.0, **kw) -> UsblFix:
    base = dict(stamp=t + 0.1, frame_id="usv/usbl", beacon_id=1, range_m=range_m, azimuth=math.radians(az_deg),
                elevation=math.radians(el_deg), fit_error=0.0, range_valid=True, usbl_valid=True,
                measurement_time=t)
    base.update(kw)
    return UsblFix(**base)


def _usv_ned() -> np.ndarray:
    n, e, _ = ORIGIN.to_ned(USV_LAT, USV_LON)
    return np.array([float(n), float(e), 0.0])


def test_head_frame_vector_dead_ahead_45_deg_down():
    """20 m dead ahead at 45 deg depression: x = z = 20 cos 45 = 14.142 m, y = 0 (FRD head frame)."""
    np.testing.assert_allclose(head_frame_vector(20.0, 0.0, math.radians(45.0)), [S2, 0.0, S2], atol=1e-12)
    # 90 deg azimuth is starboard (clockwise from the forward mark): +y
    np.testing.assert_allclose(head_frame_vector(10.0, math.pi / 2, 0.0), [0.0, 10.0, 0.0], atol=1e-12)


def test_worked_chain_heading_090_puts_auv_east_and_below_within_1cm():
    """Issue 5 Must show: USV heading 090 deg, fix 20 m dead ahead at 45 deg depression ->
    14.142 m east and 14.142 m below the head. Checked in NED and, independently, on the
    ellipsoid: the AUV's WGS84 position is the geodesic 14.142 m from the USV along azimuth 90."""
    nav = _nav(depth_source="elevation")
    _feed_usv(nav, 90.0)
    out = nav.on_fix(_fix())
    assert out is not None
    usv = _usv_ned()
    assert out.north - usv[0] == pytest.approx(0.0, abs=0.01)
    assert out.east - usv[1] == pytest.approx(14.142, abs=0.01)
    assert out.down - usv[2] == pytest.approx(14.142, abs=0.01)
    lat, lon, _ = ORIGIN.to_wgs84(out.north, out.east, out.down)
    lon_g, lat_g, _ = GEOD.fwd(USV_LON, USV_LAT, 90.0, S2)
    az, _, dist = GEOD.inv(lon_g, lat_g, float(lon), float(lat))
    assert dist < 0.01
    # the output is stamped when the AUV was there: one travel time before the reply arrived
    assert out.stamp == pytest.approx(10.0 - 20.0 / 1500.0)
    assert out.frame_id == "ned"


def test_worked_chain_with_depth_aiding_gives_the_same_point():
    """SeaTrac enhanced mode: the AUV's own depth sensor gives dz; horizontal sqrt(r^2 - dz^2) = 14.142 m."""
    nav = _nav(depth_source="auv")
    _feed_usv(nav, 90.0)
    nav.on_depth(Depth(10.0, "auv/depth", S2))
    out = nav.on_fix(_fix(el_deg=30.0))  # a wrong elevation does not matter when the depth is known
    usv = _usv_ned()
    assert out.east - usv[1] == pytest.approx(S2, abs=0.01)
    assert out.north - usv[0] == pytest.approx(0.0, abs=0.01)
    assert out.down == pytest.approx(S2, abs=1e-9)
    assert nav.depth_used["auv"] == 1


def test_worked_chain_mount_offset_lever_arm_and_heading_030():
    """Heading 030, head mounted rotated 15 deg to port (mount yaw -15 deg) 1 m forward and 0.5 m
    down of the GPS reference, fix at azimuth 45 deg, elevation 30 deg, range 20 m:
    head frame x = y = 20 cos30 cos45 = 12.247 m, z = 20 sin30 = 10 m; true bearing
    30 - 15 + 45 = 60 deg, horizontal 20 cos30 = 17.3205 m -> (8.6603, 15.0000) from the head;
    lever arm (1, 0, 0.5) rotated by 30 deg -> (0.8660, 0.5000, 0.5). AUV - USV =
    (9.5263, 15.5000, 10.5000) m."""
    mount = UsblMount.from_deg((1.0, 0.0, 0.5), yaw_deg=-15.0)
    nav = _nav(depth_source="elevation", mount=mount)
    _feed_usv(nav, 30.0)
    out = nav.on_fix(_fix(20.0, 45.0, 30.0))
    usv = _usv_ned()
    assert out.north - usv[0] == pytest.approx(9.5263, abs=0.01)
    assert out.east - usv[1] == pytest.approx(15.5000, abs=0.01)
    assert out.down - usv[2] == pytest.approx(10.5000, abs=0.01)
    # the pure functions agree
    p = usbl_to_ned(head_frame_vector(20.0, math.radians(45), math.radians(30)), usv, (0, 0, math.radians(30)), mount)
    np.testing.assert_allclose(p - usv, [9.5263, 15.5, 10.5], atol=1e-3)


def test_worked_chain_heading_270_mount_yaw_180():
    """A head mounted backwards (mount yaw 180 deg) on a USV heading 270: dead ahead of the head is
    true bearing 090, so a 10 m level fix lands 10 m east of the USV."""
    mount = UsblMount.from_deg(yaw_deg=180.0)
    nav = _nav(depth_source="elevation", mount=mount)
    _feed_usv(nav, 270.0)
    out = nav.on_fix(_fix(10.0, 0.0, 0.0))
    usv = _usv_ned()
    np.testing.assert_allclose([out.north - usv[0], out.east - usv[1], out.down], [0.0, 10.0, 0.0], atol=0.01)


def test_head_pose_rolls_with_the_usv():
    """USV rolled 90 deg to starboard: the head's +y (starboard) points down (Fossen Eq 2.18)."""
    _, r = head_pose((0, 0, 0), (math.pi / 2, 0, 0), UsblMount())
    np.testing.assert_allclose(r @ [0, 1, 0], [0, 0, 1], atol=1e-12)


def test_usv_pose_interpolated_to_the_measurement_time():
    """A USV turning at 10 deg/s: the heading used is the one at measurement_time, not the newest."""
    nav = _nav(depth_source="elevation")
    for k in range(21):
        t = 9.0 + 0.1 * k
        nav.on_gps(GnssFix(t, "g", USV_LAT, USV_LON, 0.0, fix_quality=4))
        nav.on_heading(Heading(t, "g", math.radians(80.0 + 10.0 * (t - 9.0))))  # 90 deg at t = 10
    out = nav.on_fix(_fix(20.0, 0.0, 0.0, t=10.0, stamp=11.0))
    usv = _usv_ned()
    assert out.north - usv[0] == pytest.approx(0.0, abs=0.01)
    assert out.east - usv[1] == pytest.approx(20.0, abs=0.01)


def test_covariance_is_wider_across_the_line_of_sight():
    """1 deg azimuth at 40 m: sigma across = 0.70 m; along: the 0.1 m range noise."""
    nav = _nav(depth_source="elevation", heading_noise_deg=0.0, elevation_noise_deg=0.0)
    _feed_usv(nav, 0.0)
    out = nav.on_fix(_fix(40.0, 0.0, 0.0))  # due north: along = north, across = east
    c = out.covariance
    assert math.sqrt(c[1, 1]) == pytest.approx(math.sqrt((40 * math.radians(1.0)) ** 2 + 0.02 ** 2), rel=1e-6)
    assert math.sqrt(c[0, 0]) == pytest.approx(math.hypot(0.1, 0.02), rel=1e-6)
    assert np.all(np.linalg.eigvalsh(c[:2, :2]) > 0)
    # a poor fit error widens it: sigma_az (1 + fit)
    out2 = nav.on_fix(_fix(40.0, 0.0, 0.0, t=10.5, fit_error=1.0))
    assert out2.covariance[1, 1] > 3.5 * c[1, 1]


@pytest.mark.parametrize("bad, reason", [
    (dict(range_m=float("nan")), "nan"),
    (dict(azimuth=float("nan")), "nan"),
    (dict(measurement_time=float("nan")), "nan"),
    (dict(range_m=-1.0), "negative_range"),
    (dict(elevation=math.radians(95.0)), "elevation"),
    (dict(elevation=math.radians(-90.5)), "elevation"),
    (dict(usbl_valid=False), "flags"),
    (dict(range_valid=False), "flags"),
    (dict(range_m=5000.0), "range"),
    (dict(fit_error=9.0), "fit_error"),
    (dict(measurement_time=10.0, stamp=9.0), "timestamp"),
])
def test_bad_fixes_are_rejected_and_counted(bad, reason):
    nav = _nav()
    _feed_usv(nav, 90.0)
    assert nav.on_fix(_fix(**bad)) is None
    assert nav.rejected[reason] == 1
    assert nav.accepted == 0


def test_out_of_order_fix_is_rejected():
    nav = _nav(depth_source="elevation")
    _feed_usv(nav, 90.0)
    assert nav.on_fix(_fix(t=10.5)) is not None
    assert nav.on_fix(_fix(t=10.2)) is None  # measured before the last accepted one
    assert nav.on_fix(_fix(t=10.5)) is None  # a duplicate
    assert nav.rejected["out_of_order"] == 2
    assert nav.accepted == 1


def test_no_usv_pose_and_impossible_geometry():
    nav = _nav()
    assert nav.on_fix(_fix()) is None  # no GPS/heading yet
    assert nav.rejected["no_usv_pose"] == 1
    _feed_usv(nav, 90.0)
    nav.on_depth(Depth(10.0, "auv", 30.0))  # 30 m deep cannot be 20 m away
    assert nav.on_fix(_fix(t=10.3)) is None
    assert nav.rejected["geometry"] == 1


def test_invalid_gnss_is_not_used():
    """A quality-0 GGA (outage) carries no position; the navigator keeps only valid fixes."""
    nav = _nav(depth_source="elevation")
    nav.on_gps(GnssFix(10.0, "g", float("nan"), float("nan"), fix_quality=0))
    nav.on_heading(Heading(10.0, "g", float("nan"), valid=False))
    assert nav.on_fix(_fix()) is None
    assert nav.rejected["no_usv_pose"] == 1


def test_params_validation_names_the_field():
    with pytest.raises(ConfigError, match="depth_source"):
        UsblNavParams(depth_source="sonar")
    with pytest.raises(ConfigError, match="range_noise_m"):
        UsblNavParams(range_noise_m=-1.0)
    with pytest.raises(ConfigError, match="lever_arm_m"):
        UsblMount(lever_arm_m=(0.0, float("nan"), 0.0))


# ------------------------------------------------------------------------------ property tests
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_any_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e4, 1e4))


@settings(max_examples=200, deadline=None)
@given(r=_any_float, az=_any_float, el=_any_float, tm=_any_float, fit=_any_float,
       rv=st.booleans(), uv=st.booleans())
def test_any_fix_gives_a_finite_position_or_a_counted_rejection(r, az, el, tm, fit, rv, uv):
    nav = _nav()
    _feed_usv(nav, 90.0)
    nav.on_depth(Depth(10.0, "auv", 1.5))
    stamp = tm + 0.1 if math.isfinite(tm) else tm
    out = nav.on_fix(UsblFix(stamp, "usv/usbl", 1, range_m=r, azimuth=az, elevation=el, fit_error=fit,
                             range_valid=rv, usbl_valid=uv, measurement_time=tm))
    if out is None:
        assert sum(nav.rejected.values()) == 1 and nav.accepted == 0
    else:
        assert all(math.isfinite(v) for v in (out.north, out.east, out.down, out.stamp))
        assert np.all(np.isfinite(out.covariance[:3, :3]))
        assert rv and uv and r >= 0 and abs(el) <= math.pi / 2 + 1e-12
