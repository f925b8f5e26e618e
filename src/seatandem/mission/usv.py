"""The USV's mission state machine (paper Fig 9 and Section 3.2.3, plus ack / re-plan / manual).

States (`UsvState`):

- ``DP_WAIT``: dynamic positioning at the start point while the AUV searches.
- ``TRANSIT``: a /target arrived: a straight-line path from the USV's position at that moment
  to the stand-off point (10 m waypoint spacing, Section 3.2.3) followed by LOS with obstacle
  avoidance.
- ``DP_STANDOFF``: the LOS reached the last waypoint (the circle-of-acceptance stop of
  Section 3.2.3): DP at the stand-off point with the heading of the last leg (Fig 18: the yaw
  settles to the path angle). Done; a newer /target re-plans from here.
- ``MANUAL``: the steering wheel / joystick are in use: the operator's joystick passes
  through and autonomy waits (Fig 9: manual control always wins, Section 4.1's priority levels
  on the display computers). Leaving manual re-plans from the current position.
- ``HOLD``: ground-station "hold": DP at the current position until "resume".
- ``ABORTED``: ground-station "abort": DP hold at the position of the abort (the safe state of
  a boat in a current), final.

Beyond the paper: every /target received is acknowledged with /target_ack (id and stamp), and
a /target newer than the one being served (a later stamp) re-plans the path.

`UsvMission.step(t, ...)` is pure logic; path planning is injected (``planner(start_ne,
target_ne) -> (waypoints (k, 2), standoff (north, east, heading))``) so that the guidance
area's path generator is used, not a copy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..errors import ConfigError
from ..messages import Command, Target, TargetAck

__all__ = ["UsvState", "UsvMission", "UsvDecision", "UsvMissionParams"]


class UsvState(str, Enum):
    DP_WAIT = "DP_WAIT"
    TRANSIT = "TRANSIT"
    DP_STANDOFF = "DP_STANDOFF"
    MANUAL = "MANUAL"
    HOLD = "HOLD"
    ABORTED = "ABORTED"


@dataclass(frozen=True)
class UsvMissionParams:
    """replan_m: a newer /target moved less than this from the served one does not re-plan [m]
    (it is still acknowledged)."""

    replan_m: float = 0.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.replan_m) and self.replan_m >= 0):
            raise ConfigError(f"usv mission replan_m must be >= 0, got {self.replan_m}")


@dataclass(frozen=True)
class UsvDecision:
    """state; path: a NEW path to follow from now on (None: keep the current one);
    dp_setpoint: (north, east, heading) to hold in the DP states (None in TRANSIT / MANUAL);
    ack: a /target_ack to publish now; detail: why the state is what it is."""

    state: UsvState
    path: np.ndarray | None = None
    dp_setpoint: tuple[float, float, float] | None = None
    ack: TargetAck | None = None
    detail: str = ""


class UsvMission:
    """Fig 9, USV side."""

    def __init__(self, planner, start_pose: tuple[float, float, float] | None = None,
                 params: UsvMissionParams | None = None) -> None:
        self.planner = planner
        self.params = params or UsvMissionParams()
        self.state = UsvState.DP_WAIT
        self.detail = "DP while the AUV searches"
        self.dp_setpoint = start_pose  # set from the first pose if None
        self.target: Target | None = None  # the target being served
        self.standoff: tuple[float, float, float] | None = None
        self.path: np.ndarray | None = None
        self.arrival_time = math.nan
        self.target_time = math.nan
        self.replans = 0
        self._last_target_seen: tuple[int, float] | None = None
        self._last_cmd_stamp = -math.inf
        self._before_manual: UsvState | None = None
        self._held_from: UsvState | None = None
        self.transitions: list[tuple[float, str, str]] = []

    def _go(self, t: float, new: UsvState, why: str) -> None:
        if new is not self.state:
            self.transitions.append((t, self.state.value, new.value))
            self.state = new
        self.detail = why

    def _plan(self, pose) -> np.ndarray:
        wps, standoff = self.planner((pose[0], pose[1]), (self.target.north, self.target.east))
        self.path = np.asarray(wps, dtype=float)
        self.standoff = (float(standoff[0]), float(standoff[1]), float(standoff[2]))
        self.replans += 1
        return self.path

    def step(self, t: float, *, pose: tuple[float, float, float] | None, target: Target | None = None,
             path_finished: bool = False, command: Command | None = None, manual: bool = False) -> UsvDecision:
        """One step. pose: the USV's (north, east, heading) estimate (None before the first fix);
        target: the latest /target (depth 1, may repeat); path_finished: the LOS stop criterion;
        command: the latest ground-station command; manual: the wheel / joystick are in use."""
        if self.dp_setpoint is None and pose is not None:
            self.dp_setpoint = (float(pose[0]), float(pose[1]), float(pose[2]))
        new_path = None
        ack = None
        # ground station
        if command is not None and command.stamp > self._last_cmd_stamp and command.vehicle in ("usv", "all"):
            self._last_cmd_stamp = command.stamp
            c = command.command
            if c == "abort" and self.state is not UsvState.ABORTED:
                if pose is not None:
                    self.dp_setpoint = (float(pose[0]), float(pose[1]), float(pose[2]))
                self._go(t, UsvState.ABORTED, "ground station abort: DP hold")
            elif c == "hold" and self.state not in (UsvState.ABORTED, UsvState.HOLD, UsvState.MANUAL):
                self._held_from = self.state
                if pose is not None:
                    self._hold_point = (float(pose[0]), float(pose[1]), float(pose[2]))
                self._go(t, UsvState.HOLD, "ground station hold")
            elif c == "resume" and self.state is UsvState.HOLD:
                back = self._held_from or UsvState.DP_WAIT
                if back is UsvState.TRANSIT and pose is not None and self.target is not None:
                    new_path = self._plan(pose)
                self._go(t, back, "ground station resume")
        # manual always wins (except after an abort: the boat stays safe until the operator takes it)
        if manual and self.state is not UsvState.MANUAL:
            self._before_manual = self.state
            self._go(t, UsvState.MANUAL, "manual control (wheel / joystick)")
        elif not manual and self.state is UsvState.MANUAL:
            back = self._before_manual or UsvState.DP_WAIT
            if back in (UsvState.TRANSIT, UsvState.DP_STANDOFF) and pose is not None and self.target is not None:
                new_path = self._plan(pose)
                back = UsvState.TRANSIT
            elif back in (UsvState.DP_WAIT, UsvState.HOLD) and pose is not None:
                self.dp_setpoint = (float(pose[0]), float(pose[1]), float(pose[2]))
            self._go(t, back, "back from manual control")
        # /target: acknowledge every copy; serve a newer one
        if target is not None:
            key = (int(target.target_id), float(target.stamp))
            if key != self._last_target_seen:
                self._last_target_seen = key
                ack = TargetAck(stamp=float(t), frame_id="usv", target_id=key[0], target_stamp=key[1])
                newer = self.target is None or target.stamp > self.target.stamp
                if newer and self.state not in (UsvState.ABORTED,):
                    moved = self.target is None or math.hypot(target.north - self.target.north,
                                                              target.east - self.target.east) > self.params.replan_m
                    first = self.target is None
                    self.target = target
                    if first:
                        self.target_time = t
                    if moved and self.state in (UsvState.DP_WAIT, UsvState.TRANSIT, UsvState.DP_STANDOFF) \
                            and pose is not None:
                        new_path = self._plan(pose)
                        self.arrival_time = math.nan if not first else self.arrival_time
                        self._go(t, UsvState.TRANSIT, f"path to target {target.target_id}")
                    elif moved and self.state in (UsvState.MANUAL, UsvState.HOLD):
                        # served on return: manual/hold resume re-plans toward self.target
                        if self.state is UsvState.MANUAL:
                            self._before_manual = UsvState.TRANSIT
                        else:
                            self._held_from = UsvState.TRANSIT
        if self.state is UsvState.TRANSIT and path_finished and new_path is None:
            self.arrival_time = t
            self._go(t, UsvState.DP_STANDOFF, "at the stand-off point: DP")
        sp = None
        if self.state is UsvState.DP_STANDOFF:
            sp = self.standoff
        elif self.state is UsvState.DP_WAIT or self.state is UsvState.ABORTED:
            sp = self.dp_setpoint
        elif self.state is UsvState.HOLD:
            sp = getattr(self, "_hold_point", self.dp_setpoint)
        return UsvDecision(self.state, new_path, sp, ack, self.detail)
