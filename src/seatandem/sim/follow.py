"""The result of one vehicle following a path (`seatandem follow`, paper Figs 15-19).

Runs for the USV live in `sim/usv_follow.py`, for the AUV in `sim/auv_follow.py`; both return a
`FollowResult`, whose metrics are the JSON keys of `seatandem follow`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray


@dataclass
class FollowResult:
    """Time series of a path-following run (all arrays of length n, SI units, NED, radians).

    ``cte`` is the LOS cross-track error e(t) (paper Eq 22) of the active leg, ``along`` the
    distance travelled along the whole path [m], ``yaw_cmd`` the desired heading from guidance.
    """

    vehicle: str
    law: str
    waypoints: NDArray[np.float64]  # (k, 2) or (k, 3)
    t: NDArray[np.float64]
    north: NDArray[np.float64]
    east: NDArray[np.float64]
    yaw: NDArray[np.float64]
    yaw_cmd: NDArray[np.float64]
    cte: NDArray[np.float64]
    along: NDArray[np.float64]
    reached: bool
    down: NDArray[np.float64] | None = None
    depth_cmd: NDArray[np.float64] | None = None
    speed: NDArray[np.float64] | None = None
    extra: dict = field(default_factory=dict)

    @property
    def time_s(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def path_length_m(self) -> float:
        w = np.asarray(self.waypoints)[:, :2]
        return float(np.sum(np.hypot(*np.diff(w, axis=0).T)))

    def metrics(self) -> dict:
        """cte_rms_m, cte_max_m, cte_last50m_max_m (over the last 50 m of the path), time_s, reached."""
        cte = np.asarray(self.cte, dtype=float)
        ok = np.isfinite(cte)
        last = ok & (np.asarray(self.along) >= self.path_length_m - 50.0)
        out = {
            "vehicle": self.vehicle,
            "law": self.law,
            "cte_rms_m": float(np.sqrt(np.mean(cte[ok] ** 2))) if ok.any() else float("nan"),
            "cte_max_m": float(np.max(np.abs(cte[ok]))) if ok.any() else float("nan"),
            "cte_last50m_max_m": float(np.max(np.abs(cte[last]))) if last.any() else float("nan"),
            "time_s": self.time_s,
            "reached": bool(self.reached),
        }
        out.update(self.extra)
        return out
