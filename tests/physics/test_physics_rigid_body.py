"""Mass matrix, gravity and the hydraulic modes of the rigid table."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.parameters import PlantParameters
from ehst.physics.rigid_body import (
    hydraulic_modes,
    mass_matrix,
    skew,
    static_gravity_force,
)

P = PlantParameters()


def point_mass_matrix(points, masses):
    """Sum of m_k G_k^T G_k with G_k = [I, -[p_k]x]: velocity of point k = v + w x p_k."""
    total = np.zeros((6, 6))
    for point, m in zip(points, masses, strict=True):
        g = np.hstack([np.eye(3), -skew(point)])
        total += m * g.T @ g
    return total


def lumped_body(mass, centre, inertia):
    """Six point masses at centre +- a e_k with m a^2 / 3 ... giving inertia about centre.

    Points at +-a along each axis, mass m/6 each: I_xx = (m/6) * 4 a^2 = (2/3) m a^2.
    """
    a = math.sqrt(1.5 * inertia / mass)
    points = [centre + s * a * e for e in np.eye(3) for s in (1.0, -1.0)]
    return points, [mass / 6.0] * 6


def test_mass_matrix_matches_point_mass_model():
    # an independent construction: point masses for payload and (isotropic part) table
    params = P.with_values(inertia_xx=500.0, inertia_yy=500.0, inertia_zz=500.0,
                           payload_cg_x=0.1, payload_cg_y=-0.05, payload_cg_z=0.3)
    pts_t, m_t = lumped_body(params.mass, np.zeros(3), 500.0)
    centre = np.array([0.1, -0.05, 0.3])
    pts_p, m_p = lumped_body(params.payload_mass, centre, params.payload_inertia)
    expected = point_mass_matrix(pts_t + pts_p, m_t + m_p)
    assert_allclose(mass_matrix(params), expected, rtol=1e-12, atol=1e-9)


def test_mass_matrix_symmetric_positive_definite():
    m = mass_matrix(P)
    assert_allclose(m, m.T, atol=0.0)
    assert np.all(np.linalg.eigvalsh(m) > 0.0)


def test_raised_payload_couples_x_with_ry():
    m = mass_matrix(P)
    # T contains m_p v_x w_y c_z: M[X, Ry] = +m_p c_z = 300 kg m, M[Y, Rx] = -300 kg m
    assert m[0, 4] == pytest.approx(P.payload_mass * P.payload_cg_z)
    assert m[1, 3] == pytest.approx(-P.payload_mass * P.payload_cg_z)
    # a push along +X at the actuator plane pitches the table top back: Ry'' < 0
    acc = np.linalg.solve(m, np.array([1000.0, 0, 0, 0, 0, 0]))
    assert acc[0] > 0.0 and acc[4] < 0.0


def test_static_gravity_of_an_offset_payload():
    params = P.with_values(payload_cg_x=0.1, payload_cg_y=-0.2)
    g = static_gravity_force(params)
    w = params.payload_mass * params.gravity
    # moment of the weight (0, 0, -w) at (c_x, c_y, c_z) about the origin: c x F
    moment = np.cross([0.1, -0.2, 0.3], [0.0, 0.0, -w])
    assert_allclose(g, [0, 0, -params.total_mass * params.gravity, *moment], atol=1e-9)


def test_heave_mode_frequency():
    freqs, shapes = hydraulic_modes(P)
    expected = math.sqrt(4 * P.bulk_modulus * P.area**2
                         / (P.total_volume * P.total_mass / 4)) / (2 * math.pi)
    heave = np.argmax(np.abs(shapes[2]) / np.linalg.norm(shapes, axis=0))
    assert_allclose(freqs[heave], expected, rtol=1e-12)
    assert 29.5 < expected < 30.5  # the paper's 30 Hz power-mechanism frequency
