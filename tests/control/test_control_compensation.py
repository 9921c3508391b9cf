"""Valve-lag inverse (biquad) and dead-zone inverse."""

import math

import numpy as np
from numpy.testing import assert_allclose

from ehst.control.compensation import (
    biquad_rest_state,
    biquad_step,
    dead_zone_inverse,
    valve_inverse_biquad,
)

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
