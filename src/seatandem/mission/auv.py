"""The AUV's mission state machine (paper Fig 9 and Section 3.2.3, plus the /target hand-shake).

States (`AuvState`):

- ``IDLE``: waiting for the coverage path (/path_coverage) and the start time.
- ``COVERAGE``: path following on /path_coverage (LOS + yaw/heave controllers).
- ``TARGET_FOUND``: a confirmed sonar target: thrusters STOP (neutral PWM, Section 3.2.3: the AUV
  has no DP, it "stops its thrusters"), /target is published (NED and WGS84) and repeated every
  ``repeat_period_s`` until the USV acknowledges it (beyond the paper: one lost message
  cannot stall the mission). While stopped the sonar keeps sweeping; when the confirmed
  estimate of the same track moves more than ``retarget_m`` a newer /target is sent (the USV
  re-plans); other tracks do not replace it.
- ``NO_TARGET``: the end of the coverage path without a target: STOP and report no target.
- ``HOLD``: a ground-station "hold": STOP until "resume" (back to the state held from).
- ``ABORTED``: a ground-station "abort": STOP (thrusters neutral; the positively buoyant
  BlueROV2 rises to the surface), final.

`AuvMission.step(t, ...)` is pure logic on plain inputs (no I/O, no simulation); the stack
node wraps it with topics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import Enum

from ..errors import ConfigError
from ..messages import Command, Target, TargetAck

__all__ = ["AuvState", "AuvMissionParams", "AuvMission", "AuvDecision"]


class AuvState(str, Enum):
    IDLE = "IDLE"
    COVERAGE = "COVERAGE"
    TARGET_FOUND = "TARGET_FOUND"
    NO_TARGET = "NO_TARGET"
    HOLD = "HOLD"
    ABORTED = "ABORTED"


#: States in which the thrusters are neutral (STOP).
STOPPED = (AuvState.IDLE, AuvState.TARGET_FOUND, AuvState.NO_TARGET, AuvState.HOLD, AuvState.ABORTED)


@dataclass(frozen=True)
class AuvMissionParams:
    """start_s: when COVERAGE may begin [s]; repeat_period_s: /target repeat period until acked [s];
    retarget_m: a moved estimate that triggers a newer /target [m]; max_repeats: give up after
    this many sends of one target (0: never)."""

    start_s: float = 0.0
    repeat_period_s: float = 2.0
    retarget_m: float = 1.0
    max_repeats: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start_s) and self.start_s >= 0):
            raise ConfigError(f"auv mission start_s must be >= 0, got {self.start_s}")
        if not (math.isfinite(self.repeat_period_s) and self.repeat_period_s > 0):
            raise ConfigError(f"auv mission repeat_period_s must be > 0, got {self.repeat_period_s}")
        if not (self.retarget_m > 0):
            raise ConfigError(f"auv mission retarget_m must be > 0, got {self.retarget_m}")
        if self.max_repeats < 0:
            raise ConfigError(f"auv mission max_repeats must be >= 0, got {self.max_repeats}")


@dataclass(frozen=True)
class AuvDecision:
    """What the mission wants this step: its state, whether to follow the path (else STOP),
    and a /target to publish now (None: nothing)."""

    state: AuvState
    follow: bool
    target: Target | None = None
    detail: str = ""


class AuvMission:
    """Fig 9, AUV side. ``to_wgs84(north, east, down) -> (lat, lon)`` fills /target's WGS84."""

    def __init__(self, params: AuvMissionParams | None = None, to_wgs84=None) -> None:
        self.params = params or AuvMissionParams()
        self.to_wgs84 = to_wgs84
        self.state = AuvState.IDLE
        self.detail = ""
        self.has_path = False
        self.target: Target | None = None  # the latest target sent
        self.acked = False
        self.sends = 0
        self.detect_time = math.nan
        self._next_send = -math.inf
        self._held_from: AuvState | None = None
        self._last_cmd_stamp = -math.inf
        self._track_id: int | None = None
        self.transitions: list[tuple[float, str, str]] = []

    # ------------------------------------------------------------------ helpers
    def _go(self, t: float, new: AuvState, why: str) -> None:
        if new is not self.state:
            self.transitions.append((t, self.state.value, new.value))
            self.state = new
            self.detail = why

    def _make_target(self, t: float, c: Target) -> Target:
        lat = lon = math.nan
        if self.to_wgs84 is not None:
            lat, lon = self.to_wgs84(c.north, c.east, c.down)
        tid = self.target.target_id if self.target is not None else max(int(c.target_id), 1)
        return replace(c, stamp=float(t), frame_id="ned", lat_deg=float(lat), lon_deg=float(lon), target_id=tid)

    def _command(self, t: float, cmd: Command | None) -> None:
        if cmd is None or cmd.stamp <= self._last_cmd_stamp or cmd.vehicle not in ("auv", "all"):
            return
        self._last_cmd_stamp = cmd.stamp
        c = cmd.command
        if c == "abort":
            self._go(t, AuvState.ABORTED, "ground station abort")
        elif c == "hold" and self.state not in (AuvState.ABORTED, AuvState.HOLD):
            self._held_from = self.state
            self._go(t, AuvState.HOLD, "ground station hold")
        elif c == "resume" and self.state is AuvState.HOLD:
            self._go(t, self._held_from or AuvState.IDLE, "ground station resume")

    # ------------------------------------------------------------------ step
    def step(self, t: float, *, path_available: bool, path_finished: bool, confirmed: list[Target] | None = None,
             ack: TargetAck | None = None, command: Command | None = None) -> AuvDecision:
        """One mission step at time t [s].

        path_available: /path_coverage has arrived; path_finished: the LOS reached the last
        waypoint (Section 3.2.3 stop criterion); confirmed: the detector's confirmed targets
        (NED); ack: the latest /target_ack; command: the latest ground-station command.
        """
        p = self.params
        self.has_path = self.has_path or path_available
        self._command(t, command)
        if ack is not None and self.target is not None and not self.acked:
            if ack.target_id == self.target.target_id and abs(ack.target_stamp - self.target.stamp) < 1e-6:
                self.acked = True
        s = self.state
        if s is AuvState.IDLE:
            if self.has_path and t >= p.start_s:
                self._go(t, AuvState.COVERAGE, "coverage path following")
        s = self.state
        if s in (AuvState.COVERAGE, AuvState.TARGET_FOUND) and confirmed:
            best = self._pick(confirmed)
            if best is None:
                pass
            elif s is AuvState.COVERAGE:
                self._track_id = best.target_id
                self.target = self._make_target(t, best)
                self.acked, self.sends, self._next_send = False, 0, t
                self.detect_time = t
                self._go(t, AuvState.TARGET_FOUND, f"target {self.target.target_id} confirmed")
            elif self.target is not None and math.hypot(best.north - self.target.north,
                                                        best.east - self.target.east) > p.retarget_m:
                self.target = self._make_target(t, best)
                self.acked, self.sends, self._next_send = False, 0, t
        if self.state is AuvState.COVERAGE and path_finished:
            self._go(t, AuvState.NO_TARGET, "end of the coverage path, no target")
        out = None
        if self.target is not None and not self.acked and self.state is not AuvState.ABORTED \
                and t >= self._next_send and (p.max_repeats == 0 or self.sends < p.max_repeats):
            out = self.target
            self.sends += 1
            self._next_send = t + p.repeat_period_s
        st = self.state
        return AuvDecision(st, st is AuvState.COVERAGE, out, self.detail)

    def _pick(self, confirmed: list[Target]) -> Target | None:
        """While searching: the target with most confirmations, then hits. Once one is found, only
        that track refines it (None while it is not confirmed): a stopped BlueROV2 rises and drifts,
        and another track then (surface clutter, a new view of the mooring) must not replace the
        target the AUV stopped for."""
        if self._track_id is not None:
            for c in confirmed:
                if c.target_id == self._track_id:
                    return c
            return None
        return max(confirmed, key=lambda c: (c.confirmations, c.hits, -c.target_id))
