"""Nominal third-order model (Eqs. 13-14) and the rigid-body mass matrix."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.control.nominal import mass_matrix, nominal_model, paper_scaling
from ehst.physics.kinematics import PAPER_DECOMPOSITION, decomposition_matrix
from ehst.physics.parameters import PlantParameters


def test_mass_matrix_hand_values():
    m = mass_matrix(PlantParameters())
    # table 2000 kg + payload 1000 kg at z = 0.3 m, payload inertia 60 kg m^2 per axis
    assert_allclose(np.diag(m), [3000, 3000, 3000, 333 + 60 + 1000 * 0.09,
                                 333 + 60 + 1000 * 0.09, 653 + 60], rtol=1e-12)
    # a rotation about +Y moves the payload CoG (above the reference) along +X: M[X,Ry] = m c_z
    assert m[0, 4] == pytest.approx(300.0) and m[4, 0] == pytest.approx(300.0)
    assert m[1, 3] == pytest.approx(-300.0) and m[3, 1] == pytest.approx(-300.0)
    off = m.copy()
    off[[0, 4, 1, 3], [4, 0, 3, 1]] = 0.0
    assert_allclose(off - np.diag(np.diag(off)), 0.0, atol=1e-12)


def test_diagonal_terms_are_the_hydraulic_modes_by_hand():
    p = PlantParameters(payload_cg_z=0.0)  # no X-Ry coupling: every DOF decouples
    model = nominal_model(p)
    k_h = 4 * 700e6 * 0.0019**2 / 3.8e-4  # oil-column stiffness per actuator, N/m
    factor = 1 + 2e-12 * 2000.0 / 0.0019**2  # leakage-damping coupling C_tl B_c / A^2
    r = 0.32
    expected_w2 = np.array([
        2 * k_h / 3000, 2 * k_h / 3000, 4 * k_h / 3000,  # two x, two y, four z actuators
        4 * k_h * r**2 / 393.0, 4 * k_h * r**2 / 393.0,  # Rx, Ry: 4 z actuators at r
        4 * k_h * r**2 / 713.0,  # Rz: 4 horizontal actuators at r
    ]) * factor
    assert_allclose(np.diag(model.a2), expected_w2, rtol=1e-12)
    assert_allclose(model.a2 - np.diag(np.diag(model.a2)), 0.0, atol=1e-9)
    # g0 / a2 is the velocity gain K_q A / (A^2 + C_tl B_c) on every DOF
    k_q = 400e-3 / 60 / 0.01 * math.sqrt(25 / 7)
    assert_allclose(np.diag(model.g0) / np.diag(model.a2),
                    k_q * 0.0019 / (0.0019**2 + 2e-12 * 2000.0), rtol=1e-12)
    # a3 = 4 beta C_tl / V_t + B_c * (J^T J M^-1)_jj
    jtj = np.array([2, 2, 4, 4 * r**2, 4 * r**2, 4 * r**2])
    inertia = np.array([3000, 3000, 3000, 393.0, 393.0, 713.0])
    assert_allclose(np.diag(model.a3), 4 * 700e6 * 2e-12 / 3.8e-4 + 2000 * jtj / inertia,
                    rtol=1e-12)


def _physical_response(p: PlantParameters, w: float) -> np.ndarray:
    """u (A, paper J) -> pose in paper units at s = j w, from the linear actuator physics.

    Written in SI coordinates (rotations in rad) with the SI Jacobian, independently of the
    paper-unit algebra of nominal_model: per actuator (V/4 beta) s P = K_q i - C_tl P - A s x,
    f = A P - B_c s x, x = J_SI q, M s^2 q = J_SI^T f, i = J_paper u.
    """
    s = 1j * w
    j_si = decomposition_matrix(p.rotation_scale)
    c = p.total_volume / (4 * p.bulk_modulus)
    den = c * s + p.leakage_coefficient
    lhs = (mass_matrix(p) * s**2 + p.viscous_damping * s * j_si.T @ j_si
           + p.area**2 * s / den * j_si.T @ j_si)
    rhs = p.area * p.no_load_flow_gain / den * j_si.T @ PAPER_DECOMPOSITION
    q_si = np.linalg.solve(lhs, rhs)
    return paper_scaling(p.rotation_scale)[:, None] * q_si


@pytest.mark.parametrize("w", [1.0, 30.0, 150.0, 800.0], ids=["1", "30", "150", "800"])
def test_eq13_matches_linear_actuator_physics(w):
    p = PlantParameters()  # with the X-Ry / Y-Rx coupling of the raised payload
    model = nominal_model(p)
    s = 1j * w
    nominal = np.linalg.solve(s**3 * np.eye(6) + s**2 * model.a3 + s * model.a2, model.g0)
    physical = _physical_response(p, w)
    # exact algebraic identity; 1e-10 relative to the largest entry covers rounding
    assert_allclose(nominal, physical, rtol=0, atol=1e-10 * np.abs(physical).max())
