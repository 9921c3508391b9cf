"""What the fit needs from the readings: velocity and rates by non-causal derivatives, the
spool from the valve current, the pose from the strokes (SI units throughout)."""

from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete, lfilter, lfiltic, savgol_filter, ss2tf

from ..physics.kinematics import decomposition_matrix
from ..physics.parameters import PlantParameters
from ..physics.valve import valve_command

#: Savitzky-Golay window (samples) and order of the derivatives: at 0.5 ms, 10.5 ms and a
#: cubic, flat (within 1 %) to about 30 Hz, above the 0.1-10 Hz of a random test
DERIVATIVE_WINDOW = 21
DERIVATIVE_ORDER = 3


def derivative(values: np.ndarray, step: float, order: int = 1) -> np.ndarray:
    """d^order/dt^order of ``values`` (n, ...) along axis 0, sampled every ``step`` s: a
    non-causal Savitzky-Golay derivative (no phase lag; the record is offline)."""
    return savgol_filter(values, DERIVATIVE_WINDOW, DERIVATIVE_ORDER, deriv=order,
                         delta=step, axis=0, mode="interp")


def smoothed(values: np.ndarray) -> np.ndarray:
    """``values`` (n, ...) through the derivatives' Savitzky-Golay filter (order 0)."""
    return savgol_filter(values, DERIVATIVE_WINDOW, DERIVATIVE_ORDER, axis=0, mode="interp")


def spool_response(current: np.ndarray, params: PlantParameters, step: float):
    """(spool xv (n, 8), spool rate (n, 8) 1/s) at each sample for the total current (n, 8)
    A held over each step: the valve's second-order dynamics, discretised exactly for a held
    input, at rest at the command of the first sample. Row k is the state at t_k (before
    row k's current acts)."""
    command = valve_command(current, params.rated_current, params.dead_zone * params.rated_current,
                            params.current_limit)
    omega, zeta = params.valve_omega, params.valve_damping
    a = np.array([[0.0, 1.0], [-omega**2, -2.0 * zeta * omega]])
    b = np.array([[0.0], [omega**2]])
    ad, bd, *_ = cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), step, method="zoh")
    out = []
    for row, rest in ((0, command[0]), (1, np.zeros(8))):
        # y_k = C x_k with x_{k+1} = Ad x_k + Bd u_k: a filter of u without feedthrough,
        # started at rest at u_0 (past inputs u_0, past outputs the rest value)
        num, den = ss2tf(ad, bd, np.eye(2)[row:row + 1], np.zeros((1, 1)))
        num = num[0]
        zi = np.stack([lfiltic(num, den, np.full(2, y), np.full(2, u))
                       for u, y in zip(command[0], rest, strict=True)], axis=1)
        out.append(lfilter(num, den, command, axis=0, zi=zi)[0])
    return out[0], out[1]


def pose_from_strokes(strokes: np.ndarray, lever_arm: float) -> np.ndarray:
    """Pose (n, 6) m, rad from strokes (n, 8) m: least squares through the small-angle
    decomposition J0 (x = J0 q)."""
    return np.linalg.lstsq(decomposition_matrix(lever_arm), strokes.T, rcond=None)[0].T
