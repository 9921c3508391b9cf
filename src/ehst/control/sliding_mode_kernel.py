"""The sliding-mode law's compiled kernels (numba, via :func:`ehst.physics.jit.kernel`):
the equivalent control with its switching term and one whole update of the law's state.
The layout of the state and the meaning of every argument: :mod:`ehst.control.sliding_mode`."""

from __future__ import annotations

import numpy as np

from ..physics.jit import kernel
from .compensation import biquad_rest_state, biquad_step, dead_zone_added, internal_current


@kernel
def matvec(matrix, vector):
    out = np.zeros(matrix.shape[0])
    for i in range(matrix.shape[0]):
        acc = 0.0
        for j in range(matrix.shape[1]):
            acc += matrix[i, j] * vector[j]
        out[i] = acc
    return out


@kernel
def equivalent_current(e, e_d, e_dd, ref_jerk, vel, acc, s, k_hat, a2, a3, g0_inv, c1, c2, c3,
                        gamma, eps, sign_law):
    sat = np.sign(s) if sign_law else np.minimum(np.maximum(s / eps, -1.0), 1.0)
    v = (ref_jerk + matvec(a2, vel) + matvec(a3, acc) + c1 * e_dd + c2 * e_d + c3 * e
         + gamma * s + k_hat * sat)
    return matvec(g0_inv, v)


@kernel
def update_law(st, h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc, sc, a2, a3, g0_inv,
            fb, fa, bias, effective_bias, decomposition, synthesis, gains, integral, adaptive,
            valve, friction, sign_law, internal):
    """One step of the law on the state st (49,) in place (layout:
    ``SlidingModeController._SLICES``); returns u_dof.

    friction (6,) A: the friction feedforward added to the equivalent control (zeros if off).
    internal (8,) A: written with the dead-zone inverse's part along the internal-force
    patterns (zeros without the inverse).

    gains = (c1, c2, c3 (0 unless integral), Gamma, eps, kbar, gamma, sigma, beta, k_max,
    dead zone d (0: no dead-zone inverse), smoothing width w (A), current limit (A)).
    """
    (c1, c2, c3, gamma, eps, adapt_rate, adapt_exponent, leakage, k_floor, k_max, dead_zone,
     width, limit) = gains
    e = sc * (ref_pose - pose)
    e_d = sc * (ref_vel - vel)
    e_dd = sc * (ref_acc - acc)
    saturated = st[24:30] > 0.5
    if integral:
        st[0:6] += np.where(saturated, 0.0, h * e)
    s = e_dd + c1 * e_d + c2 * e + c3 * st[0:6]
    k_hat = st[6:12].copy()
    u = equivalent_current(e, e_d, e_dd, sc * ref_jerk, sc * vel, sc * acc, s, k_hat, a2, a3,
                            g0_inv, c1, c2, c3, gamma, eps, sign_law)
    st[43:49] = u
    u = u + friction
    if valve:
        if st[42] < 0.5:  # first step: start the filter at rest on its input
            z1, z2 = biquad_rest_state(fb, fa, u)
            st[12:18] = z1
            st[18:24] = z2
            st[42] = 1.0
        u, z1, z2 = biquad_step(fb, fa, u, st[12:18].copy(), st[18:24].copy())
        st[12:18] = z1
        st[18:24] = z2
    u_act = matvec(decomposition, u)
    if dead_zone > 0.0:
        # the plant's dead band acts on the total current bias + J u: invert it there
        u_act = dead_zone_added(effective_bias + u_act, dead_zone, width) - bias
        u = matvec(synthesis, u_act)
        internal_current(u_act, decomposition, synthesis, internal)
    else:
        internal[:] = 0.0
    act_saturated = np.abs(bias + u_act) >= limit
    for dof in range(6):  # a DOF saturates when any actuator it drives does
        hit = 0.0
        for i in range(8):
            if decomposition[i, dof] != 0.0 and act_saturated[i]:
                hit = 1.0
        st[24 + dof] = hit
    if adaptive:
        abs_s = np.abs(s)
        rise = adapt_rate * abs_s**adapt_exponent * np.sign(abs_s - eps)
        rise = np.where(saturated & (rise > 0.0), 0.0, rise)
        k_next = k_hat + h * (rise - leakage * (k_hat - k_floor))
        st[6:12] = np.minimum(np.maximum(k_next, k_floor), k_max)
    st[30:36] = s
    st[36:42] = u
    return u.copy()
