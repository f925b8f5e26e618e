"""Simulated SeaTrac pair: an X150 USBL head on the USV pinging an X110 beacon on the AUV (issue 5).

Paper Sections 2.4 and 4.2 (Fig 13): the USV's X150 ("USBL #1") sends PING messages, the AUV's
X110 ("USBL #2") replies, and the X150 outputs the fix (SeaTrac ACOFIX_T, Serial Command
Interface Reference UM-140-D00221 Sec 6.4.2) with the beacon's range, incoming-signal azimuth and
elevation, a fit error and the position. This simulator emits `messages.UsblFix` exactly as the
driver (`drivers/seatrac.acofix_to_usbl_fix`) maps ACOFIX_T: head frame FRD, azimuth clockwise
from the head's forward mark, elevation positive DOWN, values quantised as on the wire
(range 0.1 m, angles 0.1 deg, fit error 0.01).

Timing (manual Sec 8.1, PING protocol). A ping leaves the head at t_p every ``ping_period_s``
(about 1 s, the paper's rate). The X110 replies after ``turnaround_s``; the reply leaves the AUV
at t_tx = t_p + r/c + turnaround and reaches the head at t_a = t_tx + r/c. The geometry of
the fix is the AUV at t_tx and the head at t_a (the simulator takes both at the simulation step
that contains t_tx; the head is on a moored USV). ``measurement_time = t_a`` (the
`UsblFix` docstring); the fix is output, and ``stamp``-ed, ``output_delay_s`` later (DSP + serial;
0.1 s, our estimate). The device's range is its VOS setting times half the round trip minus the
turnaround (manual 6.4.2 RANGE_TIME/RANGE_DIST), so a wrong ``vos_setting_mps`` scales the range.

Errors, per fix:
- range: white noise ``range_noise_m`` (0.1 m);
- azimuth / elevation: white noise ``azimuth_noise_deg`` / ``elevation_noise_deg`` times
  (1 + ``fit_gain`` * fit_error), with the fit error drawn Exponential(``fit_error_mean``)
  (0 = the noise is exactly the stated figure); the manual: fit error "towards 0.0 indicate a
  better fit, ... increasing above 2-3 indicate poorer fits and larger error tolerances";
- dropouts: with ``dropout_prob`` no reply is decoded (the X150 reports a ping timeout, no fix),
  and no fix at all during the ``outages`` intervals;
- multipath outliers: with ``outlier_prob`` the decoded reply is a reflection: the range
  grows by U(``outlier_extra_min_m``, ``outlier_extra_max_m``), the azimuth is off by
  U(-``outlier_azimuth_deg``, +), the elevation is mirrored about the horizontal with
  probability 1/2 (a surface bounce) and the fit error is U(0, 3). ``last_outlier`` says
  whether the last fix returned was one (for scoring, never for the navigation code).

Enhanced mode (ACOFIX POSITION_ENHANCED, MSG_REQX): the fix carries the X110's own depth
sensor reading in ``remote_depth_m`` (``remote_depth_noise_m``) and the position is computed
from it, as the device does (manual 6.4.2, POSITION_DEPTH).

``SeatracUsbl(SeatracParams.x150()).sample(t, PairTruth(usv, auv), rng) -> UsblFix | None``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..frames import rot_zyx, ssa
from ..messages import UsblFix

__all__ = ["SeatracParams", "SeatracUsbl"]

_DD = math.radians(0.1)  # deci-degree


@dataclass(frozen=True)
class SeatracParams:
    """X150/X110 pair parameters (module docstring). Mounting: head lever arm in the USV body
    frame FRD [m] and head attitude relative to the USV body (zyx roll, pitch, yaw) [deg]."""

    ping_period_s: float = 1.0
    sound_speed_mps: float = 1500.0
    vos_setting_mps: float = 1500.0
    turnaround_s: float = 0.0
    output_delay_s: float = 0.1
    range_noise_m: float = 0.1
    azimuth_noise_deg: float = 1.0
    elevation_noise_deg: float = 1.0
    fit_error_mean: float = 0.0
    fit_gain: float = 1.0
    dropout_prob: float = 0.1
    outlier_prob: float = 0.02
    outlier_extra_min_m: float = 2.0
    outlier_extra_max_m: float = 20.0
    outlier_azimuth_deg: float = 30.0
    max_range_m: float = 1000.0
    outages: tuple[tuple[float, float], ...] = ()
    enhanced: bool = True
    remote_depth_noise_m: float = 0.02
    lever_arm_m: tuple[float, float, float] = (0.0, 0.0, 0.5)
    mount_rpy_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    beacon_id: int = 1
    frame_id: str = "usv/usbl"

    def __post_init__(self) -> None:
        pos = ("ping_period_s", "sound_speed_mps", "vos_setting_mps", "max_range_m")
        nonneg = ("turnaround_s", "output_delay_s", "range_noise_m", "azimuth_noise_deg", "elevation_noise_deg",
                  "fit_error_mean", "fit_gain", "outlier_extra_min_m", "outlier_azimuth_deg", "remote_depth_noise_m")
        for k in pos:
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"usbl.{k} must be > 0, got {v}")
        for k in nonneg:
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"usbl.{k} must be >= 0, got {v}")
        for k in ("dropout_prob", "outlier_prob"):
            v = getattr(self, k)
            if not (math.isfinite(v) and 0 <= v <= 1):
                raise ConfigError(f"usbl.{k} must be within [0, 1], got {v}")
        if not self.outlier_extra_max_m >= self.outlier_extra_min_m:
            raise ConfigError(f"usbl.outlier_extra_max_m must be >= outlier_extra_min_m, got {self.outlier_extra_max_m}")
        for k in ("lever_arm_m", "mount_rpy_deg"):
            v = tuple(float(a) for a in getattr(self, k))
            if len(v) != 3 or not all(math.isfinite(a) for a in v):
                raise ConfigError(f"usbl.{k} must be three finite numbers, got {getattr(self, k)}")
            object.__setattr__(self, k, v)
        object.__setattr__(self, "outages", tuple((float(a), float(b)) for a, b in self.outages))
        for a, b in self.outages:
            if not (math.isfinite(a) and math.isfinite(b) and b > a):
                raise ConfigError(f"usbl.outages: each interval needs finite t0 < t1, got {(a, b)}")

    @classmethod
    def x150(cls, **kw) -> "SeatracParams":
        """The issue's figures: 1 deg angles, 0.1 m range, 10 % dropouts, 2 % multipath outliers."""
        return cls(**kw)

    @classmethod
    def ideal(cls, **kw) -> "SeatracParams":
        """No noise, no dropouts, no outliers, no delay beyond the acoustics (worked tests)."""
        base = dict(range_noise_m=0.0, azimuth_noise_deg=0.0, elevation_noise_deg=0.0, dropout_prob=0.0,
                    outlier_prob=0.0, remote_depth_noise_m=0.0, output_delay_s=0.0)
        base.update(kw)
        return cls(**base)

    def head_pose(self, usv) -> tuple[np.ndarray, np.ndarray]:
        """(head position in NED (3,), R head -> NED (3, 3)) for a USV truth."""
        r_nb = rot_zyx(usv.roll, usv.pitch, usv.yaw)
        r_bh = rot_zyx(*np.radians(self.mount_rpy_deg))
        p = np.array([usv.north, usv.east, usv.down]) + r_nb @ np.asarray(self.lever_arm_m)
        return p, r_nb @ r_bh


class SeatracUsbl:
    """The ping/reply state machine (module docstring)."""

    def __init__(self, params: SeatracParams | None = None) -> None:
        self.params = params or SeatracParams()
        self.next_ping = 0.0
        self._pending: tuple[float, float, float] | None = None  # (t_ping, t_tx, outbound range)
        self._queue: deque[tuple[UsblFix, bool]] = deque()
        self.last_outlier = False
        self.pings = 0
        self.dropped = 0

    def _in_outage(self, t: float) -> bool:
        return any(a <= t < b for a, b in self.params.outages)

    def sample(self, t: float, truth, rng: np.random.Generator) -> UsblFix | None:
        """Advance to time t; return a fix whose output time has come, else None."""
        p = self.params
        usv, auv = (truth.usv, truth.auv) if hasattr(truth, "usv") else truth
        if self._pending is None and t + 1e-9 >= self.next_ping:
            t_p = self.next_ping
            self.next_ping += p.ping_period_s
            if self.next_ping <= t:
                self.next_ping = t + p.ping_period_s
            head, _ = p.head_pose(usv)
            r0 = float(np.linalg.norm(auv.position - head))
            self._pending = (t_p, t_p + r0 / p.sound_speed_mps + p.turnaround_s, r0)
            self.pings += 1
        if self._pending is not None and t + 1e-9 >= self._pending[1]:
            t_p, t_tx, r0 = self._pending
            self._pending = None
            fix = self._reply(t_tx, t_p, r0, usv, auv, rng)
            if fix is not None:
                self._queue.append(fix)
            else:
                self.dropped += 1
        if self._queue and t + 1e-9 >= self._queue[0][0].stamp:
            fix, outlier = self._queue.popleft()
            self.last_outlier = outlier
            return fix
        return None

    def _reply(self, t_tx: float, t_p: float, r0: float, usv, auv, rng: np.random.Generator):
        p = self.params
        head, r_nh = p.head_pose(usv)
        vec_h = r_nh.T @ (auv.position - head)
        r_true = float(np.linalg.norm(vec_h))
        t_a = t_tx + r_true / p.sound_speed_mps
        # draw every random number of a ping, whatever happens, so a seed gives the same stream
        u_drop, u_out, u_mirror = rng.random(3)
        n = rng.standard_normal(4)
        extra = rng.uniform(p.outlier_extra_min_m, p.outlier_extra_max_m)
        daz = math.radians(rng.uniform(-p.outlier_azimuth_deg, p.outlier_azimuth_deg))
        fit_out = rng.uniform(0.0, 3.0)
        fit = rng.exponential(p.fit_error_mean) if p.fit_error_mean > 0 else 0.0
        if self._in_outage(t_p) or u_drop < p.dropout_prob or r_true > p.max_range_m:
            return None
        outlier = u_out < p.outlier_prob
        # round trip t_a - t_p = (r0 + r) / c + turnaround (outbound leg at the ping, return leg at the
        # reply) -> the device's range with its VOS setting
        rng_m = p.vos_setting_mps * (r0 + r_true) / p.sound_speed_mps / 2.0
        az = math.atan2(vec_h[1], vec_h[0])
        el = math.atan2(vec_h[2], math.hypot(vec_h[0], vec_h[1]))
        if outlier:
            rng_m += extra
            az += daz
            if u_mirror < 0.5:
                el = -el
            fit = fit_out
        k = 1.0 + p.fit_gain * fit
        rng_m += p.range_noise_m * n[0]
        az += math.radians(p.azimuth_noise_deg) * k * n[1]
        el += math.radians(p.elevation_noise_deg) * k * n[2]
        el = min(max(el, -math.pi / 2), math.pi / 2)
        rng_m = max(round(rng_m * 10.0) / 10.0, 0.0)
        az = float(ssa(round(az / _DD) * _DD))
        el = round(el / _DD) * _DD
        fit = round(fit * 100.0) / 100.0
        fix = UsblFix(stamp=t_a + p.output_delay_s, frame_id=p.frame_id, beacon_id=p.beacon_id, range_m=rng_m,
                      azimuth=az, elevation=el, fit_error=fit, rssi_db=-60.0 - 20 * math.log10(max(r_true, 1.0)),
                      range_valid=True, usbl_valid=True, position_valid=True, position_enhanced=p.enhanced,
                      measurement_time=t_a)
        ce = math.cos(el)
        xyz = np.array([rng_m * ce * math.cos(az), rng_m * ce * math.sin(az), rng_m * math.sin(el)])
        if p.enhanced:
            d_remote = max(auv.down + p.remote_depth_noise_m * n[3], 0.0)
            fix.remote_depth_m = round(d_remote * 10.0) / 10.0
            # the device: bearing from the levelled direction, depth from the remote sensor
            lev = r_nh @ xyz
            dz = fix.remote_depth_m - head[2]
            h = math.sqrt(max(rng_m * rng_m - dz * dz, 0.0))
            b = math.atan2(lev[1], lev[0])
            xyz = r_nh.T @ np.array([h * math.cos(b), h * math.sin(b), dz])
        fix.position_xyz = np.round(xyz * 10.0) / 10.0
        return fix, outlier
