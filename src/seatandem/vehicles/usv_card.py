"""The USV model card (`seatandem model usv`): derived figures of `UsvParams`.

Steady states solve the force balances of Eq 1 with Eqs 9-13; step-response times come from
simulating the full model (waterjet dynamics and dead time included) with a fine step.
Reference values (PAPER_NOTES.md, recomputed from Tables 1-4): I_z = 11284.608 kg m^2; full
joystick 3.276 m/s; full joystick + full nozzle 2.227 m/s and 0.304 rad/s; surge step
Joy_u 400 -> 1000 reaches 63 % at 3.97 s and 95 % at 9.98 s.
"""

from __future__ import annotations

import math

import numpy as np

from .usv import IX_R, IX_U, Usv, UsvParams, steady_surge, steady_yaw_rate

FULL_JOY_U = 1000.0
FULL_JOY_R = 400.0  # the end of Table 2's nozzle table (P = 9325)


def _crossing_times(t: np.ndarray, y: np.ndarray, y0: float, y1: float, fractions=(0.63, 0.95)) -> list[float]:
    """First times y crosses y0 + f (y1 - y0), linearly interpolated between samples."""
    out = []
    z = (y - y0) / (y1 - y0)
    for f in fractions:
        k = int(np.argmax(z >= f))
        if z[k] < f:
            out.append(math.nan)
            continue
        if k == 0:
            out.append(float(t[0]))
            continue
        w = (f - z[k - 1]) / (z[k] - z[k - 1])
        out.append(float(t[k - 1] + w * (t[k] - t[k - 1])))
    return out


def surge_step_times(params: UsvParams, joy_from: float = 400.0, joy_to: float = FULL_JOY_U,
                     dt: float = 0.005, t_end: float = 40.0) -> tuple[float, float]:
    """63 % and 95 % times [s] of u after a Joy_u step from steady state (straight running)."""
    boat = Usv(params, dt=dt)
    u0 = steady_surge(params, joy_from)
    u1 = steady_surge(params, joy_to)
    boat.reset(u=u0, joy_u=joy_from)
    n = int(round(t_end / dt))
    u = np.empty(n + 1)
    u[0] = u0
    for k in range(n):
        u[k + 1] = boat.step(joy_to, 0.0)[IX_U]
    t = np.arange(n + 1) * dt
    t63, t95 = _crossing_times(t, u, u0, u1)
    return t63, t95


def yaw_step_times(params: UsvParams, joy_u: float = FULL_JOY_U, joy_r: float = FULL_JOY_R,
                   dt: float = 0.005, t_end: float = 40.0) -> tuple[float, float]:
    """63 % and 95 % times [s] of r after a Joy_r step 0 -> joy_r from straight steady running.

    Includes the 0.25 s nozzle dead time and the surge slow-down that the nozzle efficiency causes.
    """
    boat = Usv(params, dt=dt)
    boat.reset(u=steady_surge(params, joy_u), joy_u=joy_u)
    r1 = steady_yaw_rate(params, joy_u, joy_r)
    n = int(round(t_end / dt))
    r = np.empty(n + 1)
    r[0] = 0.0
    for k in range(n):
        r[k + 1] = boat.step(joy_u, joy_r)[IX_R]
    t = np.arange(n + 1) * dt
    t63, t95 = _crossing_times(t, r, 0.0, r1)
    return t63, t95


def model_card(params: UsvParams | None = None) -> dict:
    """Everything `seatandem model usv` prints, as a JSON-ready dict."""
    p = params or UsvParams.paper()
    wj = p.waterjet
    u_by_joy = {str(int(j)): steady_surge(p, j) for j in wj.joy_u_table}
    t63, t95 = surge_step_times(p)
    y63, y95 = yaw_step_times(p)
    return {
        "model": "usv3dof (paper Eq 1, Tables 3-4, consistent sign reading) + twin AJ245 waterjets (Eqs 9-13)",
        "parameters": {
            "m_kg": p.m, "x_g_m": p.x_g, "l_usv_m": p.l_usv, "l_pivot_m": p.l_pivot,
            "X_u": p.X_u, "X_udot": p.X_udot, "X_uu": p.X_uu,
            "N_r": p.N_r, "N_rdot": p.N_rdot, "N_rr": p.N_rr,
            "m_minus_X_udot_kg": p.mass_surge, "I_z_minus_N_rdot_kgm2": p.inertia_yaw,
            "thrust_F0_N": wj.thrust_f0_n, "thrust_F1_Ns_per_m": wj.thrust_f1_ns_per_m,
            "thrust_n_ref_rpm": wj.thrust_n_ref_rpm, "nozzle_delay_s": wj.nozzle_delay_s,
            "nozzle_tau_s": wj.nozzle_tau_s, "efficiency_b": wj.eff_b,
        },
        "I_z_rear": p.I_z_rear,
        "I_z_front": p.I_z_front,
        "I_z": p.I_z,
        "u_ss_by_joy_u_mps": u_by_joy,
        "u_ss_full_mps": u_by_joy[str(int(FULL_JOY_U))],
        "u_ss_full_kt": u_by_joy[str(int(FULL_JOY_U))] / (1852.0 / 3600.0),
        "u_ss_full_nozzle_mps": steady_surge(p, FULL_JOY_U, FULL_JOY_R),
        "r_ss_full_nozzle_radps": steady_yaw_rate(p, FULL_JOY_U, FULL_JOY_R),
        "r_ss_full_nozzle_degps": math.degrees(steady_yaw_rate(p, FULL_JOY_U, FULL_JOY_R)),
        "turn_radius_full_nozzle_m": steady_surge(p, FULL_JOY_U, FULL_JOY_R) / steady_yaw_rate(p, FULL_JOY_U, FULL_JOY_R),
        "surge_t63_s": t63,
        "surge_t95_s": t95,
        "yaw_t63_s": y63,
        "yaw_t95_s": y95,
    }
