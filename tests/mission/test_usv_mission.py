"""mission.usv: the USV side of Fig 9 (Section 3.2.3): DP wait, transit, DP at the stand-off, manual, abort, re-plan."""

from __future__ import annotations

import math

import numpy as np

from seatandem.messages import Command, Target
from seatandem.mission.usv import UsvMission, UsvState


def planner(start, target):
    s, t = np.asarray(start, float), np.asarray(target, float)
    chi = math.atan2(t[1] - s[1], t[0] - s[0])
    end = t - 5.0 * np.array([math.cos(chi), math.sin(chi)])
    return np.array([s, end]), (end[0], end[1], chi)


def _target(stamp=1.0, n=30.0, e=0.0, tid=1):
    return Target(stamp, "ned", n, e, target_id=tid)


def test_dp_wait_holds_start():
    m = UsvMission(planner, (1.0, 2.0, 0.5))
    d = m.step(0.0, pose=(1.2, 2.1, 0.4))
    assert d.state is UsvState.DP_WAIT and d.dp_setpoint == (1.0, 2.0, 0.5) and d.path is None


def test_target_plans_acks_and_arrives():
    m = UsvMission(planner, (0.0, 0.0, 0.0))
    d = m.step(1.0, pose=(0.0, 0.0, 0.0), target=_target())
    assert d.state is UsvState.TRANSIT and d.path is not None and d.ack is not None
    assert d.ack.target_id == 1 and d.ack.target_stamp == 1.0
    assert d.dp_setpoint is None
    # a repeat of the same /target is acknowledged once (depth 1: the same copy is not re-acked)
    d = m.step(1.1, pose=(0.5, 0.0, 0.0), target=_target())
    assert d.ack is None and d.path is None
    # a repeated copy (same id, same stamp) that arrives again after a loss is not a new target
    d = m.step(20.0, pose=(24.0, 0.0, 0.0), path_finished=True)
    assert d.state is UsvState.DP_STANDOFF and d.dp_setpoint[:2] == (25.0, 0.0)
    assert m.arrival_time == 20.0


def test_newer_target_replans():
    m = UsvMission(planner, (0.0, 0.0, 0.0))
    m.step(1.0, pose=(0.0, 0.0, 0.0), target=_target(1.0, 30.0, 0.0))
    d = m.step(5.0, pose=(5.0, 0.0, 0.0), target=_target(4.0, 30.0, 10.0))
    assert d.path is not None and d.ack.target_stamp == 4.0 and m.replans == 2
    assert d.path[0].tolist() == [5.0, 0.0]
    # an older copy arriving late does not re-plan but is acknowledged
    d = m.step(6.0, pose=(6.0, 0.0, 0.0), target=_target(1.0, 30.0, 0.0))
    assert d.path is None and d.ack is not None and m.target.stamp == 4.0
    # after arrival, a newer target re-plans from DP
    m.step(30.0, pose=(24.0, 8.0, 0.0), path_finished=True)
    d = m.step(31.0, pose=(24.0, 8.0, 0.0), target=_target(30.0, 50.0, 8.0))
    assert d.state is UsvState.TRANSIT and d.path is not None


def test_stale_finished_flag_does_not_end_new_path():
    m = UsvMission(planner, (0.0, 0.0, 0.0))
    d = m.step(1.0, pose=(0.0, 0.0, 0.0), target=_target(), path_finished=True)
    assert d.state is UsvState.TRANSIT


def test_manual_always_wins_and_returns_with_replan():
    m = UsvMission(planner, (0.0, 0.0, 0.0))
    m.step(1.0, pose=(0.0, 0.0, 0.0), target=_target())
    d = m.step(2.0, pose=(1.0, 0.0, 0.0), manual=True)
    assert d.state is UsvState.MANUAL and d.dp_setpoint is None
    d = m.step(3.0, pose=(2.0, 1.0, 0.0), manual=True, path_finished=True)
    assert d.state is UsvState.MANUAL
    d = m.step(4.0, pose=(3.0, 1.0, 0.0), manual=False)
    assert d.state is UsvState.TRANSIT and d.path is not None and d.path[0].tolist() == [3.0, 1.0]
    # manual while waiting: back to DP where the operator left the boat
    m2 = UsvMission(planner, (0.0, 0.0, 0.0))
    m2.step(0.0, pose=(0.0, 0.0, 0.0), manual=True)
    d = m2.step(1.0, pose=(4.0, 4.0, 1.0), manual=False)
    assert d.state is UsvState.DP_WAIT and d.dp_setpoint == (4.0, 4.0, 1.0)


def test_target_during_manual_is_served_after():
    m = UsvMission(planner, (0.0, 0.0, 0.0))
    m.step(0.0, pose=(0.0, 0.0, 0.0), manual=True)
    d = m.step(1.0, pose=(0.0, 0.0, 0.0), manual=True, target=_target())
    assert d.state is UsvState.MANUAL and d.ack is not None
    d = m.step(2.0, pose=(1.0, 0.0, 0.0), manual=False)
    assert d.state is UsvState.TRANSIT and d.path is not None


def test_abort_holds_position_and_is_final():
    m = UsvMission(planner, (0.0, 0.0, 0.0))
    m.step(1.0, pose=(0.0, 0.0, 0.0), target=_target())
    d = m.step(2.0, pose=(3.0, 0.5, 0.1), command=Command(2.0, "gcs", "all", "abort"))
    assert d.state is UsvState.ABORTED and d.dp_setpoint == (3.0, 0.5, 0.1)
    d = m.step(3.0, pose=(3.0, 0.5, 0.1), target=_target(3.0, 40.0, 0.0))
    assert d.state is UsvState.ABORTED and d.path is None and d.ack is not None


def test_hold_and_resume():
    m = UsvMission(planner, (0.0, 0.0, 0.0))
    m.step(1.0, pose=(0.0, 0.0, 0.0), target=_target())
    d = m.step(2.0, pose=(2.0, 0.0, 0.0), command=Command(2.0, "gcs", "usv", "hold"))
    assert d.state is UsvState.HOLD and d.dp_setpoint[:2] == (2.0, 0.0)
    d = m.step(3.0, pose=(2.2, 0.0, 0.0), command=Command(3.0, "gcs", "usv", "resume"))
    assert d.state is UsvState.TRANSIT and d.path is not None
