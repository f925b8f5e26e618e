"""LiDAR target detection and the obstacle list for the USV (paper Section 3.1, Fig 8).

The MRS1000 gives four layers (one `messages.LidarScan` telegram each) with up to three echoes
per beam. Per telegram we pick one echo per beam (``lidar_echo``: the last echo sees through
rain and fog, which give near first echoes), gate range and RSSI, turn (range, azimuth,
elevation) into 3-D points in the sensor frame FLU and drop z (Section 3.1: "translating the
received data to 2D by avoiding the z-axis"). The layers' 2-D points, each in scan order and
separated by NaN rows, go through Algorithm 2 (`localize_targets`), so the origins of one object
seen by several layers merge.

Beyond the paper: groups split where consecutive points jump more than an adaptive
breakpoint distance (``lidar_split_distance_m`` + a range-proportional term, angle
``lidar_split_angle_deg``; Borges & Aldon 2004) and need ``lidar_min_points`` points, so rain and
fog echoes in empty beams (random ranges from beam to beam) do not form targets; and `lidar_obstacles` returns a `messages.ObstacleList`
with axis-aligned NED extents for the obstacle avoidance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from .. import frames
from ..errors import InputError
from ..messages import LidarScan, Obstacle, ObstacleList, Target
from .config import DetectionConfig
from .confirmation import TargetConfirmer
from .detection import _localize_fast, _merge_labels, group_points
from .sonar import pose_tuple

__all__ = ["check_scan", "select_echo", "scan_points_3d", "lidar_points_2d", "stack_layers",
           "lidar_targets", "lidar_obstacles", "LidarDetector", "LidarFrame"]


def check_scan(scan: LidarScan) -> tuple[NDArray, NDArray]:
    """Validated (ranges (e, n), rssi (e, n)) of a telegram; `InputError` if malformed."""
    try:
        r = np.asarray(scan.ranges_m, dtype=float)
        q = np.asarray(scan.rssi, dtype=float)
        el, a0, da = float(scan.elevation), float(scan.angle_min), float(scan.angle_increment)
    except (TypeError, ValueError, AttributeError) as exc:
        raise InputError(f"lidar scan: malformed telegram ({exc})") from None
    if r.ndim == 1:
        r = r[None, :]
    if q.ndim == 1:
        q = q[None, :]
    if r.ndim != 2 or r.shape[1] == 0:
        raise InputError(f"lidar scan: ranges must be (echoes, points) with points > 0, got {r.shape}")
    if q.shape != r.shape:
        raise InputError(f"lidar scan: rssi shape {q.shape} differs from ranges shape {r.shape}")
    # NaN (no echo) passes (comparisons with NaN are False); negative ranges, -inf and +inf fail
    if (r < 0).any() or (r == math.inf).any():
        raise InputError("lidar scan: ranges must be >= 0 or NaN (no echo)")
    if not (math.isfinite(el) and math.isfinite(a0) and math.isfinite(da)):
        raise InputError("lidar scan: elevation and angles must be finite")
    return r, q


def select_echo(ranges: NDArray, rssi: NDArray, which: str = "last") -> tuple[NDArray, NDArray]:
    """One echo per beam: the first (nearest) or the last (farthest) non-NaN echo; (n,), (n,)."""
    valid = ~np.isnan(ranges)
    if which == "first":
        k = np.argmax(valid, axis=0)
    elif which == "last":
        k = ranges.shape[0] - 1 - np.argmax(valid[::-1], axis=0)
    else:
        raise InputError(f"echo must be 'first' or 'last', got {which!r}")
    r = np.take_along_axis(ranges, k[None, :], 0)[0]
    q = np.take_along_axis(rssi, k[None, :], 0)[0]
    return r, q


def _gated_range(scan: LidarScan, cfg: DetectionConfig) -> NDArray:
    r, q = check_scan(scan)
    rr, qq = select_echo(r, q, cfg.lidar_echo)
    bad = ~((rr >= cfg.lidar_min_range_m) & (rr <= cfg.lidar_max_range_m) & (qq >= cfg.lidar_rssi_min))
    return np.where(bad, np.nan, rr)


def scan_points_3d(scan: LidarScan, cfg: DetectionConfig | None = None) -> NDArray[np.float64]:
    """(n, 3) points in the sensor frame FLU (x fwd, y left, z up) [m], NaN rows without echo."""
    cfg = cfg or DetectionConfig()
    rr = _gated_range(scan, cfg)
    az = scan.angle_min + scan.angle_increment * np.arange(rr.size)
    ce, se = math.cos(scan.elevation), math.sin(scan.elevation)
    return np.stack([rr * ce * np.cos(az), rr * ce * np.sin(az), rr * se], -1)


def lidar_points_2d(scan: LidarScan, cfg: DetectionConfig | None = None,
                    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> NDArray[np.float64]:
    """Section 3.1: the 3-D points with z dropped, (n, 2) in scan order, x fwd, y LEFT.

    With ``mount`` = (x, y, yaw) of the sensor on the vehicle, given in the vehicle's FRD frame
    (y starboard, yaw clockwise) as the vehicles' parameters are, the points are moved into the
    vehicle's FLU frame: p = (x, -y) + R(-yaw) p_sensor (`frames.flu_to_frd` for the lever arm).
    """
    xy = scan_points_3d(scan, cfg)[:, :2]
    mx, my, myaw = mount
    if mx == 0.0 and my == 0.0 and myaw == 0.0:
        return xy
    arm = frames.flu_to_frd(np.array([mx, my]))
    c, s = math.cos(-myaw), math.sin(-myaw)
    return np.stack([arm[0] + c * xy[:, 0] - s * xy[:, 1], arm[1] + s * xy[:, 0] + c * xy[:, 1]], -1)


def _arm(mount: tuple[float, float, float]) -> tuple[float, float]:
    """The sensor's lever arm in the vehicle's FLU frame (x fwd, y left) from (x, y, yaw) FRD."""
    return (float(mount[0]), -float(mount[1]))


@lru_cache(maxsize=64)
def _mount_arm(mx: float, my: float) -> tuple[float, float]:
    """The lever arm (x, y) FRD of the mount in the vehicle's FLU frame (`frames.flu_to_frd`)."""
    arm = frames.flu_to_frd(np.array([mx, my]))
    return float(arm[0]), float(arm[1])


@lru_cache(maxsize=64)
def _trig(angle_min: float, inc: float, n: int, elevations: tuple) -> NDArray[np.float64]:
    """cos(el) cos(az) and cos(el) sin(az) per layer, (L, n, 2) (the z-dropping projection)."""
    az = angle_min + inc * np.arange(n)
    ce = np.cos(np.asarray(elevations))[:, None]
    return np.stack([ce * np.cos(az), ce * np.sin(az)], -1)


def stack_layers(scans: list[LidarScan], poses: list, cfg: DetectionConfig,
                 mount: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[NDArray, NDArray]:
    """All telegrams' 2-D points in one array, layers separated by NaN rows, and the poses.

    Returns ``(points (m, 2), pose)`` with pose (3,) when every telegram has the same pose,
    else one row per point. Vectorized over the telegrams when they share the azimuth grid.
    """
    if not scans:
        return np.zeros((0, 2)), np.zeros(3)
    if len(poses) != len(scans):
        raise InputError(f"lidar: {len(scans)} telegrams but {len(poses)} poses")
    p0 = pose_tuple(poses[0])
    pt = [p0 if p is poses[0] else pose_tuple(p) for p in poses]
    same_pose = all(p == p0 for p in pt)
    shp = np.shape(scans[0].ranges_m)
    n = shp[-1] if shp else 0
    a0, da = scans[0].angle_min, scans[0].angle_increment
    gap = cfg.gap_tolerance + 1
    uniform = all(np.shape(s.ranges_m) == shp and s.angle_min == a0 and s.angle_increment == da for s in scans)
    if not uniform:
        sep = np.full((gap, 2), np.nan)
        pts, ps = [], []
        for s, p in zip(scans, pt):
            xy = lidar_points_2d(s, cfg, mount)
            pts += [xy, sep]
            ps.append(np.broadcast_to(np.asarray(p), (xy.shape[0] + gap, 3)))
        return np.concatenate(pts), (np.asarray(pt[0]) if same_pose else np.concatenate(ps))
    try:
        R = np.stack([s.ranges_m for s in scans], -2).astype(float, copy=False).reshape(-1, len(scans), n)  # (e, L, n)
        elev = tuple(float(s.elevation) for s in scans)
        for s in scans:
            if np.shape(s.rssi) != shp:
                raise InputError(f"lidar scan: rssi shape {np.shape(s.rssi)} differs from ranges shape {shp}")
        if not all(math.isfinite(e) for e in elev):
            raise InputError("lidar scan: elevation must be finite")
    except (TypeError, ValueError, AttributeError) as exc:
        if isinstance(exc, InputError):
            raise
        raise InputError(f"lidar scan: malformed telegram ({exc})") from None
    if n == 0:
        raise InputError("lidar scan: no points")
    trig = _trig(float(a0), float(da), n, elev)
    if cfg.lidar_rssi_min > 0:  # numpy path with the RSSI gate
        rs = np.stack([np.asarray(s.rssi, dtype=float).reshape(-1, n) for s in scans], 1)
        if (R < 0).any() or np.isinf(R).any():
            raise InputError("lidar scan: ranges must be >= 0 or NaN (no echo)")
        rr = np.empty((len(scans), n))
        for i in range(len(scans)):
            r1, q1 = select_echo(R[:, i], rs[:, i], cfg.lidar_echo)
            ok = (r1 >= cfg.lidar_min_range_m) & (r1 <= cfg.lidar_max_range_m) & (q1 >= cfg.lidar_rssi_min)
            rr[i] = np.where(ok, r1, np.nan)
        out = np.full((len(scans), n + gap, 2), np.nan)
        out[:, :n, :] = rr[..., None] * trig
    else:
        from ._fast import project_kernel

        mx, my, myaw = mount
        moved = not (mx == 0.0 and my == 0.0 and myaw == 0.0)
        ax = ay = 0.0
        if moved:  # the mount transform inside the kernel (same arithmetic as the numpy path below)
            ax, ay = _mount_arm(float(mx), float(my))
        flat, bad = project_kernel(R, trig, float(cfg.lidar_min_range_m), float(cfg.lidar_max_range_m),
                                   cfg.lidar_echo == "last", gap, moved, ax, ay, math.cos(-myaw), math.sin(-myaw))
        if bad:
            raise InputError("lidar scan: ranges must be >= 0 or NaN (no echo)")
        pts = flat
        if same_pose:
            return pts, np.asarray(pt[0])
        return pts, np.repeat(np.asarray(pt), n + gap, axis=0)
    mx, my, myaw = mount
    if not (mx == 0.0 and my == 0.0 and myaw == 0.0):
        arm = frames.flu_to_frd(np.array([mx, my]))
        c, s_ = math.cos(-myaw), math.sin(-myaw)
        x, y = out[..., 0].copy(), out[..., 1].copy()
        out[..., 0] = arm[0] + c * x - s_ * y
        out[..., 1] = arm[1] + s_ * x + c * y
    pts = out.reshape(-1, 2)
    if same_pose:
        return pts, np.asarray(pt[0])
    return pts, np.repeat(np.asarray(pt), n + gap, axis=0)


def lidar_targets(scans: list[LidarScan], poses: list, cfg: DetectionConfig | None = None,
                  stamp: float | None = None, mount: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> list[Target]:
    """Algorithm 2 on one LiDAR frame (one or more telegrams, each with the pose at its time).

    ``mount``: the sensor's (x, y, yaw) on the vehicle in FRD (see `lidar_points_2d`).
    """
    cfg = cfg or DetectionConfig()
    pts, ps = stack_layers(scans, poses, cfg, mount)
    if pts.shape[0] == 0:
        return []
    st = float(stamp if stamp is not None else max(s.stamp for s in scans))
    return _targets_from_points(pts, ps, cfg, mount, st)


def _targets_from_points(pts: NDArray, ps: NDArray, cfg: DetectionConfig, mount: tuple[float, float, float],
                         st: float) -> list[Target]:
    # the points come from stack_layers (finite or NaN rows, validated poses): skip the re-check
    return _localize_fast(pts, ps, cfg.merge_distance_m, cfg.gap_tolerance, cfg.lidar_split_distance_m,
                          cfg.lidar_min_points, math.radians(cfg.lidar_split_angle_deg), _arm(mount), st, "ned")


def lidar_obstacles(scans: list[LidarScan], poses: list, cfg: DetectionConfig | None = None,
                    stamp: float | None = None, mount: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> ObstacleList:
    """The obstacle list for the avoidance: one axis-aligned NED box per merged group of points.

    Groups as in `lidar_targets`; groups whose Eq 17 origins are closer than the merge distance
    or whose boxes overlap are one obstacle; the box is the union of the groups' point boxes,
    grown by ``lidar_obstacle_margin_m``.
    """
    cfg = cfg or DetectionConfig()
    st = float(stamp if stamp is not None else (max(s.stamp for s in scans) if scans else 0.0))
    pts, ps = stack_layers(scans, poses, cfg, mount)
    return _obstacles_from_points(pts, ps, cfg, mount, st)


def _obstacles_from_points(pts: NDArray, ps: NDArray, cfg: DetectionConfig, mount: tuple[float, float, float],
                           st: float) -> ObstacleList:
    if pts.shape[0] == 0:
        return ObstacleList(st, "ned", [])
    from ._fast import obstacle_groups_kernel

    # `detection.group_points` + the point-count filter, in one kernel (the points come from
    # stack_layers: finite or NaN rows, validated poses)
    sx, sy = _arm(mount)
    org, lo, hi = obstacle_groups_kernel(np.ascontiguousarray(pts), np.ascontiguousarray(ps.reshape(-1, 3)),
                                         ps.ndim == 2, int(cfg.gap_tolerance), float(cfg.lidar_split_distance_m),
                                         float(math.radians(cfg.lidar_split_angle_deg)), sx, sy,
                                         int(cfg.lidar_min_points))
    if lo.shape[0] == 0:
        return ObstacleList(st, "ned", [])
    labels = _merge_labels(org, cfg.merge_distance_m)
    # also join overlapping boxes (a long pier seen in pieces)
    for _ in range(3):
        n_l = int(labels.max()) + 1
        blo = np.full((n_l, 2), np.inf)
        bhi = np.full((n_l, 2), -np.inf)
        np.minimum.at(blo, labels, lo)
        np.maximum.at(bhi, labels, hi)
        ov = (blo[:, None, 0] <= bhi[None, :, 0]) & (bhi[:, None, 0] >= blo[None, :, 0]) & \
             (blo[:, None, 1] <= bhi[None, :, 1]) & (bhi[:, None, 1] >= blo[None, :, 1])
        new = np.argmax(ov, axis=1)  # smallest overlapping label (itself at least)
        if np.array_equal(new, np.arange(n_l)):
            break
        _, labels = np.unique(new[labels], return_inverse=True)
    n_l = int(labels.max()) + 1
    blo = np.full((n_l, 2), np.inf)
    bhi = np.full((n_l, 2), -np.inf)
    np.minimum.at(blo, labels, lo)
    np.maximum.at(bhi, labels, hi)
    m = cfg.lidar_obstacle_margin_m
    obs = [Obstacle(st, "ned", float((blo[k, 0] + bhi[k, 0]) / 2), float((blo[k, 1] + bhi[k, 1]) / 2),
                    float((bhi[k, 0] - blo[k, 0]) / 2 + m), float((bhi[k, 1] - blo[k, 1]) / 2 + m), obstacle_id=k + 1)
           for k in range(n_l)]
    return ObstacleList(st, "ned", obs)


@dataclass
class LidarFrame:
    scans: list
    poses: list
    targets: list[Target]
    raw: list[Target]
    obstacles: ObstacleList

    @property
    def stamp(self) -> float:
        return self.obstacles.stamp


@dataclass
class LidarDetector:
    """Stream use: telegrams in; when all layers of a frame are in (a layer repeats), the frame's
    targets (confirmed over frames when enabled) and obstacle list. Bad telegrams are skipped and
    counted in ``skipped``."""

    cfg: DetectionConfig = field(default_factory=DetectionConfig)
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    skipped: int = 0
    last_error: str = ""

    def __post_init__(self) -> None:
        self.confirmer = TargetConfirmer.from_config(self.cfg)
        self._scans: list = []
        self._poses: list = []

    def add(self, scan: LidarScan, pose) -> LidarFrame | None:
        try:
            check_scan(scan)
            p = pose_tuple(pose)
        except (InputError, AttributeError) as exc:
            self.skipped += 1
            self.last_error = str(exc)
            return None
        done = None
        if any(s.layer == scan.layer for s in self._scans):
            done = self.flush()
        self._scans.append(scan)
        self._poses.append(p)
        return done

    def flush(self) -> LidarFrame | None:
        if not self._scans:
            return None
        scans, poses = self._scans, self._poses
        self._scans, self._poses = [], []
        cfg = self.cfg
        # one projection of the frame for both the targets and the obstacle list
        pts, ps = stack_layers(scans, poses, cfg, self.mount)
        st = float(max(s.stamp for s in scans))
        raw = _targets_from_points(pts, ps, cfg, self.mount, st) if pts.shape[0] else []
        tg = self.confirmer.update(raw, st) if cfg.confirm else raw
        return LidarFrame(scans, poses, tg, raw, _obstacles_from_points(pts, ps, cfg, self.mount, st))
