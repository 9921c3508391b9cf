"""DOF synthesis and decomposition (paper Eqs. 5-7), in SI units.

The paper writes the rotation DOFs as equivalent actuator stroke (m). Here rotations are
in rad: with the lever arm r = hinge_spacing/2 (0.32 m), paper_rotation = r * angle.
So ``synthesis_matrix(r) = diag(1, 1, 1, 1/r, 1/r, 1/r) @ PAPER_SYNTHESIS`` and
``decomposition_matrix(r) = PAPER_DECOMPOSITION @ diag(1, 1, 1, r, r, r)``; the latter is
also the small-angle Jacobian d(stroke)/d(pose) of the exact geometry (see geometry.py).
"""

from __future__ import annotations

import numpy as np

ACTUATORS = ("x1", "x2", "y1", "y2", "z1", "z2", "z3", "z4")
AXES = ("X", "Y", "Z", "Rx", "Ry", "Rz")

#: J_t of Eq. 6: actuator strokes (m) -> pose with rotations as equivalent stroke (m).
PAPER_SYNTHESIS = np.array(
    [
        [0.5, 0.5, 0, 0, 0, 0, 0, 0],
        [0, 0, 0.5, 0.5, 0, 0, 0, 0],
        [0, 0, 0, 0, 0.25, 0.25, 0.25, 0.25],
        [0, 0, 0, 0, 0.25, -0.25, -0.25, 0.25],
        [0, 0, 0, 0, -0.25, -0.25, 0.25, 0.25],
        [0.25, -0.25, 0.25, -0.25, 0, 0, 0, 0],
    ]
)

#: J of Eq. 7, the least-squares pseudo-inverse of PAPER_SYNTHESIS.
PAPER_DECOMPOSITION = np.array(
    [
        [1, 0, 0, 0, 0, 1],
        [1, 0, 0, 0, 0, -1],
        [0, 1, 0, 0, 0, 1],
        [0, 1, 0, 0, 0, -1],
        [0, 0, 1, 1, -1, 0],
        [0, 0, 1, -1, -1, 0],
        [0, 0, 1, -1, 1, 0],
        [0, 0, 1, 1, 1, 0],
    ],
    dtype=float,
)


def _rotation_scaling(lever_arm: float) -> np.ndarray:
    return np.array([1.0, 1.0, 1.0, lever_arm, lever_arm, lever_arm])


def synthesis_matrix(lever_arm: float = 0.32) -> np.ndarray:
    """J_t in SI (6x8): actuator strokes (m) -> pose (m, m, m, rad, rad, rad)."""
    return PAPER_SYNTHESIS / _rotation_scaling(lever_arm)[:, None]


def decomposition_matrix(lever_arm: float = 0.32) -> np.ndarray:
    """J in SI (8x6): pose (m, rad) -> actuator strokes (m); pinv of synthesis_matrix."""
    return PAPER_DECOMPOSITION * _rotation_scaling(lever_arm)[None, :]


def internal_force_projector() -> np.ndarray:
    """I - J J_t (8x8): the part of an actuator-force pattern that moves no DOF (Eq. 10).

    Unit-free: the rotation scaling cancels in J @ J_t.
    """
    return np.eye(8) - PAPER_DECOMPOSITION @ PAPER_SYNTHESIS
