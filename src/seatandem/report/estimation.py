"""Figures of `seatandem estimate`: analogues of the paper's Fig 3 (transfer functions against the
field data) and Fig 5 (measured vs parameter-estimation model vs the simpler SI model)."""

from __future__ import annotations

import os

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_tf_fits(t: np.ndarray, fits: list, measured: list, path: str | os.PathLike) -> None:
    """Fig 3 analogue: per transfer function, measured vs model over the log (left) and zoomed on
    the largest input step (right, 3 s before to 12 s after), where the dead time shows."""
    plt = _plt()
    fig, axes = plt.subplots(len(fits), 2, figsize=(12, 3.2 * len(fits)), squeeze=False,
                             gridspec_kw={"width_ratios": [2.2, 1]})
    for row, fit, y in zip(axes, fits, measured):
        y = np.asarray(y)
        steps = np.abs(np.diff(fit.yhat))
        k = int(np.argmax(steps)) if steps.size else 0
        zoom = (t >= t[k] - 3.0) & (t <= t[k] + 12.0)
        for ax, sel in ((row[0], slice(None)), (row[1], zoom)):
            ax.plot(t[sel], y[sel], color="0.6", lw=0.8, label="log")
            ax.plot(t[sel], fit.yhat[sel], color="C1", lw=1.2,
                    label=f"SI transfer function (fit {fit.fit_pct:.1f} %, delay {fit.delay_s:.3f} s)")
            ax.grid(alpha=0.3)
        row[0].set_ylabel(fit.output_name)
        row[0].set_title(f"{fit.input_name} -> {fit.output_name}: {fit.n_poles} poles, {fit.n_zeros} zeros")
        row[1].set_title("largest step")
        row[0].legend(loc="best", fontsize=8)
    axes[-1, 0].set_xlabel("t [s]")
    axes[-1, 1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_hull_fit(log, fit, path: str | os.PathLike) -> None:
    """Fig 5 analogue: raw and filtered measured u and r, the estimated (PE) model, the SI model."""
    from ..estimation.hull import lowpass

    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    t = log.t
    for ax, y, yh, si, name, unit, fpe, fsi in (
            (a1, log.u, fit.u_hat, fit.si_surge, "u", "m/s", fit.fit_u_pct, fit.si_fit_u_pct),
            (a2, log.r, fit.r_hat, fit.si_yaw, "r", "rad/s", fit.fit_r_pct, fit.si_fit_r_pct)):
        ax.plot(t, y, color="0.75", lw=0.6, label="field test (raw)")
        ax.plot(t, lowpass(y, log.dt), color="0.3", lw=0.9, label="field test (filtered)")
        ax.plot(t, yh, color="C0", lw=1.2, label=f"parameter estimation (fit {fpe:.1f} %)")
        if si is not None:
            ax.plot(t, si.yhat, color="C3", lw=1.0, ls="--", label=f"SI first order (fit {fsi:.1f} %)")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
    a1.set_title("Surge motion")
    a2.set_title("Yaw motion")
    a2.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
