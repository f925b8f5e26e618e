"""The paper's target detection, sensor-agnostic (Villa et al. 2020, Section 3.1).

- Algorithm 1 (`beam_peak`, batch form `sweep_peaks`): per sonar beam, drop the bins closer
  than the blanking distance (1.5 m, the AUV's own structure), take the maximum intensity and
  return its range when it exceeds the threshold (80 of 255), else NaN.
- Algorithm 2 (`localize_targets`): rotate the scan points from the sensor frame to NED with the
  vehicle pose (Eqs 15-18), group consecutive non-NaN points as one obstacle, take the midpoint
  of each group's first and last point as its origin (Eq 17) and merge origins that are closer
  than a distance (line 12).

Frames. ``points_xy`` are in the scan frame x forward, y LEFT (ROS REP-103, FLU), ``pose`` is
(north, east, psi) with psi the NED heading (from north, clockwise). Eqs 15-16 rotate with
R_z(psi) = [[cos, sin], [-sin, cos]] and Eqs 17-18 flip the second axis with R_x(pi), so
(PAPER_NOTES, "Eqs 15-18"):

    N = N_AV + x cos(psi) + y sin(psi)
    E = E_AV + x sin(psi) - y cos(psi)

Worked example: psi = 90 deg (heading east), a point 5 m dead ahead (x = 5, y = 0) lands 5 m
east of the vehicle. A sonar gives (bearing clockwise, range) in its head frame FRD: convert
with `sonar_points_flu` (through `frames.flu_to_frd`) before Algorithm 2.

This module imports nothing from sensors, vehicles, sim, drivers or stack.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import frames
from ..errors import InputError
from ..messages import Target

__all__ = ["beam_peak", "sweep_peaks", "sonar_points_flu", "scan_to_ned", "localize_targets",
           "group_points", "Groups"]


# ----------------------------------------------------------------------------------- Algorithm 1
def _check_beam_arrays(ranges_m: ArrayLike, intensities: ArrayLike) -> tuple[NDArray, NDArray]:
    try:
        r = np.asarray(ranges_m, dtype=float)
        i_raw = np.asarray(intensities)
        i = i_raw if i_raw.dtype == np.uint8 else np.asarray(i_raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"sonar beam: ranges and intensities must be numeric arrays ({exc})") from None
    if r.ndim == 0 or i.ndim == 0:
        raise InputError("sonar beam: ranges and intensities must be arrays, got a scalar")
    if r.shape[-1] != i.shape[-1] or (r.ndim == 2 and i.ndim == 2 and r.shape[0] != i.shape[0]):
        raise InputError(f"sonar beam: {r.shape} ranges but {i.shape} intensities (lengths must match)")
    if i.shape[-1] == 0:
        raise InputError("sonar beam: empty beam (no bins)")
    if not np.isfinite(r).all():
        raise InputError("sonar beam: ranges contain NaN or inf")
    if i.dtype != np.uint8:
        if not np.isfinite(i).all():
            raise InputError("sonar beam: intensities contain NaN or inf")
        if i.size and (i.min() < 0 or i.max() > 255):
            raise InputError(f"sonar beam: intensities must be within 0..255, got {i.min():g}..{i.max():g}")
    return r, i


def beam_peak(ranges_m: ArrayLike, intensities: ArrayLike, blanking_m: float = 1.5,
              threshold: float = 80) -> float:
    """Algorithm 1 on one beam: range [m] of the strongest bin beyond ``blanking_m``, if > ``threshold``.

    Returns NaN when no bin beyond the blanking distance exceeds the threshold (Algorithm 1,
    line 13: micron = [theta, NaN]). Ties: the nearest of the strongest bins.
    Raises `InputError` for mismatched lengths, an empty beam, NaN ranges, NaN or out-of-range
    (outside 0..255) intensities.
    """
    r, i = _check_beam_arrays(ranges_m, intensities)
    if r.ndim != 1 or i.ndim != 1:
        raise InputError(f"beam_peak takes one beam (1-D arrays), got {r.shape} and {i.shape}; use sweep_peaks")
    if i.dtype == np.uint8:  # the device's format: the kernel of `sweep_peaks` (same result, ties included)
        from ._fast import peaks_u8_kernel

        return float(peaks_u8_kernel(np.ascontiguousarray(i).reshape(1, -1), np.ascontiguousarray(r),
                                     float(blanking_m), float(threshold), math.inf)[0])
    keep = r >= blanking_m  # Algorithm 1, lines 2-7: remove bins with d < 1.5 m
    if not keep.any():
        return math.nan
    vals = np.where(keep, i, -1.0) if i.dtype != np.uint8 else np.where(keep, i.astype(np.int16), -1)
    k = int(np.argmax(vals))  # line 8
    return float(r[k]) if vals[k] > threshold else math.nan  # lines 10-13


def sweep_peaks(ranges_m: ArrayLike, intensities: ArrayLike, blanking_m: float = 1.5,
                threshold: float = 80, max_range_m: float = math.inf) -> NDArray[np.float64]:
    """Algorithm 1 on a sweep at once: intensities (B, n) (uint8 or float), ranges (n,) or (B, n).

    Returns (B,) peak ranges [m], NaN where a beam has no detection. Bins beyond
    ``max_range_m`` are ignored like the blanked ones. Same checks as `beam_peak`.
    """
    r, i = _check_beam_arrays(ranges_m, intensities)
    if i.ndim != 2 or r.ndim not in (1, 2):
        raise InputError(f"sweep_peaks takes intensities (beams, bins), got {i.shape}")
    if i.dtype == np.uint8 and r.ndim == 1:
        from ._fast import peaks_u8_kernel

        return peaks_u8_kernel(np.ascontiguousarray(i), np.ascontiguousarray(r), float(blanking_m), float(threshold),
                               float(max_range_m))
    keep = (r >= blanking_m) & (r <= max_range_m)
    if i.dtype == np.uint8:
        vals = i.astype(np.int16)
        vals[np.broadcast_to(~keep, vals.shape)] = -1
    else:
        vals = np.where(keep, i, -1.0)
    k = np.argmax(vals, axis=1)
    peak = np.take_along_axis(vals, k[:, None], 1)[:, 0]
    rk = r[k] if r.ndim == 1 else np.take_along_axis(r, k[:, None], 1)[:, 0]
    return np.where(peak > threshold, rk, np.nan).astype(float)


# ----------------------------------------------------------------------------------- frames
def sonar_points_flu(bearings: ArrayLike, ranges_m: ArrayLike, mount_xy_frd: tuple[float, float] = (0.0, 0.0),
                     mount_yaw: float = 0.0) -> NDArray[np.float64]:
    """Sonar polar points -> Algorithm 2's scan frame (x forward, y LEFT), shape (n, 2).

    The Micron head gives a bearing clockwise from its forward axis (head frame FRD); the point
    (rho cos(theta + mount_yaw), rho sin(...)) + lever arm is in the vehicle's FRD frame and goes
    to FLU through `frames.flu_to_frd` (its own inverse). NaN ranges stay NaN rows.
    Worked example: bearing +90 deg (starboard), range 3 m -> (0, -3) in FLU.
    """
    b = np.asarray(bearings, dtype=float).reshape(-1)
    rho = np.asarray(ranges_m, dtype=float).reshape(-1)
    if b.shape != rho.shape:
        raise InputError(f"sonar points: {b.size} bearings but {rho.size} ranges")
    a = b + mount_yaw
    frd = np.stack([mount_xy_frd[0] + rho * np.cos(a), mount_xy_frd[1] + rho * np.sin(a)], -1)
    return frames.flu_to_frd(frd)


def scan_to_ned(points_xy: NDArray, pose: NDArray) -> NDArray[np.float64]:
    """Eqs 15-18: scan frame (x fwd, y left) -> NED with pose (north, east, psi); pose (3,) or (n, 3).

    Eq 15-16: [x_obs, y_obs] = R_z(psi) [x, y] with R_z = [[c, s], [-s, c]] (BODY -> ENU as the
    paper writes it); Eq 17-18: NED = pose + R_x(pi) [x_obs, y_obs] (flip the second axis).
    """
    x, y = points_xy[:, 0], points_xy[:, 1]
    if pose.ndim == 1:
        n0, e0, psi = pose[0], pose[1], pose[2]
    else:
        n0, e0, psi = pose[:, 0], pose[:, 1], pose[:, 2]
    c, s = np.cos(psi), np.sin(psi)
    x_obs = c * x + s * y  # Eq 15-16
    y_obs = -s * x + c * y
    return np.stack([n0 + x_obs, e0 - y_obs], -1)  # Eq 17-18, R_x(pi) = diag(1, -1)


# ----------------------------------------------------------------------------------- Algorithm 2
class Groups:
    """Groups of consecutive valid scan points in NED (Algorithm 2, line 3), before merging.

    ``ned`` (m, 2) the valid points in scan order, ``start``/``end`` (g,) inclusive indices into
    ``ned`` of each group's first and last point.
    """

    __slots__ = ("ned", "start", "end")

    def __init__(self, ned: NDArray, start: NDArray, end: NDArray) -> None:
        self.ned, self.start, self.end = ned, start, end

    def __len__(self) -> int:
        return int(self.start.size)

    @property
    def origins(self) -> NDArray[np.float64]:
        """Eq 17: midpoint of each group's first and last point, (g, 2) NED."""
        return 0.5 * (self.ned[self.start] + self.ned[self.end])

    @property
    def counts(self) -> NDArray[np.int64]:
        return self.end - self.start + 1

    def bbox(self) -> tuple[NDArray, NDArray]:
        """Per group (min, max) of the points' (north, east), each (g, 2)."""
        if len(self) == 0:
            return np.zeros((0, 2)), np.zeros((0, 2))
        return (np.minimum.reduceat(self.ned, self.start, axis=0),
                np.maximum.reduceat(self.ned, self.start, axis=0))


def _check_points_pose(points_xy: ArrayLike, pose: ArrayLike) -> tuple[NDArray, NDArray]:
    try:
        p = np.asarray(points_xy, dtype=float)
        q = np.asarray(pose, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"localize_targets: points and pose must be numeric ({exc})") from None
    if p.ndim == 1 and p.size == 0:
        p = p.reshape(0, 2)
    if p.ndim != 2 or p.shape[1] != 2:
        raise InputError(f"localize_targets: points_xy must have shape (n, 2), got {p.shape}")
    if np.isinf(p).any():
        raise InputError("localize_targets: points_xy contains inf (use NaN rows for no hit)")
    if not (q.shape == (3,) or q.shape == (p.shape[0], 3)):
        raise InputError(f"localize_targets: pose must be (north, east, yaw) (3,) or one per point ({p.shape[0]}, 3), "
                         f"got {q.shape}")
    if not np.isfinite(q).all():
        raise InputError("localize_targets: pose contains NaN or inf")
    return p, q


def group_points(points_xy: ArrayLike, pose: ArrayLike, gap_tolerance: int = 0,
                 split_distance_m: float = math.inf, split_angle: float = 0.0,
                 sensor_xy: tuple[float, float] = (0.0, 0.0)) -> Groups:
    """Algorithm 2, lines 2-6: points to NED (Eqs 15-18) and groups of consecutive valid points.

    A row is valid when both coordinates are finite. Up to ``gap_tolerance`` NaN rows inside a
    group are tolerated (paper: 0). Beyond the paper, a group also ends where two consecutive
    points are more than ``split_distance_m`` apart (inf: off). With ``split_angle`` lambda > 0
    [rad] the threshold adapts to the range (adaptive breakpoint detector, Borges & Aldon 2004):
    d_max = r_prev sin(dphi) / sin(lambda - dphi) + split_distance_m, with r_prev the previous
    point's range and dphi the angle between the two points, both seen from the vehicle; a
    step of dphi >= lambda always splits. Range and angle are taken from ``sensor_xy``, the
    sensor's position in the scan frame (its lever arm; x fwd, y left).
    """
    p, q = _check_points_pose(points_xy, pose)
    valid = ~np.isnan(p).any(axis=1)
    idx = np.flatnonzero(valid)
    if idx.size == 0:
        return Groups(np.zeros((0, 2)), np.zeros(0, np.int64), np.zeros(0, np.int64))
    ned = scan_to_ned(p[idx], q if q.ndim == 1 else q[idx])
    brk = np.diff(idx) > gap_tolerance + 1
    if math.isfinite(split_distance_m):
        step = np.hypot(*np.diff(ned, axis=0).T)
        brk |= step > _split_threshold(p[idx] - np.asarray(sensor_xy, float), split_distance_m, split_angle)
    start = np.concatenate([[0], np.flatnonzero(brk) + 1])
    end = np.concatenate([start[1:] - 1, [idx.size - 1]])
    return Groups(ned, start, end)


def _split_threshold(flu: NDArray, split_distance_m: float, split_angle: float) -> NDArray | float:
    if split_angle <= 0 or flu.shape[0] < 2:
        return split_distance_m
    a, b = flu[:-1], flu[1:]
    dphi = np.abs(np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]))
    r_prev = np.hypot(a[:, 0], a[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        thr = r_prev * np.sin(dphi) / np.sin(split_angle - dphi) + split_distance_m
    return np.where(dphi < split_angle, thr, -1.0)


def _merge_labels(origins: NDArray, merge_distance_m: float) -> NDArray[np.int64]:
    """Connected components of the graph 'origins closer than merge_distance_m' (single linkage)."""
    g = origins.shape[0]
    labels = np.arange(g)
    if g < 2:
        return labels
    d2 = (origins[:, None, 0] - origins[None, :, 0]) ** 2 + (origins[:, None, 1] - origins[None, :, 1]) ** 2
    i, j = np.nonzero(d2 < merge_distance_m * merge_distance_m)
    up = i < j
    i, j = i[up], j[up]
    if i.size == 0:
        return labels
    # connected components by min-label propagation over the edge list with pointer jumping
    while True:
        m = np.minimum(labels[i], labels[j])
        new = labels.copy()
        np.minimum.at(new, i, m)
        np.minimum.at(new, j, m)
        new = new[new]
        if np.array_equal(new, labels):
            break
        labels = new
    _, lab = np.unique(labels, return_inverse=True)
    return lab.astype(np.int64)


def localize_targets(points_xy: ArrayLike, pose: ArrayLike, merge_distance_m: float, *,
                     gap_tolerance: int = 0, split_distance_m: float = math.inf, min_points: int = 1,
                     split_angle: float = 0.0, sensor_xy: tuple[float, float] = (0.0, 0.0),
                     stamp: float = 0.0, frame_id: str = "ned", fast: bool = True) -> list[Target]:
    """Algorithm 2: target origins in NED from one scan.

    ``points_xy`` (n, 2) in scan order, x forward, y LEFT, NaN rows where a beam has no hit;
    ``pose`` (north, east, yaw) with yaw the NED heading [rad], or one pose per point (n, 3)
    when the vehicle moved during the sweep (each beam with the pose at its ping time).
    Each group's origin is the midpoint of its first and last point (Eq 17); origins closer than
    ``merge_distance_m`` are one target (line 12), at the hit-weighted mean of the origins.
    ``Target.extent_m`` is the largest distance of a group point from the target, ``hits`` the
    number of points. Groups with fewer than ``min_points`` points are dropped (beyond the paper);
    ``split_distance_m``/``split_angle``: see `group_points`.
    ``fast`` runs the numba kernel (`_fast.localize_kernel`), else the numpy reference path.
    """
    if not fast:
        return _localize_numpy(points_xy, pose, merge_distance_m, gap_tolerance=gap_tolerance,
                               split_distance_m=split_distance_m, min_points=min_points, split_angle=split_angle,
                               sensor_xy=sensor_xy, stamp=stamp, frame_id=frame_id)
    if not (isinstance(merge_distance_m, (int, float)) and merge_distance_m > 0):
        raise InputError(f"localize_targets: merge_distance_m must be > 0, got {merge_distance_m!r}")
    p, q = _check_points_pose(points_xy, pose)
    return _localize_fast(p, q, merge_distance_m, gap_tolerance, split_distance_m, min_points, split_angle,
                          sensor_xy, stamp, frame_id)


def _localize_fast(p: NDArray, q: NDArray, merge_distance_m: float, gap_tolerance: int, split_distance_m: float,
                   min_points: int, split_angle: float, sensor_xy: tuple[float, float], stamp: float,
                   frame_id: str) -> list[Target]:
    """The numba path of `localize_targets` on validated arrays (p (n, 2) float, q (3,) or (n, 3))."""
    from ._fast import localize_kernel

    out = localize_kernel(np.ascontiguousarray(p), np.ascontiguousarray(q.reshape(-1, 3)), q.ndim == 2,
                          float(merge_distance_m), int(gap_tolerance), float(split_distance_m), int(min_points),
                          float(split_angle), float(sensor_xy[0]), float(sensor_xy[1]))
    st = float(stamp)
    return [Target(stamp=st, frame_id=frame_id, north=float(r[0]), east=float(r[1]), extent_m=float(r[2]),
                   hits=int(r[3]), confirmations=1) for r in out.tolist()]


def _localize_numpy(points_xy: ArrayLike, pose: ArrayLike, merge_distance_m: float, *,
                    gap_tolerance: int = 0, split_distance_m: float = math.inf, min_points: int = 1,
                    split_angle: float = 0.0, sensor_xy: tuple[float, float] = (0.0, 0.0),
                    stamp: float = 0.0, frame_id: str = "ned") -> list[Target]:
    """The numpy path of `localize_targets` (reference for the numba kernel)."""
    if not (isinstance(merge_distance_m, (int, float)) and merge_distance_m > 0):
        raise InputError(f"localize_targets: merge_distance_m must be > 0, got {merge_distance_m!r}")
    grp = group_points(points_xy, pose, gap_tolerance, split_distance_m, split_angle, sensor_xy)
    if len(grp) == 0:
        return []
    origins = grp.origins
    counts = grp.counts
    keep = counts >= min_points
    if not keep.any():
        return []
    origins, counts = origins[keep], counts[keep]
    labels = _merge_labels(origins, merge_distance_m)
    n_t = int(labels.max()) + 1
    w = counts.astype(float)
    wsum = np.bincount(labels, w, n_t)
    on = np.bincount(labels, w * origins[:, 0], n_t) / wsum
    oe = np.bincount(labels, w * origins[:, 1], n_t) / wsum
    # extent: farthest point of the merged groups from the target origin
    gid = np.repeat(np.arange(len(grp)), grp.counts)  # group of every valid point
    kept_idx = np.cumsum(keep) - 1  # index among the kept groups
    keep_pt = keep[gid]
    pts = grp.ned[keep_pt]
    member = labels[kept_idx[gid[keep_pt]]]
    dist = np.hypot(pts[:, 0] - on[member], pts[:, 1] - oe[member])
    ext = np.zeros(n_t)
    np.maximum.at(ext, member, dist)
    hits = np.bincount(labels, counts, n_t).astype(int)
    return [Target(stamp=float(stamp), frame_id=frame_id, north=float(on[k]), east=float(oe[k]),
                   extent_m=float(ext[k]), hits=int(hits[k]), confirmations=1) for k in range(n_t)]
