"""The plant's right-hand side, RK4 integration and outputs as compiled kernels (private).

The only implementation of the plant equations (docs/model.md); PlantModel in plant.py
prepares the arguments and calls these. Written in the numba-compatible subset: scalar loops
over the 8 actuators, so the same source runs compiled (``jit.kernel``) or, with
``NUMBA_DISABLE_JIT=1``, as plain Python for debugging.

Everything that may change at run time is an argument, read at every call:

* ``c``: the per-actuator constants (18, 8), one row per field of CONSTANT_FIELDS (the rows
  are the arrays of ``_plant_constants.Constants``; actuator faults change them);
* ``mats``: (linear part (36, 36), inverse mass matrix (6, 6), platform hinges b_i (3, 8),
  base hinges a_i (3, 8), small-angle J^T (6, 8));
* ``forcing`` (36,): the inputs' constant part of dx/dt (omega^2 u in the spool-rate rows,
  M^-1 times an external wrench in the pose-rate rows);
* ``scalars``: SCALAR_FIELDS (geometry and end-stop constants, SI units).
"""

from __future__ import annotations

import math

import numpy as np

from .jit import kernel

#: order of the arrays in ``c`` (the fields of _plant_constants.Constants)
CONSTANT_FIELDS = ("minus_one", "one", "supply", "laminar2", "gain_full", "gain_slope",
                   "gain_cap", "ch_area", "coulomb", "stribeck", "inv_vs2", "exp_floor",
                   "inv_vf", "viscous", "area", "dead_band", "command_cap", "omega2_per_amp")
#: order of the floats in ``scalars``: L0 (m), payload offset c (m, 3), total weight (N),
#: payload weight (N), half stroke S (m), end-stop stiffness (N/m) and damping (N s/m)
SCALAR_FIELDS = ("length0", "offset_x", "offset_y", "offset_z", "weight", "payload_weight",
                 "half_stroke", "stop_stiffness", "stop_damping")

(_MINUS_ONE, _ONE, _SUPPLY, _LAMINAR2, _GAIN_FULL, _GAIN_SLOPE, _GAIN_CAP, _CH_AREA, _COULOMB,
 _STRIBECK, _INV_VS2, _EXP_FLOOR, _INV_VF, _VISCOUS, _AREA, _DEAD_BAND, _COMMAND_CAP,
 _OMEGA2_PER_AMP) = range(len(CONSTANT_FIELDS))

#: floor of the Stribeck exponent: exp of very negative numbers returns denormals, which are
#: ~5x slower to compute and multiply; exp(-50) < 2e-22 makes the term negligible
FRICTION_EXP_FLOOR = -50.0
#: penetration (m) over which the end-stop damping ramps up to its full value, so that the
#: contact force starts from zero instead of jumping by c*v at first contact
END_STOP_DAMPING_DEPTH = 1e-4


@kernel
def friction(v, viscous, coulomb, stribeck, inv_vs2, inv_vf, exp_floor):
    """B v + (F_c + F_s exp(max(v^2 inv_vs2, floor))) tanh(v inv_vf) (N); inv_vs2 = -1/v_s^2."""
    decay = math.exp(max(v * v * inv_vs2, exp_floor))
    return (coulomb + stribeck * decay) * math.tanh(v * inv_vf) + viscous * v


@kernel
def end_stop(x, v, half_stroke, stiffness, damping):
    """End-stop force on the rod (N), positive beyond +S: k d + c min(|d|/d0, 1) v with the
    penetration d = x - clip(x, -S, S), limited to the sign of d; zero inside the stroke."""
    pen = x - min(max(x, -half_stroke), half_stroke)
    if pen == 0.0:
        return 0.0
    ramp = min(abs(pen) * (1.0 / END_STOP_DAMPING_DEPTH), 1.0)
    raw = stiffness * pen + damping * ramp * v
    if pen > 0.0:
        return max(raw, 0.0)
    return min(raw, 0.0)


@kernel
def rotation_rates(ry, rz, wx, wy, wz, w_cross, second):
    """Fill [w]x (3, 3) and [a]x + [w]x^2 (3, 3), 1/s and 1/s^2: R' = [w]x R, R'' = second R
    for R = Rz Ry Rx at angle rates (wx, wy, wz) (rad/s) and zero angle accelerations.

    Axes a_x = Rz Ry e_x, a_y = Rz e_y, a_z = e_z; w = sum_k rate_k a_k and
    a = rate_y (rate_z a_z x a_y) + rate_x ((rate_z a_z + rate_y a_y) x a_x).
    """
    cy, sy, cz, sz = math.cos(ry), math.sin(ry), math.cos(rz), math.sin(rz)
    ax0, ax1, ax2 = cz * cy, sz * cy, -sy
    ay0, ay1 = -sz, cz
    om0, om1, om2 = wx * ax0 + wy * ay0, wx * ax1 + wy * ay1, wx * ax2 + wz
    u0, u1, u2 = wy * ay0, wy * ay1, wz
    al0 = wy * -wz * cz + wx * (u1 * ax2 - u2 * ax1)
    al1 = wy * -wz * sz + wx * (u2 * ax0 - u0 * ax2)
    al2 = wx * (u0 * ax1 - u1 * ax0)
    w_cross[0, 0], w_cross[0, 1], w_cross[0, 2] = 0.0, -om2, om1
    w_cross[1, 0], w_cross[1, 1], w_cross[1, 2] = om2, 0.0, -om0
    w_cross[2, 0], w_cross[2, 1], w_cross[2, 2] = -om1, om0, 0.0
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for k in range(3):
                acc += w_cross[i, k] * w_cross[k, j]
            second[i, j] = acc
    second[0, 1] -= al2
    second[0, 2] += al1
    second[1, 0] += al2
    second[1, 2] -= al0
    second[2, 0] -= al1
    second[2, 1] += al0


@kernel
def fill_forcing(current, c, out):
    """Fill out (36,): zero except omega^2 u in the spool-rate rows, u from the current (A):
    |i| past the dead band, capped at command_cap (A), times omega^2 / rated current."""
    out[:] = 0.0
    for i in range(8):
        magnitude = min(max(abs(current[i]) - c[_DEAD_BAND, i], 0.0), c[_COMMAND_CAP, i])
        out[8 + i] = math.copysign(magnitude, current[i]) * c[_OMEGA2_PER_AMP, i]


@kernel
def spool_bound(x, command, inv_omega):
    """max_i |u_i| + sqrt(e_i^2 + (xv'_i/w)^2), e = xv - u: the spool never leaves it over
    a step with u held (the valve's error energy does not grow)."""
    bound = 0.0
    for i in range(8):
        error = x[i] - command[i]
        swing = x[8 + i] * inv_omega
        bound = max(bound, abs(command[i]) + math.sqrt(error * error + swing * swing))
    return bound


@kernel
def rates(x, forcing, c, mats, scalars, exact, dx, force, stroke, velocity, jt, prod):
    """dx/dt into dx (36,) and the actuator forces into force (8,) for state x (36,).

    Also fills stroke and velocity (8,), J^T (6, 8) and, for the exact geometry, the hinge
    products prod (12, 8) = [R b + p; dR/dR_k b] (untouched for the small-angle geometry).
    """
    linear, minv, platform, base, jt0 = mats
    length0, ox, oy, oz, weight, payload_weight, half_stroke, stop_k, stop_c = scalars
    for r in range(36):
        acc = 0.0
        for j in range(36):
            acc += linear[r, j] * x[j]
        dx[r] = acc + forcing[r]
    # kinematics: strokes, J^T, and the z components of dR/dR{x,y} c (gravity moment)
    if exact:
        px, py, pz, rx, ry, rz = x[24], x[25], x[26], x[27], x[28], x[29]
        cx, sx = math.cos(rx), math.sin(rx)
        cy, sy = math.cos(ry), math.sin(ry)
        cz, sz = math.cos(rz), math.sin(rz)
        r00, r10, r20 = cz * cy, sz * cy, -sy
        r01 = cz * sy * sx - sz * cx
        r11 = sz * sy * sx + cz * cx
        r21 = cy * sx
        r02 = cz * sy * cx + sz * sx
        r12 = sz * sy * cx - cz * sx
        r22 = cy * cx
        # rows [R | p], dR/dRx = R [e_x]x, dR/dRy, dR/dRz = [e_z]x R, acting on [b_i; 1]
        m = ((r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz),
             (0.0, r02, -r01, 0.0), (0.0, r12, -r11, 0.0), (0.0, r22, -r21, 0.0),
             (-cz * sy, r21 * cz, r22 * cz, 0.0), (-sz * sy, r21 * sz, r22 * sz, 0.0),
             (-cy, -sy * sx, -sy * cx, 0.0),
             (-r10, -r11, -r12, 0.0), (r00, r01, r02, 0.0), (0.0, 0.0, 0.0, 0.0))
        for i in range(8):
            b0, b1, b2 = platform[0, i], platform[1, i], platform[2, i]
            for r in range(12):
                row = m[r]
                prod[r, i] = row[0] * b0 + row[1] * b1 + row[2] * b2 + row[3]
            d0 = prod[0, i] - base[0, i]
            d1 = prod[1, i] - base[1, i]
            d2 = prod[2, i] - base[2, i]
            length = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            n0, n1, n2 = d0 / length, d1 / length, d2 / length
            jt[0, i], jt[1, i], jt[2, i] = n0, n1, n2
            for k in range(3):
                jt[3 + k, i] = (prod[3 + 3 * k, i] * n0 + prod[4 + 3 * k, i] * n1
                                + prod[5 + 3 * k, i] * n2)
            stroke[i] = length - length0
        offset_z0 = r22 * oy - r21 * oz
        offset_z1 = -cy * ox - sy * sx * oy - sy * cx * oz
    else:
        for i in range(8):
            acc = 0.0
            for k in range(6):
                jt[k, i] = jt0[k, i]
                acc += jt0[k, i] * x[24 + k]
            stroke[i] = acc
        offset_z0 = oy
        offset_z1 = -ox
    # per actuator: orifice flow with the C1 laminar band -> dP/dt; friction, end stops
    for i in range(8):
        v = 0.0
        for k in range(6):
            v += x[30 + k] * jt[k, i]
        velocity[i] = v
        spool = x[i]
        pressure = x[16 + i]
        opening = min(max(spool, c[_MINUS_ONE, i]), c[_ONE, i])
        sign = 1.0 if opening > 0.0 else (-1.0 if opening < 0.0 else 0.0)
        dp = c[_SUPPLY, i] - sign * pressure
        dp2 = dp * dp
        root = dp / math.sqrt(math.sqrt(max(dp2, c[_LAMINAR2, i])))
        gain = c[_GAIN_FULL, i] - min(dp2 * c[_GAIN_SLOPE, i], c[_GAIN_CAP, i])
        dx[16 + i] += opening * root * gain - c[_CH_AREA, i] * v
        f = c[_AREA, i] * pressure - friction(v, c[_VISCOUS, i], c[_COULOMB, i],
                                              c[_STRIBECK, i], c[_INV_VS2, i], c[_INV_VF, i],
                                              c[_EXP_FLOOR, i])
        if abs(stroke[i]) > half_stroke:
            f -= end_stop(stroke[i], v, half_stroke, stop_k, stop_c)
        force[i] = f
    # rigid table: M q'' = J^T f + Q_g
    gen = np.empty(6)
    for k in range(6):
        acc = 0.0
        for i in range(8):
            acc += jt[k, i] * force[i]
        gen[k] = acc
    gen[2] -= weight
    gen[3] -= payload_weight * offset_z0
    gen[4] -= payload_weight * offset_z1
    for r in range(6):
        acc = 0.0
        for k in range(6):
            acc += minv[r, k] * gen[k]
        dx[30 + r] = acc + forcing[30 + r]


@kernel
def integrate(x, forcing, h, n, c, mats, scalars, exact):
    """State (36,) after n classical RK4 substeps of h/n (s) from x (not modified)."""
    dt = h / n
    half = 0.5 * dt
    sixth = dt / 6.0
    y = x.copy()
    tmp = np.empty(36)
    k1, k2, k3, k4 = np.empty(36), np.empty(36), np.empty(36), np.empty(36)
    force, stroke, velocity = np.empty(8), np.empty(8), np.empty(8)
    jt, prod = np.empty((6, 8)), np.empty((12, 8))
    for _ in range(n):
        rates(y, forcing, c, mats, scalars, exact, k1, force, stroke, velocity, jt, prod)
        for j in range(36):
            tmp[j] = y[j] + half * k1[j]
        rates(tmp, forcing, c, mats, scalars, exact, k2, force, stroke, velocity, jt, prod)
        for j in range(36):
            tmp[j] = y[j] + half * k2[j]
        rates(tmp, forcing, c, mats, scalars, exact, k3, force, stroke, velocity, jt, prod)
        for j in range(36):
            tmp[j] = y[j] + dt * k3[j]
        rates(tmp, forcing, c, mats, scalars, exact, k4, force, stroke, velocity, jt, prod)
        for j in range(36):
            y[j] = y[j] + sixth * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])
    return y


@kernel
def outputs(x, forcing, c, mats, scalars, exact, stroke, velocity, acceleration, force):
    """Fill the measured stroke, velocity, acceleration and force (8,) for state x (36,).

    a = J(q) q'' + (velocity-product terms of the exact geometry), with q'' from the state's
    forces and the external wrench's part of ``forcing`` (36,; its pose-rate rows: the valve
    current does not enter q'').
    """
    dx = np.empty(36)
    jt, prod = np.empty((6, 8)), np.empty((12, 8))
    rates(x, forcing, c, mats, scalars, exact, dx, force, stroke, velocity, jt, prod)
    for i in range(8):
        acc = 0.0
        for k in range(6):
            acc += dx[30 + k] * jt[k, i]
        acceleration[i] = acc
    if not exact:
        return
    length0 = scalars[0]
    w_cross, second = np.empty((3, 3)), np.empty((3, 3))
    rotation_rates(x[28], x[29], x[33], x[34], x[35], w_cross, second)
    for i in range(8):
        rotated0 = prod[0, i] - x[24]  # R b
        rotated1 = prod[1, i] - x[25]
        rotated2 = prod[2, i] - x[26]
        along = 0.0  # n . (R'' b)
        speed2 = 0.0  # |d'|^2, d' = q'_t + sum_k rate_k dR/dR_k b
        for r in range(3):
            along += jt[r, i] * (second[r, 0] * rotated0 + second[r, 1] * rotated1
                                 + second[r, 2] * rotated2)
            hinge_rate = (x[33] * prod[3 + r, i] + x[34] * prod[6 + r, i]
                          + x[35] * prod[9 + r, i] + x[30 + r])
            speed2 += hinge_rate * hinge_rate
        length = stroke[i] + length0
        acceleration[i] += along + (speed2 - velocity[i] * velocity[i]) / length
