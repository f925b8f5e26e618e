"""Obstacle avoidance with safety boundary boxes (paper Section 3.2.2, its ref [10]: Villa et al.
2020, "Path-following with LiDAR-based obstacle avoidance of an unmanned surface vehicle in
harbor conditions", IEEE/ASME TMech 25(4):1812).

Each LiDAR obstacle (`messages.Obstacle`: NED centre, axis-aligned half extents) gets a safety
boundary box inflated by the USV's half-width (1.25 m for the 2.5 m beam of the 8 m boat, an
estimate: the paper gives no beam) plus a margin; overlapping boxes merge into their bounding
box. When a path segment crosses a box, the segment is replaced by a detour around the box's
two corners on one side, in the segment's own frame (s along, y to starboard):

    leave the path at s_min - lead, corner (s_min, y_side), corner (s_max, y_side),
    rejoin the path at s_max + lead,

on the side with more free water (the larger gap to the next box on that side, capped at
`free_cap_m`; if both sides are open, the side needing the smaller deviation). Path waypoints
inside the detour are dropped, and so is any non-corner waypoint closer than `min_leg_m` to the
previous one (so LOS legs stay longer than the acceptance radius). The plan is repeated until
no segment crosses a box. Boxes that contain the final waypoint are skipped (they cannot be
avoided by re-routing; use a stand-off) and listed in `AvoidancePlanner.ignored`.

`AvoidancePlanner.update` re-plans when obstacles appear, vanish or move by more than
`move_tol_m`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConfigError
from ..messages import Obstacle

Box = tuple[float, float, float, float]  # n_min, n_max, e_min, e_max


def safety_box(ob: Obstacle, inflation_m: float) -> Box:
    """The obstacle's safety boundary box: half extents + inflation (USV half-width + margin)."""
    return (ob.north - ob.half_north_m - inflation_m, ob.north + ob.half_north_m + inflation_m,
            ob.east - ob.half_east_m - inflation_m, ob.east + ob.half_east_m + inflation_m)


def merge_boxes(boxes: list[Box]) -> list[Box]:
    """Merge overlapping boxes into their bounding boxes until none overlap."""
    out = list(boxes)
    changed = True
    while changed:
        changed = False
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                a, b = out[i], out[j]
                if a[0] <= b[1] and b[0] <= a[1] and a[2] <= b[3] and b[2] <= a[3]:
                    out[i] = (min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3]))
                    del out[j]
                    changed = True
                    break
            if changed:
                break
    return out


def inside(box: Box, p) -> bool:
    return box[0] <= p[0] <= box[1] and box[2] <= p[1] <= box[3]


def segment_hits_box(a, b, box: Box) -> tuple[float, float] | None:
    """Liang-Barsky clip of segment a -> b against `box`: (t_enter, t_exit) in [0, 1] or None."""
    t0, t1 = 0.0, 1.0
    d = (b[0] - a[0], b[1] - a[1])
    for p, q in ((-d[0], a[0] - box[0]), (d[0], box[1] - a[0]), (-d[1], a[1] - box[2]), (d[1], box[3] - a[1])):
        if p == 0:
            if q < 0:
                return None
        else:
            r = q / p
            if p < 0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
            if t0 > t1:
                return None
    return t0, t1


def box_distance(box: Box, p) -> float:
    """Distance [m] from point p (north, east) to an axis-aligned box (0 inside)."""
    dn = max(box[0] - p[0], 0.0, p[0] - box[1])
    de = max(box[2] - p[1], 0.0, p[1] - box[3])
    return math.hypot(dn, de)


def hull_clearance(north: ArrayLike, east: ArrayLike, psi: ArrayLike, ob: Obstacle,
                   length_m: float, half_width_m: float) -> float:
    """Smallest distance [m] over a trajectory between the hull rectangle (length x 2 half_width,
    centred on the position, along psi) and the obstacle's true box (0 if they touch)."""
    n, e, p = (np.asarray(v, dtype=float).reshape(-1) for v in (north, east, psi))
    if n.size == 0:
        return math.inf
    # hull outline sampled every <= 0.5 m (body x fwd, y stbd)
    hl = length_m / 2.0
    xs = np.linspace(-hl, hl, max(2, int(math.ceil(length_m / 0.5)) + 1))
    ys = np.linspace(-half_width_m, half_width_m, max(2, int(math.ceil(2 * half_width_m / 0.5)) + 1))
    bx = np.concatenate([xs, xs, np.full(ys.size, hl), np.full(ys.size, -hl)])
    by = np.concatenate([np.full(xs.size, half_width_m), np.full(xs.size, -half_width_m), ys, ys])
    c, s = np.cos(p)[:, None], np.sin(p)[:, None]
    pn = n[:, None] + c * bx - s * by
    pe = e[:, None] + s * bx + c * by
    dn = np.maximum(np.maximum(ob.north - ob.half_north_m - pn, pn - ob.north - ob.half_north_m), 0.0)
    de = np.maximum(np.maximum(ob.east - ob.half_east_m - pe, pe - ob.east - ob.half_east_m), 0.0)
    d1 = float(np.min(np.hypot(dn, de)))
    # box corners against the hull rectangle (in the body frame)
    cn = ob.north + np.array([-1, -1, 1, 1]) * ob.half_north_m
    ce = ob.east + np.array([-1, 1, -1, 1]) * ob.half_east_m
    rn, re_ = cn[None, :] - n[:, None], ce[None, :] - e[:, None]
    x = c * rn + s * re_
    y = -s * rn + c * re_
    dx = np.maximum(np.abs(x) - hl, 0.0)
    dy = np.maximum(np.abs(y) - half_width_m, 0.0)
    d2 = float(np.min(np.hypot(dx, dy)))
    return min(d1, d2)


@dataclass
class AvoidancePlanner:
    """Safety-boundary-box path planner (module docstring). Distances in metres.

    `plan(position, path, obstacles)` re-plans the ORIGINAL `path` (its straight runs keep their
    frames, so re-plans with the same obstacles give the same detours) and returns the waypoints
    from `position` to the goal.
    """

    half_width_m: float = 1.25
    margin_m: float = 4.0
    acceptance_radius_m: float = 5.0
    lead_min_m: float | None = None
    lead_per_offset: float = 3.5
    merge_gap_m: float = 20.0
    gap_min_m: float = 2.0
    free_cap_m: float = 20.0
    move_tol_m: float = 0.5

    def __post_init__(self) -> None:
        for k in ("half_width_m", "margin_m", "move_tol_m", "gap_min_m"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"avoidance.{k} must be finite and >= 0, got {v}")
        for k in ("acceptance_radius_m", "free_cap_m", "lead_per_offset"):
            v = getattr(self, k)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"avoidance.{k} must be > 0, got {v}")
        if self.lead_min_m is None:
            self.lead_min_m = 2.0 * self.acceptance_radius_m
        self.min_leg_m = 1.2 * self.acceptance_radius_m
        self.ignored: list[int] = []
        self._last: list | None = None
        self._sides: dict[int, list[tuple[float, float, float]]] = {}  # run -> (lo, hi, y*) last plan
        self._new_sides: dict[int, list[tuple[float, float, float]]] = {}

    @property
    def inflation_m(self) -> float:
        return self.half_width_m + self.margin_m

    # ---------------------------------------------------------------- re-planning
    def update(self, position, path: ArrayLike, obstacles: list[Obstacle]) -> NDArray | None:
        """A new plan if the obstacle set changed (appeared, vanished, moved > move_tol_m), else None."""
        key = sorted((o.north, o.east, o.half_north_m, o.half_east_m) for o in obstacles)
        if self._last is not None and len(key) == len(self._last) and all(
                math.hypot(a[0] - b[0], a[1] - b[1]) <= self.move_tol_m and abs(a[2] - b[2]) <= self.move_tol_m
                and abs(a[3] - b[3]) <= self.move_tol_m for a, b in zip(key, self._last)):
            return None
        self._last = key
        return self.plan(position, path, obstacles)

    # ---------------------------------------------------------------- planning
    def _boxes(self, p0, goal, obstacles) -> list[Box]:
        boxes = []
        self.ignored = []
        for k, o in enumerate(obstacles):
            b = safety_box(o, self.inflation_m)
            if inside(b, goal):
                self.ignored.append(k)
                continue
            if inside(b, p0):
                # the vehicle is already inside the margin: shrink this box to just exclude it
                # (the L-infinity distance to the true box: an axis-aligned box grown by it touches p0)
                tb = safety_box(o, 0.0)
                linf = max(tb[0] - p0[0], p0[0] - tb[1], tb[2] - p0[1], p0[1] - tb[3], 0.0)
                b = safety_box(o, max(linf - 0.05, 0.0))
                if inside(b, p0):
                    self.ignored.append(k)
                    continue
            boxes.append(b)
        return [b for b in merge_boxes(boxes) if not (inside(b, p0) or inside(b, goal))]

    @staticmethod
    def _runs(w: NDArray) -> list[list[int]]:
        """Maximal runs of collinear waypoints (heading change < 1 deg) as index lists."""
        runs = [[0, 1]]
        for k in range(2, len(w)):
            d0 = w[k - 1] - w[k - 2]
            d1 = w[k] - w[k - 1]
            turn = abs(math.remainder(math.atan2(d1[1], d1[0]) - math.atan2(d0[1], d0[0]), 2 * math.pi))
            if turn < math.radians(1.0):
                runs[-1].append(k)
            else:
                runs.append([k - 1, k])
        return runs

    def plan(self, position, path: ArrayLike, obstacles: list[Obstacle]) -> NDArray[np.float64]:
        """Waypoints (k, 2) from `position` along the original `path` ((m, 2+) NED) around the boxes."""
        p0 = (float(position[0]), float(position[1]))
        if not all(math.isfinite(v) for v in p0):
            raise ConfigError(f"avoidance position must be finite, got {position}")
        w = np.asarray(path, dtype=float)
        if w.ndim != 2 or w.shape[0] < 2 or not np.all(np.isfinite(w[:, :2])):
            raise ConfigError(f"avoidance needs a path of >= 2 finite waypoints, got shape {w.shape}")
        w = w[:, :2]
        goal = (float(w[-1, 0]), float(w[-1, 1]))
        boxes = self._boxes(p0, goal, obstacles)
        runs = self._runs(w)
        # where the vehicle is: the run it is closest to, and its (s, y) there
        best = None
        for r, idx in enumerate(runs):
            a, b = w[idx[0]], w[idx[-1]]
            L = math.hypot(*(b - a))
            c, sn = (b - a) / L
            sv = (p0[0] - a[0]) * c + (p0[1] - a[1]) * sn
            yv = -(p0[0] - a[0]) * sn + (p0[1] - a[1]) * c
            dist = math.hypot(max(-sv, 0.0, sv - L), yv)
            if best is None or dist < best[0] - 1e-9:
                best = (dist, r, sv, yv)
        _, r_v, s_v, y_v = best
        out: list[tuple[float, float, bool]] = [(p0[0], p0[1], True)]
        self._new_sides = {}
        for r, idx in enumerate(runs):
            if r < r_v:
                continue
            self._run = r
            pts = self._run_points(w, idx, boxes, (s_v, y_v) if r == r_v else None)
            for n, e, keep, sp in pts:
                if r == r_v and sp <= s_v + 0.5:
                    continue
                out.append((n, e, keep))
        if len(out) == 1 or math.hypot(out[-1][0] - goal[0], out[-1][1] - goal[1]) > 1e-9:
            out.append((goal[0], goal[1], True))
        self._sides = self._new_sides
        out = self._thin(out)
        return np.array([(a, b) for a, b, _ in out])

    def _run_points(self, w, idx, boxes, vehicle):
        """Points (n, e, keep, s) of one straight run with its detours, sorted by s."""
        a, b = w[idx[0]], w[idx[-1]]
        L = math.hypot(*(b - a))
        c, sn = (b - a) / L
        ext = self.acceptance_radius_m  # corners beyond the box along the path: LOS cuts them early

        def at(sv, yv):
            return (float(a[0] + sv * c - yv * sn), float(a[1] + sv * sn + yv * c))

        rects = []
        for box in boxes:
            corners = [(box[0], box[2]), (box[0], box[3]), (box[1], box[2]), (box[1], box[3])]
            ss = [(q[0] - a[0]) * c + (q[1] - a[1]) * sn for q in corners]
            yy = [-(q[0] - a[0]) * sn + (q[1] - a[1]) * c for q in corners]
            rects.append((min(ss), max(ss), min(yy), max(yy)))
        rects = [r for r in rects if r[1] > -ext - L and r[0] < 2 * L + ext]
        rects.sort()
        must0 = {k for k, r in enumerate(rects) if r[2] <= 0.0 <= r[3]}  # boxes across the path
        pts: list = []
        for gap in (self.merge_gap_m, 3.0 * self.merge_gap_m, math.inf):
            must = set(must0)
            for _ in range(6):
                pts = self._detours(w, idx, rects, must, vehicle, at, L, c, sn, a, gap)
                hit = set()
                legs = list(zip(pts, pts[1:]))
                if vehicle is not None:  # the leg from the vehicle to the first point ahead of it
                    ahead = [p for p in pts if p[3] > vehicle[0] + 0.5]
                    if ahead:
                        legs.append(((0.0, 0.0, True, vehicle[0], vehicle[1]), ahead[0]))
                for p, q in legs:
                    for k, r in enumerate(rects):
                        if self._leg_hits_rect((p[3], p[4]), (q[3], q[4]), r):
                            hit.add(k)
                if not hit or hit <= must:
                    break
                must |= hit  # a leave/rejoin diagonal clips a box beside the path: detour it too
            if not hit:
                break  # else: a transition leg cuts a box -> merge more detours into one
        return [(p[0], p[1], p[2], p[3]) for p in pts]

    @staticmethod
    def _leg_hits_rect(p, q, r) -> bool:
        box = (r[0], r[1], r[2], r[3])
        h = segment_hits_box(p, q, box)
        return h is not None and h[1] - h[0] > 1e-9

    def _detours(self, w, idx, rects, must, vehicle, at, L, c, sn, a, merge_gap):
        ext = self.acceptance_radius_m
        order = sorted(must, key=lambda k: rects[k][0])
        # clusters: boxes whose corner legs would be less than merge_gap apart share one detour
        clusters: list[list[int]] = []
        reach = -math.inf
        for k in order:
            if clusters and rects[k][0] - ext <= reach + merge_gap:
                clusters[-1].append(k)
            else:
                clusters.append([k])
            reach = max(reach if len(clusters[-1]) > 1 else -math.inf, rects[k][1] + ext)
        self._new_sides[self._run] = []
        plans = []
        for ks in clusters:
            s_a = max(min(rects[k][0] for k in ks) - ext, 0.0)
            s_b = max(rects[k][1] for k in ks) + ext
            lead = self.lead_min_m
            for _ in range(3):  # the boxes beside the detour depend on its lead, the lead on the offset
                lo, hi = s_a - lead, s_b + lead
                near = [r for r in rects if r[1] >= lo and r[0] <= hi]
                y_star = self._side(near, vehicle, lo, hi)
                new_lead = max(self.lead_min_m, self.lead_per_offset * abs(y_star))
                if abs(new_lead - lead) < 1e-9:
                    break
                lead = new_lead
            self._new_sides[self._run].append((s_a - lead, s_b + lead, y_star))
            plans.append([s_a - lead, s_a, s_b, s_b + lead, y_star])
        # neighbouring detours whose rejoin and leave cross go corner to corner
        for p, q in zip(plans, plans[1:]):
            if p[3] >= q[0]:
                p[3] = q[0] = math.nan
        pts = []
        for k in idx:
            sp = (w[k, 0] - a[0]) * c + (w[k, 1] - a[1]) * sn
            yp = -(w[k, 0] - a[0]) * sn + (w[k, 1] - a[1]) * c
            pts.append((float(w[k, 0]), float(w[k, 1]), k in (idx[0], idx[-1]), sp, yp))
        for m, (s_leave, s_a, s_b, s_rejoin, y_star) in enumerate(plans):
            # path waypoints under the detour go, up to the next detour's corner if joined to it
            lo = s_leave if s_leave == s_leave else s_a
            hi = s_rejoin if s_rejoin == s_rejoin else (plans[m + 1][1] if m + 1 < len(plans) else s_b)
            pts = [p for p in pts if p[2] or not (lo - 1e-9 <= p[3] <= hi + 1e-9)]
            if s_leave == s_leave and s_leave > 0:
                pts.append((*at(s_leave, 0.0), False, s_leave, 0.0))
            pts.append((*at(s_a, y_star), True, s_a, y_star))
            pts.append((*at(s_b, y_star), True, s_b, y_star))
            if s_rejoin == s_rejoin and s_rejoin < L:
                pts.append((*at(s_rejoin, 0.0), False, s_rejoin, 0.0))
        pts.sort(key=lambda p: p[3])
        # the run's end waypoint goes last (a detour corner past the goal comes before it)
        end = [p for p in pts if p[2] and abs(p[3] - L) < 1e-6 and abs(p[4]) < 1e-6]
        return [p for p in pts if p not in end] + end[:1]

    def _side(self, rects, vehicle, lo, hi):
        """Lateral offset of the detour line clearing every box of `rects` (path frame)."""
        eps = 0.05
        ivs = [(r[2], r[3]) for r in rects]

        def free_from(y, sign):
            moved = True
            while moved:
                moved = False
                for y0, y1 in ivs:
                    if y0 - eps < y < y1 + eps:
                        y = (y1 + eps) if sign > 0 else (y0 - eps)
                        moved = True
            beyond = [y0 - y for y0, _ in ivs if y0 > y] if sign > 0 else [y - y1 for _, y1 in ivs if y1 < y]
            return y, min(beyond + [self.free_cap_m])

        options = [free_from(0.0, -1.0), free_from(0.0, 1.0)]
        if vehicle is not None:
            s_v, y_v = vehicle
            if lo <= s_v <= hi:
                # already on this detour: stay on the side it is on, at its present offset if that
                # is clear (a merged cluster must not swing the line across the boat), else that of
                # the previous plan
                if abs(y_v) > 1.0:
                    sign = 1.0 if y_v > 0 else -1.0
                    near0 = options[1][0] if y_v > 0 else options[0][0]
                    here = free_from(y_v, sign)[0]
                    return here if abs(here) > abs(near0) else near0
                prev = [y for plo, phi, y in self._sides.get(self._run, []) if plo <= s_v <= phi]
                if prev and abs(prev[0]) > 0.5:
                    return options[1][0] if prev[0] > 0 else options[0][0]
        ok = [o for o in options if o[1] >= self.gap_min_m]
        if ok:
            return min(ok, key=lambda o: abs(o[0]))[0]
        return max(options, key=lambda o: o[1])[0]

    def _thin(self, pts):
        out = [pts[0]]
        for k in range(1, len(pts)):
            p = pts[k]
            last = k == len(pts) - 1
            d = math.hypot(p[0] - out[-1][0], p[1] - out[-1][1])
            if d < 1e-6:
                continue
            if d < self.min_leg_m and not p[2] and not last:
                continue
            if d < self.min_leg_m and len(out) == 1 and not last:
                continue  # a corner right beside the start: go straight to the next point
            if d < self.min_leg_m and not out[-1][2] and len(out) > 1:
                out[-1] = p  # drop the previous non-corner instead
                continue
            out.append(p)
        return out
