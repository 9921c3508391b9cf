"""Intervals and identifiability from a Jacobian and its residuals (closed-form cases)."""

from __future__ import annotations

import numpy as np
import pytest

from ehst.identify.uncertainty import autocorrelation_time, uncertainty


def _linear_fit(columns, noise, windows=50, samples=200, seed=0):
    """Least squares of y = X b + noise over windows: (Jacobian, residuals (w, s))."""
    rng = np.random.default_rng(seed)
    x = columns(rng, windows * samples)
    y = x @ np.array([1.0, 2.0]) + noise(rng, windows, samples).ravel()
    b = np.linalg.lstsq(x, y, rcond=None)[0]
    return x, (y - x @ b).reshape(windows, samples)


def test_white_residuals_give_the_classical_standard_deviation():
    x, r = _linear_fit(lambda rng, n: rng.standard_normal((n, 2)),
                       lambda rng, w, s: 0.1 * rng.standard_normal((w, s)))
    got = uncertainty(["a", "b"], x, r)
    classical = np.sqrt(np.diag(np.linalg.inv(x.T @ x)) * np.sum(r**2) / (r.size - 2))
    # the cluster estimate of a variance from 50 windows scatters by about sqrt(2/50) = 20 %
    np.testing.assert_allclose(got.std, classical, rtol=0.3)
    assert got.autocorrelation_samples == pytest.approx(1.0, abs=0.1)
    assert got.correlated_pairs() == []


def test_a_window_wide_error_widens_the_interval_as_the_window_count_says():
    # an offset per window on a regressor constant within each window: the 10 000 samples
    # carry only 50 independent values, sqrt(200) times fewer than white noise would say
    windows, samples = 50, 200

    def columns(rng, n):
        level = np.repeat(rng.standard_normal(windows), samples)
        return np.column_stack([level, rng.standard_normal(n)])

    x, r = _linear_fit(columns, lambda rng, w, s: 0.1 * np.repeat(
        rng.standard_normal((w, 1)), s, axis=1))
    got = uncertainty(["a", "b"], x, r)
    # the per-window offsets are absorbed by the level regressor (a with 50 points): its
    # standard deviation is that of a mean of 50 draws of 0.1 scaled by the level's spread
    expected = 0.1 / np.sqrt(np.sum(x[::samples, 0] ** 2))
    assert got.std[0] == pytest.approx(expected, rel=0.35)
    classical = np.sqrt(np.linalg.inv(x.T @ x)[0, 0] * np.sum(r**2) / (r.size - 2))
    assert got.std[0] > 5.0 * classical  # sqrt(200) = 14 in expectation


def test_parameters_acting_only_together_are_named():
    x, r = _linear_fit(lambda rng, n: np.column_stack([np.ones(n), np.ones(n)])
                       + 1e-4 * rng.standard_normal((n, 2)),
                       lambda rng, w, s: 0.1 * rng.standard_normal((w, s)))
    got = uncertainty(["bulk_modulus", "payload_mass"], x, r)
    (a, b, corr), = got.correlated_pairs()
    assert (a, b) == ("bulk_modulus", "payload_mass") and corr < -0.95
    assert got.condition > 1e3


def test_autocorrelation_time_of_a_moving_average():
    rng = np.random.default_rng(1)
    white = rng.standard_normal((20, 5000 + 9))
    averaged = np.stack([np.convolve(w, np.ones(10) / 10, mode="valid") for w in white])
    # a 10-sample moving average of white noise: tau = 1 + 2 sum (1 - k/10) = 10
    assert autocorrelation_time(averaged) == pytest.approx(10.0, rel=0.1)
