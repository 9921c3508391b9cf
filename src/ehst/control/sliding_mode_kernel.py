"""The sliding-mode law's compiled kernels (numba, via :func:`ehst.physics.jit.kernel`):
the equivalent control with its switching term and one whole update of the law's state.
The law's state is laid out by the named offsets below, its settings and model are records
(LAW_SETTINGS, LAW_MODEL: fields by name, not by position); the law itself:
:mod:`ehst.control.sliding_mode`."""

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


#: the law's state (LAW_SIZE,): the offset of each part (6 values each, PRIMED 1): the
#: integral of e, the adaptive gain, the valve filter's two states, the saturation flags, the
#: surface s and the command u of the last step, the filter started, the equivalent control
INTEGRAL, K_HAT, Z1, Z2, SATURATED, S, U, PRIMED, U_LINEAR = 0, 6, 12, 18, 24, 30, 36, 42, 43
LAW_SIZE = 49

#: the law's fixed settings (one record): gains, compensation widths, limits and switches
LAW_SETTINGS = np.dtype([
    ("c1", "f8"), ("c2", "f8"), ("c3", "f8"),  # surface, 1/s, 1/s^2, 1/s^3 (c3 0 unless integral)
    ("gamma", "f8"), ("eps", "f8"),  # reaching term 1/s, boundary layer m/s^2
    ("adapt_rate", "f8"), ("adapt_exponent", "f8"), ("leakage", "f8"),  # kbar, gamma, sigma
    ("k_floor", "f8"), ("k_max", "f8"),  # beta, k_max: bounds of the adaptive gain, m/s^3
    ("dead_zone", "f8"), ("width", "f8"),  # dead-zone inverse (0: none) and its smoothing, A
    ("limit", "f8"),  # current limit, A
    ("integral", "?"), ("adaptive", "?"), ("valve", "?"), ("sign_law", "?")])

#: the nominal model and the loop's constants (one record; filter_b, filter_a: the valve-lag
#: inverse's biquad at the current step, set when the step changes)
LAW_MODEL = np.dtype([
    ("scaling", "f8", (6,)), ("a2", "f8", (6, 6)), ("a3", "f8", (6, 6)),
    ("g0_inv", "f8", (6, 6)), ("bias", "f8", (8,)), ("effective_bias", "f8", (8,)),
    ("decomposition", "f8", (8, 6)), ("synthesis", "f8", (6, 8)),
    ("filter_b", "f8", (3,)), ("filter_a", "f8", (3,))])


@kernel
def update_law(st, h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc, model, settings,
               friction, internal):
    """One step of the law on the state st (LAW_SIZE,) in place; returns u_dof.

    ``model`` and ``settings``: one-element arrays of LAW_MODEL and LAW_SETTINGS.
    friction (6,) A: the friction feedforward added to the equivalent control (zeros if off).
    internal (8,) A: written with the dead-zone inverse's part along the internal-force
    patterns (zeros without the inverse).
    """
    m, g = model[0], settings[0]
    sc, c1, c2, c3 = m.scaling, g.c1, g.c2, g.c3
    e = sc * (ref_pose - pose)
    e_d = sc * (ref_vel - vel)
    e_dd = sc * (ref_acc - acc)
    saturated = st[SATURATED:SATURATED + 6] > 0.5
    if g.integral:
        st[INTEGRAL:INTEGRAL + 6] += np.where(saturated, 0.0, h * e)
    s = e_dd + c1 * e_d + c2 * e + c3 * st[INTEGRAL:INTEGRAL + 6]
    k_hat = st[K_HAT:K_HAT + 6].copy()
    u = equivalent_current(e, e_d, e_dd, sc * ref_jerk, sc * vel, sc * acc, s, k_hat, m.a2,
                            m.a3, m.g0_inv, c1, c2, c3, g.gamma, g.eps, g.sign_law)
    st[U_LINEAR:U_LINEAR + 6] = u
    u = u + friction
    if g.valve:
        fb, fa = m.filter_b, m.filter_a
        if st[PRIMED] < 0.5:  # first step: start the filter at rest on its input
            z1, z2 = biquad_rest_state(fb, fa, u)
            st[Z1:Z1 + 6] = z1
            st[Z2:Z2 + 6] = z2
            st[PRIMED] = 1.0
        u, z1, z2 = biquad_step(fb, fa, u, st[Z1:Z1 + 6].copy(), st[Z2:Z2 + 6].copy())
        st[Z1:Z1 + 6] = z1
        st[Z2:Z2 + 6] = z2
    decomposition, bias = m.decomposition, m.bias
    u_act = matvec(decomposition, u)
    if g.dead_zone > 0.0:
        # the plant's dead band acts on the total current bias + J u: invert it there
        u_act = dead_zone_added(m.effective_bias + u_act, g.dead_zone, g.width) - bias
        u = matvec(m.synthesis, u_act)
        internal_current(u_act, decomposition, m.synthesis, internal)
    else:
        internal[:] = 0.0
    act_saturated = np.abs(bias + u_act) >= g.limit
    for dof in range(6):  # a DOF saturates when any actuator it drives does
        hit = 0.0
        for i in range(8):
            if decomposition[i, dof] != 0.0 and act_saturated[i]:
                hit = 1.0
        st[SATURATED + dof] = hit
    if g.adaptive:
        abs_s = np.abs(s)
        rise = g.adapt_rate * abs_s**g.adapt_exponent * np.sign(abs_s - g.eps)
        rise = np.where(saturated & (rise > 0.0), 0.0, rise)
        k_next = k_hat + h * (rise - g.leakage * (k_hat - g.k_floor))
        st[K_HAT:K_HAT + 6] = np.minimum(np.maximum(k_next, g.k_floor), g.k_max)
    st[S:S + 6] = s
    st[U:U + 6] = u
    return u.copy()
