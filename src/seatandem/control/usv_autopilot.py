"""The USV autopilot: heading, speed and DP controllers that output the joystick commands.

Outputs are `messages.JoystickCommand` (/Joy_u 0..1000, /Joy_r -1000..1000), the same signals
as the manual three-axis joystick (paper Section 4.2), so the display computers' Table 2 lookups
(Joy_u -> rpm, Joy_r -> nozzle) sit between this controller and the waterjets. The controllers
therefore compute an rpm command and a nozzle command and map them back through the INVERSE of
Table 2 (piecewise linear, clamped). The Table 2 columns are parameters here (GNC code does not
import vehicles/); tests check that the defaults equal the waterjet model's tables.

- Heading (Section 3.2.2): PID on the wrapped heading error (`control.pid`, derivative on the
  measured heading) -> nozzle command P in Table 2 units, positive = starboard. The gain is
  scheduled on the waterjet affinity law (Eq 9: thrust ~ n^2, so yaw moment per unit P ~ n^2):
  P = P_pid (n_ref / n_cmd)^2, capped at `max_gain_schedule`.
- Speed: feedforward rpm from the paper model's steady surge speeds at the Table 2 rpm points
  (`speed_table_mps`, from Tables 1-4) plus PI on the surge speed error [rpm per m/s].
- DP (Section 3.2.3, "keeping its position constant"): the twin waterjets push only along the
  hull (no sway thrust, and the paper's model has no sway dynamics, so the hull drifts with the
  current sideways). Position is held the way Fossen & Strand's weather-optimal positioning
  control does (Fossen & Strand 2001, "Nonlinear passive weather optimal positioning control
  (WOPC) system for ships and rigs", IEEE TCST 9(3)): the bow is turned into the mean drift,
  so that the environment acts along the only actuated axis. Here a vector PI on the position
  error gives the velocity through the water that the boat needs,
      v_d = sat(Kp (p_hold - p) + Ki int (p_hold - p) dt, v_max)      [m/s, NED]
  whose integral part converges to minus the drift (current plus wind set); the heading
  set-point is the direction of v_d (the boat weathervanes into the drift) and the surge
  set-point its magnitude times cos(heading error) (astern when negative, if the bucket is
  worked; else clipped at 0). The hold heading is kept while |v_d| is below `dp_deadband_mps`.
  Holding a position needs surge speeds down to the current speed (0.2 m/s) and, with a wind
  from abaft the current-facing bow, astern thrust; the literal Table 2 cannot go below 690 rpm
  (1.33 m/s through the water), so DP needs the reversing bucket below Joy_u 400:
  `UsvAutopilotParams.with_neutral()` with a plant built by `WaterjetParams.with_bucket`.
  In that range the speed loop's "rpm" is a signed equivalent rpm n_eq (net thrust ~
  sign(n_eq) n_eq^2 at the idle engine speed), and the heading gain schedule uses the idle rpm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ..errors import ConfigError
from ..frames import ssa
from ..messages import JoystickCommand
from .pid import Pid, PidGains

# Paper Table 2 (Joy_u -> rpm, |Joy_r| -> nozzle command).
TABLE2_JOY_U = (400.0, 500.0, 600.0, 700.0, 800.0, 900.0, 1000.0)
TABLE2_RPM = (690.0, 920.0, 1110.0, 1300.0, 1480.0, 1650.0, 1820.0)
TABLE2_JOY_R = (0.0, 50.0, 150.0, 200.0, 250.0, 300.0, 400.0)
TABLE2_P_NOZZLE = (0.0, 1175.0, 3500.0, 4665.0, 5830.0, 7000.0, 9325.0)
#: Steady surge speed through the water [m/s] at each Table 2 rpm with the nozzle neutral: the
#: paper's hull and jets (Tables 1, 3, 4, Eqs 9-13; `vehicles.usv.steady_surge`, checked in tests).
STEADY_SPEED_MPS = (1.33313, 1.75455, 2.09237, 2.42108, 2.72427, 3.00343, 3.27574)

JOY_U_RANGE = (0.0, 1000.0)
JOY_R_RANGE = (-1000.0, 1000.0)


def _interp(x: float, xp: tuple[float, ...], fp: tuple[float, ...]) -> float:
    """Piecewise-linear lookup clamped at the ends (Table 2 semantics)."""
    if x <= xp[0]:
        return fp[0]
    if x >= xp[-1]:
        return fp[-1]
    k = 1
    while xp[k] < x:
        k += 1
    w = (x - xp[k - 1]) / (xp[k] - xp[k - 1])
    return fp[k - 1] + w * (fp[k] - fp[k - 1])


def _increasing(name: str, xs: tuple[float, ...], strict: bool = True) -> None:
    if len(xs) < 2 or not all(math.isfinite(v) for v in xs):
        raise ConfigError(f"autopilot.{name} must have >= 2 finite entries, got {xs}")
    if any((b <= a) if strict else (b < a) for a, b in zip(xs, xs[1:])):
        raise ConfigError(f"autopilot.{name} must be {'strictly ' if strict else ''}increasing, got {xs}")


@dataclass(frozen=True)
class UsvAutopilotParams:
    """Autopilot configuration. Tables in device units (Joy, rpm, nozzle 0..10000); gains SI.

    heading: PID from heading error [rad] to nozzle command [Table 2 units] at `n_ref_rpm`.
    speed_kp / speed_ki: rpm per (m/s) and per (m/s * s) on the surge speed error.
    dp_kp [1/s], dp_ki [1/s^2], dp_speed_max_mps, dp_int_max_mps: the DP vector PI (module doc).
    """

    joy_u_table: tuple[float, ...] = TABLE2_JOY_U
    rpm_table: tuple[float, ...] = TABLE2_RPM
    joy_r_table: tuple[float, ...] = TABLE2_JOY_R
    nozzle_table: tuple[float, ...] = TABLE2_P_NOZZLE
    speed_table_mps: tuple[float, ...] = STEADY_SPEED_MPS
    heading: PidGains = field(default_factory=lambda: PidGains(
        kp=30000.0, ki=100.0, kd=60000.0, out_min=-9325.0, out_max=9325.0, i_limit=2000.0,
        d_filter_s=0.2, angular=True))
    n_ref_rpm: float = 1110.0  # where the heading gains were designed (Joy_u 600, 2.1 m/s)
    idle_rpm: float = TABLE2_RPM[0]  # the engine speed below Table 2's range (bucket range)
    max_gain_schedule: float = 25.0
    speed_kp: float = 1500.0
    speed_ki: float = 60.0
    speed_i_limit_rpm: float = 400.0
    dp_kp: float = 0.08
    dp_ki: float = 0.002
    dp_speed_max_mps: float = 0.8
    dp_int_max_mps: float = 0.6
    dp_deadband_mps: float = 0.03

    def __post_init__(self) -> None:
        _increasing("joy_u_table", self.joy_u_table)
        _increasing("rpm_table", self.rpm_table)
        _increasing("joy_r_table", self.joy_r_table)
        _increasing("nozzle_table", self.nozzle_table)
        _increasing("speed_table_mps", self.speed_table_mps)
        if len(self.joy_u_table) != len(self.rpm_table) or len(self.rpm_table) != len(self.speed_table_mps):
            raise ConfigError("autopilot.joy_u_table, rpm_table and speed_table_mps must have the same length")
        if len(self.joy_r_table) != len(self.nozzle_table):
            raise ConfigError("autopilot.joy_r_table and nozzle_table must have the same length")
        if self.joy_u_table[0] < JOY_U_RANGE[0] or self.joy_u_table[-1] > JOY_U_RANGE[1]:
            raise ConfigError(f"autopilot.joy_u_table must lie in {JOY_U_RANGE}, got {self.joy_u_table}")
        if self.joy_r_table[0] < 0 or self.joy_r_table[-1] > JOY_R_RANGE[1]:
            raise ConfigError(f"autopilot.joy_r_table must lie in [0, 1000], got {self.joy_r_table}")
        if self.nozzle_table[0] < 0:
            raise ConfigError("autopilot.nozzle_table must start at >= 0")
        if (self.rpm_table[0] < 0) != (self.speed_table_mps[0] < 0):
            raise ConfigError("autopilot rpm_table and speed_table_mps must both start below 0 (astern, "
                              "bucket) or both at >= 0")
        for name in ("n_ref_rpm", "idle_rpm", "max_gain_schedule", "dp_speed_max_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"autopilot.{name} must be > 0, got {v}")
        for name in ("speed_kp", "speed_ki", "speed_i_limit_rpm", "dp_kp", "dp_ki", "dp_int_max_mps",
                     "dp_deadband_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"autopilot.{name} must be finite and >= 0, got {v}")
        if not self.heading.angular:
            raise ConfigError("autopilot.heading must be an angular PID (angular=True): headings wrap")

    @classmethod
    def paper(cls) -> "UsvAutopilotParams":
        """Table 2 as published (Joy_u below 400 saturates at 690 rpm)."""
        return cls()

    @classmethod
    def with_neutral(cls, reverse: float = 0.5, points: int = 8, **changes) -> "UsvAutopilotParams":
        """Table 2 extended by the reversing bucket over Joy_u 0..400 (beyond the paper; needed for DP).

        Matches `WaterjetParams.with_bucket(reverse)`: at the idle rpm n_0 the bucket's net thrust
        fraction k goes linearly from -reverse (Joy_u 0) to 1 (Joy_u 400). The table's rpm column is
        the signed equivalent rpm n_eq = n_0 sign(k) sqrt(|k|) (net thrust ~ sign(n_eq) n_eq^2, as
        Eq 9 gives above Joy_u 400), sampled at `points` values; speeds scale with n_eq.
        """
        if not (math.isfinite(reverse) and 0.0 < reverse <= 1.0) or points < 2:
            raise ConfigError(f"autopilot bucket: reverse must be in (0, 1] and points >= 2, got {reverse}, {points}")
        n0, j0, v0 = TABLE2_RPM[0], TABLE2_JOY_U[0], STEADY_SPEED_MPS[0]
        lo = -n0 * math.sqrt(reverse)
        n_eq = [lo + (n0 - lo) * i / points for i in range(points)]
        joy = [max(j0 * (math.copysign((n / n0) ** 2, n) + reverse) / (1.0 + reverse), 0.0) for n in n_eq]
        joy[0] = 0.0
        return cls(joy_u_table=tuple(joy) + TABLE2_JOY_U, rpm_table=tuple(n_eq) + TABLE2_RPM,
                   speed_table_mps=tuple(v0 * n / n0 for n in n_eq) + STEADY_SPEED_MPS, **changes)

    @property
    def reversible(self) -> bool:
        """True when the table reaches astern thrust (the bucket range of `with_neutral`)."""
        return self.rpm_table[0] < 0

    def with_(self, **changes) -> "UsvAutopilotParams":
        return replace(self, **changes)

    # ---- Table 2 and its inverse -------------------------------------------------------
    def joy_u_for_rpm(self, rpm: float) -> float:
        """Inverse Table 2: rpm command -> Joy_u (clamped to the table)."""
        return _interp(rpm, self.rpm_table, self.joy_u_table)

    def joy_r_for_nozzle(self, p_cmd: float) -> float:
        """Inverse Table 2: nozzle command (signed, + starboard) -> Joy_r with the same sign."""
        return math.copysign(_interp(abs(p_cmd), self.nozzle_table, self.joy_r_table), p_cmd)

    def rpm_for_speed(self, u_mps: float) -> float:
        """Steady-state feedforward: surge speed through the water -> rpm (clamped)."""
        return _interp(u_mps, self.speed_table_mps, self.rpm_table)


def clamp_joystick(joy_u: float, joy_r: float) -> tuple[float, float]:
    """Clamp to the device range (Joy_u 0..1000, Joy_r -1000..1000); NaN -> neutral."""
    if joy_u != joy_u:
        joy_u = 0.0
    if joy_r != joy_r:
        joy_r = 0.0
    return (min(max(joy_u, JOY_U_RANGE[0]), JOY_U_RANGE[1]),
            min(max(joy_r, JOY_R_RANGE[0]), JOY_R_RANGE[1]))


class UsvAutopilot:
    """Heading + speed autopilot and DP station keeping; every output is a clamped JoystickCommand.

    Use `track(t, heading_d, speed_d, heading, speed, dt)` while following a path and
    `hold(t, hold_ne, position_ne, heading, speed, dt)` in DP. Angles [rad], speeds [m/s]
    through the water (surge), positions NED [m].
    """

    def __init__(self, params: UsvAutopilotParams | None = None, frame_id: str = "usv/base_link") -> None:
        self.params = params or UsvAutopilotParams.paper()
        self.frame_id = frame_id
        self._heading_pid = Pid(self.params.heading)
        self.reset()

    def reset(self) -> None:
        self._heading_pid.reset()
        self._speed_i = 0.0
        self._rpm_cmd = self.params.rpm_table[0]
        self._dp_i = [0.0, 0.0]
        self._dp_heading: float | None = None
        self._dp_astern = False
        self.last_heading_cmd = float("nan")
        self.last_speed_cmd = float("nan")

    # ---- inner loops -------------------------------------------------------------------
    def _rpm(self, speed_d: float, speed: float, dt: float) -> float:
        p = self.params
        err = speed_d - speed
        cap = p.speed_i_limit_rpm / p.speed_ki if p.speed_ki > 0 else 0.0
        i_new = min(max(self._speed_i + err * dt, -cap), cap)
        rpm_u = p.rpm_for_speed(speed_d) + p.speed_kp * err + p.speed_ki * i_new
        rpm = min(max(rpm_u, p.rpm_table[0]), p.rpm_table[-1])
        if rpm == rpm_u or (rpm_u > rpm) == (err < 0):  # conditional integration (anti-windup)
            self._speed_i = i_new
        return rpm

    def _nozzle(self, heading_d: float, heading: float, rpm: float, dt: float) -> float:
        p = self.params
        p_pid = self._heading_pid.update(heading_d, heading, dt)
        sched = (p.n_ref_rpm / max(rpm, p.idle_rpm, 1.0)) ** 2
        p_cmd = p_pid * min(sched, p.max_gain_schedule)
        lim = p.nozzle_table[-1]
        return min(max(p_cmd, -lim), lim)

    def _command(self, t: float, rpm: float, p_cmd: float) -> JoystickCommand:
        p = self.params
        ju, jr = clamp_joystick(p.joy_u_for_rpm(rpm), p.joy_r_for_nozzle(p_cmd))
        return JoystickCommand(stamp=t, frame_id=self.frame_id, joy_u=ju, joy_r=jr)

    @staticmethod
    def _check(dt: float, *vals: float) -> None:
        if not (dt > 0 and math.isfinite(dt)):
            raise ConfigError(f"autopilot dt must be > 0, got {dt}")
        for v in vals:
            if not math.isfinite(v):
                raise ConfigError(f"autopilot inputs must be finite, got {vals}")

    # ---- modes -------------------------------------------------------------------------
    def track(self, t: float, heading_d: float, speed_d: float, heading: float, speed: float,
              dt: float) -> JoystickCommand:
        """Path following: hold `heading_d` [rad] and surge speed `speed_d` [m/s]."""
        self._check(dt, heading_d, speed_d, heading, speed)
        self._dp_heading = None
        self.last_heading_cmd, self.last_speed_cmd = float(ssa(heading_d)), speed_d
        rpm = self._rpm(speed_d, speed, dt)
        self._rpm_cmd = rpm
        return self._command(t, rpm, self._nozzle(heading_d, heading, rpm, dt))

    def hold(self, t: float, hold_ne, position_ne, heading: float, speed: float, dt: float,
             hold_heading: float | None = None) -> JoystickCommand:
        """DP: hold the position `hold_ne` (north, east) [m] by pointing into the drift (module doc).

        `hold_heading` [rad] is kept while no correction is needed (|v_d| < deadband); by default
        the heading at the moment DP started.
        """
        p = self.params
        hn, he = float(hold_ne[0]), float(hold_ne[1])
        n, e = float(position_ne[0]), float(position_ne[1])
        self._check(dt, hn, he, n, e, heading, speed)
        if self._dp_heading is None:
            self._dp_heading = heading if hold_heading is None else hold_heading
            self._dp_i = [0.0, 0.0]
            self._dp_astern = False
        en, ee = hn - n, he - e
        if p.dp_ki > 0:
            i_n, i_e = self._dp_i[0] + en * dt, self._dp_i[1] + ee * dt
            mag = math.hypot(i_n, i_e) * p.dp_ki
            if mag > p.dp_int_max_mps:
                i_n, i_e = i_n * p.dp_int_max_mps / mag, i_e * p.dp_int_max_mps / mag
            self._dp_i = [i_n, i_e]
        vn = p.dp_kp * en + p.dp_ki * self._dp_i[0]
        ve = p.dp_kp * ee + p.dp_ki * self._dp_i[1]
        vmag = math.hypot(vn, ve)
        if vmag > p.dp_speed_max_mps:
            vn, ve, vmag = vn * p.dp_speed_max_mps / vmag, ve * p.dp_speed_max_mps / vmag, p.dp_speed_max_mps
        psi_v = math.atan2(ve, vn) if vmag > 0 else heading
        if p.reversible:
            # with the bucket the boat may go astern: point the stern at v_d rather than turn round
            # when v_d lies abaft the beam (hysteresis +-15 deg about the beam)
            ev = abs(ssa(psi_v - heading))
            if ev > math.radians(105.0):
                self._dp_astern = True
            elif ev < math.radians(75.0):
                self._dp_astern = False
        if vmag >= p.dp_deadband_mps:
            self._dp_heading = float(ssa(psi_v + math.pi)) if self._dp_astern else psi_v
        heading_d = self._dp_heading
        c = math.cos(ssa(psi_v - heading))
        speed_d = vmag * (c if p.reversible else max(c, 0.0))
        self.last_heading_cmd, self.last_speed_cmd = float(ssa(heading_d)), speed_d
        rpm = self._rpm(speed_d, speed, dt)
        self._rpm_cmd = rpm
        return self._command(t, rpm, self._nozzle(heading_d, heading, rpm, dt))
