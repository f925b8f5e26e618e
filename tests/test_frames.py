"""frames: wrapping, rotations and frame conversions (Fossen 2011, Ch. 2), with worked examples."""

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from seatandem import frames

angles = st.floats(-1e4, 1e4, allow_nan=False)


@given(angles)
def test_ssa_range_and_equivalence(a):
    w = frames.ssa(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_ssa_arrays_and_examples():
    np.testing.assert_allclose(frames.ssa(np.array([0.0, 3 * math.pi / 2, -3 * math.pi / 2])),
                               [0.0, -math.pi / 2, math.pi / 2])
    assert frames.ssa(math.radians(350) - math.radians(10)) == math.radians(-20) or math.isclose(
        frames.ssa(math.radians(350) - math.radians(10)), math.radians(-20))


def test_body_to_ned_worked_example():
    # Heading east (psi = 90 deg): a point 5 m ahead is 5 m east; 2 m to starboard is 2 m south.
    ne = frames.body_to_ned_2d([5.0, 2.0], math.pi / 2)
    np.testing.assert_allclose(ne, [-2.0, 5.0], atol=1e-12)


@given(angles, st.floats(-100, 100), st.floats(-100, 100))
def test_body_ned_round_trip(psi, x, y):
    ne = frames.body_to_ned_2d([x, y], psi)
    np.testing.assert_allclose(frames.ned_to_body_2d(ne, psi), [x, y], atol=1e-9)


@given(angles, st.floats(-1.5, 1.5), st.floats(-3, 3))
def test_rot_zyx_is_a_rotation(phi, theta, psi):
    r = frames.rot_zyx(phi, theta, psi)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert math.isclose(np.linalg.det(r), 1.0, rel_tol=1e-12)


def test_rot_zyx_matches_rot2_for_yaw_and_batches():
    psi = np.linspace(-3, 3, 7)
    r3 = frames.rot_zyx(np.zeros(7), np.zeros(7), psi)
    np.testing.assert_allclose(r3[:, :2, :2], frames.rot2(psi), atol=1e-15)


def test_euler_rate_matrix_identity_at_level():
    np.testing.assert_allclose(frames.euler_rate_matrix(0.0, 0.0), np.eye(3))


def test_flu_frd_worked_example_and_involution():
    # A point 1 m to the left and 2 m up in ROS FLU is 1 m to port (-y) and 2 m up (-z) in FRD.
    np.testing.assert_allclose(frames.flu_to_frd([3.0, 1.0, 2.0]), [3.0, -1.0, -2.0])
    v = np.array([[1.0, 2.0, 3.0], [-4.0, 5.0, -6.0]])
    np.testing.assert_allclose(frames.frd_to_flu(frames.flu_to_frd(v)), v)


def test_enu_ned_worked_example():
    # 10 m east, 20 m north, 3 m up (ENU) is 20 m north, 10 m east, 3 m above (NED down = -3).
    np.testing.assert_allclose(frames.enu_to_ned([10.0, 20.0, 3.0]), [20.0, 10.0, -3.0])
    assert math.isclose(frames.heading_ned_to_enu_yaw(math.pi / 2), 0.0, abs_tol=1e-12)  # east
    assert math.isclose(frames.heading_ned_to_enu_yaw(0.0), math.pi / 2)  # north


def test_direction_to_vector_toward_convention():
    np.testing.assert_allclose(frames.direction_to_vector(0.2, 180.0), [-0.2, 0.0], atol=1e-15)
