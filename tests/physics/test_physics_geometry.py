"""Exact geometry: layout against Eq. 5, Jacobian, forward kinematics, acceleration bias."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.geometry import (
    KinematicsError,
    actuator_geometry,
    actuator_strokes,
    forward_kinematics,
    rotation_matrix,
    rotation_matrix_second_rate,
    rotation_rate_matrices,
    stroke_acceleration_bias,
    stroke_jacobian,
)
from ehst.physics.kinematics import (
    ACTUATORS,
    AXES,
    PAPER_DECOMPOSITION,
    PAPER_SYNTHESIS,
    decomposition_matrix,
    internal_force_projector,
    synthesis_matrix,
)
from ehst.physics.parameters import PlantParameters

P = PlantParameters()
GEO = actuator_geometry(P)
R = P.rotation_scale  # 0.32 m


def numerical_jacobian(pose, step=1e-7):
    jac = np.empty((8, 6))
    for k in range(6):
        e = np.zeros(6)
        e[k] = step
        jac[:, k] = (actuator_strokes(pose + e, GEO) - actuator_strokes(pose - e, GEO)) / (2 * step)
    return jac


def test_lever_arm_is_half_the_hinge_spacing():
    assert R == pytest.approx(0.32)


def test_the_mapping_matrices_are_eqs_5_to_7_written_out():
    # Eq. 7 by hand: x1 = X + Rz, x2 = X - Rz, y1 = Y + Rz, y2 = Y - Rz, z1 = Z + Rx - Ry,
    # z2 = Z - Rx - Ry, z3 = Z - Rx + Ry, z4 = Z + Rx + Ry (rotations as stroke, m)
    j = np.array([[1, 0, 0, 0, 0, 1], [1, 0, 0, 0, 0, -1], [0, 1, 0, 0, 0, 1],
                  [0, 1, 0, 0, 0, -1], [0, 0, 1, 1, -1, 0], [0, 0, 1, -1, -1, 0],
                  [0, 0, 1, -1, 1, 0], [0, 0, 1, 1, 1, 0]], dtype=float)
    # Eq. 5/6 by hand: X = (x1 + x2) / 2, Y = (y1 + y2) / 2, Z = (z1 + z2 + z3 + z4) / 4,
    # Rx = (z1 - z2 - z3 + z4) / 4, Ry = (-z1 - z2 + z3 + z4) / 4, Rz = (x1 - x2 + y1 - y2) / 4
    q = 0.25
    j_t = np.array([[0.5, 0.5, 0, 0, 0, 0, 0, 0], [0, 0, 0.5, 0.5, 0, 0, 0, 0],
                    [0, 0, 0, 0, q, q, q, q], [0, 0, 0, 0, q, -q, -q, q],
                    [0, 0, 0, 0, -q, -q, q, q], [q, -q, q, -q, 0, 0, 0, 0]])
    assert ACTUATORS == ("x1", "x2", "y1", "y2", "z1", "z2", "z3", "z4")
    assert AXES == ("X", "Y", "Z", "Rx", "Ry", "Rz")
    assert np.array_equal(PAPER_DECOMPOSITION, j) and np.array_equal(PAPER_SYNTHESIS, j_t)
    # in SI, rotations in rad with the lever arm r = 0.32 m (the default argument)
    rad = np.array([1, 1, 1, R, R, R])
    for synthesis, decomposition in ((synthesis_matrix(), decomposition_matrix()),
                                     (synthesis_matrix(R), decomposition_matrix(R))):
        assert_allclose(synthesis, j_t / rad[:, None], rtol=1e-15, atol=0)
        assert_allclose(decomposition, j * rad, rtol=1e-15, atol=0)
    # what no DOF moves: the scissor x1 - x2 - y1 + y2 and the twist z1 - z2 + z3 - z4
    projector = internal_force_projector()
    assert_allclose(projector, np.eye(8) - j @ j_t, rtol=0, atol=1e-15)
    scissor = np.array([1, -1, -1, 1, 0, 0, 0, 0]) / 2
    twist = np.array([0, 0, 0, 0, 1, -1, 1, -1]) / 2
    assert_allclose(projector, np.outer(scissor, scissor) + np.outer(twist, twist),
                    rtol=0, atol=1e-15)


def test_synthesis_times_decomposition_is_identity():
    # J_t J = I (6x6) and J = pinv(J_t): the paper's Eqs. 6 and 7, in SI
    assert_allclose(synthesis_matrix(R) @ decomposition_matrix(R), np.eye(6), atol=1e-15)
    assert_allclose(np.linalg.pinv(synthesis_matrix(R)), decomposition_matrix(R), atol=1e-12)


def test_small_angle_jacobian_equals_decomposition_matrix():
    assert_allclose(stroke_jacobian(np.zeros(6), GEO), decomposition_matrix(R), atol=1e-15)
    # and by finite differences of the exact strokes (independent of stroke_jacobian);
    # central differences with a 1e-7 step: truncation ~1e-14, rounding ~1e-9
    assert_allclose(numerical_jacobian(np.zeros(6)), decomposition_matrix(R), atol=1e-8)


@pytest.mark.parametrize(
    ("dof", "row"),
    [(3, 3), (4, 4), (5, 5)],
    ids=["Rx", "Ry", "Rz"],
)
def test_eq5_rotation_rows_give_lever_arm_times_angle(dof, row):
    # Eq. 5 applied to the strokes of a tiny rotation returns r * angle (paper units)
    angle = 1e-6
    pose = np.zeros(6)
    pose[dof] = angle
    paper_pose = PAPER_SYNTHESIS @ actuator_strokes(pose, GEO)
    # second-order geometry terms are ~angle^2 * 0.7 m = 7e-13 m
    assert_allclose(paper_pose[row], R * angle, atol=1e-12)
    assert_allclose(np.delete(paper_pose, row), 0.0, atol=1e-12)


def test_pure_heave_closed_form():
    z = 0.01
    strokes = actuator_strokes(np.array([0, 0, z, 0, 0, 0.0]), GEO)
    length = P.actuator_length
    assert_allclose(strokes[4:], z, atol=1e-15)  # vertical actuators: exactly the heave
    # horizontal ones swing: sqrt(L^2 + z^2) - L (Pythagoras)
    assert_allclose(strokes[:4], math.hypot(length, z) - length, rtol=1e-9)


def test_exact_jacobian_matches_finite_differences_at_a_finite_pose():
    pose = np.array([0.015, -0.012, 0.018, 0.02, -0.015, 0.018])
    assert_allclose(stroke_jacobian(pose, GEO), numerical_jacobian(pose), atol=1e-8)


@pytest.mark.parametrize("seed", [0, 1, 2, 3], ids=lambda s: f"seed{s}")
def test_forward_kinematics_round_trip(seed):
    rng = np.random.default_rng(seed)
    pose = np.concatenate([rng.uniform(-0.02, 0.02, 3), rng.uniform(-0.02, 0.02, 3)])
    back = forward_kinematics(actuator_strokes(pose, GEO), GEO)
    # Gauss-Newton to 1e-13 m per update; 1e-12 m / 1e-12 rad
    assert_allclose(back, pose, atol=1e-12)


def test_forward_kinematics_from_a_given_start():
    pose = np.array([0.01, 0.0, -0.02, 0.0, 0.01, 0.0])
    back = forward_kinematics(actuator_strokes(pose, GEO), GEO, initial_pose=np.zeros(6))
    assert_allclose(back, pose, atol=1e-12)


def test_forward_kinematics_rejects_bad_strokes():
    with pytest.raises(KinematicsError, match="8 finite"):
        forward_kinematics(np.full(7, 0.0), GEO)
    with pytest.raises(KinematicsError, match="8 finite"):
        forward_kinematics(np.array([np.nan] * 8), GEO)


def test_rotation_convention_z_y_x():
    a = np.array([0.1, -0.2, 0.3])
    rx = np.array([[1, 0, 0], [0, math.cos(0.1), -math.sin(0.1)], [0, math.sin(0.1),
                                                                   math.cos(0.1)]])
    ry = np.array([[math.cos(-0.2), 0, math.sin(-0.2)], [0, 1, 0],
                   [-math.sin(-0.2), 0, math.cos(-0.2)]])
    rz = np.array([[math.cos(0.3), -math.sin(0.3), 0], [math.sin(0.3), math.cos(0.3), 0],
                   [0, 0, 1]])
    assert_allclose(rotation_matrix(a), rz @ ry @ rx, atol=1e-15)


def test_second_rate_of_rotation_two_ways_and_by_differences():
    a = np.array([0.02, -0.01, 0.015])
    w = np.array([0.8, -0.5, 1.1])
    h = 1e-4
    # d^2/dt^2 R(a + w t) at t = 0 by central differences: error ~ h^2 |R''''| / 12 ~ 1e-9
    fd = (rotation_matrix(a + w * h) - 2 * rotation_matrix(a) + rotation_matrix(a - w * h)) / h**2
    assert_allclose(rotation_matrix_second_rate(a, w), fd, atol=1e-7)
    assert_allclose(rotation_rate_matrices(a, w)[1] @ rotation_matrix(a),
                    rotation_matrix_second_rate(a, w), atol=1e-14)


def test_stroke_acceleration_bias_by_differences():
    # along q(t) = q0 + q' t (no pose acceleration) the stroke acceleration is the bias
    q0 = np.array([0.01, -0.005, 0.012, 0.01, -0.008, 0.012])
    rate = np.array([0.4, -0.6, 0.3, 0.5, -0.4, 0.7])
    h = 1e-4
    fd = (actuator_strokes(q0 + rate * h, GEO) - 2 * actuator_strokes(q0, GEO)
          + actuator_strokes(q0 - rate * h, GEO)) / h**2
    # rounding: 1e-16 m / h^2 = 1e-8 m/s^2; truncation h^2/12 * s'''' ~ 1e-9 m/s^2
    assert_allclose(stroke_acceleration_bias(q0, rate, GEO), fd, atol=5e-7)
    assert np.abs(fd).max() > 0.1  # the check is not vacuous
