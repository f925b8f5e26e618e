"""mission.auv: the AUV side of Fig 9 (Section 3.2.3) and the /target hand-shake (beyond the paper)."""

from __future__ import annotations

import math

import pytest

from seatandem.errors import ConfigError
from seatandem.messages import Command, Target, TargetAck
from seatandem.mission.auv import AuvMission, AuvMissionParams, AuvState


def _t(n=10.0, e=5.0, tid=3):
    return Target(0.0, "ned", n, e, target_id=tid, confirmations=3, hits=9)


def test_idle_then_coverage_when_path_arrives():
    m = AuvMission()
    d = m.step(0.0, path_available=False, path_finished=False)
    assert d.state is AuvState.IDLE and not d.follow
    d = m.step(0.1, path_available=True, path_finished=False)
    assert d.state is AuvState.COVERAGE and d.follow


def test_start_time_respected():
    m = AuvMission(AuvMissionParams(start_s=5.0))
    assert m.step(1.0, path_available=True, path_finished=False).state is AuvState.IDLE
    assert m.step(5.0, path_available=True, path_finished=False).state is AuvState.COVERAGE


def test_target_stops_and_repeats_until_acked():
    m = AuvMission(AuvMissionParams(repeat_period_s=2.0), to_wgs84=lambda n, e, d: (61.0 + n * 1e-5, 23.0 + e * 1e-5))
    m.step(0.0, path_available=True, path_finished=False)
    d = m.step(1.0, path_available=True, path_finished=False, confirmed=[_t()])
    assert d.state is AuvState.TARGET_FOUND and not d.follow  # Section 3.2.3: STOP
    assert d.target is not None and d.target.stamp == 1.0 and d.target.lat_deg == pytest.approx(61.0001)
    sent = [d.target]
    for k in range(2, 12):
        d = m.step(k * 0.5, path_available=True, path_finished=False)
        if d.target is not None:
            sent.append(d.target)
    assert len(sent) >= 3 and all(s.target_id == sent[0].target_id for s in sent)  # repeated every 2 s
    ack = TargetAck(7.0, "usv", sent[0].target_id, sent[0].stamp)
    m.step(7.0, path_available=True, path_finished=False, ack=ack)
    assert m.acked
    assert all(m.step(7.0 + k, path_available=True, path_finished=False).target is None for k in range(1, 6))


def test_wrong_ack_is_ignored():
    m = AuvMission()
    m.step(0.0, path_available=True, path_finished=False)
    d = m.step(1.0, path_available=True, path_finished=False, confirmed=[_t()])
    m.step(1.1, path_available=True, path_finished=False, ack=TargetAck(1.1, "usv", d.target.target_id, 0.5))
    assert not m.acked


def test_moved_estimate_sends_newer_target():
    m = AuvMission(AuvMissionParams(retarget_m=1.0))
    m.step(0.0, path_available=True, path_finished=False)
    d1 = m.step(1.0, path_available=True, path_finished=False, confirmed=[_t(10, 5)])
    m.step(1.2, path_available=True, path_finished=False, ack=TargetAck(1.2, "usv", d1.target.target_id, 1.0))
    d = m.step(3.0, path_available=True, path_finished=False, confirmed=[_t(10.3, 5.0)])
    assert d.target is None  # within retarget_m
    d = m.step(5.0, path_available=True, path_finished=False, confirmed=[_t(12.0, 5.0)])
    assert d.target is not None and d.target.stamp == 5.0 and d.target.north == 12.0 and not m.acked


def test_other_track_does_not_replace_the_found_target():
    # once stopped, the BlueROV2 rises and drifts: a new confirmed track (surface clutter) with more
    # confirmations must not move the target the AUV stopped for; its own track still refines it
    m = AuvMission(AuvMissionParams(retarget_m=1.0))
    m.step(0.0, path_available=True, path_finished=False)
    d1 = m.step(1.0, path_available=True, path_finished=False, confirmed=[_t(10, 5, tid=1)])
    m.step(1.2, path_available=True, path_finished=False, ack=TargetAck(1.2, "usv", d1.target.target_id, 1.0))
    ghost = Target(0.0, "ned", 14.0, 8.0, target_id=2, confirmations=9, hits=30)
    assert m.step(3.0, path_available=True, path_finished=False, confirmed=[ghost]).target is None
    assert m.step(5.0, path_available=True, path_finished=False, confirmed=[ghost, _t(10.2, 5, tid=1)]).target is None
    assert (m.target.north, m.target.east) == (10.0, 5.0)
    d = m.step(7.0, path_available=True, path_finished=False, confirmed=[ghost, _t(11.5, 5, tid=1)])
    assert d.target is not None and d.target.north == 11.5


def test_end_of_path_without_target_is_no_target():
    m = AuvMission()
    m.step(0.0, path_available=True, path_finished=False)
    d = m.step(50.0, path_available=True, path_finished=True)
    assert d.state is AuvState.NO_TARGET and not d.follow and d.target is None


def test_abort_is_final_and_hold_resume():
    m = AuvMission()
    m.step(0.0, path_available=True, path_finished=False)
    d = m.step(1.0, path_available=True, path_finished=False, command=Command(1.0, "gcs", "auv", "hold"))
    assert d.state is AuvState.HOLD and not d.follow
    d = m.step(2.0, path_available=True, path_finished=False, command=Command(2.0, "gcs", "auv", "resume"))
    assert d.state is AuvState.COVERAGE
    d = m.step(3.0, path_available=True, path_finished=False, command=Command(3.0, "gcs", "all", "abort"))
    assert d.state is AuvState.ABORTED
    d = m.step(4.0, path_available=True, path_finished=False, confirmed=[_t()],
               command=Command(4.0, "gcs", "auv", "resume"))
    assert d.state is AuvState.ABORTED and d.target is None
    # a command for the other vehicle is not ours
    m2 = AuvMission()
    m2.step(0.0, path_available=True, path_finished=False)
    assert m2.step(1.0, path_available=True, path_finished=False,
                   command=Command(1.0, "gcs", "usv", "abort")).state is AuvState.COVERAGE


def test_params_validated():
    with pytest.raises(ConfigError):
        AuvMissionParams(repeat_period_s=0)
    with pytest.raises(ConfigError):
        AuvMissionParams(start_s=-1)
    assert math.isnan(AuvMission().detect_time)
