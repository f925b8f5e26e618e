"""Numba kernels of the simulated Micron ping (see sensors/sonar.py for the model).

Same arithmetic, in the same order, as the numpy formulation in the module docstring of
sensors/sonar.py (`MicronSonar.mean_power` and `MicronSonar.ping`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def mean_power_kernel(points, normals, sigma, ps, ca, sa, range_m, nb, dr, tan_cull, tilt, wh, wv,
                      r, foot, cos_floor, h, slope, bottom_lin, surface_lin):
    """Per-bin (solid, diffuse) backscatter cross-sections [m^2] of one ping; returns (P, D, any P > 0)."""
    P = np.zeros(nb)
    kg = -0.3 * math.log(10)
    for i in range(points.shape[0]):
        d0 = points[i, 0] - ps[0]
        d1 = points[i, 1] - ps[1]
        d2 = points[i, 2] - ps[2]
        along = d0 * ca + d1 * sa
        across = -d0 * sa + d1 * ca
        if not (along > 1e-6 and abs(across) < along * tan_cull and along < range_m):
            continue
        rr = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        hor = math.hypot(along, across)
        th = across / along  # |th| < 4.5 deg: tan(th) = th within 0.2 %
        tv = math.atan2(d2, hor) - tilt
        cosi = -(normals[i, 0] * d0 + normals[i, 1] * d1 + normals[i, 2] * d2) / rr
        g = math.exp(kg * ((2 * th / wh) ** 2 + (2 * tv / wv) ** 2))
        if cosi > 0 and rr < range_m:
            k = min(int(rr / dr), nb - 1)
            P[k] += sigma[i] * cosi * cosi * g
    anyp = False
    for k in range(nb):
        if P[k] != 0.0:
            anyp = True
            break
    # bottom and surface where the vertical beam meets them (Lambert's law)
    kv = 0.3 * math.log(10) * (2 / wv) ** 2
    D = np.zeros(nb)
    q = math.sqrt(1 + slope * slope)
    at = math.atan(slope)
    for k in range(nb):
        x = min(h / (r[k] * q), 1.0)  # sin(grazing)
        if x < 1:
            phi = at + math.asin(x)  # depression of the ray that meets the bottom
            cosb = max(math.sqrt(1 - x * x), cos_floor[k])
            D[k] = bottom_lin * x * x * foot[k] / cosb * math.exp(-kv * (phi - tilt) ** 2)
    hs = ps[2]
    if hs > 0:
        for k in range(nb):
            xs = min(hs / r[k], 1.0)
            if xs < 1:
                bs = math.asin(xs)
                cbs = max(math.sqrt(1 - xs * xs), cos_floor[k])
                D[k] += surface_lin * xs * xs * foot[k] / cbs * math.exp(-kv * (bs + tilt) ** 2)
    return P, D, anyp


@njit(cache=True)
def intensities_kernel(P, D, floor, expo, gam, gain_db, ad_low_db, ad_span_db):
    """Speckled power -> level (clipped to the 80 dB range) -> uint8 intensity through ADLow/ADSpan.

    ``expo`` standard exponential draws per bin (diffuse speckle), ``gam`` Gamma(m, 1/m) draws
    per bin (solids) or an empty array when there is no solid return.
    """
    n = P.shape[0]
    out = np.empty(n, np.uint8)
    has_g = gam.shape[0] > 0
    sc = 255.0 / ad_span_db
    for k in range(n):
        pm = (D[k] + floor[k]) * expo[k]
        if has_g:
            pm += P[k] * gam[k]
        level = min(max(gain_db + 10 * math.log10(pm), 0.0), 80.0)
        v = min(max((level - ad_low_db) * sc, 0.0), 255.0)
        out[k] = np.uint8(np.rint(v))
    return out
