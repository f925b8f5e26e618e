"""Figures of one mission run (matplotlib, Agg), analogues of the paper's Figs 7, 8, 15-19 plus a map.

`mission_figures(result, out_dir) -> {name: filename}` writes PNGs from a `sim.runner.MissionResult`:

- ``map.png``: both true tracks, the AUV's estimated track, the coverage path, the USV's planned
  and avoidance paths, sonar detections, LiDAR obstacles (and their safety boxes), the true and
  the estimated target, the stand-off point.
- ``fig07_sonar.png``: the confirming sonar sweep: (a) raw intensities as a fan, (b) Algorithm 1
  peaks in the head frame, (c) the points and the target origin in NED relative to the AUV,
  (d) absolute NED (paper Fig 7 a-d).
- ``fig08_lidar.png``: one LiDAR frame: (a) 3-D points by layer, (b) 2-D, (c) the detection area
  in the body frame, (d) obstacles in NED (paper Fig 8 a-d).
- ``fig15_auv_track.png``, ``fig16_auv_heading_depth.png``, ``fig17_usv_track.png``,
  ``fig18_usv_heading.png``, ``fig19_usv_cte.png``: as the paper's Figs 15-19.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["mission_figures"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _ne(ax, n, e, *a, **k):
    """Plot north up, east right (x = east, y = north)."""
    return ax.plot(e, n, *a, **k)


def _box(ax, o, **k):
    from matplotlib.patches import Rectangle

    ax.add_patch(Rectangle((o.east - o.half_east_m, o.north - o.half_north_m), 2 * o.half_east_m, 2 * o.half_north_m,
                           **k))


def _map(plt, res, path):
    s, ev, S = res.series, res.events, res.summary
    fig, ax = plt.subplots(figsize=(8, 8))
    cov = ev["coverage"]
    _ne(ax, cov[:, 0], cov[:, 1], "k--o", ms=3, lw=0.8, label="/path_coverage")
    _ne(ax, s["auv_n"], s["auv_e"], "C0", lw=1.2, label="AUV (truth)")
    _ne(ax, s["auv_est_n"], s["auv_est_e"], "C0:", lw=0.8, label="AUV (estimate, USBL + filter)")
    _ne(ax, s["usv_n"], s["usv_e"], "C3", lw=1.5, label="USV (truth)")
    if ev.get("usv_path") is not None:
        p = ev["usv_path"]
        _ne(ax, p[:, 0], p[:, 1], "C3--s", ms=3, lw=0.8, label="USV path (10 m spacing)")
    for i, p in enumerate(ev.get("active_paths") or []):
        if len(p) and i == len(ev["active_paths"]) - 1:
            _ne(ax, p[:, 0], p[:, 1], "C1-.", lw=0.8, label="USV path after avoidance")
    d = ev.get("detections")
    if d is not None and len(d):
        _ne(ax, d[:, 1], d[:, 2], "x", color="C2", ms=5, label="sonar detections (per sweep)")
    for i, o in enumerate(ev.get("obstacles_seen") or []):
        _box(ax, o, fill=False, ec="C1", lw=0.8, label="LiDAR obstacles" if i == 0 else None)
    for i, o in enumerate(ev.get("true_obstacles") or []):
        _box(ax, o, fill=True, fc="0.6", ec="k", lw=0.5, alpha=0.6, label="obstacles (truth)" if i == 0 else None)
    for i, t in enumerate(ev.get("true_targets") or []):
        _ne(ax, [t[0]], [t[1]], "k*", ms=14, label="target (truth)" if i == 0 else None)
    if S.get("target_estimated_ned"):
        te = S["target_estimated_ned"]
        _ne(ax, [te[0]], [te[1]], "*", color="C2", ms=12, mec="k", label="/target (estimate)")
    if S.get("usv_standoff_ned"):
        so = S["usv_standoff_ned"]
        _ne(ax, [so[0]], [so[1]], "o", mfc="none", mec="C3", ms=12, label="stand-off (DP)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{S['scenario']} seed {S['seed']}: {S['outcome']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig15(plt, res, path):
    s, ev = res.series, res.events
    fig, ax = plt.subplots(figsize=(6, 6))
    cov = ev["coverage"]
    _ne(ax, cov[:, 0], cov[:, 1], "k--o", ms=4, label="waypoints")
    m = s["auv_state"] == 1
    _ne(ax, np.where(m, s["auv_est_n"], np.nan), np.where(m, s["auv_est_e"], np.nan), "C0", label="AUV (estimate)")
    _ne(ax, np.where(m, s["auv_n"], np.nan), np.where(m, s["auv_e"], np.nan), "C0:", label="AUV (truth)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("AUV path following (cf. paper Fig 15)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig16(plt, res, path):
    s = res.series
    fig, (a, b) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    a.plot(s["t"], np.degrees(s["auv_psi_cmd"]), "C1", label="LOS heading command")
    a.plot(s["t"], np.degrees(s["auv_psi"]), "C0", label="AUV heading")
    a.set_ylabel("heading [deg]")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    a.set_title("AUV heading and depth (cf. paper Fig 16)")
    b.plot(s["t"], s["auv_d"], "C0", label="depth")
    b.axhline(res.events.get("auv_depth_cmd", 1.5), color="C1", ls="--", label="depth command")
    b.invert_yaxis()
    b.set_ylabel("depth [m]")
    b.set_xlabel("time [s]")
    b.legend(fontsize=8)
    b.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig17(plt, res, path):
    s, ev = res.series, res.events
    fig, ax = plt.subplots(figsize=(6, 6))
    p = ev.get("usv_path")
    if p is not None:
        _ne(ax, p[:, 0], p[:, 1], "k--s", ms=4, label="waypoints (last = /target stand-off)")
    _ne(ax, s["usv_n"], s["usv_e"], "C3", label="USV")
    for i, o in enumerate(ev.get("true_obstacles") or []):
        _box(ax, o, fill=True, fc="0.6", ec="k", alpha=0.6, label="obstacles" if i == 0 else None)
    for t in ev.get("true_targets") or []:
        _ne(ax, [t[0]], [t[1]], "k*", ms=12)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("USV path following (cf. paper Fig 17)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig18(plt, res, path):
    s = res.series
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.plot(s["t"], np.degrees(s["usv_psi_cmd"]), "C1", label="LOS heading command")
    ax.plot(s["t"], np.degrees(s["usv_psi"]), "C3", label="USV heading")
    dp = s["usv_state"] == 2
    if dp.any():
        ax.axvspan(s["t"][dp][0], s["t"][-1], color="0.9", label="DP at the stand-off")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("heading [deg]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("USV heading (cf. paper Fig 18)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig19(plt, res, path):
    s = res.series
    fig, ax = plt.subplots(figsize=(7, 3.5))
    m = s["usv_state"] == 1
    ax.plot(s["t"], np.where(m, s["usv_cte"], np.nan), "C3", label="USV e(t) (Eq 22)")
    m2 = s["auv_state"] == 1
    ax.plot(s["t"], np.where(m2, s["auv_cte"], np.nan), "C0", alpha=0.6, label="AUV e(t)")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("cross-track error [m]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("LOS cross-track error (cf. paper Fig 19)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fig07(plt, res, path) -> bool:
    snap = res.events.get("sonar_snapshot")
    if not snap:
        return False
    sweep, beams = snap["sweep"], snap["beams"]
    fig, axs = plt.subplots(2, 2, figsize=(9, 8))
    a, b, c, d = axs.ravel()
    if beams:
        br = np.array([x[0] for x in beams])
        rr = np.asarray(beams[0][1])
        I = np.array([x[2] for x in beams], dtype=float)
        X = rr[None, :] * np.sin(br[:, None])
        Y = rr[None, :] * np.cos(br[:, None])
        a.scatter(X.ravel(), Y.ravel(), c=I.ravel(), s=1, cmap="viridis", vmin=0, vmax=255)
    a.set_title("(a) sonar scan (head frame)")
    a.set_xlabel("starboard [m]")
    a.set_ylabel("forward [m]")
    a.set_aspect("equal")
    ok = np.isfinite(sweep.peaks)
    b.plot(sweep.peaks[ok] * np.sin(sweep.bearings[ok]), sweep.peaks[ok] * np.cos(sweep.bearings[ok]), "C2.")
    b.set_title("(b) Algorithm 1 peaks")
    b.set_xlabel("starboard [m]")
    b.set_ylabel("forward [m]")
    b.set_aspect("equal")
    p0 = sweep.poses[-1]
    pts = []
    for (x, y), pose in zip(sweep.points_flu, sweep.poses):
        if np.isfinite(x):
            n = pose[0] + x * math.cos(pose[2]) + y * math.sin(pose[2])  # Eq 15-18 (scan frame y LEFT)
            e = pose[1] + x * math.sin(pose[2]) - y * math.cos(pose[2])
            pts.append((n, e))
    pts = np.asarray(pts).reshape(-1, 2)
    c.plot(pts[:, 1] - p0[1], pts[:, 0] - p0[0], "C2.", ms=3)
    for tg in sweep.raw:
        c.plot(tg.east - p0[1], tg.north - p0[0], "r+", ms=12)
    c.plot(0, 0, "C0^")
    c.set_title("(c) NED relative to the AUV, target origins")
    c.set_xlabel("East [m]")
    c.set_ylabel("North [m]")
    c.set_aspect("equal", adjustable="datalim")
    d.plot(pts[:, 1], pts[:, 0], "C2.", ms=3)
    for tg in sweep.targets:
        d.plot(tg.east, tg.north, "r*", ms=12)
    for t in res.events.get("true_targets") or []:
        d.plot(t[1], t[0], "k*", ms=8)
    d.set_title("(d) absolute NED (red: confirmed, black: truth)")
    d.set_xlabel("East [m]")
    d.set_ylabel("North [m]")
    d.set_aspect("equal", adjustable="datalim")
    for x in axs.ravel():
        x.grid(alpha=0.3)
    fig.suptitle("Sonar target detection (cf. paper Fig 7)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def _fig08(plt, res, path) -> bool:
    snap = res.events.get("lidar_snapshot")
    if not snap:
        return False
    from ..perception.lidar import lidar_points_2d, scan_points_3d

    frame = snap
    fig = plt.figure(figsize=(10, 8))
    a = fig.add_subplot(2, 2, 1, projection="3d")
    b, c, d = (fig.add_subplot(2, 2, k) for k in (2, 3, 4))
    for scan in frame.scans:
        p = scan_points_3d(scan)
        a.scatter(p[:, 0], p[:, 1], p[:, 2], s=1)
        q = lidar_points_2d(scan)
        b.plot(q[:, 1], q[:, 0], ".", ms=1)
    a.set_title("(a) 3-D points (FLU)")
    b.set_title("(b) 2-D (z dropped)")
    b.set_xlabel("left [m]")
    b.set_ylabel("forward [m]")
    b.invert_xaxis()
    th = np.linspace(-math.radians(137.5), math.radians(137.5), 100)
    c.fill(np.concatenate([[0], 64 * np.sin(th), [0]]), np.concatenate([[0], 64 * np.cos(th), [0]]), alpha=0.1)
    for scan in frame.scans:
        q = lidar_points_2d(scan)
        c.plot(q[:, 1], q[:, 0], "k.", ms=1)
    c.invert_xaxis()
    c.set_title("(c) detection area (275 deg, 64 m)")
    for o in frame.obstacles.obstacles:
        _box(d, o, fill=False, ec="C1")
        d.plot(o.east, o.north, "r+")
    pose = frame.poses[-1]
    d.plot(pose[1], pose[0], "C3^")
    d.set_title("(d) obstacles in NED")
    d.set_xlabel("East [m]")
    d.set_ylabel("North [m]")
    d.set_aspect("equal", adjustable="datalim")
    fig.suptitle("LiDAR detection (cf. paper Fig 8)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return True


def mission_figures(res, out_dir) -> dict[str, str]:
    """Write the figures into out_dir; returns {name: file name}."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    for name, fn in (("map", _map), ("fig15_auv_track", _fig15), ("fig16_auv_heading_depth", _fig16),
                     ("fig17_usv_track", _fig17), ("fig18_usv_heading", _fig18), ("fig19_usv_cte", _fig19),
                     ("fig07_sonar", _fig07), ("fig08_lidar", _fig08)):
        f = f"{name}.png"
        if fn(plt, res, out / f) is not False:
            files[name] = f
    return files
