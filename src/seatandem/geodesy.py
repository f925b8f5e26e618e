"""Geodesy: WGS84 <-> ETRS-TM35FIN (EPSG:3067) and an exact local NED frame, all through pyproj.

Paper Section 2.1: the GPS-compass gives WGS84 latitude/longitude; the paper converts them to
ETRS-TM35FIN and uses the grid as NED. TM35FIN grid north is not true north (the meridian
convergence is about -2.9 deg at Tampere; 50 m of error per km), so GNC code works in a local
NED frame built about the mission origin, and TM35FIN stays for exchanging positions with
national maps (PAPER_NOTES.md, "Navigation and coordinates").

Local NED methods:
- ``"tmerc"`` (default): a transverse Mercator projection centred on the origin (scale 1), so
  north/east are exact at the origin meridian and the distortion is 1.2e-6 (1.2 cm) at 10 km;
  down = -ellipsoidal height, so a depth stays a depth.
- ``"tangent"``: the ECEF local tangent plane (exact Cartesian; at 10 km the sea surface lies
  7.8 m below the plane, which is why it is not the default for marine work).

Latitudes and longitudes are degrees (as on the wire); everything else is SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pyproj import CRS, Transformer

from .errors import ConfigError

WGS84 = "EPSG:4326"
TM35FIN = "EPSG:3067"
ECEF = "EPSG:4978"


@lru_cache(maxsize=None)
def _transformer(src: str, dst: str) -> Transformer:
    return Transformer.from_crs(src, dst, always_xy=True)


def _check_latlon(lat: ArrayLike, lon: ArrayLike) -> tuple[NDArray, NDArray]:
    la, lo = np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)
    if not (np.all(np.isfinite(la)) and np.all(np.isfinite(lo))):
        raise ConfigError(f"latitude/longitude must be finite numbers, got {lat}, {lon}")
    if np.any(np.abs(la) > 90.0):
        raise ConfigError(f"latitude must be within [-90, 90] deg, got {lat}")
    if np.any(np.abs(lo) > 180.0):
        raise ConfigError(f"longitude must be within [-180, 180] deg, got {lon}")
    return la, lo


def wgs84_to_tm35fin(lat_deg: ArrayLike, lon_deg: ArrayLike) -> tuple[NDArray, NDArray]:
    """WGS84 (ETRS89 realisation, as the paper) lat/lon [deg] -> ETRS-TM35FIN (northing, easting) [m]."""
    la, lo = _check_latlon(lat_deg, lon_deg)
    e, n = _transformer(WGS84, TM35FIN).transform(lo, la)
    return np.asarray(n), np.asarray(e)


def tm35fin_to_wgs84(northing: ArrayLike, easting: ArrayLike) -> tuple[NDArray, NDArray]:
    """ETRS-TM35FIN (northing, easting) [m] -> WGS84 (lat, lon) [deg]."""
    n, e = np.asarray(northing, dtype=float), np.asarray(easting, dtype=float)
    if not (np.all(np.isfinite(n)) and np.all(np.isfinite(e))):
        raise ConfigError(f"northing/easting must be finite numbers, got {northing}, {easting}")
    lo, la = _transformer(TM35FIN, WGS84).transform(e, n)
    return np.asarray(la), np.asarray(lo)


def tm35fin_grid_convergence(lat_deg: float, lon_deg: float) -> float:
    """Grid azimuth of true north in ETRS-TM35FIN [rad]: grid_heading = true_heading + this.

    Computed from the projection itself (the grid direction of a short step north along the
    meridian), so the sign is by construction. Positive west of the 27 deg E central meridian.
    The PROJ / textbook meridian convergence gamma is its negative (about -2.87 deg at Tampere).
    """
    la, lo = _check_latlon(lat_deg, lon_deg)
    t = _transformer(WGS84, TM35FIN)
    e0, n0 = t.transform(float(lo), float(la))
    e1, n1 = t.transform(float(lo), float(la) + 1e-5)
    return math.atan2(e1 - e0, n1 - n0)


def meridian_convergence_deg(lat_deg: float, lon_deg: float) -> float:
    """TM35FIN meridian convergence gamma [deg], PROJ's sign (about -2.87 deg at Tampere)."""
    return -math.degrees(tm35fin_grid_convergence(lat_deg, lon_deg))


def true_to_grid_heading(heading_true: float, lat_deg: float, lon_deg: float) -> float:
    """True heading [rad] -> TM35FIN grid heading [rad] at a position. Only for map exchange."""
    from .frames import ssa

    return float(ssa(heading_true + tm35fin_grid_convergence(lat_deg, lon_deg)))


def grid_to_true_heading(heading_grid: float, lat_deg: float, lon_deg: float) -> float:
    """TM35FIN grid heading [rad] -> true heading [rad]."""
    from .frames import ssa

    return float(ssa(heading_grid - tm35fin_grid_convergence(lat_deg, lon_deg)))


@dataclass(frozen=True)
class LocalNed:
    """A local NED frame about a mission origin (lat, lon [deg], ellipsoidal height [m]).

    ``to_ned(lat, lon, h=0)`` -> (north, east, down) [m]; ``to_wgs84(n, e, d=0)`` -> (lat, lon, h).
    Both take scalars or arrays.
    """

    lat0_deg: float
    lon0_deg: float
    h0_m: float = 0.0
    method: str = "tmerc"
    _fwd: Transformer = field(init=False, repr=False, compare=False)
    _inv: Transformer = field(init=False, repr=False, compare=False)
    _r: NDArray = field(init=False, repr=False, compare=False)
    _ecef0: NDArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        _check_latlon(self.lat0_deg, self.lon0_deg)
        if not math.isfinite(self.h0_m):
            raise ConfigError(f"origin height must be finite, got {self.h0_m}")
        if self.method == "tmerc":
            crs = CRS.from_proj4(
                f"+proj=tmerc +lat_0={self.lat0_deg!r} +lon_0={self.lon0_deg!r} +k=1 +x_0=0 +y_0=0 "
                "+ellps=WGS84 +units=m +no_defs"
            )
            object.__setattr__(self, "_fwd", Transformer.from_crs(CRS(WGS84), crs, always_xy=True))
            object.__setattr__(self, "_inv", Transformer.from_crs(crs, CRS(WGS84), always_xy=True))
        elif self.method == "tangent":
            object.__setattr__(self, "_fwd", _transformer("EPSG:4979", ECEF))
            object.__setattr__(self, "_inv", _transformer(ECEF, "EPSG:4979"))
            phi, lam = math.radians(self.lat0_deg), math.radians(self.lon0_deg)
            sp, cp, sl, cl = math.sin(phi), math.cos(phi), math.sin(lam), math.cos(lam)
            # Rows: north, east, down unit vectors in ECEF (Fossen 2011, Eq 2.84).
            r = np.array([[-sp * cl, -sp * sl, cp], [-sl, cl, 0.0], [-cp * cl, -cp * sl, -sp]])
            object.__setattr__(self, "_r", r)
            object.__setattr__(
                self, "_ecef0", np.array(self._fwd.transform(self.lon0_deg, self.lat0_deg, self.h0_m))
            )
        else:
            raise ConfigError(f"local NED method must be 'tmerc' or 'tangent', got {self.method!r}")

    def to_ned(self, lat_deg: ArrayLike, lon_deg: ArrayLike, h_m: ArrayLike = 0.0) -> tuple[NDArray, NDArray, NDArray]:
        la, lo = _check_latlon(lat_deg, lon_deg)
        h = np.asarray(h_m, dtype=float)
        if self.method == "tmerc":
            e, n = self._fwd.transform(lo, la)
            return np.asarray(n), np.asarray(e), np.broadcast_to(self.h0_m - h, np.shape(n)).copy()
        x, y, z = self._fwd.transform(lo, la, np.broadcast_to(h, np.broadcast(la, lo).shape))
        d = np.stack([np.asarray(x), np.asarray(y), np.asarray(z)], -1) - self._ecef0
        ned = d @ self._r.T
        return ned[..., 0], ned[..., 1], ned[..., 2]

    def to_wgs84(self, north: ArrayLike, east: ArrayLike, down: ArrayLike = 0.0) -> tuple[NDArray, NDArray, NDArray]:
        n, e, d = (np.asarray(a, dtype=float) for a in (north, east, down))
        if not all(np.all(np.isfinite(a)) for a in (n, e, d)):
            raise ConfigError("north/east/down must be finite numbers")
        if self.method == "tmerc":
            lo, la = self._inv.transform(e, n)
            return np.asarray(la), np.asarray(lo), np.broadcast_to(self.h0_m - d, np.shape(la)).copy()
        ned = np.stack(np.broadcast_arrays(n, e, d), -1)
        xyz = ned @ self._r + self._ecef0
        lo, la, h = self._inv.transform(xyz[..., 0], xyz[..., 1], xyz[..., 2])
        return np.asarray(la), np.asarray(lo), np.asarray(h)


def dms_to_deg(d: float, m: float, s: float) -> float:
    """Degrees, minutes, seconds -> decimal degrees (sign from the degrees)."""
    sign = -1.0 if d < 0 else 1.0
    return sign * (abs(d) + m / 60.0 + s / 3600.0)
