"""Actuator velocity from stroke and acceleration: a kinematic (complementary) filter.

A real shaking table has no velocity transducer: it differentiates the stroke (a 2 um
quantisation step at 2 kHz alone gives 1.6 mm/s of noise) or, better, fuses stroke and
acceleration. Per actuator, with step h, stroke reading y_k and acceleration reading a_k:

    predict (exact for an acceleration linear over the step, i.e. constant jerk):
        v_p = v_{k-1} + h (a_{k-1} + a_k) / 2
        x_p = x_{k-1} + h v_{k-1} + h^2 (a_{k-1} / 3 + a_k / 6)
    correct with the stroke:
        r = y_k - x_p,   x_k = x_p + L1 r,   v_k = v_p + L2 r

The estimation error e = (x_hat - x, v_hat - v) with exact readings obeys e_k = M e_{k-1},
M = (I - L C) A, A = [[1, h], [0, 1]], C = [1, 0], whose characteristic polynomial is
z^2 - (2 - L1 - h L2) z + (1 - L1). :func:`filter_gains` places its roots at
exp(s h) for s^2 + 2 zeta w s + w^2 = 0 (w = 2 pi crossover_frequency): below the crossover
the velocity follows the stroke, above it the integrated acceleration. With consistent
readings the output is the true velocity at every frequency (no lag); the crossover only
decides how each sensor's noise passes (:func:`noise_gains`). docs/control.md, "Velocity
estimator", gives the derivation, the choice of crossover and the measured lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_discrete_lyapunov

from .validation import check_range

#: largest damping ratio of the error poles accepted, -
DAMPING_MAX = 10.0


@dataclass(frozen=True)
class FilterGains:
    """Correction gains of the kinematic filter: L1 (-) on the stroke, L2 (1/s) on velocity."""

    l1: float
    l2: float
    step: float  # s


def filter_gains(crossover_frequency: float, damping: float, step: float) -> FilterGains:
    """Gains placing the error poles at exp(s h), s^2 + 2 zeta w s + w^2 = 0, w = 2 pi f_c.

    crossover_frequency (Hz) > 0, damping zeta in (0, 10], step h (s) > 0 with w h < pi.
    """
    check_range("step", step, 0.0, 1.0, unit="s")
    check_range("crossover_frequency", crossover_frequency, 0.0, 0.25 / step,
                unit="Hz (below a quarter of the sample rate)", high_inclusive=False)
    check_range("damping", damping, 0.0, DAMPING_MAX)
    w = 2.0 * math.pi * crossover_frequency
    trace, det = _pole_polynomial(w, damping, step)
    l1 = 1.0 - det
    l2 = (2.0 - l1 - trace) / step
    return FilterGains(l1=l1, l2=l2, step=step)


def _pole_polynomial(w: float, zeta: float, h: float) -> tuple[float, float]:
    """(sum, product) of the discrete poles exp(s h) of s^2 + 2 zeta w s + w^2."""
    if zeta < 1.0:
        wd = w * math.sqrt(1.0 - zeta * zeta)
        return 2.0 * math.exp(-zeta * w * h) * math.cos(wd * h), math.exp(-2.0 * zeta * w * h)
    root = w * math.sqrt(zeta * zeta - 1.0)
    p1, p2 = math.exp((-zeta * w + root) * h), math.exp((-zeta * w - root) * h)
    return p1 + p2, p1 * p2


def error_matrix(gains: FilterGains) -> np.ndarray:
    """M = (I - L C) A: the (2, 2) map of the estimation error over one step."""
    h = gains.step
    return np.array([[1.0 - gains.l1, h * (1.0 - gains.l1)], [-gains.l2, 1.0 - h * gains.l2]])


def estimate_step(gains: FilterGains, x_prev, v_prev, a_prev, stroke, acc):
    """One step of every channel: (x_hat, v_hat) at t_k from the estimates at t_{k-1}.

    x_prev, v_prev (m, m/s): estimates at t_{k-1}; a_prev (m/s^2): the acceleration reading
    at t_{k-1}; stroke, acc: the readings at t_k. Arrays of any equal shape.
    """
    h = gains.step
    v_pred = v_prev + 0.5 * h * (a_prev + acc)
    x_pred = x_prev + h * v_prev + h * h * (a_prev / 3.0 + acc / 6.0)
    residual = stroke - x_pred
    return x_pred + gains.l1 * residual, v_pred + gains.l2 * residual


def estimate(gains: FilterGains, stroke, acc, v0=0.0):
    """(x_hat, v_hat) over whole records, (n, ...) each, started at x_hat_0 = stroke[0], v0."""
    stroke = np.asarray(stroke, dtype=float)
    acc = np.asarray(acc, dtype=float)
    x_hat, v_hat = np.empty_like(stroke), np.empty_like(stroke)
    x_hat[0], v_hat[0] = stroke[0], v0
    for k in range(1, len(stroke)):
        x_hat[k], v_hat[k] = estimate_step(gains, x_hat[k - 1], v_hat[k - 1], acc[k - 1],
                                           stroke[k], acc[k])
    return x_hat, v_hat


def state_space(gains: FilterGains):
    """(F, G, Hc, D) of the filter as a linear system, state (x_hat, v_hat, a_{k-1}).

    s_k = F s_{k-1} + G u_k, [x_hat_k, v_hat_k] = Hc s_{k-1} + D u_k, u_k = (y_k, a_k).
    """
    h, l1, l2 = gains.step, gains.l1, gains.l2
    # predictions from the state and the new acceleration reading
    pred_from_state = np.array([[1.0, h, h * h / 3.0], [0.0, 1.0, h / 2.0]])
    pred_from_acc = np.array([h * h / 6.0, h / 2.0])
    gain = np.array([l1, l2])
    out_state = pred_from_state - np.outer(gain, pred_from_state[0])
    out_input = np.column_stack([gain, pred_from_acc - gain * pred_from_acc[0]])
    f = np.vstack([out_state, np.zeros((1, 3))])
    g = np.vstack([out_input, [0.0, 1.0]])
    return f, g, out_state, out_input


def noise_gains(gains: FilterGains) -> np.ndarray:
    """(2, 2) RMS of (x_hat, v_hat) (rows) per unit RMS of white noise on (stroke, acc) (columns).

    Units: x_hat per stroke 1, per acceleration s^2; v_hat 1/s and s. From the discrete
    Lyapunov equation of :func:`state_space` driven by unit white noise on one input at a time.
    """
    f, g, hc, d = state_space(gains)
    out = np.empty((2, 2))
    for column in range(2):
        gk = g[:, column:column + 1]
        p = solve_discrete_lyapunov(f, gk @ gk.T)
        for row in range(2):
            # y_k = Hc s_{k-1} + D u_k with s_{k-1} independent of u_k: no cross term
            out[row, column] = math.sqrt(hc[row] @ p @ hc[row] + d[row, column] ** 2)
    return out


def frequency_response(gains: FilterGains, frequency, output: int = 1):
    """(H_y, H_a): complex response of x_hat (output 0) or v_hat (1) to the stroke and the
    acceleration readings at the frequencies ``frequency`` (Hz)."""
    f, g, hc, d = state_space(gains)
    out = []
    for freq in np.atleast_1d(np.asarray(frequency, dtype=float)):
        z = np.exp(2j * math.pi * freq * gains.step)
        # s_k = F s_{k-1} + G u_k  ->  s = (I - F/z)^-1 G u;  y = Hc s / z + D u
        state = np.linalg.solve(np.eye(3) - f / z, g)
        out.append(hc[output] @ state / z + d[output])
    response = np.array(out)
    return response[:, 0], response[:, 1]


def kalman_crossover(stroke_noise_rms: float, acc_noise_rms: float) -> float:
    """Crossover (Hz) of the steady-state Kalman filter of a double integrator.

    With white acceleration-reading noise as process noise and white stroke noise as the
    measurement noise, both sampled at the same rate, the continuous-time Kalman filter is
    this second-order filter with w = (q/r)^(1/4) = sqrt(sigma_a / sigma_x) (q, r: the two
    noise densities, sigma^2 h each) and zeta = 1/sqrt(2).
    """
    check_range("stroke_noise_rms", stroke_noise_rms, 0.0, unit="m")
    check_range("acc_noise_rms", acc_noise_rms, 0.0, unit="m/s2")
    return math.sqrt(acc_noise_rms / stroke_noise_rms) / (2.0 * math.pi)
