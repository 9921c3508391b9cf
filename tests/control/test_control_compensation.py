"""Valve-lag inverse (biquad) and dead-zone inverse."""

import math

import numpy as np
from numpy.testing import assert_allclose

from ehst.control.compensation import (
    biquad_rest_state,
    biquad_step,
    dead_zone_inverse,
    friction_feedforward_current,
    friction_force,
    valve_inverse_biquad,
)
from ehst.physics.actuator import friction_force as plant_friction_force

WV, XV, WF, XF, H = 2 * math.pi * 120, 0.6, 2 * math.pi * 400, 0.8, 5e-4


def _analog(s):
    return (s**2 / WV**2 + 2 * XV * s / WV + 1) / (s**2 / WF**2 + 2 * XF * s / WF + 1)


def test_biquad_keeps_dc_and_the_prewarp_frequency():
    b, a = valve_inverse_biquad(WV, XV, WF, XF, H)
    def response(w):
        z = np.exp(1j * w * H)
        return np.polyval(b, z) / np.polyval(a, z)
    assert_allclose(response(0.0), 1.0, rtol=1e-12)
    # bilinear prewarped at w_v: exact there (up to rounding)
    assert_allclose(response(WV), _analog(1j * WV), rtol=1e-10)
    # at 10 Hz the warping error of the poles is below 1e-3
    assert_allclose(response(2 * math.pi * 10), _analog(2j * math.pi * 10), rtol=1e-3)


def test_biquad_step_response_matches_difference_equation():
    b, a = valve_inverse_biquad(WV, XV, WF, XF, H)
    x = np.ones(400)
    y_ref = np.zeros_like(x)  # direct evaluation of a0 y[n] = sum b x - a1 y - a2 y
    for n in range(x.size):
        y_ref[n] = (b[0] * x[n] + (b[1] * x[n - 1] if n >= 1 else 0)
                    + (b[2] * x[n - 2] if n >= 2 else 0)
                    - (a[1] * y_ref[n - 1] if n >= 1 else 0)
                    - (a[2] * y_ref[n - 2] if n >= 2 else 0))
    z1 = z2 = np.zeros(1)
    out = []
    for xn in x:
        y, z1, z2 = biquad_step(b, a, np.array([xn]), z1, z2)
        out.append(y[0])
    assert_allclose(out, y_ref, rtol=1e-12, atol=1e-14)
    assert_allclose(out[-1], 1.0, rtol=1e-6)  # unit DC gain, settled after 0.2 s


def test_rest_state_gives_constant_output():
    b, a = valve_inverse_biquad(WV, XV, WF, XF, H)
    x = np.array([2e-3, -1e-4])
    z1, z2 = biquad_rest_state(b, a, x)
    for _ in range(5):
        y, z1, z2 = biquad_step(b, a, x, z1, z2)
        assert_allclose(y, x, rtol=1e-12)


def test_dead_zone_inverse_cancels_a_dead_band():
    d, w = 5e-5, 5e-6
    u = np.array([-2e-3, -1e-4, 1e-4, 3e-3])  # |u| >= 20 w: tanh(20) = 1 - 8e-18
    cmd = dead_zone_inverse(u, d, w)
    passed = np.sign(cmd) * np.maximum(np.abs(cmd) - d, 0.0)  # the dead band, by hand
    assert_allclose(passed, u, rtol=1e-12)
    assert dead_zone_inverse(np.array([0.0]), d, w)[0] == 0.0
    assert_allclose(dead_zone_inverse(u, 0.0, w), u)


FRICTION = dict(coulomb=150.0, stribeck=100.0, stribeck_velocity=0.01, friction_velocity=1e-3)
CHAMBER = dict(area=0.0019, flow_gain=1.26, leakage=2e-12, compliance=3.8e-4 / (4 * 7e8))


def test_friction_force_is_the_plants_law_without_the_viscous_part():
    v = np.linspace(-0.05, 0.05, 101)
    plant = plant_friction_force(v, 0.0, 150.0, 100.0, 0.01, 1e-3)
    assert_allclose(friction_force(v, **FRICTION), plant, rtol=1e-12, atol=1e-12)


def test_friction_feedforward_closed_forms():
    a_kq = CHAMBER["area"] * CHAMBER["flow_gain"]
    # steady sliding at 0.1 m/s: F_n = F_c, no change over the step -> leakage flow only
    v = np.array([0.1, -0.1])
    i = friction_feedforward_current(v, v, v, H, **FRICTION, **CHAMBER)
    assert_allclose(i, np.array([1, -1]) * 2e-12 * 150.0 / a_kq, rtol=1e-12)
    # a reversal from -0.1 to +0.1 m/s within the step (F_n(0) = 0): the chambers must
    # swing the force by 2 F_c in h -> compliance 2 F_c / h of flow
    i = friction_feedforward_current(np.array([-0.1]), np.array([0.0]), np.array([0.1]), H,
                                     **FRICTION, **CHAMBER)
    assert_allclose(i, CHAMBER["compliance"] * 2 * 150.0 / H / a_kq, rtol=1e-12)


def test_held_feedforward_builds_the_friction_force_in_the_chamber():
    # The chamber alone, (V_t/4 beta) P' = K_q i - C_tl P, driven by the zero-order-held
    # feedforward of a reversal v(t) = -5 mm/s + 1 m/s^2 t (the friction swings by 2 x 250 N
    # through the Stribeck peak): solved exactly over each step, A P must equal F_n(v) at
    # every sample. The only approximation is the leakage term at the step's midpoint
    # velocity: its error is C_tl/compliance h (14.7 1/s x 0.5 ms = 0.7 %) of how far F_n
    # departs from its midpoint value over a step, at most ~20 N at the zero crossing where
    # the tanh swings 115 N per step: about 0.15 N (0.12 N measured). 0.25 N is asserted
    # (0.05 % of the 500 N swing; a feedforward off by one step would miss by ~115 N).
    c = CHAMBER
    decay = math.exp(-c["leakage"] / c["compliance"] * H)
    t = np.arange(21) * H
    v = -5e-3 + 1.0 * t
    pressure = friction_force(v[0], **FRICTION) / c["area"]
    built = [pressure * c["area"]]
    for k in range(20):
        i = friction_feedforward_current(v[k], 0.5 * (v[k] + v[k + 1]), v[k + 1], H,
                                         **FRICTION, **c)
        steady = c["flow_gain"] * i / c["leakage"]
        pressure = steady + (pressure - steady) * decay
        built.append(pressure * c["area"])
    assert_allclose(built, friction_force(v, **FRICTION), atol=0.25)


def test_internal_current_is_what_j_u_cannot_carry():
    from ehst.control.compensation import internal_current
    from ehst.physics.kinematics import PAPER_DECOMPOSITION as J
    from ehst.physics.kinematics import PAPER_SYNTHESIS as JP

    out = np.full(8, np.nan)
    internal_current(J @ np.array([1.0, -2.0, 3.0, 0.5, -0.25, 0.125]), J, JP, out)
    assert_allclose(out, 0.0, atol=1e-15)  # a DOF pattern has no internal part
    twist = np.array([0, 0, 0, 0, 1.0, -1.0, 1.0, -1.0])
    scissor = np.array([1.0, -1.0, -1.0, 1.0, 0, 0, 0, 0])
    internal_current(twist + 2 * scissor, J, JP, out)
    assert_allclose(out, twist + 2 * scissor, atol=1e-15)  # the patterns pass whole
    # three vertical valves open one way, one the other: the inverse's +-d has a twist part
    d = 5e-5
    mixed = dead_zone_inverse(np.array([0, 0, 0, 0, 2e-6, 3e-6, 1e-6, -1e-6]), d, 1e-7)
    internal_current(mixed, J, JP, out)
    assert_allclose(J @ (JP @ mixed) + out, mixed, atol=1e-18)
    assert abs(out[4] - 0.5 * d) < 1e-6 and abs(out[7] + 0.5 * d) < 1e-6
