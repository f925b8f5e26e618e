"""guidance.avoidance: safety boundary boxes (paper ref [10]) and detour planning."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from seatandem.errors import ConfigError
from seatandem.guidance.avoidance import (AvoidancePlanner, hull_clearance, safety_box, segment_hits_box)
from seatandem.guidance.paths import straight_line
from seatandem.messages import Obstacle

PATH = straight_line((0, 0), (200, 0))


def ob(n, e, hn=1.0, he=1.0, i=0):
    return Obstacle(stamp=0.0, frame_id="ned", north=n, east=e, half_north_m=hn, half_east_m=he, obstacle_id=i)


def _legs_clear(plan, obstacles, planner):
    for o in obstacles:
        box = safety_box(o, planner.inflation_m)
        for a, b in zip(plan[:-1], plan[1:]):
            h = segment_hits_box(a, b, box)
            if h is not None and h[1] - h[0] > 1e-9:
                return False
    return True


def test_safety_box_is_inflated_by_half_width_and_margin():
    # 1.25 m (half of the 8 m boat's 2.5 m beam) + 4 m margin around a 2 x 3 m obstacle
    box = safety_box(ob(50, 2, 1.0, 1.5), AvoidancePlanner().inflation_m)
    assert box == pytest.approx((50 - 6.25, 50 + 6.25, 2 - 6.75, 2 + 6.75))


def test_no_obstacle_keeps_the_path():
    plan = AvoidancePlanner().plan((0, 0), PATH, [])
    assert np.allclose(plan, PATH)


def test_detour_around_an_obstacle_on_the_path_rejoins_it():
    pl = AvoidancePlanner()
    obs = [ob(100, 0.5, 2, 2)]
    plan = pl.plan((0, 0), PATH, obs)
    assert _legs_clear(plan, obs, pl)
    assert plan[0].tolist() == [0, 0] and plan[-1].tolist() == [200, 0]
    # slightly to starboard of the path: the smaller deviation is to port (east < 0)
    assert plan[:, 1].min() < -5.0 and plan[:, 1].max() <= 1e-9
    # it rejoins: the last part of the path is the original line
    assert np.all(plan[plan[:, 0] > 160, 1] == 0.0)
    # legs stay longer than the LOS acceptance radius (no cascading switches, Eq 24)
    assert np.hypot(*np.diff(plan, axis=0).T).min() > pl.acceptance_radius_m


def test_side_with_more_free_water():
    pl = AvoidancePlanner()
    # on the path slightly to starboard, but a second obstacle crowds the port side
    obs = [ob(100, 0.5, 2, 2, 0), ob(100, -14.0, 2, 2, 1)]
    plan = pl.plan((0, 0), PATH, obs)
    assert _legs_clear(plan, obs, pl)
    assert plan[:, 1].max() > 5.0  # went to starboard, the open side


def test_replans_only_when_obstacles_appear_or_move():
    pl = AvoidancePlanner()
    first = pl.update((0, 0), PATH, [ob(100, 0)])
    assert first is not None
    assert pl.update((5, 0), PATH, [ob(100.2, 0.1)]) is None  # moved less than move_tol_m
    moved = pl.update((5, 0), PATH, [ob(100, 6.0)])
    assert moved is not None
    # the box moved 6 m to starboard: its port edge is now at 6 - 1 - 5.25 = -0.25 m, so the
    # detour just clears it (-0.30 m) instead of the first plan's -6.30 m
    assert first[:, 1].min() == pytest.approx(-6.30) and moved[:, 1].min() == pytest.approx(-0.30)
    assert pl.update((5, 0), PATH, [ob(100, 6.0), ob(150, 0)]) is not None  # a new one appeared


def test_vehicle_inside_margin_still_gets_a_way_out():
    pl = AvoidancePlanner()
    o = ob(100, 4.0, 2, 2)
    plan = pl.plan((99.0, -1.0), PATH, [o])  # 3 m from the box edge, inside its 5.25 m margin
    assert plan[0].tolist() == [99.0, -1.0]
    assert pl.ignored == []
    assert plan[-1].tolist() == [200, 0]


def test_goal_inside_a_box_is_ignored_and_listed():
    pl = AvoidancePlanner()
    plan = pl.plan((0, 0), PATH, [ob(199, 0)])
    assert pl.ignored == [0] and plan[-1].tolist() == [200, 0]


def test_hull_clearance_worked_example():
    o = ob(100, 0, 1, 1)
    # abeam 10 m east, heading north: 10 - 1 (box) - 1.25 (half beam) = 7.75 m
    assert hull_clearance([100], [10], [0.0], o, 8.0, 1.25) == pytest.approx(7.75)
    # heading east, bow toward the box: 10 - 1 - 4 (half length) = 5 m
    assert hull_clearance([100], [10], [-math.pi / 2], o, 8.0, 1.25) == pytest.approx(5.0, abs=1e-6)
    assert hull_clearance([100], [0], [0.0], o, 8.0, 1.25) == 0.0


def test_bad_config():
    with pytest.raises(ConfigError, match="margin_m"):
        AvoidancePlanner(margin_m=-1.0)
    with pytest.raises(ConfigError, match="position"):
        AvoidancePlanner().plan((float("nan"), 0), PATH, [])


@settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(40, 170), st.floats(-8, 8), st.floats(0.5, 3), st.floats(0.5, 3)),
                min_size=1, max_size=5))
def test_planned_legs_never_cross_a_safety_box(specs):
    # with every obstacle known, no leg of the plan enters any inflated box
    pl = AvoidancePlanner()
    obs = [ob(n, e, hn, he, i) for i, (n, e, hn, he) in enumerate(specs)]
    plan = pl.plan((0, 0), PATH, obs)
    assert plan[-1].tolist() == [200, 0]
    assert _legs_clear(plan, [o for k, o in enumerate(obs) if k not in pl.ignored], pl)
