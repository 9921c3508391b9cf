"""Servo valve: dead band, saturation and the second-order spool step response."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.physics.parameters import PlantParameters
from ehst.physics.plant import SPOOL, SPOOL_RATE, PlantModel
from ehst.physics.valve import holding_current, spool_acceleration, valve_command

P = PlantParameters()
RATED = P.rated_current
BAND = P.dead_zone * P.rated_current  # 5e-5 A


@pytest.mark.parametrize(
    ("current", "expected"),
    [
        (0.0, 0.0),
        (0.5 * BAND, 0.0),  # inside the dead band
        (-BAND, 0.0),  # its edge
        (BAND + 1e-3, 0.1),  # 1 mA past the band: 10 % of the rated current
        (-(BAND + 2e-3), -0.2),
        (RATED, (RATED - BAND) / RATED),  # rated current: the band is still subtracted
        (5 * RATED, (RATED - BAND) / RATED),  # amplifier limit at current_limit = rated
        (-5 * RATED, -(RATED - BAND) / RATED),
    ],
    ids=["zero", "inside", "edge", "plus-1mA", "minus-2mA", "rated", "over", "under"],
)
def test_valve_command_dead_band_and_limit(current, expected):
    # exact arithmetic up to rounding of a few operations
    assert_allclose(valve_command(current, RATED, BAND, P.current_limit), expected,
                    rtol=1e-12, atol=1e-15)


def test_valve_command_is_continuous_at_the_band_edge():
    eps = 1e-12  # A
    inside = valve_command(BAND - eps, RATED, BAND, P.current_limit)
    outside = valve_command(BAND + eps, RATED, BAND, P.current_limit)
    # the jump across the edge is at most the slope 1/i_r times 2 eps
    assert abs(outside - inside) <= 2 * eps / RATED * 1.000001


def test_holding_current_inverts_the_dead_band():
    command = np.array([0.0, 1e-3, -0.3, 0.9])
    current = holding_current(command, RATED, BAND)
    assert_allclose(valve_command(current, RATED, BAND, P.current_limit), command,
                    rtol=1e-12, atol=1e-16)


def test_spool_acceleration_formula():
    w, z = 2 * math.pi * 120.0, 0.6
    # by hand: w^2 (0.3 - 0.1) - 2 z w * 2.0
    expected = w * w * 0.2 - 2 * z * w * 2.0
    assert_allclose(spool_acceleration(0.1, 2.0, 0.3, w, z), expected, rtol=1e-14)


def test_spool_step_response_matches_the_analytic_second_order_solution():
    """A small current step (no saturation) against x(t) = u (1 - e^{-zwt}(cos + z/sqrt sin))."""
    model = PlantModel()
    x = model.initial_state()
    x[SPOOL] = 0.0  # start from the centred spool, at rest
    step_current = np.full(8, BAND + 0.05 * RATED)  # u = 0.05
    u = 0.05
    w, z = P.valve_omega, P.valve_damping
    wd = w * math.sqrt(1 - z * z)
    h = 5e-4
    times, spool, rate = [], [], []
    for k in range(1, 41):  # 20 ms: many valve time constants
        x = model.step(x, step_current, h)
        times.append(k * h)
        spool.append(x[SPOOL].copy())
        rate.append(x[SPOOL_RATE].copy())
    t = np.array(times)[:, None]
    decay = np.exp(-z * w * t)
    expected = u * (1 - decay * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t)))
    expected_rate = u * w / math.sqrt(1 - z * z) * decay * np.sin(wd * t)
    # RK4 with 2 substeps of 0.25 ms (asserted): w h_sub = 0.19; the largest error over the
    # 40 steps is 7.7e-6 u (measured), under 1e-5 u, while a wrong RK4 coefficient leaves a
    # lower-order method with errors ~ (w h_sub)^2 = 4e-2 u
    assert model.last_substeps == 2
    assert_allclose(np.array(spool), np.broadcast_to(expected, (40, 8)), atol=1e-5 * u)
    assert_allclose(np.array(rate), np.broadcast_to(expected_rate, (40, 8)), atol=1e-5 * u * w)
    # overshoot of a z = 0.6 second-order system: exp(-pi z / sqrt(1 - z^2)) = 9.48 %
    assert_allclose(np.max(spool) / u - 1, math.exp(-math.pi * z / math.sqrt(1 - z * z)),
                    atol=5e-3)  # sampled at 0.5 ms: the true peak falls between samples


def test_flow_saturates_at_the_spool_stops():
    model = PlantModel()
    x = model.initial_state()
    current = model.holding_current()
    x[SPOOL] = 1.0
    at_stop = model.derivatives(x, current)
    x[SPOOL] = 1.15  # the spool state overshoots; the orifice sees the stop at 1
    beyond = model.derivatives(x, current)
    assert_allclose(beyond[16:24], at_stop[16:24], rtol=1e-15)
    assert np.all(beyond[SPOOL_RATE] < at_stop[SPOOL_RATE])  # the state is pulled back


def test_spool_state_stays_within_the_impulse_response_bound():
    """|xv| <= max|u| * integral |g| dt for the valve's impulse response g (-)."""
    w, z = P.valve_omega, P.valve_damping
    wd = w * math.sqrt(1 - z * z)
    t = np.linspace(0.0, 0.05, 500001)
    bound = np.trapezoid(np.abs(w * w / wd * np.exp(-z * w * t) * np.sin(wd * t)), t)
    model = PlantModel()
    x = model.initial_state()
    x[SPOOL] = 0.0
    peak = 0.0
    # bang-bang full current, reversed every 5 ms (about half the damped period 10.4 ms)
    for k in range(80):
        sign = 1.0 if (k // 10) % 2 == 0 else -1.0
        x = model.step(x, np.full(8, sign * P.current_limit), 5e-4)
        peak = max(peak, np.abs(x[SPOOL]).max())
    assert 1.0 < peak <= bound  # beyond the stop, but bounded (bound = 1.209)
