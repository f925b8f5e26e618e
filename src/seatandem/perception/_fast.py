"""Numba fast path of Algorithm 2 (`detection.localize_targets`), beside the checked numpy one.

Same arithmetic as the numpy path (Eqs 15-18, Eq 17 midpoints, single-linkage merging,
hit-weighted origins, extents); tests/perception check that the two agree. Inputs are
validated by the public function before they get here.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(inline="always", cache=True)
def _project(pts, poses, per_point):
    """Eqs 15-18 on the valid (non-NaN) rows of pts (n, 2) FLU: (ned (n, 2), source row (n,), count)."""
    n = pts.shape[0]
    ned = np.empty((n, 2))
    idx = np.empty(n, np.int64)
    m = 0
    c, s = math.cos(poses[0, 2]), math.sin(poses[0, 2])
    for k in range(n):
        x, y = pts[k, 0], pts[k, 1]
        if math.isnan(x) or math.isnan(y):
            continue
        p = 0
        if per_point:
            p = k
            c, s = math.cos(poses[p, 2]), math.sin(poses[p, 2])
        x_obs = c * x + s * y  # Eq 15-16
        y_obs = -s * x + c * y
        ned[m, 0] = poses[p, 0] + x_obs  # Eq 17-18
        ned[m, 1] = poses[p, 1] - y_obs
        idx[m] = k
        m += 1
    return ned, idx, m


@njit(inline="always", cache=True)
def _split_threshold(pts, i0, i1, sx, sy, split_d, sin_l, cos_l):
    """The adaptive breakpoint distance between points i0 and i1 seen from the sensor (sx, sy)
    (detection._split_threshold, trig-free): r sin(dphi) / sin(lambda - dphi) + c while
    dphi < lambda, else -1 (always split). split_d alone when lambda = 0 (sin_l = 0)."""
    if sin_l == 0.0:
        return split_d
    ax, ay = pts[i0, 0] - sx, pts[i0, 1] - sy
    bx, by = pts[i1, 0] - sx, pts[i1, 1] - sy
    ra = math.sqrt(ax * ax + ay * ay)
    rab = ra * math.sqrt(bx * bx + by * by)
    if rab > 0:
        sphi = abs(ax * by - ay * bx) / rab  # sin and cos of the angle between them
        cphi = (ax * bx + ay * by) / rab
        den = sin_l * cphi - cos_l * sphi  # sin(lambda - dphi)
        if cphi > cos_l and den > 0.0:  # dphi < lambda
            return ra * sphi / den + split_d
    return -1.0


@njit(cache=True)
def localize_kernel(pts, poses, per_point, merge_d, gap_tol, split_d, min_points, split_angle, sx, sy):
    """pts (n, 2) FLU with NaN rows, poses (n, 3) or (1, 3); returns (north, east, extent, hits) per target."""
    ned, idx, m = _project(pts, poses, per_point)
    sin_l, cos_l = (math.sin(split_angle), math.cos(split_angle)) if split_angle > 0 else (0.0, 1.0)
    # groups of consecutive valid points (Algorithm 2, line 3)
    start = np.empty(m, np.int64)
    end = np.empty(m, np.int64)
    g = 0
    for q in range(m):
        new = q == 0
        if not new:
            if idx[q] - idx[q - 1] > gap_tol + 1:
                new = True
            elif split_d < np.inf:
                dn = ned[q, 0] - ned[q - 1, 0]
                de = ned[q, 1] - ned[q - 1, 1]
                thr = _split_threshold(pts, idx[q - 1], idx[q], sx, sy, split_d, sin_l, cos_l)
                if math.sqrt(dn * dn + de * de) > thr:
                    new = True
        if new:
            if g > 0:
                end[g - 1] = q - 1
            start[g] = q
            g += 1
    if g > 0:
        end[g - 1] = m - 1
    # Eq 17 origins of the groups with enough points
    on = np.empty(g)
    oe = np.empty(g)
    cnt = np.empty(g, np.int64)
    gs = np.empty(g, np.int64)
    ge = np.empty(g, np.int64)
    h = 0
    for a in range(g):
        c_ = end[a] - start[a] + 1
        if c_ < min_points:
            continue
        on[h] = 0.5 * (ned[start[a], 0] + ned[end[a], 0])
        oe[h] = 0.5 * (ned[start[a], 1] + ned[end[a], 1])
        cnt[h] = c_
        gs[h] = start[a]
        ge[h] = end[a]
        h += 1
    # single-linkage merge (Algorithm 2, line 12): union-find
    parent = np.arange(h)
    md2 = merge_d * merge_d
    for a in range(h):
        for b in range(a + 1, h):
            dn = on[a] - on[b]
            de = oe[a] - oe[b]
            if dn * dn + de * de < md2:
                ra = a
                while parent[ra] != ra:
                    ra = parent[ra]
                rb = b
                while parent[rb] != rb:
                    rb = parent[rb]
                if ra != rb:
                    if ra < rb:
                        parent[rb] = ra
                    else:
                        parent[ra] = rb
    lab = np.empty(h, np.int64)
    roots = np.full(h, -1, np.int64)
    nt = 0
    for a in range(h):
        r = a
        while parent[r] != r:
            r = parent[r]
        if roots[r] < 0:
            roots[r] = nt
            nt += 1
        lab[a] = roots[r]
    out = np.zeros((nt, 4))
    for a in range(h):
        t = lab[a]
        out[t, 0] += cnt[a] * on[a]
        out[t, 1] += cnt[a] * oe[a]
        out[t, 3] += cnt[a]
    for t in range(nt):
        out[t, 0] /= out[t, 3]
        out[t, 1] /= out[t, 3]
    for a in range(h):
        t = lab[a]
        for q in range(gs[a], ge[a] + 1):
            dn = ned[q, 0] - out[t, 0]
            de = ned[q, 1] - out[t, 1]
            d = math.sqrt(dn * dn + de * de)
            if d > out[t, 2]:
                out[t, 2] = d
    return out


@njit(cache=True)
def project_kernel(R, trig, rmin, rmax, last, gap, mount, ax, ay, c, s):
    """Echo selection + range gate + 3-D -> 2-D for telegrams R (e, L, n) on one azimuth grid.

    trig (L, n, 2) = cos(el) (cos az, sin az). With ``mount`` the points move into the vehicle
    frame: (ax + c x - s y, ay + s x + c y) (see `lidar.lidar_points_2d`). Returns (points
    (L*(n+gap), 2) with NaN rows, bad) where bad is True if a range is negative or infinite
    (the caller raises).
    """
    e, L, n = R.shape
    out = np.empty((L * (n + gap), 2))
    bad = False
    nan = np.nan
    for l in range(L):
        base = l * (n + gap)
        for k in range(n):
            r = nan
            # the first non-NaN echo from the chosen end (a NaN is neither < 0 nor inf)
            if last:
                for q in range(e - 1, -1, -1):
                    v = R[q, l, k]
                    if v == v:
                        if v < 0 or v == np.inf:
                            bad = True
                        r = v
                        break
            else:
                for q in range(e):
                    v = R[q, l, k]
                    if v == v:
                        if v < 0 or v == np.inf:
                            bad = True
                        r = v
                        break
            if r >= rmin and r <= rmax:
                x = r * trig[l, k, 0]
                y = r * trig[l, k, 1]
                if mount:
                    out[base + k, 0] = ax + c * x - s * y
                    out[base + k, 1] = ay + s * x + c * y
                else:
                    out[base + k, 0] = x
                    out[base + k, 1] = y
            else:
                out[base + k, 0] = nan
                out[base + k, 1] = nan
        for k in range(n, n + gap):
            out[base + k, 0] = nan
            out[base + k, 1] = nan
    return out, bad


@njit(cache=True)
def obstacle_groups_kernel(pts, poses, per_point, gap_tol, split_d, split_angle, sx, sy, min_points):
    """`detection.group_points` (same formulas: Eqs 15-18, the gap and adaptive-breakpoint splits)
    followed by the point-count filter: per kept group its Eq 17 origin and its (north, east)
    box. pts (n, 2) FLU with NaN rows, poses (n, 3) or (1, 3).

    Returns (origins (g, 2), lo (g, 2), hi (g, 2)).
    """
    ned, idx, m = _project(pts, poses, per_point)
    sin_l, cos_l = (math.sin(split_angle), math.cos(split_angle)) if split_angle > 0 else (0.0, 1.0)
    org = np.empty((m, 2))
    lo = np.empty((m, 2))
    hi = np.empty((m, 2))
    g = 0
    q0 = 0
    finite_split = split_d < np.inf
    for q in range(1, m + 1):
        brk = q == m
        if not brk:
            brk = idx[q] - idx[q - 1] > gap_tol + 1
            if finite_split:
                step = math.hypot(ned[q, 0] - ned[q - 1, 0], ned[q, 1] - ned[q - 1, 1])
                if step > _split_threshold(pts, idx[q - 1], idx[q], sx, sy, split_d, sin_l, cos_l):
                    brk = True
        if brk:
            if q - q0 >= min_points:
                org[g, 0] = 0.5 * (ned[q0, 0] + ned[q - 1, 0])
                org[g, 1] = 0.5 * (ned[q0, 1] + ned[q - 1, 1])
                lo[g, 0], lo[g, 1] = ned[q0, 0], ned[q0, 1]
                hi[g, 0], hi[g, 1] = ned[q0, 0], ned[q0, 1]
                for j in range(q0 + 1, q):
                    for a in range(2):
                        v = ned[j, a]
                        if v < lo[g, a]:
                            lo[g, a] = v
                        if v > hi[g, a]:
                            hi[g, a] = v
                g += 1
            q0 = q
    return org[:g], lo[:g], hi[:g]


@njit(cache=True)
def peaks_u8_kernel(inten, r, blank, thr, rmax):
    """Algorithm 1 on a uint8 sweep (B, n) with bin ranges r (n,): peak range per beam or NaN.

    Ties go to the nearest bin (the first in index order), as np.argmax in `beam_peak`.
    """
    B, n = inten.shape
    out = np.full(B, np.nan)
    ascending = True
    for k in range(1, n):
        if r[k] < r[k - 1]:
            ascending = False
            break
    if ascending:
        k0 = 0
        while k0 < n and r[k0] < blank:
            k0 += 1
        k1 = n
        while k1 > k0 and r[k1 - 1] > rmax:
            k1 -= 1
        if k1 <= k0:
            return out
        for b in range(B):
            best = np.uint8(0)
            for k in range(k0, k1):  # branchless max (vectorizes), then the first bin holding it
                best = max(best, inten[b, k])
            if np.float64(best) > thr:
                for k in range(k0, k1):
                    if inten[b, k] == best:
                        out[b] = r[k]
                        break
        return out
    for b in range(B):
        best = -1
        kb = -1
        for k in range(n):
            if r[k] >= blank and r[k] <= rmax:
                v = np.int64(inten[b, k])
                if v > best:
                    best = v
                    kb = k
        if kb >= 0 and best > thr:
            out[b] = r[kb]
    return out
