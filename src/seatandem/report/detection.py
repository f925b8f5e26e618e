"""Figures of the target detection: analogues of the paper's Fig 7 (sonar) and Fig 8 (LiDAR).

Inputs are plain arrays and dicts (no simulator objects), so the figures can be drawn from a
log as well as from a simulation. Matplotlib with the Agg backend; every function writes one
PNG and returns its path.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["fig7_sonar", "fig8_lidar"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _truth(ax, truth: list[dict], rel: tuple[float, float] = (0.0, 0.0)) -> None:
    for k, t in enumerate(truth):
        e, n = t["east"] - rel[1], t["north"] - rel[0]
        if t.get("corners") is not None:
            c = np.asarray(t["corners"])
            ax.fill(c[:, 1] - rel[1], c[:, 0] - rel[0], fc="none", ec="k", ls="--", lw=1,
                    label="truth" if k == 0 else None)
        else:
            ax.plot(e, n, "k+", ms=12, mew=2, label="truth" if k == 0 else None)


def fig7_sonar(path: str | Path, bearings: np.ndarray, ranges_m: np.ndarray, intensities: np.ndarray,
               peaks: np.ndarray, points_ned: np.ndarray, poses: np.ndarray, raw_targets: list[dict],
               targets: list[dict], truth: list[dict], track: np.ndarray, blanking_m: float = 1.5,
               threshold: float = 80.0) -> Path:
    """Fig 7 analogue for one sweep: (a) raw scan, (b) Algorithm 1, (c) relative NED with the
    Eq 17 origins, (d) absolute NED with the confirmed targets and the vehicle track.

    ``bearings`` (B,) [rad, head FRD], ``ranges_m`` (n,), ``intensities`` (B, n), ``peaks`` (B,)
    Algorithm 1 ranges (NaN: none), ``points_ned`` (B, 2), ``poses`` (B, 3) (north, east, yaw),
    targets as dicts with north/east, truth as dicts with north/east (and corners for boxes).
    """
    plt = _plt()
    fig, axs = plt.subplots(2, 2, figsize=(11, 10))
    B = np.asarray(bearings)
    R = np.asarray(ranges_m)
    bb, rr = np.meshgrid(B, R, indexing="ij")
    ax = axs[0, 0]
    sc = ax.scatter(rr * np.sin(bb), rr * np.cos(bb), c=np.asarray(intensities, float), s=2, cmap="viridis",
                    vmin=0, vmax=255)
    fig.colorbar(sc, ax=ax, label="intensity (0-255)")
    ax.set_title("(a) scan data (BODY: x forward, y starboard)")
    ax.set_xlabel("y starboard [m]")
    ax.set_ylabel("x forward [m]")
    ax.set_aspect("equal")
    ax = axs[0, 1]
    ok = np.isfinite(peaks)
    th = np.linspace(B.min(), B.max(), 50)
    ax.plot(blanking_m * np.sin(th), blanking_m * np.cos(th), "r--", lw=1, label=f"blanking {blanking_m} m")
    ax.plot(R.max() * np.sin(th), R.max() * np.cos(th), "k:", lw=1)
    ax.plot(peaks[ok] * np.sin(B[ok]), peaks[ok] * np.cos(B[ok]), "o", ms=4, label=f"max intensity > {threshold:g}")
    ax.set_title("(b) Algorithm 1 (BODY)")
    ax.set_xlabel("y starboard [m]")
    ax.set_ylabel("x forward [m]")
    ax.set_aspect("equal")
    ax.legend(loc="lower right", fontsize=8)
    P = np.asarray(points_ned)
    poses = np.asarray(poses)
    ref = (float(poses[-1, 0]), float(poses[-1, 1])) if poses.size else (0.0, 0.0)
    ax = axs[1, 0]
    okp = np.isfinite(P).all(axis=1) if P.size else np.zeros(0, bool)
    ax.plot(P[okp, 1] - ref[1], P[okp, 0] - ref[0], ".", ms=4, label="points")
    for k, t in enumerate(raw_targets):
        ax.plot(t["east"] - ref[1], t["north"] - ref[0], "rx", ms=10, mew=2, label="origin (Eq 17)" if k == 0 else None)
    ax.plot(0, 0, "b^", ms=9, label="vehicle")
    if poses.size:  # the scanned sector at the end of the sweep
        fan = float(poses[-1, 2]) + np.concatenate([[B.min()], np.linspace(B.min(), B.max(), 50), [B.max()]])
        rad = np.concatenate([[0.0], np.full(50, R.max()), [0.0]])
        ax.plot(rad * np.sin(fan), rad * np.cos(fan), "k:", lw=1, label="sector")
    _truth(ax, truth, ref)
    ax.set_title("(c) relative NED, origin [0, 0] (Algorithm 2)")
    ax.set_xlabel("E [m]")
    ax.set_ylabel("N [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax = axs[1, 1]
    tr = np.asarray(track)
    if tr.size:
        ax.plot(tr[:, 1], tr[:, 0], "b-", lw=1, label="vehicle track")
    ax.plot(P[okp, 1], P[okp, 0], ".", ms=3, color="0.5")
    if poses.size:
        ax.plot(ref[1] + rad * np.sin(fan), ref[0] + rad * np.cos(fan), "k:", lw=1)
    for k, t in enumerate(targets):
        ax.plot(t["east"], t["north"], "ro", ms=9, mfc="none", mew=2, label="target (confirmed)" if k == 0 else None)
    _truth(ax, truth)
    ax.set_title("(d) absolute NED")
    ax.set_xlabel("E [m]")
    ax.set_ylabel("N [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fig8_lidar(path: str | Path, points_3d: list[np.ndarray], points_2d: np.ndarray, pose: tuple[float, float, float],
               targets: list[dict], obstacles: list[dict], truth: list[dict], aperture_deg: float = 275.0,
               range_max_m: float = 64.0, sensor_xy: tuple[float, float] = (0.0, 0.0)) -> Path:
    """Fig 8 analogue for one frame: (a) 3-D points per layer (sensor FLU), (b) 2-D points
    (z dropped), (c) detection area in BODY with the points, (d) absolute NED with the Eq 17
    origins, the obstacle boxes and the truth.

    ``points_3d``: one (n, 3) FLU array per layer; ``points_2d`` (m, 2) vehicle FLU;
    obstacles as dicts with north/east/half_north_m/half_east_m.
    """
    plt = _plt()
    fig = plt.figure(figsize=(11, 10))
    ax = fig.add_subplot(2, 2, 1, projection="3d")
    for k, p in enumerate(points_3d):
        ok = np.isfinite(p).all(axis=1)
        ax.scatter(p[ok, 0], p[ok, 1], p[ok, 2], s=2, label=f"layer {k}")
    ax.set_title("(a) scan data in 3-D (sensor FLU)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y left [m]")
    ax.set_zlabel("z up [m]")
    ax.legend(fontsize=7)
    P = np.asarray(points_2d)
    ok = np.isfinite(P).all(axis=1)
    ax = fig.add_subplot(2, 2, 2)
    ax.plot(-P[ok, 1], P[ok, 0], ".", ms=2)
    ax.set_title("(b) scan data in 2-D (z dropped)")
    ax.set_xlabel("-y (starboard) [m]")
    ax.set_ylabel("x forward [m]")
    ax.set_aspect("equal")
    ax = fig.add_subplot(2, 2, 3)
    half = math.radians(aperture_deg) / 2
    th = np.linspace(-half, half, 200)
    sx, sy = sensor_xy
    wedge_x = np.concatenate([[sx], sx + range_max_m * np.cos(th), [sx]])
    wedge_y = np.concatenate([[sy], sy + range_max_m * np.sin(th), [sy]])
    ax.fill(-wedge_y, wedge_x, fc="tab:green", alpha=0.15, ec="tab:green", label=f"{aperture_deg:g} deg, {range_max_m:g} m")
    ax.plot(-P[ok, 1], P[ok, 0], ".", ms=2, color="k")
    ax.plot(0, 0, "b^", ms=9)
    ax.set_title("(c) detection area in BODY")
    ax.set_xlabel("-y (starboard) [m]")
    ax.set_ylabel("x forward [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(2, 2, 4)
    n0, e0, psi = pose
    c, s = math.cos(psi), math.sin(psi)
    N = n0 + c * P[ok, 0] + s * P[ok, 1]  # Eqs 15-18
    E = e0 + s * P[ok, 0] - c * P[ok, 1]
    ax.plot(E, N, ".", ms=2, color="0.5")
    for k, o in enumerate(obstacles):
        ax.add_patch(plt.Rectangle((o["east"] - o["half_east_m"], o["north"] - o["half_north_m"]), 2 * o["half_east_m"],
                                   2 * o["half_north_m"], fc="none", ec="tab:orange", lw=1.5,
                                   label="obstacle box" if k == 0 else None))
    for k, t in enumerate(targets):
        ax.plot(t["east"], t["north"], "rx", ms=9, mew=2, label="origin (Eq 17)" if k == 0 else None)
    ax.plot(e0, n0, "b^", ms=9, label="USV")
    _truth(ax, truth)
    ax.set_title("(d) absolute NED (Algorithm 2)")
    ax.set_xlabel("E [m]")
    ax.set_ylabel("N [m]")
    ax.set_aspect("equal")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
