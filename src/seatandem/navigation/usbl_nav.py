"""The paper's USBL navigation chain: a SeaTrac fix in the USV's USBL head frame -> the AUV in NED.

Paper Section 4.2 (Figs 12-13): "the USBL collects the position of the AUV in the BODY
reference frame of the USBL ... the change from this reference frame to the NED coordinate
system is defined by the combination of a translation and a rotation matrix. These matrices
use the initial heading of the USBL and the /heading and /gps variables from the GPS-Compass."
Written out (Fossen 2011, Eq 2.18 for the rotations; PAPER_NOTES.md "Navigation and
coordinates"):

    p_head = p_usv + R_nb(phi, theta, psi_usv) l_mount                 (head position, NED)
    R_nh   = R_nb(phi, theta, psi_usv) R_bh(mount roll, pitch, yaw)    (head frame -> NED)
    p_auv  = p_head + R_nh x_head,   x_head = r [cos el cos az, cos el sin az, sin el]

with p_usv from /usv_gps through `geodesy.LocalNed` (down 0: the GPS reference point is at the
surface; the GNSS altitude is too noisy to use), psi_usv the GPS-compass true heading
(/usv_heading), phi, theta the USV roll and pitch if an attitude is given (the paper has none:
0), ``l_mount`` the head's lever arm and ``mount_rpy`` its mounting rotation (the "initial
heading of the USBL" is the mounting yaw). Azimuth clockwise from the head's forward mark,
elevation positive down (`messages.UsblFix`).

Depth (SeaTrac's enhanced fix, manual UM-140-D00221 Sec 6.4.2, MSG_REQX): the elevation of a
short-baseline array is its weakest measurement, so by default the AUV's own depth sensor gives
the vertical: dz = d_auv - d_head, the horizontal distance h = sqrt(r^2 - dz^2), the bearing from
the levelled direction R_nh x_head. ``depth_source`` picks "auv" (the AUV's `Depth`, newest
within ``depth_max_age_s``), "remote" (the depth the X110 sent in the fix) or "elevation" (the
angles only); "auv" falls back to "remote" and then to "elevation" when it has nothing.

Timing: the USV pose is interpolated to the fix's ``measurement_time`` (when the reply reached
the head); the AUV was where the fix puts it one travel time earlier, so the output's ``stamp``
is ``measurement_time - range / c``: the time the estimator must apply it at.

Covariance (first order, per fix): along the line of sight ``range_noise_m``; across it
h * sigma_az with sigma_az = ``azimuth_noise_deg`` (1 + ``fit_gain`` fit_error) (the same law as
the device model of `sensors/usbl.py`, stated here independently); plus the GPS position by fix
quality and h * the GPS-compass heading noise; vertical: the depth sensor's noise.

Input checks (a rejected fix is counted in ``rejected[reason]`` and produces nothing):
``flags`` (range or USBL block not valid), ``nan`` (non-finite range, angles or times),
``negative_range``, ``range`` (beyond ``max_range_m``), ``elevation`` (beyond +-90 deg),
``azimuth`` (beyond +-360 deg), ``fit_error`` (above ``max_fit_error``), ``timestamp``
(measurement after its own stamp), ``out_of_order`` (measurement time not after the last
accepted one), ``no_usv_pose`` (no GPS/heading within ``usv_max_age_s`` of the fix),
``geometry`` (the depth difference exceeds the range by more than 3 sigma).
"""

from __future__ import annotations

import bisect
import math
from collections import Counter, deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from ..frames import rot_zyx, ssa
from ..geodesy import LocalNed
from ..messages import Attitude, Depth, GnssFix, Heading, Odometry, UsblFix

__all__ = ["UsblMount", "UsblNavParams", "UsblNavigator", "head_frame_vector", "head_pose", "usbl_to_ned",
           "GNSS_SIGMA_M"]

#: Horizontal 1-sigma [m] of a GNSS fix by GGA quality, for the covariance (receiver typical figures).
GNSS_SIGMA_M = {4: 0.02, 5: 0.3, 2: 0.7, 1: 2.0, 3: 2.0, 6: 5.0}


def head_frame_vector(range_m: float, azimuth: float, elevation: float) -> NDArray[np.float64]:
    """(x, y, z) in the USBL head frame FRD from range [m], azimuth, elevation (down positive) [rad]."""
    ce = math.cos(elevation)
    return np.array([range_m * ce * math.cos(azimuth), range_m * ce * math.sin(azimuth), range_m * math.sin(elevation)])


@dataclass(frozen=True)
class UsblMount:
    """The X150 head on the USV: lever arm in the USV body frame FRD [m], mounting zyx angles [rad]."""

    lever_arm_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0

    def __post_init__(self) -> None:
        la = tuple(float(a) for a in self.lever_arm_m)
        if len(la) != 3 or not all(math.isfinite(a) for a in la):
            raise ConfigError(f"mount.lever_arm_m must be three finite numbers, got {self.lever_arm_m}")
        object.__setattr__(self, "lever_arm_m", la)
        for k in ("roll", "pitch", "yaw"):
            v = getattr(self, k)
            if not (math.isfinite(v) and abs(v) <= 2 * math.pi):
                raise ConfigError(f"mount.{k} must be a finite angle in rad within +-2 pi, got {v}")

    @classmethod
    def from_deg(cls, lever_arm_m=(0.0, 0.0, 0.0), roll_deg=0.0, pitch_deg=0.0, yaw_deg=0.0) -> "UsblMount":
        return cls(tuple(lever_arm_m), math.radians(roll_deg), math.radians(pitch_deg), math.radians(yaw_deg))


def head_pose(usv_ned: ArrayLike, usv_rpy: ArrayLike, mount: UsblMount) -> tuple[NDArray, NDArray]:
    """(head position NED (3,), R head -> NED (3, 3)) from the USV position, zyx attitude and mount."""
    r_nb = rot_zyx(*np.asarray(usv_rpy, dtype=float))
    r_nh = r_nb @ rot_zyx(mount.roll, mount.pitch, mount.yaw)
    return np.asarray(usv_ned, dtype=float) + r_nb @ np.asarray(mount.lever_arm_m), r_nh


def usbl_to_ned(x_head: ArrayLike, usv_ned: ArrayLike, usv_rpy: ArrayLike, mount: UsblMount) -> NDArray[np.float64]:
    """The chain without depth aiding: p_auv = p_head + R_nh x_head (module docstring)."""
    p_h, r_nh = head_pose(usv_ned, usv_rpy, mount)
    return p_h + r_nh @ np.asarray(x_head, dtype=float)


@dataclass(frozen=True)
class UsblNavParams:
    """Chain parameters (module docstring). Noise figures are for the covariance only."""

    mount: UsblMount = UsblMount()
    sound_speed_mps: float = 1500.0
    depth_source: str = "auv"
    depth_max_age_s: float = 1.0
    usv_max_age_s: float = 1.0
    range_noise_m: float = 0.1
    azimuth_noise_deg: float = 1.0
    elevation_noise_deg: float = 1.0
    fit_gain: float = 1.0
    heading_noise_deg: float = 0.1
    depth_noise_m: float = 0.02
    max_range_m: float = 1000.0
    max_fit_error: float = 5.0
    frame_id: str = "ned"

    def __post_init__(self) -> None:
        if self.depth_source not in ("auv", "remote", "elevation"):
            raise ConfigError(f"usbl_nav.depth_source must be 'auv', 'remote' or 'elevation', got {self.depth_source!r}")
        for k in ("sound_speed_mps", "depth_max_age_s", "usv_max_age_s", "max_range_m", "max_fit_error"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"usbl_nav.{k} must be > 0, got {v}")
        for k in ("range_noise_m", "azimuth_noise_deg", "elevation_noise_deg", "fit_gain", "heading_noise_deg",
                  "depth_noise_m"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"usbl_nav.{k} must be >= 0, got {v}")

    @classmethod
    def paper(cls, **kw) -> "UsblNavParams":
        """The paper's chain: heading rotation and GPS translation, here with depth aiding by default."""
        return cls(**kw)


class _Series:
    """A short time series (time-ordered) with linear interpolation; angles interpolate through ssa."""

    def __init__(self, maxlen: int = 64, angle: bool = False) -> None:
        self.t: deque[float] = deque(maxlen=maxlen)
        self.v: deque = deque(maxlen=maxlen)
        self.angle = angle

    def add(self, t: float, v) -> bool:
        if self.t and t <= self.t[-1]:
            return False
        self.t.append(t)
        self.v.append(v)
        return True

    def at(self, t: float, max_age: float):
        if not self.t:
            return None
        ts = self.t
        if t >= ts[-1]:
            return self.v[-1] if t - ts[-1] <= max_age else None
        if t <= ts[0]:
            return self.v[0] if ts[0] - t <= max_age else None
        i = bisect.bisect_right(list(ts), t)
        t0, t1 = ts[i - 1], ts[i]
        if min(t - t0, t1 - t) > max_age:
            return None
        a = (t - t0) / (t1 - t0)
        v0, v1 = self.v[i - 1], self.v[i]
        if self.angle:
            return float(ssa(v0 + a * float(ssa(v1 - v0))))
        return tuple(x0 + a * (x1 - x0) for x0, x1 in zip(v0, v1))


class UsblNavigator:
    """Turns /usv_gps, /usv_heading, the AUV's depth and USBL fixes into AUV positions (Odometry).

    Feed it with `on_gps`, `on_heading`, `on_usv_attitude` (optional), `on_depth` (the AUV's
    pressure sensor) and `on_fix`; `on_fix` returns an `Odometry` in NED stamped at the time the
    AUV was there, with the position covariance in ``covariance[:3, :3]`` (NaN elsewhere), or
    None when the fix is rejected (counted in ``rejected``).
    """

    def __init__(self, origin: LocalNed, params: UsblNavParams | None = None) -> None:
        self.origin = origin
        self.params = params or UsblNavParams()
        self._pos = _Series()
        self._hdg = _Series(angle=True)
        self._rp = (0.0, 0.0)
        self._depth: tuple[float, float] | None = None
        self._last_meas = -math.inf
        self.rejected: Counter[str] = Counter()
        self.depth_used: Counter[str] = Counter()
        self.accepted = 0
        self.last_info: dict = {}

    # ---------------------------------------------------------------- inputs
    def on_gps(self, msg: GnssFix) -> None:
        if msg.fix_quality <= 0 or not (math.isfinite(msg.lat_deg) and math.isfinite(msg.lon_deg)
                                        and math.isfinite(msg.stamp)):
            return
        n, e, _ = self.origin.to_ned(msg.lat_deg, msg.lon_deg, 0.0)
        if not self._pos.add(msg.stamp, (float(n), float(e), float(msg.fix_quality))):
            self.rejected["gps_out_of_order"] += 1

    def on_heading(self, msg: Heading) -> None:
        if not msg.valid or not (math.isfinite(msg.heading) and math.isfinite(msg.stamp)):
            return
        if not self._hdg.add(msg.stamp, float(ssa(msg.heading))):
            self.rejected["heading_out_of_order"] += 1

    def on_usv_attitude(self, msg: Attitude) -> None:
        if math.isfinite(msg.roll) and math.isfinite(msg.pitch):
            self._rp = (float(msg.roll), float(msg.pitch))

    def on_depth(self, msg: Depth) -> None:
        if math.isfinite(msg.depth_m) and math.isfinite(msg.stamp) and msg.depth_m >= -1.0:
            if self._depth is None or msg.stamp > self._depth[0]:
                self._depth = (float(msg.stamp), float(msg.depth_m))

    # ---------------------------------------------------------------- the fix
    def _reject(self, why: str) -> None:
        self.rejected[why] += 1
        return None

    def check(self, fix: UsblFix) -> str | None:
        """The reason a fix is unusable, or None (module docstring lists the reasons)."""
        p = self.params
        if not (fix.range_valid and fix.usbl_valid):
            return "flags"
        vals = (fix.range_m, fix.azimuth, fix.elevation, fix.stamp, fix.measurement_time)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
            return "nan"
        if fix.range_m < 0:
            return "negative_range"
        if fix.range_m > p.max_range_m:
            return "range"
        if abs(fix.elevation) > math.pi / 2 + 1e-12:
            return "elevation"
        if abs(fix.azimuth) > 2 * math.pi:
            return "azimuth"
        if math.isfinite(fix.fit_error) and fix.fit_error > p.max_fit_error:
            return "fit_error"
        if fix.measurement_time > fix.stamp + 1e-9:
            return "timestamp"
        if fix.measurement_time <= self._last_meas:
            return "out_of_order"
        return None

    def on_fix(self, fix: UsblFix) -> Odometry | None:
        p = self.params
        why = self.check(fix)
        if why is not None:
            return self._reject(why)
        tm = fix.measurement_time
        pos = self._pos.at(tm, p.usv_max_age_s)
        hdg = self._hdg.at(tm, p.usv_max_age_s)
        if pos is None or hdg is None:
            return self._reject("no_usv_pose")
        r = float(fix.range_m)
        p_h, r_nh = head_pose((pos[0], pos[1], 0.0), (self._rp[0], self._rp[1], hdg), p.mount)
        x_h = head_frame_vector(r, float(fix.azimuth), float(fix.elevation))
        lev = r_nh @ x_h
        t_auv = tm - r / p.sound_speed_mps
        d_auv, src = math.nan, "elevation"
        if p.depth_source == "auv" and self._depth is not None and abs(self._depth[0] - t_auv) <= p.depth_max_age_s:
            d_auv, src = self._depth[1], "auv"
        elif p.depth_source in ("auv", "remote") and math.isfinite(fix.remote_depth_m):
            d_auv, src = float(fix.remote_depth_m), "remote"
        sig_az = math.radians(p.azimuth_noise_deg) * (1.0 + p.fit_gain * (fix.fit_error if math.isfinite(fix.fit_error)
                                                                           else 0.0))
        if src != "elevation":
            dz = d_auv - p_h[2]
            if abs(dz) > r + 3.0 * p.range_noise_m + 3.0 * p.depth_noise_m:
                return self._reject("geometry")
            h = math.sqrt(max(r * r - dz * dz, 0.0))
            b = math.atan2(lev[1], lev[0])
            pn, pe, pd = p_h[0] + h * math.cos(b), p_h[1] + h * math.sin(b), d_auv
            # dh = (r dr - dz ddz) / h (bounded near h = 0 by r)
            hh = max(h, 0.05 * r, 0.1)
            var_along = (r * p.range_noise_m / hh) ** 2 + (dz * p.depth_noise_m / hh) ** 2
            var_down = p.depth_noise_m ** 2
        else:
            pn, pe, pd = p_h + lev
            h = math.hypot(lev[0], lev[1])
            b = math.atan2(lev[1], lev[0])
            el = float(fix.elevation)
            sig_el = math.radians(p.elevation_noise_deg) * (1.0 + p.fit_gain * (fix.fit_error if math.isfinite(
                fix.fit_error) else 0.0))
            var_along = (math.cos(el) * p.range_noise_m) ** 2 + (r * math.sin(el) * sig_el) ** 2
            var_down = (math.sin(el) * p.range_noise_m) ** 2 + (r * math.cos(el) * sig_el) ** 2
        var_cross = (h * sig_az) ** 2 + (h * math.radians(p.heading_noise_deg)) ** 2
        var_gps = GNSS_SIGMA_M.get(int(pos[2]), 2.0) ** 2
        c, s = math.cos(b), math.sin(b)
        cov = np.full((6, 6), np.nan)
        cov[:3, :3] = 0.0
        cov[0, 0] = c * c * var_along + s * s * var_cross + var_gps
        cov[1, 1] = s * s * var_along + c * c * var_cross + var_gps
        cov[0, 1] = cov[1, 0] = c * s * (var_along - var_cross)
        cov[2, 2] = var_down
        self._last_meas = tm
        self.accepted += 1
        self.depth_used[src] += 1
        self.last_info = {"range_m": r, "horizontal_m": h, "bearing": b, "depth_source": src,
                          "measurement_time": tm, "arrival_stamp": fix.stamp}
        return Odometry(stamp=t_auv, frame_id=p.frame_id, north=float(pn), east=float(pe), down=float(pd),
                        roll=math.nan, pitch=math.nan, yaw=math.nan, covariance=cov)
