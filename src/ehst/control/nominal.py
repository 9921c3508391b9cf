"""Nominal linear third-order DOF model of the table (paper Eqs. 13-14, derived properly).

Controller coordinates ("paper units"): the pose q_p = S q with S = diag(1, 1, 1, r, r, r),
i.e. rotations expressed as equivalent actuator stroke (m), as in the paper's Eqs. 5-7, so
every DOF is in m and one set of gains fits all six. Actuator strokes are x_a = J q_p with
the paper's J (``PAPER_DECOMPOSITION``), and the controller output u (6,) is in A: the valve
currents are i = J u, so +1 mA on a rotation DOF puts +-1 mA on each of its actuators.

Per actuator (no-load linearisation, critical-centre valve so K_c = 0 at null):

    (V_t / 4 beta) dP_L/dt = K_q i - C_tl P_L - A dx_a/dt,     f = A P_L - B_c dx_a/dt,
    M_p d2q_p/dt2 = J^T f,      M_p = S^-1 M S^-1   (M: the plant's rigid-body mass matrix
                                                      in SI, ``physics.rigid_body.mass_matrix``).

Differentiating the force balance once and eliminating P_L and f gives Eq. 13,

    d3q/dt3 = -a2 dq/dt - a3 d2q/dt2 + g0 u - rho,
    a2 = (4 beta / V_t) (A^2 + C_tl B_c) M_p^-1 J^T J          (1/s^2)
    a3 = (4 beta C_tl / V_t) I + B_c M_p^-1 J^T J               (1/s)
    g0 = (4 beta A K_q / V_t) M_p^-1 J^T J                      (m/s^3 per A)

(the paper's Eq. 14 prints A^2 + B_c and 4 A beta for the a2 factor: a units typo). Gravity,
friction, the dead zone, the valve lag and the orifice nonlinearity are all in rho.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..physics.kinematics import PAPER_DECOMPOSITION
from ..physics.parameters import PlantParameters
from ..physics.rigid_body import mass_matrix

__all__ = ["NominalModel", "mass_matrix", "nominal_model", "paper_scaling"]


def paper_scaling(lever_arm: float) -> np.ndarray:
    """S = (1, 1, 1, r, r, r): SI pose (m, rad) times S is the pose in paper units (m)."""
    return np.array([1.0, 1.0, 1.0, lever_arm, lever_arm, lever_arm])


@dataclass(frozen=True)
class NominalModel:
    """d3q/dt3 = -a2 dq/dt - a3 d2q/dt2 + g0 u in paper units (q in m, u in A)."""

    a2: np.ndarray  # (6, 6) 1/s^2
    a3: np.ndarray  # (6, 6) 1/s
    g0: np.ndarray  # (6, 6) m/s^3/A
    lever_arm: float  # m, r of S = diag(1, 1, 1, r, r, r)
    velocity_gain: float  # m/s per A: K = K_q A / (A^2 + C_tl B_c) = g0_jj / a2_jj

    @property
    def scaling(self) -> np.ndarray:
        """S (6,): pose in paper units = S * SI pose."""
        return paper_scaling(self.lever_arm)

    def hydraulic_frequency(self) -> np.ndarray:
        """Per-DOF hydraulic natural frequency sqrt(a2_jj) (rad/s), diagonal terms."""
        return np.sqrt(np.diag(self.a2))

    def hydraulic_damping(self) -> np.ndarray:
        """Per-DOF hydraulic damping ratio a3_jj / (2 sqrt(a2_jj)) (-), diagonal terms."""
        return np.diag(self.a3) / (2.0 * np.sqrt(np.diag(self.a2)))


def nominal_model(params: PlantParameters) -> NominalModel:
    """The nominal model of Eqs. 13-14 from the plant parameters (see the module docstring)."""
    r = params.rotation_scale
    s_inv = 1.0 / paper_scaling(r)
    m_paper = mass_matrix(params) * s_inv[:, None] * s_inv[None, :]
    jtj = PAPER_DECOMPOSITION.T @ PAPER_DECOMPOSITION
    minv_jtj = np.linalg.solve(m_paper, jtj)
    c_h = 4.0 * params.bulk_modulus / params.total_volume  # Pa per m^3 of net inflow
    area, c_tl, b_c = params.area, params.leakage_coefficient, params.viscous_damping
    a2 = c_h * (area**2 + c_tl * b_c) * minv_jtj
    a3 = c_h * c_tl * np.eye(6) + b_c * minv_jtj
    g0 = c_h * area * params.no_load_flow_gain * minv_jtj
    return NominalModel(a2=a2, a3=a3, g0=g0, lever_arm=r,
                        velocity_gain=params.no_load_flow_gain * area / (area**2 + c_tl * b_c))
