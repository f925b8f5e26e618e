"""Paths for the LOS guidance: waypoint arrays in NED [m], (k, 2) north, east or (k, 3) with down.

- `straight_line`: the USV's path to a received /target (paper Section 3.2.3): from the current
  position to the target (or a stand-off before it) with waypoints about 10 m apart. The leg
  length is L / ceil(L / spacing), i.e. equal legs no longer than `spacing_m` (and longer than
  spacing/2 when L > spacing), so no leg is shorter than the acceptance radius allows
  (PAPER_NOTES "Circle of acceptance vs waypoint spacing").
- `waypoint_path`: a given list (the AUV's straight coverage path of Section 3.2.3), validated.
- `lawnmower`: a boustrophedon coverage of a convex polygon (the paper's future work, Section 5)
  with line spacing from the sonar: swath = 2 range sin(sector / 2) (a forward sector of
  `sector_deg`, 90 deg for the paper's Micron set-up, Section 4.3), spacing = swath (1 - overlap).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError


def _point(p, name: str) -> NDArray[np.float64]:
    a = np.asarray(p, dtype=float).reshape(-1)
    if a.shape[0] not in (2, 3) or not np.all(np.isfinite(a)):
        raise ConfigError(f"{name} must be 2 or 3 finite numbers (north, east[, down]), got {p!r}")
    return a


def straight_line(start: ArrayLike, target: ArrayLike, spacing_m: float = 10.0,
                  standoff_m: float = 0.0) -> NDArray[np.float64]:
    """Waypoints from `start` to `target` (or `standoff_m` before it), equal legs <= spacing_m.

    The first waypoint is `start` (the USV's position when /target arrives), the last the target
    itself or the stand-off point on the line (Section 3.2.3). 2-D or 3-D points (down linear).
    """
    a, b = _point(start, "start"), _point(target, "target")
    if a.shape != b.shape:
        raise ConfigError("start and target must both be 2-D or both 3-D")
    if not (math.isfinite(spacing_m) and spacing_m > 0):
        raise ConfigError(f"spacing_m must be > 0, got {spacing_m}")
    if not (math.isfinite(standoff_m) and standoff_m >= 0):
        raise ConfigError(f"standoff_m must be >= 0, got {standoff_m}")
    d = b - a
    horiz = math.hypot(d[0], d[1])
    if horiz - standoff_m <= 1e-6:
        raise ConfigError(f"target is {horiz:.3f} m away, not beyond the stand-off of {standoff_m} m: no path")
    end = a + d * ((horiz - standoff_m) / horiz)
    length = horiz - standoff_m
    n = max(1, math.ceil(length / spacing_m - 1e-9))
    f = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a + f * (end - a)


def waypoint_path(waypoints: ArrayLike, min_spacing_m: float = 1e-6) -> NDArray[np.float64]:
    """A given waypoint list as an array, checked: (k >= 2, 2 or 3) finite, no repeated neighbours."""
    w = np.asarray(waypoints, dtype=float)
    if w.ndim != 2 or w.shape[1] not in (2, 3) or w.shape[0] < 2:
        raise ConfigError(f"a path needs >= 2 waypoints of 2 or 3 columns, got shape {w.shape}")
    bad = np.argwhere(~np.isfinite(w))
    if len(bad):
        i = int(bad[0, 0])
        raise ConfigError(f"waypoint {i} is not finite: {w[i].tolist()}")
    gaps = np.linalg.norm(np.diff(w, axis=0), axis=1)
    rep = np.flatnonzero(gaps <= min_spacing_m)
    if len(rep):
        i = int(rep[0])
        raise ConfigError(f"waypoints {i} and {i + 1} are repeated: {w[i].tolist()}")
    return w


def swath_width_m(sonar_range_m: float, sector_deg: float = 90.0) -> float:
    """Across-track width [m] covered by a forward sonar sector: 2 range sin(sector / 2)."""
    return 2.0 * sonar_range_m * math.sin(math.radians(min(sector_deg, 180.0)) / 2.0)


def lawnmower(polygon: ArrayLike, sonar_range_m: float, overlap: float = 0.2, sector_deg: float = 90.0,
              direction_deg: float | None = None, down_m: float | None = None) -> NDArray[np.float64]:
    """Boustrophedon waypoints covering a convex polygon ((m, 2) NED vertices [m]).

    Lines run along `direction_deg` (true; default the polygon's longest edge), spaced
    swath (1 - overlap) apart, the first and last half a spacing inside the polygon; each line is
    clipped to the polygon and consecutive lines alternate direction. `down_m` adds a depth column.
    """
    poly = np.asarray(polygon, dtype=float)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3 or not np.all(np.isfinite(poly)):
        raise ConfigError(f"polygon must be >= 3 finite (north, east) vertices, got shape {poly.shape}")
    if not (math.isfinite(sonar_range_m) and sonar_range_m > 0):
        raise ConfigError(f"sonar_range_m must be > 0, got {sonar_range_m}")
    if not (0.0 <= overlap < 1.0):
        raise ConfigError(f"overlap must be in [0, 1), got {overlap}")
    if not (0.0 < sector_deg <= 360.0):
        raise ConfigError(f"sector_deg must be in (0, 360], got {sector_deg}")
    spacing = swath_width_m(sonar_range_m, sector_deg) * (1.0 - overlap)
    edges = np.roll(poly, -1, axis=0) - poly
    if direction_deg is None:
        k = int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))
        ang = math.atan2(edges[k, 1], edges[k, 0])
    else:
        ang = math.radians(direction_deg)
    c, s = math.cos(ang), math.sin(ang)
    # path frame: x along the lines, y across (to starboard of the line direction)
    x = poly[:, 0] * c + poly[:, 1] * s
    y = -poly[:, 0] * s + poly[:, 1] * c
    ymin, ymax = float(y.min()), float(y.max())
    width = ymax - ymin
    n_lines = max(1, math.ceil(width / spacing - 1e-9))
    ys = ymin + (np.arange(n_lines) + 0.5) * (width / n_lines)
    pts = []
    for j, yl in enumerate(ys):
        xs = []
        for i in range(len(poly)):
            y0, y1 = y[i], y[(i + 1) % len(poly)]
            x0, x1 = x[i], x[(i + 1) % len(poly)]
            if (y0 - yl) * (y1 - yl) <= 0 and y0 != y1:
                xs.append(x0 + (yl - y0) * (x1 - x0) / (y1 - y0))
        if len(xs) < 2:
            continue
        a, b = min(xs), max(xs)
        if b - a < 1e-6:
            continue
        seg = [(a, yl), (b, yl)] if j % 2 == 0 else [(b, yl), (a, yl)]
        pts.extend(seg)
    out = np.array([[px * c - py * s, px * s + py * c] for px, py in pts])
    if down_m is not None:
        out = np.column_stack([out, np.full(len(out), float(down_m))])
    return out
