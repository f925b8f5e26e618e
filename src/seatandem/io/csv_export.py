"""CSV export of a mission's recorded time series (10 Hz): truth, estimates, commands, states.

One row per record; the header names each column with its unit suffix. Angles in degrees at
this edge (``*_deg``); states as the Fig 9 state names.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

__all__ = ["export_series", "COLUMNS"]

#: series key -> (CSV column, scale)
COLUMNS = {
    "t": ("t_s", 1.0), "usv_n": ("usv_north_m", 1.0), "usv_e": ("usv_east_m", 1.0),
    "usv_psi": ("usv_heading_deg", 180 / math.pi), "usv_u": ("usv_surge_mps", 1.0),
    "auv_n": ("auv_north_m", 1.0), "auv_e": ("auv_east_m", 1.0), "auv_d": ("auv_depth_m", 1.0),
    "auv_psi": ("auv_heading_deg", 180 / math.pi),
    "usv_est_n": ("usv_est_north_m", 1.0), "usv_est_e": ("usv_est_east_m", 1.0),
    "usv_est_psi": ("usv_est_heading_deg", 180 / math.pi),
    "auv_est_n": ("auv_est_north_m", 1.0), "auv_est_e": ("auv_est_east_m", 1.0), "auv_est_d": ("auv_est_depth_m", 1.0),
    "auv_est_psi": ("auv_est_heading_deg", 180 / math.pi),
    "usv_psi_cmd": ("usv_heading_cmd_deg", 180 / math.pi), "usv_cte": ("usv_cte_m", 1.0),
    "auv_psi_cmd": ("auv_heading_cmd_deg", 180 / math.pi), "auv_cte": ("auv_cte_m", 1.0),
    "auv_cte_true": ("auv_cte_true_m", 1.0),
    "joy_u": ("joy_u", 1.0), "joy_r": ("joy_r", 1.0), "rc3": ("rc3_pwm_us", 1.0), "rc4": ("rc4_pwm_us", 1.0),
    "rc5": ("rc5_pwm_us", 1.0),
}


def export_series(series: dict, path: str | Path) -> None:
    from ..sim.runner import AUV_CODES, USV_CODES

    us = {v: k for k, v in USV_CODES.items()}
    au = {v: k for k, v in AUV_CODES.items()}
    keys = [k for k in COLUMNS if k in series]
    n = len(series["t"]) if "t" in series else 0
    with open(path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow([COLUMNS[k][0] for k in keys] + ["usv_state", "auv_state"])
        cols = [np.asarray(series[k], dtype=float) * COLUMNS[k][1] for k in keys]
        ust = series.get("usv_state", np.zeros(n))
        ast = series.get("auv_state", np.zeros(n))
        for i in range(n):
            w.writerow([("" if not math.isfinite(c[i]) else f"{c[i]:.6g}") for c in cols]
                       + [us.get(int(ust[i]), ""), au.get(int(ast[i]), "")])
