"""ThreeState's compensations: the designed response 1/P(s), the per-valve dead-zone inverse,
and the friction feedforward at the table's designed velocity."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.control.actuator_compensation import static_opening
from ehst.control.compensation import dead_zone_inverse, friction_dof_current
from ehst.control.designed_response import DesignedResponse
from ehst.control.three_state import ThreeState, ThreeStateCompensation
from ehst.control.validation import ControlParameterError
from ehst.physics.kinematics import PAPER_DECOMPOSITION as J
from ehst.physics.parameters import PlantParameters
from ehst.physics.plant import PlantModel
from ehst.physics.valve import valve_command

H = 0.0005
Z6 = np.zeros(6)
W_B, W_H, XI_H = 2 * math.pi * 20, 2 * math.pi * 30, 0.6  # ThreeState's defaults


def _designed(frequency):
    """1/P(j w) of Eq. 2 from its factors (not from the code under test)."""
    s = 2j * math.pi * frequency
    return 1.0 / ((s / W_B + 1.0) * (s * s / W_H**2 + 2 * XI_H * s / W_H + 1.0))


@pytest.mark.parametrize("frequency", [0.5, 5.0, 20.0])
def test_the_designed_response_is_one_over_p_at_steady_state(frequency):
    # a sine through the discretised 1/P(s), after 0.4 s (the slowest pole, w_b, has decayed
    # to e^-50): amplitude and phase of 1/P(j w). Tolerance 0.3 % of the amplitude: the
    # bilinear transform's warping, prewarped at w_b and w_h, is (w h)^2 / 12 relative away
    # from those frequencies (4e-4 at 20 Hz); an error in a coefficient is larger
    response = DesignedResponse(W_B, W_H, XI_H, 2)
    t = np.arange(0.0, 0.6, H)
    x = np.sin(2 * math.pi * frequency * t)
    y = np.array([response.step(H, np.array([v, -2.0 * v])) for v in x])
    g = _designed(frequency)
    expected = abs(g) * np.sin(2 * math.pi * frequency * t + np.angle(g))
    late = t >= 0.4
    assert_allclose(y[late, 0], expected[late], atol=3e-3 * abs(g))
    assert_allclose(y[late, 1], -2.0 * y[late, 0], rtol=1e-12)  # channels independent


def test_the_designed_response_lags_by_the_closed_loops_delay():
    # at low frequency 1/P(s) ~ exp(-s tau), tau = 1/w_b + 2 xi_h/w_h = 14.3 ms: a ramp
    # comes out shifted by tau (to 1 % of tau once the transient has gone)
    response = DesignedResponse(W_B, W_H, XI_H, 1)
    t = np.arange(0.0, 0.5, H)
    y = np.array([response.step(H, np.array([0.0 if k == 0 else k * H]))[0]
                  for k in range(t.size)])
    tau = 1 / W_B + 2 * XI_H / W_H
    assert_allclose(t[-1] - y[-1], tau, rtol=1e-2)


def test_the_designed_response_starts_at_rest_on_its_first_input_and_restores_its_state():
    response = DesignedResponse(W_B, W_H, XI_H, 3)
    x = np.array([0.1, -2.0, 3.0])
    for _ in range(5):  # a constant input from the start gives itself (DC gain 1, at rest)
        assert_allclose(response.step(H, x), x, rtol=1e-12)
    response.step(H, 2 * x)
    saved = response.get_state()
    after = [response.step(H, 3 * x) for _ in range(4)]
    response.set_state(saved)
    assert_allclose([response.step(H, 3 * x) for _ in range(4)], after, rtol=0, atol=0)
    with pytest.raises(ControlParameterError, match="expected 10 finite values"):
        response.set_state(np.zeros(9))


def test_j_u_plus_internal_current_is_the_per_valve_dead_zone_inverse():
    # ThreeState with and without its dead-zone inverse on the same inputs: J u + internal of
    # the first is the per-valve inverse of the second's valve currents about the valves'
    # static opening b, also where the vertical valves want currents of mixed sign; and the
    # plant's dead band turns those currents back into b + the wanted ones (|i| >> w, to
    # 1e-9 of the rated current: the tanh is within e^-40 of its limit at 40 w)
    params = PlantParameters()
    d = params.dead_zone * params.rated_current
    on = ThreeState(params, compensation=ThreeStateCompensation(
        dead_zone_compensation=True, dead_zone_smoothing=0.01))
    off = ThreeState(params)
    opening = static_opening(params)
    rng = np.random.default_rng(3)
    mixed = 0
    for _ in range(40):
        ref = rng.normal(0.0, [3e-4, 3e-4, 3e-5, 5e-4, 5e-4, 3e-4])
        args = (H, ref, Z6, Z6, Z6, Z6, Z6, Z6)
        wanted = opening + J @ off.update(*args)
        valves = J @ on.update(*args) + on.internal_current
        mixed += int(len(set(np.sign(wanted[4:]))) > 1)
        assert_allclose(valves, dead_zone_inverse(wanted, d, 0.01 * d), rtol=1e-12,
                        atol=1e-15)
        far = np.abs(wanted) > 40 * 0.01 * d
        passed = valve_command(valves, params.rated_current, d, params.current_limit)
        assert_allclose(passed[far], wanted[far] / params.rated_current, atol=1e-9)
    assert mixed > 5  # the case the internal current exists for was exercised
    assert np.abs(off.internal_current).max() == 0.0


def test_at_rest_the_inverse_commands_the_plants_holding_current():
    # reference, table and measurements at rest: the compensated law's valve currents are
    # the plant's own holding current (the static opening past the dead band on the four
    # vertical valves, zero on the horizontal ones), to 1e-12 A (the opening is 13 smoothing
    # widths past zero: tanh within 1e-11 of 1), so the table does not sag at the start;
    # the paper's law commands none
    params = PlantParameters()
    on = ThreeState(params, compensation=ThreeStateCompensation(
        dead_zone_compensation=True, dead_zone_smoothing=0.01))
    held = PlantModel(params).holding_current()
    assert np.abs(held[4:]).min() > params.dead_zone * params.rated_current  # vertical: open
    assert_allclose(J @ on.update(H, *[Z6] * 7) + on.internal_current, held, atol=1e-12)
    assert_allclose(J @ ThreeState(params).update(H, *[Z6] * 7), np.zeros(8), atol=0)


def test_the_friction_is_fed_forward_at_the_designed_motion_of_the_table():
    # a 1-Hz X sine reference: the feedforward current (with it on, less without) is the
    # nominal friction current at the table's designed motion, the reference through
    # 1/P(j w) (amplitude 0.998, 14 ms later), here computed in closed form. Within 1 % of its
    # peak after 0.5 s (the response's start has decayed; the bilinear response is within
    # 2e-4 of 1/P(j w) at 1 Hz, and the friction is steep: 250 N per mm/s at reversal).
    # Feeding the reference's own motion forward, as the sliding-mode laws do, is 14 ms
    # early: 54 % of the peak off
    params = PlantParameters()
    on = ThreeState(params, compensation=ThreeStateCompensation(friction_compensation=True))
    off = ThreeState(params)
    t = np.arange(0.0, 1.5, H)
    w, amplitude = 2 * math.pi, 1e-3
    delta, expected = [], []
    lead = 2 * params.valve_damping / params.valve_omega
    g = _designed(1.0)
    for tk in t:
        phasor = amplitude * np.exp(1j * w * tk)
        pose, vel, acc, jerk = (np.array([x, 0, 0, 0, 0, 0]) for x in (
            phasor.imag, (1j * w * phasor).imag, ((1j * w) ** 2 * phasor).imag,
            ((1j * w) ** 3 * phasor).imag))
        delta.append((on.update(H, pose, vel, acc, jerk, pose, vel, acc)
                      - off.update(H, pose, vel, acc, jerk, pose, vel, acc))[0])
        motion = [np.array([(g * (1j * w) ** k * phasor).imag, 0, 0, 0, 0, 0])
                  for k in (1, 2, 3)]
        expected.append(friction_dof_current(params, off._scale, lead, H, *motion)[0])
    late = t > 0.5
    peak = np.abs(expected).max()
    assert_allclose(np.array(delta)[late], np.array(expected)[late], atol=0.01 * peak)


def test_the_friction_current_is_the_nominal_one_at_the_designed_motion():
    # a constant reference velocity from the start: the designed response is at rest on it,
    # so the feedforward is friction_dof_current of exactly that motion
    params = PlantParameters()
    on = ThreeState(params, compensation=ThreeStateCompensation(friction_compensation=True))
    off = ThreeState(params)
    vel = np.array([0.01, -0.02, 0.005, 0.0, 0.0, 0.0])
    args = (H, Z6, vel, Z6, Z6, Z6, Z6, Z6)
    lead = 2 * params.valve_damping / params.valve_omega
    expected = friction_dof_current(params, off._scale, lead, H, vel, Z6, Z6)
    assert np.abs(expected[:3]).min() > 0
    assert_allclose(on.update(*args) - off.update(*args), expected, rtol=1e-9)


def test_the_state_holds_the_designed_response_with_the_friction_feedforward():
    on = ThreeState(compensation=ThreeStateCompensation(friction_compensation=True))
    plain = ThreeState()
    assert on.get_state().size == plain.get_state().size + 18 * 3 + 1
    rng = np.random.default_rng(1)
    inputs = [(H, *rng.normal(0, 1e-3, (7, 6))) for _ in range(6)]
    on.update(*inputs[0])
    saved = on.get_state()
    first = [on.update(*a) for a in inputs[1:]]
    on.set_state(saved)
    assert_allclose([on.update(*a) for a in inputs[1:]], first, rtol=0, atol=0)
    on.reset()
    with pytest.raises(ControlParameterError):
        on.set_state(np.zeros(3))
