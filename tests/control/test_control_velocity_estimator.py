"""Kinematic velocity estimator: exactness, designed poles, complementarity, noise gain."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.control.sensor import noise_rms_tolerance
from ehst.control.validation import ControlParameterError
from ehst.control.velocity_estimator import (
    error_matrix,
    estimate,
    filter_gains,
    frequency_response,
    kalman_crossover,
    noise_gains,
)

H = 5e-4  # s
ZETA = 1.0 / math.sqrt(2.0)


def _cubic(n, x0=1e-3, v0=-2e-2, a0=0.7, jerk=-40.0):
    """Stroke, velocity, acceleration of a constant-jerk motion at t_k = k h."""
    t = np.arange(n) * H
    return (x0 + v0 * t + a0 * t**2 / 2 + jerk * t**3 / 6, v0 + a0 * t + jerk * t**2 / 2,
            a0 + jerk * t)


def test_exact_on_a_constant_jerk_trajectory():
    # the prediction integrates an acceleration linear over the step exactly, so an estimate
    # started on the true state never leaves it: to rounding (a few ulp of the largest value
    # per step, damped by the filter's poles)
    x, v, a = _cubic(4000)
    gains = filter_gains(15.0, ZETA, H)
    x_hat, v_hat = estimate(gains, x, a, v0=v[0])
    assert_allclose(x_hat, x, rtol=0, atol=1e-13 * np.abs(x).max())
    assert_allclose(v_hat, v, rtol=0, atol=1e-11 * np.abs(v).max())


def test_an_initial_error_decays_as_the_designed_poles():
    # error e_k = M^k e_0 exactly; M's eigenvalues are exp(s h) of s^2 + 2 zeta w s + w^2
    x, v, a = _cubic(400)
    gains = filter_gains(20.0, 0.6, H)
    w = 2 * math.pi * 20.0
    poles = np.sort_complex(np.exp(np.roots([1.0, 2 * 0.6 * w, w * w]) * H))
    assert_allclose(np.sort_complex(np.linalg.eigvals(error_matrix(gains))), poles, rtol=1e-12)
    x_hat, v_hat = estimate(gains, x, a, v0=0.0)  # starts 20 mm/s off
    m = error_matrix(gains)
    e = np.array([0.0, -v[0]])
    for k in range(1, 400):
        e = m @ e
        assert_allclose([x_hat[k] - x[k], v_hat[k] - v[k]], e, rtol=0, atol=1e-14)


def test_constant_velocity_from_the_stroke_alone_has_steady_state_gain_one():
    # a ramp with no acceleration reading: after the transient v_hat = v exactly
    n = 4000
    stroke = 3e-2 * np.arange(n) * H
    _, v_hat = estimate(filter_gains(15.0, ZETA, H), stroke, np.zeros(n))
    assert_allclose(v_hat[-100:], 3e-2, rtol=1e-10)


@pytest.mark.parametrize("f_c", [5.0, 15.0, 50.0])
def test_the_two_paths_are_complementary_and_cross_over_at_the_design_frequency(f_c):
    gains = filter_gains(f_c, ZETA, H)
    freqs = np.array([0.1, 1.0, 10.0, f_c, 100.0])
    jw = 2j * math.pi * freqs
    h_stroke, h_acc = frequency_response(gains, freqs)
    # consistent readings (y = x, a = (jw)^2 x): v_hat / v = 1 up to the discretisation,
    # |1 - H| of order (w h)^2 (< 1e-3 up to 100 Hz at 2 kHz)
    total = h_stroke / jw + h_acc * jw
    assert np.all(np.abs(total - 1.0) < 2 * (2 * math.pi * freqs * H) ** 2 + 1e-12)
    # the stroke path is the second-order low pass w^2/(s^2 + 2 zeta w s + w^2): 1/(2 zeta)
    # at the crossover, to the same discretisation order (w_c h <= 0.16)
    stroke_share = np.abs(h_stroke / jw)
    assert stroke_share[3] == pytest.approx(1 / (2 * ZETA), rel=0.05)
    assert stroke_share[0] == pytest.approx(1.0, abs=1e-3) and stroke_share[4] < 0.5


def test_noise_gain_matches_a_long_simulation():
    gains = filter_gains(15.0, ZETA, H)
    n = 200_000
    rng = np.random.default_rng(7)
    expected = noise_gains(gains)
    for column in range(2):
        readings = [np.zeros(n), np.zeros(n)]
        readings[column] = rng.standard_normal(n)
        x_hat, v_hat = estimate(gains, readings[0], readings[1])
        # the filtered noise is correlated over ~1/(zeta w h) = 15 steps: about 40 times
        # fewer independent samples than n for the chi-square tolerance
        tol = noise_rms_tolerance(n // 40)
        assert np.sqrt(np.mean(x_hat[2000:] ** 2)) == pytest.approx(expected[0, column], rel=tol)
        assert np.sqrt(np.mean(v_hat[2000:] ** 2)) == pytest.approx(expected[1, column], rel=tol)


def test_the_kalman_crossover_balances_the_two_noises():
    # continuous double-integrator Kalman filter: w = sqrt(sigma_a / sigma_x); the total
    # velocity noise of the discrete filter is smallest close to it
    sx, sa = 1.15e-6, 9.8e-3
    f_opt = kalman_crossover(sx, sa)
    assert f_opt == pytest.approx(math.sqrt(sa / sx) / (2 * math.pi))

    def v_noise(f_c):
        g = noise_gains(filter_gains(f_c, ZETA, H))
        return math.hypot(g[1, 0] * sx, g[1, 1] * sa)

    assert v_noise(f_opt) < min(v_noise(f_opt / 1.5), v_noise(f_opt * 1.5))


@pytest.mark.parametrize("args, match", [
    ((0.0, ZETA, H), "crossover_frequency"), ((500.0, ZETA, H), "quarter of the sample rate"),
    ((15.0, 0.0, H), "damping"), ((15.0, ZETA, -H), "step")])
def test_bad_design_parameters_are_refused_naming_them(args, match):
    with pytest.raises(ControlParameterError, match=match):
        filter_gains(*args)
