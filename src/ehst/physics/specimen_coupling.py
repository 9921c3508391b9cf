"""Stability of the table-specimen coupling as the co-simulation carries it out.

The plant holds the specimen's wrench over each communication step h (it reads it at t_k and
integrates to t_k+1); the specimen follows the table moving at its t_k velocity. On the
simplest model of that loop, a table of mass M on a spring-damper (frequency f_t, damping
ratio zeta_t: the hydraulic mode under its controller) carrying a one-storey specimen (mass m,
frequency f_s, damping zeta_s), both integrated exactly over a step, :func:`step_matrix` is
the map of one communication step and :func:`spectral_radius` decides stability (< 1).

The held wrench lags the motion by about h / 2. At the table's mode, above its own frequency,
the specimen acts on the table as its storey spring k_s = m w_s^2 and damper c_s = 2 zeta_s m
w_s; the spring delayed by h / 2 is a negative damper of k_s h / 2, so the coupling takes the
damping ratio

    (k_s h / 2 - c_s) / (2 M w_t) = m w_s (w_s h - 4 zeta_s) / (4 M w_t)

from the table's mode (:func:`damping_loss`; negative: it adds damping), and stays stable
while that is below zeta_t (docs/model.md, Section 12, compares it with the spectral radius).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm


def _oscillator(frequency: float, damping: float) -> np.ndarray:
    """d/dt [x, v] matrix (2, 2) of a unit-mass oscillator (Hz, -)."""
    omega = 2.0 * math.pi * frequency
    return np.array([[0.0, 1.0], [-omega * omega, -2.0 * damping * omega]])


def step_matrix(table_mass: float, table_frequency: float, table_damping: float,
                specimen_mass: float, specimen_frequency: float, specimen_damping: float,
                h: float) -> np.ndarray:
    """(4, 4) map of [x_t, v_t, x_s, v_s] (m, m/s) over one communication step h (s).

    Masses in kg, frequencies in Hz, damping ratios as fractions of critical. The table's
    force f = k_s (x_s - x_t) + c_s (v_s - v_t) is taken at the step's start and held (zero
    order hold, exact integration); the specimen's relative motion is its free response with
    the table at constant velocity.
    """
    table = _oscillator(table_frequency, table_damping)
    augmented = np.zeros((3, 3))  # [x, v, f]: the held force enters v' as f / M
    augmented[:2, :2] = table
    augmented[1, 2] = 1.0 / table_mass
    table_step = expm(augmented * h)  # [[Phi, Gamma], [0, 1]]
    specimen = _oscillator(specimen_frequency, specimen_damping)
    specimen_step = expm(specimen * h)
    stiffness = -specimen_mass * specimen[1, 0]
    damper = -specimen_mass * specimen[1, 1]
    columns = []
    for unit in np.eye(4):
        xt, vt, xs, vs = unit
        force = stiffness * (xs - xt) + damper * (vs - vt)
        table_next = table_step[:2] @ np.array([xt, vt, force])
        relative = specimen_step @ np.array([xs - xt, vs - vt])
        columns.append([table_next[0], table_next[1], relative[0] + xt + vt * h,
                        relative[1] + vt])
    return np.array(columns).T


def spectral_radius(*args, **kwargs) -> float:
    """Largest |eigenvalue| of :func:`step_matrix` (same arguments): < 1 is stable."""
    return float(np.max(np.abs(np.linalg.eigvals(step_matrix(*args, **kwargs)))))


def damping_loss(table_mass: float, table_frequency: float, specimen_mass: float,
                 specimen_frequency: float, specimen_damping: float, h: float) -> float:
    """Damping ratio (-) the held wrench takes from the table's mode (kg, Hz, kg, Hz, -, s):
    m w_s (w_s h - 4 zeta_s) / (4 M w_t); negative when the specimen's damper outweighs the
    delay."""
    omega_s = 2.0 * math.pi * specimen_frequency
    return (specimen_mass * omega_s * (omega_s * h - 4.0 * specimen_damping)
            / (4.0 * table_mass * 2.0 * math.pi * table_frequency))
