"""Figure of the AUV navigation test (issue 5): raw USBL fixes vs the filtered estimate vs truth.

The analogue of the paper's Fig 15 (the AUV trajectory "using the USBL data for navigation")
with what the paper could not show: the truth, and the filter beside the raw chain. Inputs are
plain arrays (no simulator objects), so the figure can be drawn from a log as well. Matplotlib
with the Agg backend; the function writes one PNG and returns its path.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_navigation"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _rows(a) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    return np.zeros((0, 3)) if a.size == 0 else a.reshape(len(a), -1)


def plot_navigation(path: str | Path, t_truth: np.ndarray, truth: np.ndarray, raw_t: np.ndarray, raw: np.ndarray,
                    raw_outlier: np.ndarray, raw_fused: np.ndarray, est_t: np.ndarray, est: np.ndarray,
                    est_std: np.ndarray, waypoints: np.ndarray | None = None, usv_ne: tuple[float, float] | None = None,
                    outages: list[tuple[float, float]] | None = None, title: str = "") -> Path:
    """Left: the track in the horizontal plane (east right, north up). Right: horizontal error vs time.

    ``truth``/``raw``/``est`` are (n, >=2) arrays of (north, east[, down]) [m]; ``est_std`` is
    sqrt(P_nn + P_ee) [m]; ``raw_outlier`` marks the simulator's multipath outliers (scoring
    only); ``raw_fused`` the fixes the filter fused (the others were gated out).
    """
    plt = _plt()
    path = Path(path)
    truth, raw, est = (_rows(a) for a in (truth, raw, est))
    raw_t, est_t = np.asarray(raw_t, dtype=float), np.asarray(est_t, dtype=float)
    raw_outlier = np.asarray(raw_outlier, bool)
    raw_fused = np.asarray(raw_fused, bool)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [1.0, 1.3]})
    ax.plot(truth[:, 1], truth[:, 0], "k-", lw=1.5, label="truth")
    ok = ~raw_outlier
    ax.plot(raw[ok, 1], raw[ok, 0], ".", color="tab:orange", ms=4, label="raw USBL (paper chain)")
    if raw_outlier.any():
        ax.plot(raw[raw_outlier, 1], raw[raw_outlier, 0], "x", color="tab:red", ms=7, mew=1.5,
                label="multipath outliers")
    gated = ~raw_fused
    if gated.any():
        ax.plot(raw[gated, 1], raw[gated, 0], "o", mfc="none", mec="tab:purple", ms=9, label="not fused (gated out, or before the filter started)")
    ax.plot(est[:, 1], est[:, 0], "-", color="tab:blue", lw=1.2, label="filtered (EKF)")
    if waypoints is not None and len(waypoints):
        w = np.asarray(waypoints, dtype=float)
        ax.plot(w[:, 1], w[:, 0], "s--", color="tab:green", mfc="none", ms=8, lw=0.8, label="waypoints")
    if usv_ne is not None:
        ax.plot(usv_ne[1], usv_ne[0], "^", color="tab:green", ms=11, label="USV (moored)")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title("track (NED, relative to the origin)")

    def terr(t, xy):
        tn = np.interp(t, t_truth, truth[:, 0])
        te = np.interp(t, t_truth, truth[:, 1])
        return np.hypot(xy[:, 0] - tn, xy[:, 1] - te)

    if len(raw):
        bx.plot(raw_t[ok], terr(raw_t[ok], raw[ok]), ".", color="tab:orange", ms=4, label="raw USBL error")
        if raw_outlier.any():
            bx.plot(raw_t[raw_outlier], terr(raw_t[raw_outlier], raw[raw_outlier]), "x", color="tab:red", ms=7,
                    label="outlier error")
    if len(est):
        bx.plot(est_t, terr(est_t, est), "-", color="tab:blue", lw=1.2, label="filter error")
        bx.plot(est_t, 2.0 * np.asarray(est_std), "--", color="tab:blue", lw=0.8, alpha=0.7,
                label="filter 2 sqrt(P_nn + P_ee)")
    for k, (a, b) in enumerate(outages or []):
        bx.axvspan(a, b, color="0.85", label="USBL outage" if k == 0 else None)
    bx.set_yscale("log")
    bx.set_ylim(0.01, 50)
    bx.set_xlabel("time [s]")
    bx.set_ylabel("horizontal error [m]")
    bx.grid(True, which="both", alpha=0.3)
    bx.legend(fontsize=8, loc="upper right")
    bx.set_title("horizontal error")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
