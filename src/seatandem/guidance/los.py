"""Line-of-sight (LOS) path following over a list of waypoints (paper Section 3.2, Eqs 19-24).

Geometry, per leg k -> k+1 (horizontal plane, NED):

    chi_p = atan2(E_k+1 - E_k, N_k+1 - N_k)                          (Eq 20, path angle)
    e     = -(N - N_k) sin chi_p + (E - E_k) cos chi_p                 (Eq 22, cross-track, > 0 to starboard)
    s     =  (N - N_k) cos chi_p + (E - E_k) sin chi_p                 (along-track on the leg)

Steering laws (Delta = lookahead_m, Kp = 1/Delta; states advance by explicit Euler *after*
the output is formed, so the output at step k uses the state at step k):

- ``proportional``  psi_d = chi_p + atan(-Kp e)                          (Eqs 19, 21 with Ki = 0;
  Breivik & Fossen 2004). Under a crab angle beta it settles at e = Delta tan(beta).
- ``integral``      psi_d = chi_p + atan(-Kp e - Ki z),  z' = e        (Eq 21), with the
  anti-windup clamp |Ki z| <= tan(MAX_CRAB).
- ``ilos``          psi_d = chi_p - atan(Kp (e + kappa y_int)),
  y_int' = Delta e / (Delta^2 + (e + kappa y_int)^2)                   (Borhaug, Pavlov &
  Pettersen 2008, "Integral LOS control for path following of underactuated marine surface
  vessels in the presence of constant ocean currents", IEEE CDC, Eqs 14-15).
- ``alos``          psi_d = chi_p - beta_hat - atan(e / Delta),
  beta_hat' = gamma Delta e / sqrt(Delta^2 + e^2)                       (Fossen 2023, "An
  adaptive line-of-sight (ALOS) guidance law for path following of aircraft and marine
  craft", IEEE TCST 31(6):2887, Eqs 22-23), with |beta_hat| <= MAX_CRAB.

Switching: the next waypoint is taken when the position is inside its circle of acceptance
(Eq 24, position (north, east)) or sphere of acceptance (Eq 23, position (north, east, down),
3-column waypoints), or when the vehicle has passed the normal to the leg through it (s >= leg
length; so a missed circle never makes the vehicle turn back). Reaching the last waypoint this
way sets ``finished`` (the final-waypoint stop of Section 3.2.3); it latches.

Integral states are kept across a switch between collinear legs (the paper's 10 m-spaced
straight lines) and reset when the path turns by more than ``RESET_TURN`` (their meaning is
tied to the path direction).

Consistency of the set-up is checked: R must be smaller than every leg, otherwise switches
cascade (PAPER_NOTES: the paper's R = 2 L_USV = 16 m with 10 m spacing is invalid; this
project uses R = 5 m for the USV, R = 3 L_AUV = 1.37 m for the AUV).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..errors import ConfigError

LAWS = ("proportional", "integral", "ilos", "alos")
#: Largest crab angle the integral states may represent [rad] (anti-windup clamp).
MAX_CRAB = math.radians(30.0)
#: A switch to a leg turning more than this [rad] resets the integral states.
RESET_TURN = math.radians(1.0)
#: Consecutive waypoints closer than this [m] are "repeated".
MIN_SPACING_M = 1e-6

#: The project's acceptance radii (PAPER_NOTES "Circle of acceptance vs waypoint spacing").
USV_ACCEPTANCE_RADIUS_M = 5.0  # < the 10 m spacing of Section 3.2.3 (paper's 2 L = 16 m is invalid)
AUV_ACCEPTANCE_RADIUS_M = 3 * 0.457  # R = 3 L_AUV (Eq 23), BlueROV2 length 0.457 m
PAPER_LOOKAHEAD_M = 3.0  # Table 5: Kp = 0.333 = 1/Delta


class LosOutput(NamedTuple):
    """One LOS update. Angles [rad] (NED, from north clockwise), distances [m].

    heading: desired heading psi_d (Eq 19), wrapped with ssa; path_angle: chi_p (Eq 20) of the
    active leg; cross_track_error: e (Eq 22), positive to starboard of the path;
    along_track: distance along the whole path (previous legs plus s on this leg);
    leg: index k of the active leg (waypoint k -> k+1); finished: the last waypoint is reached.
    """

    heading: float
    path_angle: float
    cross_track_error: float
    along_track: float
    leg: int
    finished: bool


def _wrap(a: float) -> float:
    # frames.ssa inlined for the hot path (same formula: wrap to [-pi, pi)).
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _finite(name: str, v: float) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(f):
        raise ConfigError(f"{name} must be finite, got {v}")
    return f


class LineOfSight:
    """LOS guidance over `waypoints` ((k, 2) north, east or (k, 3) north, east, down) [m].

    ``update(position, dt) -> LosOutput``; position (north, east) uses the circle of acceptance
    (Eq 24), (north, east, down) the sphere (Eq 23, needs 3-column waypoints). ``dt`` [s] is the
    time since the previous update (used by the integral laws).
    """

    def __init__(self, waypoints, lookahead_m: float, acceptance_radius_m: float,
                 law: str = "proportional", ki: float = 0.0, kappa: float = 0.0,
                 gamma: float = 0.0) -> None:
        if law not in LAWS:
            raise ConfigError(f"LOS law must be one of {', '.join(LAWS)}, got {law!r}")
        self.law = law
        self.lookahead_m = _finite("lookahead_m", lookahead_m)
        if self.lookahead_m <= 0:
            raise ConfigError(f"lookahead_m must be > 0, got {lookahead_m}")
        self.acceptance_radius_m = _finite("acceptance_radius_m", acceptance_radius_m)
        if self.acceptance_radius_m <= 0:
            raise ConfigError(f"acceptance_radius_m must be > 0, got {acceptance_radius_m}")
        self.ki = _finite("ki", ki)
        self.kappa = _finite("kappa", kappa)
        self.gamma = _finite("gamma", gamma)
        for name, v in (("ki", self.ki), ("kappa", self.kappa), ("gamma", self.gamma)):
            if v < 0:
                raise ConfigError(f"LOS gain {name} must be >= 0, got {v}")
        need = {"integral": "ki", "ilos": "kappa", "alos": "gamma"}.get(law)
        if need is not None and getattr(self, need) <= 0:
            raise ConfigError(f"LOS law {law!r} needs {need} > 0, got {getattr(self, need)}")
        for name in ("ki", "kappa", "gamma"):
            if name != need and getattr(self, name) != 0:
                raise ConfigError(f"LOS gain {name}={getattr(self, name)} is not used by law {law!r} "
                                  f"(set it to 0 or choose the law that uses it)")
        self.waypoints = self._check_waypoints(waypoints)
        self.dim = len(self.waypoints[0])
        self._legs = self._build_legs()
        self.reset()

    # ------------------------------------------------------------------ set-up
    def _check_waypoints(self, waypoints) -> list[tuple[float, ...]]:
        try:
            rows = [tuple(float(c) for c in row) for row in waypoints]
        except (TypeError, ValueError):
            raise ConfigError("waypoints must be rows of 2 (north, east) or 3 (north, east, down) numbers") from None
        if len(rows) < 2:
            raise ConfigError(f"LOS needs at least two waypoints, got {len(rows)}")
        dims = {len(r) for r in rows}
        if len(dims) != 1 or dims.pop() not in (2, 3):
            raise ConfigError("waypoints must all have 2 (north, east) or all 3 (north, east, down) columns")
        for i, r in enumerate(rows):
            if not all(math.isfinite(c) for c in r):
                raise ConfigError(f"waypoint {i} is not finite: {r}")
        return rows

    def _build_legs(self) -> list[tuple]:
        legs = []
        total = 0.0
        R = self.acceptance_radius_m
        wp = self.waypoints
        for k in range(len(wp) - 1):
            a, b = wp[k], wp[k + 1]
            dn, de = b[0] - a[0], b[1] - a[1]
            length = math.hypot(dn, de)
            full = math.dist(a, b)
            if full <= MIN_SPACING_M:
                raise ConfigError(f"waypoints {k} and {k + 1} are repeated: {a} and {b}")
            if length <= MIN_SPACING_M:
                raise ConfigError(f"leg {k} (waypoints {k} {a} -> {k + 1} {b}) has no horizontal length: "
                                  f"the path angle (Eq 20) is undefined")
            if R >= full:
                raise ConfigError(f"acceptance_radius_m = {R} m must be smaller than the spacing of waypoints "
                                  f"{k} and {k + 1} ({full:.3f} m): switches would cascade (Eqs 23-24)")
            chi = math.atan2(de, dn)
            legs.append((a[0], a[1], math.cos(chi), math.sin(chi), chi, length, total))
            total += length
        self.path_length_m = total
        return legs

    def reset(self) -> None:
        """Back to the first leg with zero integral states."""
        self.leg = 0
        self.finished = False
        self.z = 0.0  # integral law state: int e dt [m s]
        self.y_int = 0.0  # ILOS state [m]
        self.beta_hat = 0.0  # ALOS crab-angle estimate [rad]

    # ------------------------------------------------------------------ hot path
    def _switch(self, n: float, e: float, d: float | None) -> None:
        R2 = self.acceptance_radius_m * self.acceptance_radius_m
        last = len(self._legs) - 1
        while not self.finished:
            k = self.leg
            nk, ek, c, s, chi, length, _ = self._legs[k]
            wp = self.waypoints[k + 1]
            dn, de = wp[0] - n, wp[1] - e
            dist2 = dn * dn + de * de
            if d is not None:
                dd = wp[2] - d
                dist2 += dd * dd
            along = (n - nk) * c + (e - ek) * s
            if dist2 <= R2 or along >= length:
                if k == last:
                    self.finished = True
                else:
                    self.leg = k + 1
                    if abs(_wrap(self._legs[k + 1][4] - chi)) > RESET_TURN:
                        self.z = self.y_int = self.beta_hat = 0.0
            else:
                break

    def update(self, position, dt: float) -> LosOutput:
        """Desired heading for `position` ((north, east) or (north, east, down) [m]) after `dt` [s]."""
        n = float(position[0])
        e = float(position[1])
        if len(position) == 3:
            if self.dim != 3:
                raise ConfigError("a 3-D position (sphere of acceptance, Eq 23) needs 3-column waypoints")
            d = float(position[2])
        else:
            d = None
        if not (n == n and e == e) or (d is not None and d != d):
            raise ConfigError(f"LOS position must be finite, got {tuple(position)}")
        self._switch(n, e, d)
        nk, ek, c, s, chi, _length, before = self._legs[self.leg]
        dn, de = n - nk, e - ek
        y = -dn * s + de * c  # Eq 22
        along = before + dn * c + de * s
        D = self.lookahead_m
        law = self.law
        if law == "proportional":
            psi = chi + math.atan(-y / D)
        elif law == "alos":
            psi = chi - self.beta_hat - math.atan(y / D)
            if not self.finished:
                b = self.beta_hat + dt * self.gamma * D * y / math.sqrt(D * D + y * y)
                self.beta_hat = min(max(b, -MAX_CRAB), MAX_CRAB)
        elif law == "ilos":
            ye = y + self.kappa * self.y_int
            psi = chi - math.atan(ye / D)
            if not self.finished:
                self.y_int += dt * D * y / (D * D + ye * ye)
        else:  # integral
            psi = chi + math.atan(-y / D - self.ki * self.z)
            if not self.finished:
                cap = math.tan(MAX_CRAB) / self.ki
                self.z = min(max(self.z + y * dt, -cap), cap)
        return LosOutput(_wrap(psi), chi, y, along, self.leg, self.finished)
