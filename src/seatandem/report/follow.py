"""Figures of a path-following run (`seatandem follow`), the analogues of the paper's Figs 15-19.

- ``trajectory.png``: the track over the waypoints (Fig 15 for the AUV, Fig 17 for the USV),
  east right, north up, with the circle/sphere of acceptance around each waypoint and the
  avoidance detour (if any) and obstacles.
- ``heading.png``: commanded (LOS, Eq 19) vs actual heading over time (Figs 16a, 18).
- ``depth.png``: commanded vs actual depth, AUV only (Fig 16b).
- ``cte.png``: the LOS cross-track error e(t) of Eq 22 (Fig 19).

Matplotlib with the Agg backend; inputs are a `sim.follow.FollowResult` (arrays only).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["write_follow_figures"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_follow_figures(result, out_dir: str | Path, acceptance_radius_m: float | None = None,
                         obstacles=None, active_path=None) -> list[Path]:
    """Write the figures of `result` into `out_dir`; returns the paths written."""
    plt = _plt()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    name = result.vehicle.upper()
    w = np.asarray(result.waypoints, dtype=float)
    t = np.asarray(result.t, dtype=float)

    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    ax.plot(w[:, 1], w[:, 0], "o--", color="tab:gray", ms=4, lw=1, label="waypoints")
    if acceptance_radius_m:
        for n, e in w[:, :2]:
            ax.add_patch(plt.Circle((e, n), acceptance_radius_m, fill=False, ls=":", color="tab:gray", lw=0.7))
    if active_path is not None and len(active_path) and not np.array_equal(np.asarray(active_path)[:, :2], w[:, :2]):
        a = np.asarray(active_path, dtype=float)
        ax.plot(a[:, 1], a[:, 0], ".-", color="tab:orange", lw=0.8, label="last avoidance plan")
    for ob in obstacles or []:
        ax.add_patch(plt.Rectangle((ob.east - ob.half_east_m, ob.north - ob.half_north_m), 2 * ob.half_east_m,
                                   2 * ob.half_north_m, color="tab:red", alpha=0.8))
    ax.plot(result.east, result.north, "-", color="tab:blue", lw=1.5, label=f"{name} ({result.law} LOS)")
    if len(t):
        ax.plot(result.east[0], result.north[0], "^", color="tab:blue", ms=8, label="start")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{name} trajectory (paper Fig {'15' if result.vehicle == 'auv' else '17'})")
    p = out / "trajectory.png"
    fig.savefig(p, dpi=110, bbox_inches="tight")
    plt.close(fig)
    written.append(p)

    fig, ax = plt.subplots(figsize=(8, 4))
    unwrap = np.degrees(np.unwrap(result.yaw)) if len(t) else np.zeros(0)
    cmd = np.asarray(result.yaw_cmd, dtype=float)
    # the command on the same branch as the heading, for plotting
    cmd_plot = unwrap + np.degrees((cmd - result.yaw + np.pi) % (2 * np.pi) - np.pi) if len(t) else cmd
    ax.plot(t, cmd_plot, "--", color="tab:orange", label="LOS heading command psi_d (Eq 19)")
    ax.plot(t, unwrap, "-", color="tab:blue", label="heading")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("heading [deg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"{name} heading (paper Fig {'16a' if result.vehicle == 'auv' else '18'})")
    p = out / "heading.png"
    fig.savefig(p, dpi=110, bbox_inches="tight")
    plt.close(fig)
    written.append(p)

    if result.down is not None:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        if result.depth_cmd is not None:
            ax.plot(t, result.depth_cmd, "--", color="tab:orange", label="depth command")
        ax.plot(t, result.down, "-", color="tab:blue", label="depth")
        ax.invert_yaxis()
        ax.set_xlabel("time [s]")
        ax.set_ylabel("depth [m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        ax.set_title("AUV depth (paper Fig 16b)")
        p = out / "depth.png"
        fig.savefig(p, dpi=110, bbox_inches="tight")
        plt.close(fig)
        written.append(p)

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, result.cte, "-", color="tab:blue")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("cross-track error e [m]")
    ax.grid(alpha=0.3)
    ax.set_title(f"{name} LOS cross-track error (Eq 22, paper Fig 19)")
    p = out / "cte.png"
    fig.savefig(p, dpi=110, bbox_inches="tight")
    plt.close(fig)
    written.append(p)
    return written
