"""Numba kernel assembling the MRS1000 echoes per beam (see sensors/lidar.py for the model)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._fast import finish_hits, raycast_core


@njit(cache=True)
def assemble_echoes(t, refl, noise, t_water, clut_r, clut_q, rmin, rmax, max_e):
    """Per beam: the hard echo (detected within rmax sqrt(refl / 0.9), plus noise), a water return
    where given, and the clutter echoes in front of it, sorted by range; at most max_e.

    Returns ranges and RSSI, each (max_e, N), NaN where there is no echo.
    """
    n = t.shape[0]
    k = clut_r.shape[0]
    R = np.full((max_e, n), np.nan)
    Q = np.full((max_e, n), np.nan)
    br = np.empty(k + 1)
    bq = np.empty(k + 1)
    for i in range(n):
        h = np.nan
        hq = np.nan
        ti = t[i]
        if not math.isnan(ti) and ti <= rmax * math.sqrt(max(refl[i], 0.0) / 0.9):
            h = ti + noise[i]
            hq = 254.0 * min(max(refl[i] * min(1.0, (10.0 / max(h, 1e-3)) ** 2), 0.0), 1.0)
        elif not math.isnan(t_water[i]):
            h = t_water[i]
            hq = 10.0
        if not math.isnan(h) and (h < rmin or h > rmax):
            h = np.nan
        m = 0
        for c in range(k):
            rc = clut_r[c, i]
            if not math.isnan(rc) and rc >= rmin and rc <= rmax and (math.isnan(h) or rc < h):
                j = m  # insertion sort by range
                while j > 0 and br[j - 1] > rc:
                    br[j] = br[j - 1]
                    bq[j] = bq[j - 1]
                    j -= 1
                br[j] = rc
                bq[j] = clut_q[c, i]
                m += 1
        if not math.isnan(h):
            br[m] = h
            bq[m] = hq
            m += 1
        for e in range(min(m, max_e)):
            R[e, i] = br[e]
            Q[e, i] = bq[e]
    return R, Q


@njit(cache=True)
def cast_telegram(o, dirs_frd, az_frd, yaw, c, s, cyl, sph, box, solid_of, optical_of, max_range):
    """One telegram's rays: rotate the FRD ray directions (n, 3) by the yaw (c, s) into NED, cast
    them (`_fast.raycast_kernel` + `_fast.finish_hits`, the same arithmetic as `World.raycast`).
    ``az_frd`` (n,): the bearings atan2(y, x) of the FRD directions (the bearing cull's buckets
    from az_frd + yaw, see `_fast.raycast_core`).

    Returns (dirs NED (n, 3), t (NaN: no hard hit), reflectivity optical * cos(incidence),
    water (bool), number of hard hits).
    """
    n = dirs_frd.shape[0]
    d = np.empty((n, 3))
    for i in range(n):
        x, y = dirs_frd[i, 0], dirs_frd[i, 1]
        d[i, 0] = c * x - s * y
        d[i, 1] = s * x + c * y
        d[i, 2] = dirs_frd[i, 2]
    t, kind, prim, cosb = raycast_core(o, d, az_frd, yaw, cyl, sph, box, max_range)
    t_out, solid, optical, cos_out, water = finish_hits(o, d, t, kind, prim, cosb, solid_of, optical_of, max_range)
    refl = optical * cos_out
    nh = 0
    for i in range(n):
        if not math.isnan(t_out[i]):
            nh += 1
    return d, t_out, refl, water, nh


@njit(cache=True)
def assemble_hits(t, refl, noise_h, rmin, rmax, max_e):
    """`assemble_echoes` without water returns and clutter (their probabilities 0): the hard echo
    per beam only. ``noise_h`` holds one range noise per hard hit, in ray order (NaN t: none)."""
    n = t.shape[0]
    R = np.full((max_e, n), np.nan)
    Q = np.full((max_e, n), np.nan)
    j = 0
    for i in range(n):
        ti = t[i]
        if math.isnan(ti):
            continue
        nz = noise_h[j] if noise_h.shape[0] else 0.0
        j += 1
        if ti <= rmax * math.sqrt(max(refl[i], 0.0) / 0.9):
            h = ti + nz
            if h >= rmin and h <= rmax:
                R[0, i] = h
                Q[0, i] = 254.0 * min(max(refl[i] * min(1.0, (10.0 / max(h, 1e-3)) ** 2), 0.0), 1.0)
    return R, Q
