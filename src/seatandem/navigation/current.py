"""The water current seen by a surface vessel without sway, from its GNSS velocity and heading.

The paper's USV model has no sway dynamics (Section 2.1: surge and yaw only), so the hull's
velocity over ground is its surge through the water along the bow plus the current:

    v_ground (NED) = u_r (cos psi, sin psi) + V_c.

Across the hull (unit vector l = (-sin psi, cos psi)) that leaves v_lat = l . V_c exactly: each
GNSS fix with a heading is one linear measurement of the current, y = h^T V_c with h = l. A
recursive least-squares estimator with exponential forgetting (Ljung 1999, Sec 11.2; forgetting
factor lambda per second) keeps V_c; it is identifiable once the heading has changed (a turn, a
transit), and while the heading stays put it still tracks the component across the bow, which is
the one that moves a boat in DP. Water-relative surge then follows: u_r = u_ground - e_psi . V_c.

Units SI (m/s, rad); NED. Used by the USV controller node in DP.
"""

from __future__ import annotations

import math

from ..errors import InputError


class CurrentEstimator:
    """RLS estimate of the current (north, east) [m/s] from lateral ground speed.

    `update(heading, v_lateral, dt)` with heading [rad] and the ground velocity across the hull
    [m/s, + starboard]; `water_surge(heading, u_ground)` -> surge through the water [m/s].
    """

    def __init__(self, forgetting_time_s: float = 120.0, prior_sigma_mps: float = 0.3,
                 max_speed_mps: float = 3.0) -> None:
        if not (forgetting_time_s > 0 and prior_sigma_mps > 0 and max_speed_mps > 0):
            raise InputError("CurrentEstimator: forgetting_time_s, prior_sigma_mps and max_speed_mps must be > 0")
        self.tf = float(forgetting_time_s)
        self.p0 = float(prior_sigma_mps) ** 2
        self.vmax = float(max_speed_mps)
        self.reset()

    def reset(self) -> None:
        self.c = [0.0, 0.0]
        self.P = [[self.p0, 0.0], [0.0, self.p0]]

    def update(self, heading: float, v_lateral: float, dt: float, sigma_mps: float = 0.05) -> None:
        """One measurement v_lateral = (-sin psi, cos psi) . V_c; non-finite inputs are skipped."""
        if not (math.isfinite(heading) and math.isfinite(v_lateral) and math.isfinite(dt) and dt > 0):
            return
        if abs(v_lateral) > self.vmax:  # a GNSS glitch, not a current
            return
        lam = math.exp(-dt / self.tf)
        h0, h1 = -math.sin(heading), math.cos(heading)
        P = self.P
        # forgetting, bounded by the prior so a long straight run does not blow up the unseen axis
        p00, p01, p11 = P[0][0] / lam, P[0][1] / lam, P[1][1] / lam
        ph0, ph1 = p00 * h0 + p01 * h1, p01 * h0 + p11 * h1
        s = h0 * ph0 + h1 * ph1 + sigma_mps ** 2
        k0, k1 = ph0 / s, ph1 / s
        innov = v_lateral - (h0 * self.c[0] + h1 * self.c[1])
        self.c = [self.c[0] + k0 * innov, self.c[1] + k1 * innov]
        p00, p01, p11 = p00 - k0 * ph0, p01 - k0 * ph1, p11 - k1 * ph1
        tr = p00 + p11
        if tr > 2.0 * self.p0:
            f = 2.0 * self.p0 / tr
            p00, p01, p11 = p00 * f, p01 * f, p11 * f
        self.P = [[p00, p01], [p01, p11]]

    @property
    def current_ne(self) -> tuple[float, float]:
        return float(self.c[0]), float(self.c[1])

    def water_surge(self, heading: float, u_ground: float) -> float:
        """u_r = u_ground - (cos psi, sin psi) . V_c [m/s]."""
        return u_ground - (math.cos(heading) * self.c[0] + math.sin(heading) * self.c[1])
