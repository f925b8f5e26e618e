"""Simulated GPS-compass (dual-antenna GNSS) on the USV: WGS84 position and true heading (issue 5).

Paper Sections 2.1 and 4.2: the USV carries a "high precision GPS-compass" that publishes the
/usv_gps position (WGS84 latitude/longitude) and the /usv_heading true heading. This simulator
emits exactly what the NMEA driver (`drivers/nmea.py`: GGA/RMC -> `GnssFix`, HDT/THS ->
`Heading`) produces, at ``rate_hz`` (10 Hz default, a common GPS-compass output rate):

- Position error: a first-order Gauss-Markov process per axis (north, east, up) with the
  steady-state standard deviation and correlation time of the fix quality (GNSS errors are
  correlated over tens of seconds; Farrell, "Aided Navigation", 2008, Sec 8.5). The defaults
  are typical receiver figures, not a datasheet of the paper's (unnamed) unit: RTK fixed 2 cm,
  RTK float 0.3 m, DGPS 0.7 m, autonomous GPS 2.0 m (1 sigma, per horizontal axis).
- True heading: white noise, ``heading_noise_deg`` (0.1 deg rms, the order of a 1-2 m baseline
  GPS-compass) plus an optional ``heading_bias_deg`` (antenna-baseline misalignment).
- Outages: listed ``outages`` intervals [(t0, t1), ...] and random ones (``outage_rate_per_h``
  with exponentially distributed lengths of mean ``outage_mean_s``). During an outage the GGA
  reports fix quality 0 with no position (NaN lat/lon) and the heading is invalid, as a
  receiver does.

Use: ``GpsCompass(GnssParams.rtk(), origin).sample(t, truth, rng) -> [GnssFix, Heading] | None``
with ``truth`` a `sensors.truth.VehicleTruth` (or anything with north, east, down, yaw, u, v).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..frames import ssa
from ..geodesy import LocalNed
from ..messages import GnssFix, Heading

__all__ = ["GnssParams", "GpsCompass", "QUALITY_CODES", "QUALITY_SIGMA_M"]

#: Fix-quality names -> NMEA GGA codes (GGA field 6).
QUALITY_CODES = {"gps": 1, "dgps": 2, "rtk": 4, "float": 5}
#: Horizontal 1-sigma per axis [m] and correlation time [s] by GGA code (module docstring).
QUALITY_SIGMA_M = {4: (0.02, 10.0), 5: (0.3, 30.0), 2: (0.7, 60.0), 1: (2.0, 60.0)}
_HDOP = {4: 0.7, 5: 0.8, 2: 0.9, 1: 1.2}
_SATS = {4: 16, 5: 14, 2: 12, 1: 9}


@dataclass(frozen=True)
class GnssParams:
    """GPS-compass parameters; ``quality`` is one of ``gps``, ``dgps``, ``rtk``, ``float``.

    ``sigma_m``/``tau_s`` NaN take the figures of the quality (`QUALITY_SIGMA_M`); the vertical
    error is twice the horizontal one (the usual VDOP/HDOP ratio).
    """

    quality: str = "rtk"
    rate_hz: float = 10.0
    sigma_m: float = math.nan
    tau_s: float = math.nan
    heading_noise_deg: float = 0.1
    heading_bias_deg: float = 0.0
    outages: tuple[tuple[float, float], ...] = ()
    outage_rate_per_h: float = 0.0
    outage_mean_s: float = 10.0
    frame_id: str = "usv/gnss"

    def __post_init__(self) -> None:
        if self.quality not in QUALITY_CODES:
            raise ConfigError(f"gnss.quality must be one of {sorted(QUALITY_CODES)}, got {self.quality!r}")
        for k in ("rate_hz", "outage_mean_s"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"gnss.{k} must be > 0, got {v}")
        for k in ("heading_noise_deg", "outage_rate_per_h"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"gnss.{k} must be >= 0, got {v}")
        if not math.isfinite(self.heading_bias_deg):
            raise ConfigError(f"gnss.heading_bias_deg must be finite, got {self.heading_bias_deg}")
        for k in ("sigma_m", "tau_s"):
            v = getattr(self, k)
            if not math.isnan(v) and not (math.isfinite(v) and v > 0 if k == "tau_s" else v >= 0):
                raise ConfigError(f"gnss.{k} must be NaN (quality default) or positive, got {v}")
        object.__setattr__(self, "outages", tuple((float(a), float(b)) for a, b in self.outages))
        for a, b in self.outages:
            if not (math.isfinite(a) and math.isfinite(b) and b > a):
                raise ConfigError(f"gnss.outages: each interval needs finite t0 < t1, got {(a, b)}")

    @classmethod
    def rtk(cls, **kw) -> "GnssParams":
        return cls(quality="rtk", **kw)

    @property
    def code(self) -> int:
        return QUALITY_CODES[self.quality]

    @property
    def horizontal_sigma_m(self) -> float:
        return QUALITY_SIGMA_M[self.code][0] if math.isnan(self.sigma_m) else self.sigma_m

    @property
    def correlation_time_s(self) -> float:
        return QUALITY_SIGMA_M[self.code][1] if math.isnan(self.tau_s) else self.tau_s


@dataclass
class GpsCompass:
    """The GPS-compass simulator (module docstring). One instance per run; state: the error process."""

    params: GnssParams
    origin: LocalNed
    next_time: float = 0.0
    _err: np.ndarray | None = field(default=None, repr=False)
    _t_last: float = field(default=math.nan, repr=False)
    _random_outage_until: float = field(default=-math.inf, repr=False)

    def in_outage(self, t: float) -> bool:
        return t < self._random_outage_until or any(a <= t < b for a, b in self.params.outages)

    def sample(self, t: float, truth, rng: np.random.Generator) -> list | None:
        """[GnssFix, Heading] at time t when an output is due, else None."""
        p = self.params
        if t + 1e-9 < self.next_time:
            return None
        self.next_time += 1.0 / p.rate_hz
        if self.next_time <= t:
            self.next_time = t + 1.0 / p.rate_hz
        sig, tau = p.horizontal_sigma_m, p.correlation_time_s
        scale = np.array([sig, sig, 2.0 * sig])
        if self._err is None:
            self._err = rng.standard_normal(3) * scale
        else:
            dt = max(t - self._t_last, 0.0)
            a = math.exp(-dt / tau)
            self._err = a * self._err + math.sqrt(max(1.0 - a * a, 0.0)) * scale * rng.standard_normal(3)
        if p.outage_rate_per_h > 0 and t >= self._random_outage_until and not math.isnan(self._t_last):
            if rng.random() < p.outage_rate_per_h / 3600.0 * (t - self._t_last):
                self._random_outage_until = t + rng.exponential(p.outage_mean_s)
        self._t_last = t
        if self.in_outage(t):
            return [GnssFix(t, p.frame_id, math.nan, math.nan, math.nan, fix_quality=0, num_sats=0),
                    Heading(t, p.frame_id, math.nan, valid=False)]
        n = truth.north + self._err[0]
        e = truth.east + self._err[1]
        h = -getattr(truth, "down", 0.0) + self._err[2]
        lat, lon, alt = self.origin.to_wgs84(n, e, -h)
        c, s = math.cos(truth.yaw), math.sin(truth.yaw)
        vn, ve = c * truth.u - s * truth.v, s * truth.u + c * truth.v
        sog = math.hypot(vn, ve)
        cog = float(ssa(math.atan2(ve, vn))) if sog > 0.05 else math.nan
        fix = GnssFix(t, p.frame_id, float(lat), float(lon), float(alt), fix_quality=p.code,
                      num_sats=_SATS[p.code], hdop=_HDOP[p.code], speed_mps=sog, course=cog)
        hdg = truth.yaw + math.radians(p.heading_bias_deg) + math.radians(p.heading_noise_deg) * rng.standard_normal()
        return [fix, Heading(t, p.frame_id, float(ssa(hdg)), valid=True)]
