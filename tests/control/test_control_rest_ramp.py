"""The quintic rest ramp: boundary values at both ends and consistent derivatives."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from ehst.control.rest_ramp import rest_ramp

P0, V0, A0 = np.array([1e-3, -2e-3, 0.5]), np.array([0.03, 0.01, -0.2]), np.array([2.0, -1, 0])
P1, T = np.array([0.0, -2e-3, 0.4]), 0.5


def test_starts_at_the_moving_state_and_ends_at_rest_at_the_target():
    start = rest_ramp(P0, V0, A0, P1, T, 0.0)
    assert_allclose(start[:3], [P0, V0, A0], rtol=0, atol=1e-15)
    end = rest_ramp(P0, V0, A0, P1, T, T * (1 - 1e-12))
    assert_allclose(end[0], P1, atol=1e-12)
    assert_allclose(end[1:3], 0.0, atol=1e-9)
    after = rest_ramp(P0, V0, A0, P1, T, 2 * T)
    assert_allclose(after, [P1, 0 * P1, 0 * P1, 0 * P1], rtol=0, atol=0)


def test_velocity_acceleration_and_jerk_are_the_derivatives():
    dt = 1e-6
    for tau in (0.05, 0.2, 0.41):
        before, now, after = (rest_ramp(P0, V0, A0, P1, T, tau + s) for s in (-dt, 0, dt))
        # central differences: error ~ dt^2 * third derivative, far below 1e-6 relative
        assert_allclose((after[:3] - before[:3]) / (2 * dt), now[1:], rtol=1e-6, atol=1e-9)
