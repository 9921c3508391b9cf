"""ThreeState: the closed loop of Eq. 1 with the derived gains equals Eq. 2."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

from ehst.control.nominal import nominal_model
from ehst.control.three_state import ThreeState, three_state_gains_for_loop
from ehst.control.validation import ControlParameterError
from ehst.physics.parameters import PlantParameters

# one loop per row: K (m/s/A), w_v, xi_v, w_n, xi_n, w_b, w_h, xi_h (rad/s, -)
LOOPS = [
    (662.0, 2 * math.pi * 120, 0.6, 137.6, 0.059, 2 * math.pi * 20, 2 * math.pi * 30, 0.6),
    (662.0, 2 * math.pi * 120, 0.6, 188.4, 0.046, 2 * math.pi * 0.5, 2 * math.pi * 30, 0.6),
    (10.0, 300.0, 0.7, 50.0, 0.2, 20.0, 80.0, 0.5),
]


def _open_loop(k, wv, xv, wn, xn):
    """Eq. 1 as a scipy TransferFunction, built from its factors (not from our code)."""
    valve = [1 / wv**2, 2 * xv / wv, 1.0]
    hydraulic = [1 / wn**2, 2 * xn / wn, 1.0]
    den = np.polymul([1.0, 0.0], np.polymul(valve, hydraulic))
    return np.array([k]), den


@pytest.mark.parametrize("loop", LOOPS, ids=["X-20Hz", "Z-0.5Hz", "generic"])
def test_closed_loop_equals_eq2(loop):
    k, wv, xv, wn, xn, wb, wh, xh = loop
    g = three_state_gains_for_loop(k, wv, xv, wn, xn, wb, wh, xh)
    num_w, den_w = _open_loop(k, wv, xv, wn, xn)
    ff = [float(g.k_ar), float(g.k_vr), float(g.k_dr)]
    fb = [float(g.k_af), float(g.k_vf), float(g.k_df)]
    # y/r = W ff / (1 + W fb) = k ff / (den + k fb)
    cl_num = np.polymul(num_w, ff)
    cl_den = np.polyadd(den_w, np.polymul(num_w, fb))
    desired_den = np.polymul([1 / wb, 1.0], [1 / wh**2, 2 * xh / wh, 1.0])
    w = np.logspace(-2, 4, 400)
    _, closed = signal.freqs(cl_num, cl_den, worN=w)
    _, desired = signal.freqs([1.0], desired_den, worN=w)
    # Both sides are ratios of double-precision polynomials; the cancelled quadratic Q
    # is exact only to rounding, so a relative 1e-7 bounds what 5th-order polynomial
    # evaluation over six decades can keep.
    assert_allclose(closed, desired, rtol=1e-7)
    # the cancelled quadratic Q = k (K_dr + K_vr s + K_ar s^2) must be a stable pole pair
    assert np.all(np.roots(np.array(ff)).real < 0.0)


def test_closed_loop_coefficients_divide_exactly():
    """Closed-loop denominator = P(s) * Q(s) coefficient by coefficient (Q = numerator)."""
    k, wv, xv, wn, xn, wb, wh, xh = LOOPS[2]
    g = three_state_gains_for_loop(k, wv, xv, wn, xn, wb, wh, xh)
    num_w, den_w = _open_loop(k, wv, xv, wn, xn)
    q = k * np.array([float(g.k_ar), float(g.k_vr), float(g.k_dr)])
    cl_den = np.polyadd(den_w, np.polymul(num_w, [float(g.k_af), float(g.k_vf),
                                                  float(g.k_df)]))
    desired = np.polymul(np.polymul([1 / wb, 1.0], [1 / wh**2, 2 * xh / wh, 1.0]), q)
    # coefficients span ~1e-9..1; compare each relative to the largest: 1e-12
    assert_allclose(cl_den, desired, rtol=0, atol=1e-12 * np.max(np.abs(desired)))


def test_gains_use_the_nominal_model_per_dof():
    params = PlantParameters()
    ctl = ThreeState(params)
    model = nominal_model(params)
    # K = K_q A / (A^2 + C_tl B_c), by hand from Table 1 and the chosen parameters
    k_q = (400e-3 / 60 / 0.01) * math.sqrt(25e6 / 7e6)
    k_expected = k_q * 0.0019 / (0.0019**2 + 2e-12 * 2000.0)
    assert_allclose(model.velocity_gain, k_expected, rtol=1e-12)
    g = three_state_gains_for_loop(k_expected, 2 * math.pi * 120, 0.6,
                                   model.hydraulic_frequency(), model.hydraulic_damping(),
                                   2 * math.pi * 20, 2 * math.pi * 30, 0.6)
    assert_allclose(ctl.gains.k_vf, g.k_vf, rtol=1e-12)
    assert_allclose(ctl.gains.k_df, ctl.gains.k_dr, rtol=0)


def test_update_is_feedforward_minus_feedback_with_rotation_scaling():
    ctl = ThreeState()
    g = ctl.gains
    pose = np.array([1e-3, 0, 0, 2e-3, 0, 0])  # X in m, Rx in rad
    vel = np.array([0.01, 0, 0, 0.0, 0, 0])
    acc = np.zeros(6)
    zero = np.zeros(6)
    u = ctl.update(5e-4, pose, zero, zero, zero, zero, vel, acc)
    # X: K_dr r - K_vf v; Rx: paper units are r * angle with r = 0.32 m
    assert_allclose(u[0], g.k_dr[0] * 1e-3 - g.k_vf[0] * 0.01, rtol=1e-12)
    assert_allclose(u[3], g.k_dr[3] * 0.32 * 2e-3, rtol=1e-12)
    # perfect tracking of a constant pose: K_dr = K_df, so no current
    still = ctl.update(5e-4, pose, zero, zero, zero, pose, zero, zero)
    assert_allclose(still, 0.0, atol=1e-18)


@pytest.mark.parametrize("name,value", [("omega_b", 0.0), ("omega_h", -1.0), ("xi_h", 0.0)],
                         ids=["omega_b", "omega_h", "xi_h"])
def test_parameter_errors_name_the_parameter(name, value):
    with pytest.raises(ControlParameterError, match=f"'{name}'.*out of range"):
        ThreeState(**{name: value})


def test_state_is_the_delay_compensations_only():
    ctl = ThreeState()
    assert ctl.get_state().size == ctl.delay.get_state().size
    with pytest.raises(ControlParameterError, match="expected"):
        ctl.set_state(np.ones(2))
