"""The paper's AUV controller (Section 3.2.1, Table 5): yaw PID, heave P, constant surge PWM.

Outputs ArduSub RC channel PWMs (`messages.RcCommand`: ch3 heave/throttle, ch4 yaw, ch5
forward, ch6 lateral; 1100..1900 us, 1500 neutral), the /rc_channel3..5 topics of the paper's
BlueRov-ROS-playground bridge (Section 4.1), which ArduSub takes in MANUAL mode:

    ch4 = 1500 + PID_yaw(ssa(psi_d - psi))                 [us], error in the paper's degrees
    ch3 = 1500 + heave_trim - Kp_heave (z_d - z)            [us], z depth [m], positive down
    ch5 = surge_pwm (constant),  ch6 = 1500

each clamped to 1100..1900. Units of Table 5 (the paper prints none; our reading):

- Yaw: error in degrees, output in microseconds of ch4 offset. Kp = 0.580 us/deg,
  Ki = 0.276 us/(deg s), Kd = 0.812 us/(deg/s). Inside we work in radians, so the gains are
  multiplied by 180/pi (Kp = 33.2 us/rad, Ki = 15.8 us/(rad s), Kd = 46.5 us/(rad/s)).
  Why this reading: ArduSub maps a ch4 offset one-to-one onto the four horizontal thrusters
  (AP_Motors6DOF, yaw factor +-1), and with the constant surge command those thrusters run
  outside the T200 dead band, so even a few microseconds turn the vehicle. Checked on the
  BlueROV2 model at the default surge (ch5 = 1570 us, 0.44 m/s), 20 Hz: a 45 deg heading step
  reaches 90 % in about 1.6 s, overshoots by about 20 deg (the destabilising Munk yaw moment of
  the added masses, (m_22 - m_11) u v, against small gains) and settles within 1 deg; a 90 deg
  error asks for only ~50 us. The other readings fail on the same model: radians ->
  microseconds (0.58 us/rad) cannot hold the heading against the Munk moment at all, and
  radians -> ArduSub's normalised stick (x 400 us) makes the sampled derivative term chatter
  between 1100 and 1900 us at 10-20 Hz (Kd B / I dt > 2 on a 0.28 kg m^2 yaw inertia).
  Table 5 is not Ziegler-Nichols (PAPER_NOTES: classic ZN from K_u = 5.8, T_u = 2.1 s would be
  3.48 / 3.31 / 0.91); we treat the gains as the paper's empirical values.
- Heave: Kp = 300 us/m (the natural reading, kept). Checked against the model: with a
  slightly positive vehicle (B - W = 2 N) and the +-36 us T200 dead band, pure P settles
  ~0.18 m above the set point (the thrusters need ~53 us before they push 1 N each), outside
  the +-0.1 m the issue asks for. `heave_trim_us` is the ch3 offset that holds the net
  buoyancy (an operator trims it in the tank, as the paper tuned its gains there); with it the
  same Kp = 300 us/m holds depth within centimetres. The paper's "surge PID" is a constant
  PWM (Section 3.2.1); ArduSub ch3 > 1500 ascends, hence the minus sign on the depth error.

The guidance gains of Table 5 (LOS Kp = 0.333 1/m, i.e. lookahead Delta = 3 m; sphere of
acceptance R = 3 L_AUV, Eq 23) are kept here too, for whoever builds the LineOfSight.
STOP (Section 3.2.3) sets every channel to neutral and latches until `resume`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..errors import ConfigError
from ..messages import Attitude, Depth, HeadingCommand, RcCommand
from .pid import Pid, PidGains

RAD2DEG = 180.0 / math.pi
BLUEROV2_LENGTH_M = 0.457  # PAPER_NOTES "Guidance": R = 3 L_AUV


@dataclass(frozen=True)
class AuvAutopilotParams:
    """Table 5 gains in the paper's units (suffixes), channel limits and the constant surge PWM."""

    yaw_kp_us_per_deg: float = 0.580
    yaw_ki_us_per_deg_s: float = 0.276
    yaw_kd_us_s_per_deg: float = 0.812
    heave_kp_us_per_m: float = 300.0
    surge_pwm_us: float = 1600.0
    heave_trim_us: float = 0.0
    yaw_i_limit_us: float = 100.0  # anti-windup: |Ki integral| <= this [us]
    los_kp_per_m: float = 0.333
    acceptance_radius_m: float = 3 * BLUEROV2_LENGTH_M
    pwm_min_us: float = 1100.0
    pwm_max_us: float = 1900.0
    neutral_us: float = 1500.0
    frame_id: str = "auv/base_link"

    def __post_init__(self) -> None:
        for k in ("yaw_kp_us_per_deg", "yaw_ki_us_per_deg_s", "yaw_kd_us_s_per_deg", "heave_kp_us_per_m",
                  "surge_pwm_us", "heave_trim_us", "yaw_i_limit_us", "los_kp_per_m", "acceptance_radius_m",
                  "pwm_min_us", "pwm_max_us", "neutral_us"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ConfigError(f"auv autopilot {k} must be a finite number, got {v!r}")
        for k in ("yaw_kp_us_per_deg", "heave_kp_us_per_m", "los_kp_per_m", "acceptance_radius_m"):
            v = getattr(self, k)
            if v <= 0:
                raise ConfigError(f"auv autopilot {k} must be > 0 (a gain of the wrong sign destabilises "
                                  f"the loop), got {v}")
        for k in ("yaw_ki_us_per_deg_s", "yaw_kd_us_s_per_deg", "yaw_i_limit_us"):
            v = getattr(self, k)
            if v < 0:
                raise ConfigError(f"auv autopilot {k} must be >= 0, got {v}")
        if not self.pwm_min_us < self.neutral_us < self.pwm_max_us:
            raise ConfigError(f"auv autopilot needs pwm_min_us < neutral_us < pwm_max_us, got "
                              f"{self.pwm_min_us}, {self.neutral_us}, {self.pwm_max_us}")
        if not self.pwm_min_us <= self.surge_pwm_us <= self.pwm_max_us:
            raise ConfigError(f"auv autopilot surge_pwm_us must be in [{self.pwm_min_us}, {self.pwm_max_us}], "
                              f"got {self.surge_pwm_us}")
        half = min(self.pwm_max_us - self.neutral_us, self.neutral_us - self.pwm_min_us)
        if abs(self.heave_trim_us) >= half:
            raise ConfigError(f"auv autopilot heave_trim_us must be within +-{half} us, got {self.heave_trim_us}")

    @classmethod
    def paper(cls, **changes) -> "AuvAutopilotParams":
        """Table 5 (yaw 0.580 / 0.276 / 0.812, heave 300, LOS 0.333) with optional changes."""
        return cls(**changes)

    def with_(self, **changes) -> "AuvAutopilotParams":
        return replace(self, **changes)

    @property
    def lookahead_m(self) -> float:
        """LOS lookahead Delta = 1 / Kp [m] (Eq 21: Kp = 1/Delta; Table 5: 0.333 -> 3 m)."""
        return 1.0 / self.los_kp_per_m

    @property
    def yaw_gains(self) -> PidGains:
        """The yaw PID in radians: Table 5 gains times 180/pi, output limited to the ch4 offset range."""
        half = min(self.pwm_max_us - self.neutral_us, self.neutral_us - self.pwm_min_us)
        return PidGains(kp=self.yaw_kp_us_per_deg * RAD2DEG, ki=self.yaw_ki_us_per_deg_s * RAD2DEG,
                        kd=self.yaw_kd_us_s_per_deg * RAD2DEG, out_min=-half, out_max=half,
                        i_limit=self.yaw_i_limit_us, angular=True)


class AuvAutopilot:
    """Stateful controller: `update(...) -> RcCommand` each control period; `stop` / `resume`."""

    def __init__(self, params: AuvAutopilotParams | None = None) -> None:
        self.params = params or AuvAutopilotParams.paper()
        self._yaw = Pid(self.params.yaw_gains)
        self.stopped = False

    def reset(self) -> None:
        self._yaw.reset()
        self.stopped = False

    def _clamp(self, pwm: float) -> int:
        p = self.params
        return int(round(min(max(pwm, p.pwm_min_us), p.pwm_max_us)))

    def neutral(self, stamp: float) -> RcCommand:
        n = int(round(self.params.neutral_us))
        return RcCommand(stamp, self.params.frame_id, n, n, n, n)

    def stop(self, stamp: float) -> RcCommand:
        """Section 3.2.3: the AUV stops its thrusters (no DP). Latches until `resume`."""
        self.stopped = True
        self._yaw.reset()
        return self.neutral(stamp)

    def resume(self) -> None:
        self.stopped = False

    def update(self, stamp: float, heading_cmd: float, heading: float, depth_cmd: float, depth: float,
               dt: float) -> RcCommand:
        """RC PWMs for a desired heading [rad, true], heading [rad], desired and actual depth [m], dt [s]."""
        for name, v in (("heading_cmd", heading_cmd), ("heading", heading), ("depth_cmd", depth_cmd),
                        ("depth", depth), ("dt", dt)):
            if not math.isfinite(v):
                raise ConfigError(f"auv autopilot input {name} must be finite, got {v}")
        if self.stopped:
            return self.neutral(stamp)
        p = self.params
        yaw = self._yaw.update(heading_cmd, heading, dt)
        heave = p.heave_trim_us - p.heave_kp_us_per_m * (depth_cmd - depth)
        return RcCommand(stamp, p.frame_id, self._clamp(p.neutral_us + heave), self._clamp(p.neutral_us + yaw),
                         self._clamp(p.surge_pwm_us), int(round(p.neutral_us)))

    def update_msgs(self, cmd: HeadingCommand, attitude: Attitude, depth: Depth, dt: float,
                    depth_cmd: float | None = None) -> RcCommand:
        """Message form: heading (and depth, unless `depth_cmd` is given) from `cmd`, yaw from the AHRS."""
        zc = cmd.depth_m if depth_cmd is None else depth_cmd
        return self.update(max(cmd.stamp, attitude.stamp, depth.stamp), cmd.heading, attitude.yaw, zc,
                           depth.depth_m, dt)
