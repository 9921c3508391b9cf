"""Loop-delay compensation: the discrete predictor, its bookkeeping, the identification bank."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import solve_ivp

from ehst.control.nominal import nominal_model
from ehst.control.predictor import (
    DWELL_TIME,
    IDENTIFY_TIME,
    MAX_DELAY,
    WARM_UP,
    DelayCompensator,
    DelaySettings,
    continuous_model,
    discrete_model,
    extrapolate_reference,
    predict,
)
from ehst.control.validation import ControlParameterError
from ehst.physics.parameters import PlantParameters

H = 5e-4
MODEL = nominal_model(PlantParameters())
OMEGA, XI = 2 * np.pi * 1000.0, 0.5  # the valve-lag inverse's roll-off (sliding modes)


def _random_state(rng):
    scale = np.repeat([1e-4, 1e-2, 1.0, 1e-4, 1.0], 6)  # m, m/s, m/s^2, A, A/s
    return rng.standard_normal(30) * scale


@pytest.mark.parametrize("d", [1, 3, MAX_DELAY])
def test_predictor_equals_the_continuous_model_integrated_with_held_commands(d):
    # closed form of the held-input linear ODE, integrated independently (solve_ivp, rtol
    # 1e-11): the predictor must match it to 1e-7 of the state's scale per component
    rng = np.random.default_rng(d)
    a_c, b_c, e_c = continuous_model(MODEL, OMEGA, XI)
    z0 = _random_state(rng)
    past = rng.standard_normal((d, 6)) * 1e-4  # u(n-1) .. u(n-d): different every step
    w = rng.standard_normal(6) * 50.0  # m/s^3
    z = z0.copy()
    for j in range(d):  # the oldest command, u(n-d), acts first
        u = past[d - 1 - j]
        sol = solve_ivp(lambda t, x, u=u: a_c @ x + b_c @ u + e_c @ w, (0.0, H), z,
                        method="DOP853", rtol=1e-11, atol=1e-16)
        z = sol.y[:, -1]
    a, b, e = discrete_model(MODEL, OMEGA, XI, H)
    got = predict(a, b, z0, past, e @ w)
    scale = np.abs(z) + np.repeat([1e-9, 1e-7, 1e-5, 1e-9, 1e-5], 6)
    assert np.max(np.abs(got - z) / scale) < 1e-7
    if d > 1:  # the order matters: the same commands applied newest first miss it by far
        wrong = predict(a, b, z0, past[::-1], e @ w)
        assert np.max(np.abs(wrong - z) / scale) > 1e-3


def test_noise_gain_of_the_prediction_is_about_one():
    # measurement noise reaches each predicted pose, vel, acc through A^d's diagonal (the
    # kinematic cross terms d h, (d h)^2/2 aside): at most 1, and at d = 4 no lower than
    # 1 - a2 (d h)^2 / 2 - a3 d h (Z, the stiffest DOF: 0.90) less 5 %
    a, _, _ = discrete_model(MODEL, OMEGA, XI, H)
    gain = np.diag(np.linalg.matrix_power(a, 4)[:18, :18])
    assert np.all(gain <= 1.0 + 1e-12)
    assert np.all(gain >= 0.85)
    assert_allclose(gain[:6], 1.0, rtol=1e-12)  # pose: only the kinematic terms reach it


def test_reference_extrapolation_is_exact_for_a_cubic():
    c = np.array([1e-3, 2e-2, -3.0, 40.0])  # r = c0 + c1 t + c2 t^2/2 + c3 t^3/6
    tau = 3 * H
    r = extrapolate_reference(tau, *(np.full(6, v) for v in c))
    expected = (c[0] + c[1] * tau + c[2] * tau**2 / 2 + c[3] * tau**3 / 6,
                c[1] + c[2] * tau + c[3] * tau**2 / 2, c[2] + c[3] * tau, c[3])
    for got, want in zip(r, expected, strict=True):
        assert_allclose(got, want, rtol=1e-14)


class _DelayedNominalLoop:
    """The exact discrete nominal model (spool lag included) with d steps from the controller
    to the valves; ``measured()`` is the plant's [q, q', q''] in SI (rotations / r)."""

    def __init__(self, d, rng):
        self.a, self.b, self.e = discrete_model(MODEL, OMEGA, XI, H)
        self.z = _random_state(rng) * 0.1
        self.queue = [np.zeros(6)] * d
        self.sc = MODEL.scaling

    def measured(self):
        return self.z[0:6] / self.sc, self.z[6:12] / self.sc, self.z[12:18] / self.sc

    def step(self, u, w):
        self.queue.append(np.asarray(u, float))
        self.z = self.a @ self.z + self.b @ self.queue.pop(0) + self.e @ w


@pytest.mark.parametrize("d", [0, 2, 3])
def test_compensator_predicts_the_state_at_the_time_its_command_acts(d):
    # on the exact model with a constant disturbance jerk w (which the compensator must
    # learn from its one-step mispredictions), prepare()'s pose/vel/acc equal the plant's
    # state d steps later, once w's estimate has converged (exp(-25) after 25 BIAS_TIMEs)
    rng = np.random.default_rng(10 + d)
    loop = _DelayedNominalLoop(d, rng)
    comp = DelayCompensator(MODEL, OMEGA, XI, DelaySettings(loop_delay_steps=d,
                                                            identify=False))
    w = np.array([30.0, -20.0, 80.0, 5.0, -5.0, 1.0])
    zero = np.zeros(6)
    predicted = []
    truth = []
    for k in range(1000):
        pose, vel, acc = loop.measured()
        out = comp.prepare(H, zero, zero, zero, zero, pose, vel, acc)
        predicted.append(np.concatenate(out[4:]))
        truth.append(np.concatenate(loop.measured()))
        u = 1e-5 * np.sin(0.3 * k + np.arange(6))  # a command that differs every step
        comp.record(u)
        loop.step(u, w)
    predicted, truth = np.array(predicted), np.array(truth)
    late = slice(900, 1000 - d)
    miss = predicted[late] - truth[900 + d:1000]
    scale = np.abs(truth[900 + d:1000]).max(axis=0) + 1e-12
    assert np.max(np.abs(miss) / scale) < 1e-8
    if d == 0:  # no delay: the measurement itself, untouched
        assert np.array_equal(predicted, truth)


def test_compensator_state_restores_exactly():
    rng = np.random.default_rng(3)
    loop = _DelayedNominalLoop(3, rng)
    comp = DelayCompensator(MODEL, OMEGA, XI, DelaySettings(loop_delay_steps=3))
    zero = np.zeros(6)

    def run(n):
        out = []
        for k in range(n):
            res = comp.prepare(H, zero, zero, zero, zero, *loop.measured())
            out.append(np.concatenate(res[4:]))
            u = 1e-5 * np.cos(0.2 * k + np.arange(6))
            comp.record(u)
            loop.step(u, np.zeros(6))
        return np.array(out)

    run(30)
    saved, saved_z, saved_q = comp.get_state(), loop.z.copy(), list(loop.queue)
    first = run(20)
    comp.set_state(saved)
    loop.z, loop.queue = saved_z, saved_q
    assert np.array_equal(run(20), first)
    with pytest.raises(ControlParameterError, match="expected"):
        comp.set_state(np.zeros(3))


@pytest.mark.parametrize("bad", [-1, MAX_DELAY + 1, 1.5, True])
def test_delay_settings_refuse_bad_steps(bad):
    with pytest.raises(ControlParameterError, match="loop_delay_steps.*expected an integer"):
        DelaySettings(loop_delay_steps=bad)


def test_the_largest_compensated_delay_is_eight_steps():
    # the controllers' loop_delay_steps and measurement_delay_steps range: [0, 8]
    assert DelaySettings(loop_delay_steps=8, measurement_delay_steps=8).loop_delay_steps == 8
    for name in ("loop_delay_steps", "measurement_delay_steps"):
        with pytest.raises(ControlParameterError,
                           match=rf"'{name}' = 9 is out of range: expected an integer in "
                                 r"\[0, 8\] steps"):
            DelaySettings(**{name: 9})


@pytest.mark.parametrize("d", [2, 3])
def test_identification_switches_only_after_its_warm_up_and_dwell(d):
    # On the exact model the true delay's candidate predicts without error from the first
    # step, every other one misses by far more than SCORE_FLOOR: the switch test is met at
    # every step it is made. It is made once WARM_UP forgetting times of measurements are
    # recorded (2 x 2.5 ms = 10 steps of 0.5 ms: prepare() number 10, counting from 0) and
    # must hold for DWELL_TIME (2.5 ms = 5 steps, that one included): the delay in use
    # changes at prepare() number 14, and to d.
    warm_up, dwell = math.ceil(WARM_UP * IDENTIFY_TIME / H), math.ceil(DWELL_TIME / H)
    assert (warm_up, dwell) == (10, 5)
    rng = np.random.default_rng(3)
    loop = _DelayedNominalLoop(d, rng)
    loop.z[:] = 0.0  # the compensator's spool states start at rest too
    comp = DelayCompensator(MODEL, OMEGA, XI, DelaySettings(identify=True))
    zero = np.zeros(6)
    used = []
    for _ in range(30):
        comp.prepare(H, zero, zero, zero, zero, *loop.measured())
        used.append(comp.delay_in_use)
        u = 1e-3 * rng.standard_normal(6)
        comp.record(u)
        loop.step(u, zero)
    assert used == [0] * (warm_up + dwell - 1) + [d] * (30 - warm_up - dwell + 1)
