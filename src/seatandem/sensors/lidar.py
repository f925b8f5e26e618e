"""Simulated SICK MRS1000 4-layer LiDAR (paper Section 3.1, Fig 8).

Device (SICK MRS1000 datasheet, as the paper quotes it): four layers at -2.5, 0, +2.5, +5.0 deg
elevation, 275 deg aperture at 0.25 deg steps (1101 points per layer), working range
0.2-64 m, 50 Hz telegrams each carrying one layer (so each layer at 12.5 Hz), up to three
echoes per beam with RSSI. One `messages.LidarScan` per telegram, frame FLU (x forward, y left,
z up), azimuth counter-clockwise from x.

Model, per telegram, vectorized over the 1101 rays (and the solids, `World.raycast`):

- Hard echo: the nearest solid along the ray, opaque. Detected when its range is within
  ``range_max_m * sqrt(remission * cos(incidence) / 0.9)`` (the datasheet's 64 m at 90 %
  remission; lidar equation 1/r^2 for a Lambertian target), range noise N(0, 30 mm).
- Calm water surface: a ray that meets it gives no return and stops (specular reflection);
  ``water_return_prob`` > 0 gives random returns there (a rough surface).
- Rain and fog: each beam gets, with probability ``rain_prob`` / ``fog_prob``, a near echo
  (range 0.2 m + exponential with mean ``rain_mean_m`` / ``fog_mean_m``, within 10 m and in
  front of the hard echo) with a low RSSI. Echoes are sorted by range: clutter comes first, the
  solid behind it last; that is why the device's multi-echo output is used (last echo).
- RSSI (device units 0..254): 254 * remission * cos(incidence) * min(1, (10 m / r)^2) for
  solids, 2..20 for clutter.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError
from ..messages import LidarScan
from .sonar import pose4
from .world import World

__all__ = ["Mrs1000Params", "Mrs1000", "CLUTTER_MAX_M"]

CLUTTER_MAX_M = 10.0
_EMPTY = np.zeros(0)


@dataclass(frozen=True)
class Mrs1000Params:
    layers_deg: tuple[float, ...] = (-2.5, 0.0, 2.5, 5.0)
    aperture_deg: float = 275.0
    step_deg: float = 0.25
    range_min_m: float = 0.2
    range_max_m: float = 64.0
    telegram_rate_hz: float = 50.0
    max_echoes: int = 3
    range_noise_m: float = 0.03
    rain_prob: float = 0.0
    rain_mean_m: float = 2.0
    fog_prob: float = 0.0
    fog_mean_m: float = 1.0
    water_return_prob: float = 0.0
    mount_xyz_frd: tuple[float, float, float] = (1.0, 0.0, -1.2)  # 1.2 m above the waterline
    mount_yaw: float = 0.0
    frame_id: str = "usv/lidar"

    def __post_init__(self) -> None:
        def need(ok: bool, name: str, why: str) -> None:
            if not ok:
                raise ConfigError(f"Mrs1000Params.{name} {why}, got {getattr(self, name)!r}")

        for name in ("aperture_deg", "step_deg", "range_min_m", "range_max_m", "telegram_rate_hz",
                     "range_noise_m", "rain_prob", "rain_mean_m", "fog_prob", "fog_mean_m",
                     "water_return_prob", "mount_yaw"):
            v = getattr(self, name)
            need(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v), name,
                 "must be a finite number")
        need(len(self.layers_deg) >= 1 and all(-90 < float(a) < 90 for a in self.layers_deg), "layers_deg",
             "must be one or more elevations in (-90, 90) deg")
        need(0 < self.aperture_deg <= 360, "aperture_deg", "must be in (0, 360]")
        need(self.step_deg > 0, "step_deg", "must be > 0")
        need(0 <= self.range_min_m < self.range_max_m, "range_min_m", "must be >= 0 and < range_max_m")
        need(self.telegram_rate_hz > 0, "telegram_rate_hz", "must be > 0")
        need(isinstance(self.max_echoes, int) and 1 <= self.max_echoes <= 3, "max_echoes", "must be 1, 2 or 3")
        need(self.range_noise_m >= 0, "range_noise_m", "must be >= 0")
        for name in ("rain_prob", "fog_prob", "water_return_prob"):
            need(0 <= getattr(self, name) <= 1, name, "must be a probability in [0, 1]")
        need(self.rain_mean_m > 0 and self.fog_mean_m > 0, "rain_mean_m", "and fog_mean_m must be > 0")
        need(len(self.mount_xyz_frd) == 3, "mount_xyz_frd", "must be three numbers")

    @property
    def n_points(self) -> int:
        return int(round(self.aperture_deg / self.step_deg)) + 1

    @property
    def angle_min(self) -> float:
        return -math.radians(self.aperture_deg) / 2

    @property
    def azimuths(self) -> NDArray[np.float64]:
        return self.angle_min + math.radians(self.step_deg) * np.arange(self.n_points)


@dataclass
class Mrs1000:
    """The simulated LiDAR. `sample(t, truth, world, rng)` returns one telegram (one layer) when due."""

    params: Mrs1000Params = field(default_factory=Mrs1000Params)
    t_start: float = 0.0

    def __post_init__(self) -> None:
        p = self.params
        self.next_time = float(self.t_start)
        self.layer = 0
        az = p.azimuths
        el = np.radians(np.asarray(p.layers_deg, dtype=float))
        # ray directions per layer in FRD (x fwd, y stbd, z down) from FLU (cos el cos az, cos el sin az, sin el)
        ce, se = np.cos(el)[:, None], np.sin(el)[:, None]
        self._dirs_frd = np.stack([ce * np.cos(az), -ce * np.sin(az), -se * np.ones_like(az)], -1)
        self._layer_dirs = [np.ascontiguousarray(self._dirs_frd[i]) for i in range(len(p.layers_deg))]
        self._layer_az = [np.arctan2(d[:, 1], d[:, 0]) for d in self._layer_dirs]  # bearings in FRD
        self._elev = [math.radians(a) for a in p.layers_deg]
        self._inc = math.radians(p.step_deg)

    def sample(self, t: float, truth, world: World, rng: np.random.Generator) -> LidarScan | None:
        if t + 1e-9 < self.next_time:
            return None
        scans = self.telegrams(pose4(truth), [self.layer], world, rng, t)
        self.layer = (self.layer + 1) % len(self.params.layers_deg)
        self.next_time += 1.0 / self.params.telegram_rate_hz
        if self.next_time <= t:
            self.next_time = t + 1.0 / self.params.telegram_rate_hz
        return scans[0]

    def origin_ned(self, pose) -> NDArray[np.float64]:
        n, e, d, yaw = pose
        mx, my, mz = self.params.mount_xyz_frd
        c, s = math.cos(yaw), math.sin(yaw)
        return np.array([n + c * mx - s * my, e + s * mx + c * my, d + mz])

    def telegrams(self, pose, layers: list[int], world: World, rng: np.random.Generator,
                  stamp: float = 0.0) -> list[LidarScan]:
        """Telegrams for the given layers from one pose, with one ray cast over all of them.

        Random draws, in this order: the range noise of the hard hits (one normal per hit, in ray
        order), then, only when their probabilities are > 0, the water returns and the rain and fog
        clutter.
        """
        from ._lidar_fast import assemble_echoes, assemble_hits, cast_telegram

        p = self.params
        n, e, dd, yaw0 = pose4(pose)
        mx, my, mz = p.mount_xyz_frd
        c0, s0 = math.cos(yaw0), math.sin(yaw0)
        o = np.array([n + c0 * mx - s0 * my, e + s0 * mx + c0 * my, dd + mz])  # = origin_ned(pose)
        yaw = yaw0 + p.mount_yaw
        c, s = math.cos(yaw), math.sin(yaw)
        layers = list(layers)
        if len(layers) == 1:
            d_frd, az_frd = self._layer_dirs[layers[0]], self._layer_az[layers[0]]
        else:
            d_frd = np.ascontiguousarray(self._dirs_frd[layers].reshape(-1, 3))
            az_frd = np.concatenate([self._layer_az[i] for i in layers])
        cyl, sph, box, solid_of, optical_of = world._kernel_arrays
        rmax = float(p.range_max_m)
        dirs, t_hit, refl, water, nh = cast_telegram(o, d_frd, az_frd, yaw, c, s, cyl, sph, box, solid_of,
                                                     optical_of, float(min(rmax, 1e300)))
        n_l, n_p = len(layers), p.n_points
        N = t_hit.size
        noise_h = rng.normal(0.0, p.range_noise_m, nh) if (p.range_noise_m > 0 and nh) else _EMPTY
        clutter = p.rain_prob > 0 or p.fog_prob > 0
        if p.water_return_prob <= 0 and not clutter:
            R, Q = assemble_hits(t_hit, refl, noise_h, float(p.range_min_m), rmax, int(p.max_echoes))
        else:
            noise = np.zeros(N)
            if noise_h.size:
                noise[~np.isnan(t_hit)] = noise_h
            t_water = np.full(N, np.nan)
            if p.water_return_prob > 0:
                with np.errstate(divide="ignore", invalid="ignore"):
                    tw = np.where(dirs[:, 2] > 0, -o[2] / dirs[:, 2], np.inf)
                wr = water & (rng.random(N) < p.water_return_prob) & (tw <= p.range_max_m)
                t_water[wr] = tw[wr]
            # clutter: near echoes (rain, fog), at most one of each per beam, kept if in front of the hard echo
            rows_r, rows_q = [], []
            for prob, mean in ((p.rain_prob, p.rain_mean_m), (p.fog_prob, p.fog_mean_m)):
                if prob > 0:
                    sel = np.flatnonzero(rng.random(N) < prob)
                    rc = np.full(N, np.nan)
                    rq = np.full(N, np.nan)
                    r_sel = p.range_min_m + rng.exponential(mean, sel.size)
                    rc[sel] = np.where(r_sel < CLUTTER_MAX_M, r_sel, np.nan)
                    rq[sel] = rng.uniform(2, 20, sel.size)
                    rows_r.append(rc)
                    rows_q.append(rq)
            clut_r = np.array(rows_r).reshape(len(rows_r), N)
            clut_q = np.array(rows_q).reshape(len(rows_q), N)
            R, Q = assemble_echoes(t_hit, refl, noise, t_water, clut_r, clut_q,
                                   float(p.range_min_m), rmax, int(p.max_echoes))
        inc = self._inc
        st = float(stamp)
        if n_l == 1:
            L = layers[0]
            return [LidarScan(stamp=st, frame_id=p.frame_id, layer=int(L), elevation=self._elev[L],
                              angle_min=p.angle_min, angle_increment=inc, ranges_m=R, rssi=Q,
                              range_min_m=p.range_min_m, range_max_m=p.range_max_m)]
        R = R.reshape(p.max_echoes, n_l, n_p)
        Q = Q.reshape(p.max_echoes, n_l, n_p)
        return [LidarScan(stamp=st, frame_id=p.frame_id, layer=int(L),
                          elevation=self._elev[L], angle_min=p.angle_min, angle_increment=inc,
                          ranges_m=R[:, i, :], rssi=Q[:, i, :], range_min_m=p.range_min_m,
                          range_max_m=p.range_max_m) for i, L in enumerate(layers)]

    def frame(self, pose, world: World, rng: np.random.Generator, stamp: float = 0.0) -> list[LidarScan]:
        """All layers from one pose (a static sensor; the moving case uses `sample`)."""
        return self.telegrams(pose, list(range(len(self.params.layers_deg))), world, rng, stamp)
