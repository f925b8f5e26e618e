"""Numba fast path of `World.raycast` (same geometry as the numpy path in world.py; a test checks they agree)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def raycast_kernel(o, d, cyl, sph, box, max_range):
    """Nearest entry distance per ray over vertical cylinders (n, e, r, z_top, z_bottom),
    spheres (n, e, d, r) and yawed boxes (n, e, d, hl, hw, hh, yaw).

    Returns t (inf: none), kind (0 cyl, 1 sph, 2 box, -1 none), primitive index, |cos incidence|.
    """
    return raycast_core(o, d, np.empty(0), 0.0, cyl, sph, box, max_range)


@njit(cache=True)
def raycast_core(o, d, az0, dyaw, cyl, sph, box, max_range):
    """`raycast_kernel`; with ``az0`` (one per ray, else empty) the rays' horizontal bearings are
    taken as az0 + dyaw instead of atan2(d_e, d_n) (a fan of rays rotated by dyaw: the bearing
    of a rotated ray, to rounding). The bearing only picks the ray's bucket of the bearing cull,
    whose primitives are padded by a bucket on each side, so the hits are the same.
    """
    nr = d.shape[0]
    fan = az0.shape[0] == nr and nr > 0
    t_best = np.full(nr, np.inf)
    kind = np.full(nr, -1, np.int64)
    prim = np.full(nr, -1, np.int64)
    cosb = np.zeros(nr)
    nb = box.shape[0]
    bc = np.empty(nb)
    bs = np.empty(nb)
    for j in range(nb):
        bc[j] = math.cos(box[j, 6])
        bs[j] = math.sin(box[j, 6])
    # bearing cull: each primitive's bounding circle seen from o covers an azimuth interval; the
    # primitives are binned into NBK azimuth buckets, each ray tests only its bucket's list
    nc, ns = cyl.shape[0], sph.shape[0]
    npr = nc + ns + nb
    NBK = 720
    wbk = 2 * math.pi / NBK
    lo_b = np.empty(npr, np.int64)
    hi_b = np.empty(npr, np.int64)
    for j in range(npr):
        if j < nc:
            cn, ce, br = cyl[j, 0], cyl[j, 1], cyl[j, 2]
        elif j < nc + ns:
            cn, ce, br = sph[j - nc, 0], sph[j - nc, 1], sph[j - nc, 3]
        else:
            q = j - nc - ns
            cn, ce, br = box[q, 0], box[q, 1], math.hypot(box[q, 3], box[q, 4])
        vn, ve = cn - o[0], ce - o[1]
        dist = math.hypot(vn, ve)
        if dist <= br * 1.000001 + 1e-9:
            lo_b[j], hi_b[j] = 0, NBK - 1  # inside: every bucket
        else:
            bear = math.atan2(ve, vn) + math.pi
            half = math.asin(br / dist)
            lo_b[j] = int(math.floor((bear - half) / wbk)) - 1
            hi_b[j] = int(math.floor((bear + half) / wbk)) + 1
            if hi_b[j] - lo_b[j] >= NBK:
                lo_b[j], hi_b[j] = 0, NBK - 1
    count = np.zeros(NBK + 1, np.int64)
    for j in range(npr):
        for k in range(lo_b[j], hi_b[j] + 1):
            count[(k % NBK) + 1] += 1
    for k in range(NBK):
        count[k + 1] += count[k]
    fill = count[:-1].copy()
    members = np.empty(count[NBK], np.int64)
    for j in range(npr):
        for k in range(lo_b[j], hi_b[j] + 1):
            kk = k % NBK
            members[fill[kk]] = j
            fill[kk] += 1
    for i in range(nr):
        dx, dy, dz = d[i, 0], d[i, 1], d[i, 2]
        a = dx * dx + dy * dy
        best = max_range
        if a > 1e-24:
            ang = az0[i] + dyaw if fan else math.atan2(dy, dx)
            kb = int(math.floor((ang + math.pi) / wbk)) % NBK
            m0, m1 = count[kb], count[kb + 1]
        else:  # a vertical ray: test everything
            kb = -1
            m0, m1 = 0, npr
        for mm in range(m0, m1):
            j = members[mm] if kb >= 0 else mm
            if j < nc:
                ox, oy = o[0] - cyl[j, 0], o[1] - cyl[j, 1]
                r = cyl[j, 2]
                b = ox * dx + oy * dy
                c = ox * ox + oy * oy - r * r
                if a > 1e-15:
                    disc = b * b - a * c
                    if disc >= 0:
                        sq = math.sqrt(disc)
                        ts = (-b - sq) / a
                        if ts > 0 and ts < best:
                            z = o[2] + ts * dz
                            if z >= cyl[j, 3] and z <= cyl[j, 4]:
                                best = ts
                                t_best[i] = ts
                                kind[i] = 0
                                prim[i] = j
                                cosb[i] = min(sq / r, 1.0)
                if dz != 0.0:
                    for zc in (cyl[j, 3], cyl[j, 4]):
                        tc = (zc - o[2]) / dz
                        if tc > 0 and tc < best:
                            xc, yc = ox + tc * dx, oy + tc * dy
                            if xc * xc + yc * yc <= r * r:
                                best = tc
                                t_best[i] = tc
                                kind[i] = 0
                                prim[i] = j
                                cosb[i] = min(abs(dz), 1.0)
            elif j < nc + ns:
                q = j - nc
                ox, oy, oz = o[0] - sph[q, 0], o[1] - sph[q, 1], o[2] - sph[q, 2]
                b = ox * dx + oy * dy + oz * dz
                c = ox * ox + oy * oy + oz * oz - sph[q, 3] ** 2
                disc = b * b - c
                if disc >= 0:
                    sq = math.sqrt(disc)
                    t = -b - sq
                    if t > 0 and t < best:
                        best = t
                        t_best[i] = t
                        kind[i] = 1
                        prim[i] = q
                        cosb[i] = min(sq / sph[q, 3], 1.0)
            else:
                q = j - nc - ns
                cy, sy = bc[q], bs[q]
                rn, re, rd = o[0] - box[q, 0], o[1] - box[q, 1], o[2] - box[q, 2]
                ol = (cy * rn + sy * re, -sy * rn + cy * re, rd)
                dl = (cy * dx + sy * dy, -sy * dx + cy * dy, dz)
                hl = (box[q, 3], box[q, 4], box[q, 5])
                tn, tf = -np.inf, np.inf
                ax = 0
                miss = False
                for k in range(3):
                    if dl[k] == 0.0:
                        if abs(ol[k]) > hl[k]:
                            miss = True
                            break
                        continue
                    t1 = (-hl[k] - ol[k]) / dl[k]
                    t2 = (hl[k] - ol[k]) / dl[k]
                    lo, hi = min(t1, t2), max(t1, t2)
                    if lo > tn:
                        tn = lo
                        ax = k
                    if hi < tf:
                        tf = hi
                if miss or tn > tf or tn <= 0 or tn >= best:
                    continue
                best = tn
                t_best[i] = tn
                kind[i] = 2
                prim[i] = q
                cosb[i] = min(abs(dl[ax]), 1.0)
    return t_best, kind, prim, cosb


@njit(cache=True)
def finish_hits(o, d, t, kind, prim, cosb, solid_of, optical_of, max_range):
    """Water surface (z = 0 stops rays from above) and per-hit solid index and remission.

    ``solid_of``/``optical_of`` (3, P): per kind and primitive. Returns t (NaN: none), solid,
    optical, cos, water.
    """
    nr = t.shape[0]
    solid = np.full(nr, -1, np.int64)
    optical = np.zeros(nr)
    water = np.zeros(nr, np.bool_)
    t_out = np.full(nr, np.nan)
    cos_out = np.zeros(nr)
    for i in range(nr):
        tw = np.inf
        if o[2] < 0 and d[i, 2] > 0:
            tw = -o[2] / d[i, 2]
        if tw < t[i]:
            water[i] = tw < max_range
            continue
        if kind[i] >= 0:
            t_out[i] = t[i]
            solid[i] = solid_of[kind[i], prim[i]]
            optical[i] = optical_of[kind[i], prim[i]]
            cos_out[i] = cosb[i]
    return t_out, solid, optical, cos_out, water
