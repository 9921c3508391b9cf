"""The 6-DOF rigid table with payload: mass matrix, gravity, hydraulic modes.

Generalised coordinates are the pose q = [X Y Z Rx Ry Rz] (m, rad) of the reference point at
the centre of the actuator plane (geometry.py). The equations of motion used by the plant are

    M q'' = J(q)^T f + Q_g(q),

with the constant mass matrix M at q = 0, J the exact stroke Jacobian, f the actuator forces
and Q_g = -dV/dq the exact generalised gravity force. The velocity-product (Coriolis,
centrifugal) terms and the pose dependence of M are dropped: docs/model.md gives their size.
"""

from __future__ import annotations

import numpy as np

from .geometry import rotation_matrix_derivatives
from .kinematics import decomposition_matrix
from .parameters import PlantParameters


def skew(vector) -> np.ndarray:
    """[c]x (3, 3): skew(c) @ v == cross(c, v)."""
    cx, cy, cz = (float(c) for c in vector)
    return np.array([[0.0, -cz, cy], [cz, 0.0, -cx], [-cy, cx, 0.0]])


def payload_offset(params: PlantParameters) -> np.ndarray:
    """Payload CoG relative to the reference point, table coordinates (3,), m."""
    return np.array([params.payload_cg_x, params.payload_cg_y, params.payload_cg_z])


def rigid_body_mass_matrix(mass: float, offset, inertia_cog) -> np.ndarray:
    """6x6 mass matrix of one body about a reference point (kg, kg m, kg m^2).

    M = [[m I, -m [c]x], [m [c]x, I_c - m [c]x [c]x]] for CoG offset c (m) and inertia I_c
    (3x3, kg m^2) about the CoG: the kinetic energy is q'^T M q' / 2 for q' = [v, omega].
    """
    c = skew(offset)
    mat = np.zeros((6, 6))
    mat[:3, :3] = mass * np.eye(3)
    mat[:3, 3:] = -mass * c
    mat[3:, :3] = mass * c
    mat[3:, 3:] = np.asarray(inertia_cog, dtype=float) - mass * c @ c
    return mat


def mass_matrix(params: PlantParameters) -> np.ndarray:
    """Table (CoG at the reference point) plus payload, 6x6, about the reference point."""
    table = rigid_body_mass_matrix(
        params.mass, np.zeros(3), np.diag([params.inertia_xx, params.inertia_yy,
                                           params.inertia_zz]))
    payload = rigid_body_mass_matrix(
        params.payload_mass, payload_offset(params), params.payload_inertia * np.eye(3))
    return table + payload


def gravity_force(d_rotation_offset_z, params: PlantParameters) -> np.ndarray:
    """Generalised gravity force Q_g (6,): N for translations, N m for rotations.

    V = g (m_total Z + m_p (R c)_z), so Q_g = [0, 0, -m_total g, -m_p g d(Rc)_z/dRx, ...].
    ``d_rotation_offset_z`` (3,), m/rad: the z components of dR/dR{x,y,z} @ c.
    """
    force = np.zeros(6)
    force[2] = -params.total_mass * params.gravity
    force[3:] = -params.payload_mass * params.gravity * np.asarray(d_rotation_offset_z)
    return force


def gravity_force_at(pose, params: PlantParameters) -> np.ndarray:
    """Exact Q_g(q) (6,) for a pose [X Y Z Rx Ry Rz] (m, rad): the payload's weight moment
    follows its rotated CoG (an inverted-pendulum stiffness m_p g c_z for a raised payload)."""
    derivatives = rotation_matrix_derivatives(np.asarray(pose, dtype=float)[3:])
    return gravity_force(derivatives[:, 2, :] @ payload_offset(params), params)


def static_gravity_force(params: PlantParameters) -> np.ndarray:
    """Q_g at q = 0 (6,): [0, 0, -m g, -m_p g c_y, m_p g c_x, 0] (N, N m)."""
    c = payload_offset(params)
    return gravity_force(np.array([c[1], -c[0], 0.0]), params)


def hydraulic_stiffness_matrix(params: PlantParameters) -> np.ndarray:
    """J0^T diag(4 beta A^2 / V_t) J0 (6x6): oil-column stiffness in pose coordinates."""
    jac = decomposition_matrix(params.rotation_scale)
    return params.hydraulic_stiffness * jac.T @ jac


def hydraulic_modes(params: PlantParameters) -> tuple[np.ndarray, np.ndarray]:
    """Undamped hydraulic modes: frequencies (6,) in Hz, ascending, and mode shapes (6, 6).

    Generalised eigenproblem K phi = w^2 M phi with the oil-column stiffness K (spool closed,
    no leakage, no friction): the linearised plant's mechanical resonances.
    """
    stiffness = hydraulic_stiffness_matrix(params)
    mass = mass_matrix(params)
    chol = np.linalg.cholesky(mass)
    inv_chol = np.linalg.inv(chol)
    omega2, vectors = np.linalg.eigh(inv_chol @ stiffness @ inv_chol.T)
    shapes = inv_chol.T @ vectors
    return np.sqrt(omega2) / (2.0 * np.pi), shapes
