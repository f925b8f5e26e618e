"""The scene the simulated sonar and LiDAR look at (issue 3, "Build" item 1).

Frame: the mission's local NED (x north, y east, z down) [m]; the calm water surface is the
plane z = 0; the bottom is a plane ``z = depth_m + slope_north * north + slope_east * east``
(flat when both slopes are 0), positive down.

Solids, each with an acoustic backscatter strength [dB, Lambert-law mu re 1 m^2/m^2] for the
sonar and an optical reflectivity (remission, 0..1) for the LiDAR, and a vertical extent:

- `Buoy`: a float (vertical cylinder) at the surface with ``freeboard_m`` above and
  ``draft_m`` below the water, a mooring line (thin vertical cylinder) down to a sinker (a
  cube resting on the bottom). The sonar sees the draft, the line and the sinker; the LiDAR
  only the freeboard.
- `Cylinder`: a vertical cylinder (pile) between two depths (``z_top_m`` < ``z_bottom_m``;
  a pile standing out of the water has a negative ``z_top_m``).
- `Box`: a box with a yaw (boat hull, pier), centre and half sizes.
- `Sphere`.

Every solid decomposes into three primitive kinds (vertical cylinders, spheres, yawed boxes),
stored as arrays so that `World.raycast` is vectorized over rays *and* primitives (LiDAR),
and into surface scatterer patches (`World.scatterers`) that the sonar sums per range bin.
No occlusion between solids is modelled for the sonar (no acoustic shadows).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..errors import ConfigError

__all__ = ["Buoy", "Cylinder", "Box", "Sphere", "World", "RayHits", "Scatterers"]


def _finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return v


def _positive(name: str, value: float) -> float:
    v = _finite(name, value)
    if v <= 0:
        raise ConfigError(f"{name} must be > 0, got {value!r}")
    return v


def _reflectivity(name: str, acoustic_db: float, optical: float) -> None:
    _finite(f"{name}.acoustic_db", acoustic_db)
    if not (-80.0 <= acoustic_db <= 0.0):
        raise ConfigError(f"{name}.acoustic_db must be in [-80, 0] dB, got {acoustic_db!r}")
    o = _finite(f"{name}.optical", optical)
    if not (0.0 <= o <= 1.0):
        raise ConfigError(f"{name}.optical must be in [0, 1], got {optical!r}")


# ----------------------------------------------------------------------------------- solids
@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder (pile, pole) with axis at (north, east) between two depths [m, NED z]."""

    north: float
    east: float
    radius_m: float
    z_top_m: float
    z_bottom_m: float
    acoustic_db: float = -10.0
    optical: float = 0.3
    name: str = "cylinder"

    def __post_init__(self) -> None:
        _finite(f"{self.name}.north", self.north)
        _finite(f"{self.name}.east", self.east)
        _positive(f"{self.name}.radius_m", self.radius_m)
        _finite(f"{self.name}.z_top_m", self.z_top_m)
        _finite(f"{self.name}.z_bottom_m", self.z_bottom_m)
        if not self.z_top_m < self.z_bottom_m:
            raise ConfigError(f"{self.name}: z_top_m ({self.z_top_m}) must be above (<) z_bottom_m ({self.z_bottom_m})")
        _reflectivity(self.name, self.acoustic_db, self.optical)

    def primitives(self, world: World) -> list[tuple]:
        zb = min(self.z_bottom_m, world.depth_at(self.north, self.east))
        return [("cyl", (self.north, self.east, self.radius_m, self.z_top_m, max(zb, self.z_top_m + 1e-3)),
                 self.acoustic_db, self.optical)]

    @property
    def centre_ne(self) -> tuple[float, float]:
        return (self.north, self.east)


@dataclass(frozen=True)
class Sphere:
    north: float
    east: float
    down: float
    radius_m: float
    acoustic_db: float = -10.0
    optical: float = 0.3
    name: str = "sphere"

    def __post_init__(self) -> None:
        for k in ("north", "east", "down"):
            _finite(f"{self.name}.{k}", getattr(self, k))
        _positive(f"{self.name}.radius_m", self.radius_m)
        _reflectivity(self.name, self.acoustic_db, self.optical)

    def primitives(self, world: World) -> list[tuple]:
        return [("sph", (self.north, self.east, self.down, self.radius_m), self.acoustic_db, self.optical)]

    @property
    def centre_ne(self) -> tuple[float, float]:
        return (self.north, self.east)


@dataclass(frozen=True)
class Box:
    """A box with centre (north, east, down) [m], half sizes along its own axes and a yaw [rad].

    ``half_length_m`` is along the box's heading ``yaw`` (from north, clockwise), ``half_width_m``
    across it, ``half_height_m`` vertical. A boat: centre a little above the waterline.
    """

    north: float
    east: float
    down: float
    half_length_m: float
    half_width_m: float
    half_height_m: float
    yaw: float = 0.0
    acoustic_db: float = -10.0
    optical: float = 0.5
    name: str = "box"

    def __post_init__(self) -> None:
        for k in ("north", "east", "down", "yaw"):
            _finite(f"{self.name}.{k}", getattr(self, k))
        for k in ("half_length_m", "half_width_m", "half_height_m"):
            _positive(f"{self.name}.{k}", getattr(self, k))
        _reflectivity(self.name, self.acoustic_db, self.optical)

    def primitives(self, world: World) -> list[tuple]:
        return [("box", (self.north, self.east, self.down, self.half_length_m, self.half_width_m,
                         self.half_height_m, self.yaw), self.acoustic_db, self.optical)]

    def corners_ne(self) -> NDArray[np.float64]:
        """The footprint's four corners (north, east) [m], shape (4, 2), counter-clockwise seen from above-NED."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        out = []
        for a, b in ((1, 1), (1, -1), (-1, -1), (-1, 1)):
            x, y = a * self.half_length_m, b * self.half_width_m
            out.append((self.north + c * x - s * y, self.east + s * x + c * y))
        return np.array(out)

    @property
    def centre_ne(self) -> tuple[float, float]:
        return (self.north, self.east)


@dataclass(frozen=True)
class Buoy:
    """A moored buoy: float at the surface + mooring line + sinker on the bottom (see module doc)."""

    north: float
    east: float
    float_radius_m: float = 0.15
    freeboard_m: float = 0.3
    draft_m: float = 0.3
    line_radius_m: float = 0.01
    sinker_half_m: float = 0.15
    acoustic_db: float = -5.0  # the air-filled float: a strong reflector
    line_acoustic_db: float = -12.0
    sinker_acoustic_db: float = -10.0
    optical: float = 0.8  # a painted marker float
    name: str = "buoy"

    def __post_init__(self) -> None:
        _finite(f"{self.name}.north", self.north)
        _finite(f"{self.name}.east", self.east)
        for k in ("float_radius_m", "freeboard_m", "draft_m", "line_radius_m", "sinker_half_m"):
            _positive(f"{self.name}.{k}", getattr(self, k))
        _reflectivity(self.name, self.acoustic_db, self.optical)
        _reflectivity(self.name + ".line", self.line_acoustic_db, self.optical)
        _reflectivity(self.name + ".sinker", self.sinker_acoustic_db, self.optical)

    def primitives(self, world: World) -> list[tuple]:
        depth = world.depth_at(self.north, self.east)
        out = [("cyl", (self.north, self.east, self.float_radius_m, -self.freeboard_m, self.draft_m),
                self.acoustic_db, self.optical)]
        sinker_top = depth - 2 * self.sinker_half_m
        if sinker_top > self.draft_m + 0.05:
            out.append(("cyl", (self.north, self.east, self.line_radius_m, self.draft_m, sinker_top),
                        self.line_acoustic_db, self.optical))
            out.append(("box", (self.north, self.east, depth - self.sinker_half_m, self.sinker_half_m,
                                self.sinker_half_m, self.sinker_half_m, 0.0), self.sinker_acoustic_db, self.optical))
        return out

    @property
    def centre_ne(self) -> tuple[float, float]:
        return (self.north, self.east)


Solid = Buoy | Cylinder | Box | Sphere


# ----------------------------------------------------------------------------------- results
@dataclass(slots=True)
class RayHits:
    """Nearest hard hit per ray: distance [m] (NaN: none), solid index (-1: none), optical
    reflectivity, cosine of the incidence angle; ``water`` True where the ray met the water
    surface first (calm water: no return)."""

    t: NDArray[np.float64]
    solid: NDArray[np.int64]
    optical: NDArray[np.float64]
    cos_incidence: NDArray[np.float64]
    water: NDArray[np.bool_]


@dataclass(slots=True)
class Scatterers:
    """Surface patches for the sonar: centres (M, 3) NED, outward normals (M, 3), linear
    backscatter area 10^(mu/10) * patch area [m^2] (M,), solid index (M,)."""

    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    sigma: NDArray[np.float64]
    solid: NDArray[np.int64]


# ----------------------------------------------------------------------------------- world
@dataclass(frozen=True)
class World:
    """Water surface z = 0, a planar bottom and the solids (see module doc).

    ``bottom_db``/``surface_db``: Lambert backscatter strengths of the bottom (lake mud/silt
    about -40..-30 dB at 700 kHz) and of the calm surface seen from below.
    """

    depth_m: float = 4.0
    slope_north: float = 0.0
    slope_east: float = 0.0
    solids: tuple = field(default_factory=tuple)
    bottom_db: float = -33.0
    surface_db: float = -45.0
    patch_m: float = 0.04  # sonar scatterer patch size on small solids

    def __post_init__(self) -> None:
        _positive("world.depth_m", self.depth_m)
        for k in ("slope_north", "slope_east"):
            v = _finite(f"world.{k}", getattr(self, k))
            if abs(v) > 1.0:
                raise ConfigError(f"world.{k} must be within [-1, 1] (45 deg), got {v!r}")
        for k in ("bottom_db", "surface_db"):
            v = _finite(f"world.{k}", getattr(self, k))
            if not -90 <= v <= 0:
                raise ConfigError(f"world.{k} must be in [-90, 0] dB, got {v!r}")
        _positive("world.patch_m", self.patch_m)
        object.__setattr__(self, "solids", tuple(self.solids))
        for i, s in enumerate(self.solids):
            if not isinstance(s, (Buoy, Cylinder, Box, Sphere)):
                raise ConfigError(f"world.solids[{i}] must be a Buoy, Cylinder, Box or Sphere, got {type(s).__name__}")

    # ------------------------------------------------------------------ bottom
    def depth_at(self, north, east):
        """Bottom depth [m, positive down] at (north, east); scalars or arrays."""
        if np.isscalar(north) and np.isscalar(east):
            return self.depth_m + self.slope_north * float(north) + self.slope_east * float(east)
        return self.depth_m + self.slope_north * np.asarray(north, float) + self.slope_east * np.asarray(east, float)

    # ------------------------------------------------------------------ primitives
    @cached_property
    def _prims(self) -> dict[str, dict[str, NDArray]]:
        groups: dict[str, list] = {"cyl": [], "sph": [], "box": []}
        for i, s in enumerate(self.solids):
            for kind, params, ac, op in s.primitives(self):
                groups[kind].append((params, ac, op, i))
        out = {}
        for kind, rows in groups.items():
            if rows:
                p = np.array([r[0] for r in rows], dtype=float)
                out[kind] = {"p": p, "acoustic_db": np.array([r[1] for r in rows]),
                             "optical": np.array([r[2] for r in rows]), "solid": np.array([r[3] for r in rows])}
                out[kind]["bound"] = _bounding(kind, p)
        return out

    @cached_property
    def _all_bounds(self) -> tuple[NDArray, dict]:
        """All primitives' bounding circles in one array and each kind's index range in it."""
        rows, ranges, k = [], {}, 0
        for kind in ("cyl", "sph", "box"):
            g = self._prims.get(kind)
            if g is not None:
                rows.append(g["bound"])
                ranges[kind] = (k, k + g["bound"].shape[0])
                k += g["bound"].shape[0]
        return (np.concatenate(rows) if rows else np.zeros((0, 3))), ranges

    # ------------------------------------------------------------------ ray casting (LiDAR)
    def raycast(self, origin, dirs, max_range: float = np.inf, fast: bool = True) -> RayHits:
        """Nearest hard hit of each ray ``origin + t * dirs`` (unit directions, NED, (R, 3)).

        Vectorized over rays and primitives: a bearing cull (each primitive's bounding circle
        seen from ``origin``) selects candidate (ray, primitive) pairs, then the exact
        intersections (slab method for boxes, quadratic for cylinders and spheres) run on the
        pairs. Rays that go down meet the water surface z = 0 and stop there (``water``).
        ``fast`` runs the numba kernel (`_fast.raycast_kernel`, a brute-force loop over rays and
        primitives) instead of the numpy path; both give the same hits.
        """
        o = np.asarray(origin, dtype=float).reshape(3)
        d = np.asarray(dirs, dtype=float).reshape(-1, 3)
        nr = d.shape[0]
        t_best = np.full(nr, np.inf)
        solid = np.full(nr, -1, dtype=np.int64)
        optical = np.zeros(nr)
        cos_best = np.zeros(nr)
        if nr == 0:
            return RayHits(np.zeros(0), np.zeros(0, np.int64), np.zeros(0), np.zeros(0), np.zeros(0, bool))
        if fast:
            return self._raycast_fast(o, d, max_range)
        az = np.arctan2(d[:, 1], d[:, 0])
        order = np.argsort(az)
        az_sorted = az[order]
        allb = self._all_bounds
        ri_all, pj_all = _candidates(allb[0], o, order, az_sorted)
        for kind in ("cyl", "sph", "box"):
            g = self._prims.get(kind)
            if g is None:
                continue
            lo, hi = allb[1][kind]
            sel = (pj_all >= lo) & (pj_all < hi)
            ri, pj = ri_all[sel], pj_all[sel] - lo
            if ri.size == 0:
                continue
            t, cosi = _intersect(kind, g["p"][pj], o, d[ri])
            ok = np.isfinite(t) & (t < max_range)
            ri, pj, t, cosi = ri[ok], pj[ok], t[ok], cosi[ok]
            if ri.size == 0:
                continue
            # nearest per ray: sort by (ray, t) and take the first of each ray
            srt = np.lexsort((t, ri))
            ri, pj, t, cosi = ri[srt], pj[srt], t[srt], cosi[srt]
            first = np.ones(ri.size, bool)
            first[1:] = ri[1:] != ri[:-1]
            ri, pj, t, cosi = ri[first], pj[first], t[first], cosi[first]
            better = t < t_best[ri]
            ri, pj, t, cosi = ri[better], pj[better], t[better], cosi[better]
            t_best[ri] = t
            solid[ri] = g["solid"][pj]
            optical[ri] = g["optical"][pj]
            cos_best[ri] = cosi
        # the water surface z = 0 (for rays from above going down)
        water = np.zeros(nr, bool)
        if o[2] < 0:
            with np.errstate(divide="ignore", invalid="ignore"):
                tw = np.where(d[:, 2] > 0, -o[2] / d[:, 2], np.inf)
            water = tw < t_best
            t_best = np.where(water, np.inf, t_best)
            water &= tw < max_range
        hit = np.isfinite(t_best)
        return RayHits(np.where(hit, t_best, np.nan), np.where(hit, solid, -1), np.where(hit, optical, 0.0),
                       np.where(hit, cos_best, 0.0), water)

    @cached_property
    def _kernel_arrays(self) -> tuple:
        empty = {"cyl": np.zeros((0, 5)), "sph": np.zeros((0, 4)), "box": np.zeros((0, 7))}
        kinds = ("cyl", "sph", "box")
        arrs = [np.ascontiguousarray(self._prims[k]["p"]) if k in self._prims else empty[k] for k in kinds]
        npmax = max(1, max(a.shape[0] for a in arrs))
        solid_of = np.full((3, npmax), -1, dtype=np.int64)
        optical_of = np.zeros((3, npmax))
        for i, k in enumerate(kinds):
            if k in self._prims:
                n = self._prims[k]["p"].shape[0]
                solid_of[i, :n] = self._prims[k]["solid"]
                optical_of[i, :n] = self._prims[k]["optical"]
        return arrs[0], arrs[1], arrs[2], solid_of, optical_of

    def _raycast_fast(self, o: NDArray, d: NDArray, max_range: float) -> RayHits:
        from ._fast import finish_hits, raycast_kernel

        cyl, sph, box, solid_of, optical_of = self._kernel_arrays
        d = np.ascontiguousarray(d)
        mr = float(min(max_range, 1e300))
        t, kind, prim, cosi = raycast_kernel(o, d, cyl, sph, box, mr)
        return RayHits(*finish_hits(o, d, t, kind, prim, cosi, solid_of, optical_of, mr))

    # ------------------------------------------------------------------ scatterers (sonar)
    @cached_property
    def scatterers(self) -> Scatterers:
        """Surface patches of the parts of the solids below the water surface and above the bottom."""
        pts, nrm, area, db, sid = [], [], [], [], []
        h = self.patch_m
        for kind, g in self._prims.items():
            for p, ac, si in zip(g["p"], g["acoustic_db"], g["solid"]):
                if kind == "cyl":
                    P, N, A = _cyl_patches(p, h)
                elif kind == "sph":
                    P, N, A = _sph_patches(p, h)
                else:
                    P, N, A = _box_patches(p, max(h, 0.08))
                keep = (P[:, 2] > 0) & (P[:, 2] < self.depth_at(P[:, 0], P[:, 1]) + 1e-6)
                pts.append(P[keep])
                nrm.append(N[keep])
                area.append(A[keep])
                db.append(np.full(int(keep.sum()), ac))
                sid.append(np.full(int(keep.sum()), si, dtype=np.int64))
        if not pts:
            return Scatterers(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64))
        area_a = np.concatenate(area)
        return Scatterers(np.concatenate(pts), np.concatenate(nrm), area_a * 10 ** (np.concatenate(db) / 10),
                          np.concatenate(sid))


# ----------------------------------------------------------------------------------- geometry
def _candidates(bound: NDArray, o: NDArray, order: NDArray, az_sorted: NDArray) -> tuple[NDArray, NDArray]:
    """(ray, primitive) pairs whose horizontal bearing lies within each primitive's bounding
    circle seen from ``o``: a binary search in the rays sorted by azimuth per primitive."""
    bn, be, br = bound[:, 0] - o[0], bound[:, 1] - o[1], bound[:, 2]
    dist = np.hypot(bn, be)
    bear = np.arctan2(be, bn)
    inside = dist <= br
    half = np.arcsin(np.clip(br / np.maximum(dist, 1e-12), 0.0, 1.0)) + 1e-6
    lo_a, hi_a = bear - half, bear + half
    los = np.searchsorted(az_sorted, lo_a)
    his = np.searchsorted(az_sorted, hi_a, side="right")
    # intervals that wrap through +-pi get a second piece
    nr = az_sorted.size
    wrap_lo, wrap_hi = lo_a < -np.pi, hi_a > np.pi
    los2 = np.where(wrap_lo, np.searchsorted(az_sorted, lo_a + 2 * np.pi), 0)
    his2 = np.where(wrap_lo, nr, np.where(wrap_hi, np.searchsorted(az_sorted, hi_a - 2 * np.pi, side="right"), 0))
    los = np.where(inside, 0, los)
    his = np.where(inside, nr, his)
    his2 = np.where(inside, 0, his2)
    m = bound.shape[0]
    lo_all = np.concatenate([los, los2])
    hi_all = np.concatenate([his, his2])
    j_all = np.concatenate([np.arange(m), np.arange(m)])
    ln = np.maximum(hi_all - lo_all, 0)
    total = int(ln.sum())
    if total == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    # concatenated ranges lo..hi-1 without a Python loop
    start = np.cumsum(ln) - ln
    pos = np.arange(total) - np.repeat(start - lo_all, ln)
    return order[pos], np.repeat(j_all, ln)


def _bounding(kind: str, p: NDArray) -> NDArray:
    """Bounding circle (north, east, radius) of each primitive (horizontal plane)."""
    if kind == "cyl":
        return np.stack([p[:, 0], p[:, 1], p[:, 2]], 1)
    if kind == "sph":
        return np.stack([p[:, 0], p[:, 1], p[:, 3]], 1)
    return np.stack([p[:, 0], p[:, 1], np.hypot(p[:, 3], p[:, 4])], 1)


def _intersect(kind: str, p: NDArray, o: NDArray, d: NDArray) -> tuple[NDArray, NDArray]:
    """Entry distance t (inf: miss) and |cos incidence| for pairs of rays d (K, 3) from o and primitives p (K, .)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if kind == "cyl":
            ox, oy = o[0] - p[:, 0], o[1] - p[:, 1]
            a = d[:, 0] ** 2 + d[:, 1] ** 2
            b = ox * d[:, 0] + oy * d[:, 1]
            c = ox * ox + oy * oy - p[:, 2] ** 2
            disc = b * b - a * c
            sq = np.sqrt(np.maximum(disc, 0))
            t_side = (-b - sq) / a
            z_side = o[2] + t_side * d[:, 2]
            side_ok = (disc >= 0) & (a > 1e-15) & (t_side > 0) & (z_side >= p[:, 3]) & (z_side <= p[:, 4])
            t_side = np.where(side_ok, t_side, np.inf)
            t = t_side
            cosi = np.where(side_ok, sq / p[:, 2], 0.0)  # |d . n| = sq / r at the entry point
            for zc in (p[:, 3], p[:, 4]):
                tc = (zc - o[2]) / d[:, 2]
                xc, yc = ox + tc * d[:, 0], oy + tc * d[:, 1]
                ok = (tc > 0) & (xc * xc + yc * yc <= p[:, 2] ** 2)
                tc = np.where(ok, tc, np.inf)
                better = tc < t
                t = np.where(better, tc, t)
                cosi = np.where(better, np.abs(d[:, 2]), cosi)
            return t, np.clip(cosi, 0, 1)
        if kind == "sph":
            oc = o[None, :] - p[:, :3]
            b = np.einsum("ij,ij->i", oc, d)
            c = np.einsum("ij,ij->i", oc, oc) - p[:, 3] ** 2
            disc = b * b - c
            t = -b - np.sqrt(np.maximum(disc, 0))
            ok = (disc >= 0) & (t > 0)
            t = np.where(ok, t, np.inf)
            cosi = np.where(ok, np.sqrt(np.maximum(disc, 0)) / p[:, 3], 0.0)
            return t, np.clip(cosi, 0, 1)
        # box: rotate into the box frame (yaw about NED z), slab method
        cy, sy = np.cos(p[:, 6]), np.sin(p[:, 6])
        rn, re, rd = o[0] - p[:, 0], o[1] - p[:, 1], o[2] - p[:, 2]
        lx = cy * rn + sy * re
        ly = -sy * rn + cy * re
        dx = cy * d[:, 0] + sy * d[:, 1]
        dy = -sy * d[:, 0] + cy * d[:, 1]
        dz = d[:, 2]
        tn = np.full(len(p), -np.inf)
        tf = np.full(len(p), np.inf)
        axis = np.zeros(len(p), dtype=np.int64)
        comps = (dx, dy, dz)
        for k, (ol, dl, hl) in enumerate(((lx, dx, p[:, 3]), (ly, dy, p[:, 4]), (rd, dz, p[:, 5]))):
            inv = 1.0 / dl
            t1 = (-hl - ol) * inv
            t2 = (hl - ol) * inv
            lo = np.fmin(t1, t2)
            hi = np.fmax(t1, t2)
            par = dl == 0
            lo = np.where(par, np.where(np.abs(ol) <= hl, -np.inf, np.inf), lo)
            hi = np.where(par, np.where(np.abs(ol) <= hl, np.inf, -np.inf), hi)
            newax = lo > tn
            axis = np.where(newax, k, axis)
            tn = np.maximum(tn, lo)
            tf = np.minimum(tf, hi)
        ok = (tn <= tf) & (tn > 0)
        t = np.where(ok, tn, np.inf)
        cosi = np.abs(np.choose(axis, comps))
        return t, np.where(ok, np.clip(cosi, 0, 1), 0.0)


def _cyl_patches(p: NDArray, h: float) -> tuple[NDArray, NDArray, NDArray]:
    cn, ce, r, zt, zb = p
    thin = r < h  # a line: 8 facets around, 2 patches per h along
    n_around = 8 if thin else max(12, int(math.ceil(2 * math.pi * r / h)))
    n_z = max(1, int(math.ceil((zb - zt) / (2 * h if thin else h))))
    th = (np.arange(n_around) + 0.5) * 2 * math.pi / n_around
    z = zt + (np.arange(n_z) + 0.5) * (zb - zt) / n_z
    TH, Z = np.meshgrid(th, z)
    TH, Z = TH.ravel(), Z.ravel()
    N = np.stack([np.cos(TH), np.sin(TH), np.zeros_like(TH)], 1)
    P = np.stack([cn + r * N[:, 0], ce + r * N[:, 1], Z], 1)
    A = np.full(TH.size, 2 * math.pi * r * (zb - zt) / TH.size)
    return P, N, A


def _sph_patches(p: NDArray, h: float) -> tuple[NDArray, NDArray, NDArray]:
    cn, ce, cd, r = p
    n = max(32, int(math.ceil(4 * math.pi * r * r / (h * h))))
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    th = math.pi * (1 + 5 ** 0.5) * i
    N = np.stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)], 1)
    P = np.array([cn, ce, cd]) + r * N
    return P, N, np.full(n, 4 * math.pi * r * r / n)


def _box_patches(p: NDArray, h: float) -> tuple[NDArray, NDArray, NDArray]:
    cn, ce, cd, hl, hw, hh, yaw = p
    pts, nrm, area = [], [], []
    half = (hl, hw, hh)
    for ax in range(3):
        o1, o2 = [a for a in range(3) if a != ax]
        n1 = max(1, int(math.ceil(2 * half[o1] / h)))
        n2 = max(1, int(math.ceil(2 * half[o2] / h)))
        u = -half[o1] + (np.arange(n1) + 0.5) * 2 * half[o1] / n1
        v = -half[o2] + (np.arange(n2) + 0.5) * 2 * half[o2] / n2
        U, V = np.meshgrid(u, v)
        for sgn in (-1.0, 1.0):
            L = np.zeros((U.size, 3))
            L[:, o1], L[:, o2], L[:, ax] = U.ravel(), V.ravel(), sgn * half[ax]
            Nl = np.zeros((U.size, 3))
            Nl[:, ax] = sgn
            pts.append(L)
            nrm.append(Nl)
            area.append(np.full(U.size, 4 * half[o1] * half[o2] / U.size))
    L, Nl, A = np.concatenate(pts), np.concatenate(nrm), np.concatenate(area)
    c, s = math.cos(yaw), math.sin(yaw)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    return L @ R.T + np.array([cn, ce, cd]), Nl @ R.T, A
