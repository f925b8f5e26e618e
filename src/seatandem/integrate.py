"""Fixed-step integrators for dynamics written as ``f(t, x, u, params) -> x_dot``.

The input ``u`` is held constant over a step (zero-order hold, as a digital controller
commands). Works on one state ``(nx,)`` or a batch ``(B, nx)``: the dynamics decide.
Vehicles may have a fused fast path (numba) that a test checks against these.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Dynamics = Callable[[float, NDArray, NDArray, object], NDArray]


def rk4_step(f: Dynamics, t: float, x: NDArray, u: NDArray, params: object, dt: float) -> NDArray:
    """One classical 4th-order Runge-Kutta step of size dt [s]."""
    k1 = f(t, x, u, params)
    k2 = f(t + 0.5 * dt, x + 0.5 * dt * k1, u, params)
    k3 = f(t + 0.5 * dt, x + 0.5 * dt * k2, u, params)
    k4 = f(t + dt, x + dt * k3, u, params)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def euler_step(f: Dynamics, t: float, x: NDArray, u: NDArray, params: object, dt: float) -> NDArray:
    """One explicit Euler step (for comparison and very cheap sweeps only)."""
    return x + dt * f(t, x, u, params)


def simulate(f: Dynamics, x0: NDArray, u_of_t: Callable[[float], NDArray], params: object,
             dt: float, t_end: float, step: Callable = rk4_step) -> tuple[NDArray, NDArray]:
    """Integrate from t=0 to t_end with a fixed step; returns (t, x) with x shape (n, *x0.shape)."""
    n = int(round(t_end / dt))
    ts = np.arange(n + 1) * dt
    xs = np.empty((n + 1,) + np.shape(x0))
    xs[0] = x0
    x = np.asarray(x0, dtype=float)
    for k in range(n):
        x = step(f, ts[k], x, u_of_t(ts[k]), params, dt)
        xs[k + 1] = x
    return ts, xs
