"""Command compensations shared by the controllers: valve-lag, dead-zone and friction.

Valve inverse: the servo valve follows its current command through V(s) =
s^2/w_v^2 + 2 xi_v s/w_v + 1 (in the denominator). Multiplying the command by the realisable
lead filter L(s) = V(s) / F(s), F(s) = s^2/w_f^2 + 2 xi_f s/w_f + 1 with w_f > w_v, makes the
spool follow the wanted current through 1/F(s) instead: the lag moves from w_v to w_f.
L is discretised by the bilinear transform prewarped at w_v (or at a quarter of the sample
rate if the valve is faster than that), as a biquad in direct form II transposed (two
states per channel).

Dead-zone inverse: the valve passes no flow for |i| < d. Adding d tanh(u / w) to a wanted
current u cancels the dead band for |u| >> w; w is a small smoothing width that keeps the
command continuous through zero.

The dead band is per valve, so its inverse is too: it acts on the eight actuator currents
J u after the decomposition. Its added part d tanh(u_i / w) generally has a component along
the two internal-force patterns (x1 - x2 - y1 + y2, z1 - z2 + z3 - z4), which no DOF current
can make (J J^+ removes it): wherever the valves of a group want currents of mixed sign,
e.g. the four vertical valves near a vertical velocity reversal, that component is what
opens the minority valves. ``internal_current`` is that remainder, u_act - J J^+ u_act; the
loop delivers it next to J u_dof (the decomposition's ``u_internal`` input), or it is lost.

Friction feedforward: the plant's actuator friction beyond the viscous term (which the
nominal model already holds), F_n(v) = (F_c + F_s exp(-v^2/v_s^2)) tanh(v/v_f), is a force
the chambers must build. Per actuator, (V_t/4 beta) P_L' = K_q i - C_tl P_L - A x' with
A P_L = f + B x' + F_n, so supplying F_n on top of the nominal force takes the extra flow
(V_t/4 beta) F_n'/A + C_tl F_n/A. Held constant over one sample step h (zero-order hold),
the current that builds exactly the change of F_n over the step is

    i_f = [ (V_t/4 beta) (F_n(v_end) - F_n(v_start)) / h + C_tl F_n(v_mid) ] / (A K_q)   (A)

with v_start, v_mid, v_end the actuator velocities at the start, middle and end of the
interval the force must follow. The controller evaluates them on the reference (smooth and
known ahead, so no measurement noise or loop delay enters), shifted by the lag the spool
still has after the valve-lag inverse.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.jit import kernel
from ..physics.kinematics import PAPER_DECOMPOSITION, PAPER_SYNTHESIS


def bilinear_biquad(num: tuple[float, float, float], den: tuple[float, float, float],
                    h: float, prewarp: float) -> tuple[np.ndarray, np.ndarray]:
    """Discrete (b, a) of H(s) = (n2 s^2 + n1 s + n0) / (d2 s^2 + d1 s + d0), a[0] = 1.

    Bilinear transform s = c (z - 1)/(z + 1) with c = w_p / tan(w_p h / 2), so H(j w_p) is
    kept exactly. ``h`` in s, ``prewarp`` w_p in rad/s (w_p h < pi).
    """
    c = prewarp / math.tan(0.5 * prewarp * h)

    def z_poly(p2: float, p1: float, p0: float) -> np.ndarray:
        cc = c * c
        return np.array([p2 * cc + p1 * c + p0, 2.0 * (p0 - p2 * cc), p2 * cc - p1 * c + p0])

    b, a = z_poly(*num), z_poly(*den)
    return b / a[0], a / a[0]


def valve_inverse_biquad(omega_v: float, xi_v: float, omega_f: float, xi_f: float,
                         h: float, prewarp: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(b, a) of L(s) = V(s)/F(s) at sample step ``h`` (s); frequencies in rad/s.

    ``prewarp`` (rad/s) defaults to omega_v (needs omega_v h < pi).
    """
    num = (1.0 / omega_v**2, 2.0 * xi_v / omega_v, 1.0)
    den = (1.0 / omega_f**2, 2.0 * xi_f / omega_f, 1.0)
    return bilinear_biquad(num, den, h, omega_v if prewarp is None else prewarp)


@kernel
def biquad_step(b: np.ndarray, a: np.ndarray, x: np.ndarray, z1: np.ndarray,
                z2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One step of y = H(z) x per channel (direct form II transposed): (y, z1', z2')."""
    y = b[0] * x + z1
    return y, b[1] * x - a[1] * y + z2, b[2] * x - a[2] * y


@kernel
def biquad_rest_state(b: np.ndarray, a: np.ndarray, x: np.ndarray) -> tuple[np.ndarray,
                                                                                np.ndarray]:
    """States (z1, z2) at which a constant input x gives the steady output y = H(1) x."""
    y = x * (b.sum() / a.sum())
    z2 = b[2] * x - a[2] * y
    return y - b[0] * x, z2


def dead_zone_inverse(u: np.ndarray, dead_zone: float, width: float) -> np.ndarray:
    """u + d tanh(u / w) (A): the current that a dead band of half-width d (A) turns into u."""
    if dead_zone == 0.0:
        return np.asarray(u, dtype=float)
    return dead_zone_added(np.asarray(u, dtype=float), dead_zone, width)


@kernel
def dead_zone_added(u, dead_zone, width):
    """u + d tanh(u / w) for an array u (A), d > 0 (the compiled part of dead_zone_inverse)."""
    return u + dead_zone * np.tanh(u / width)


@kernel
def internal_current(u_act, decomposition, synthesis, out):
    """Write u_act - J (J^+ u_act) (A, (8,)) into ``out``: the part of the actuator currents
    along the internal-force patterns, which a DOF current J u cannot carry."""
    for i in range(decomposition.shape[0]):
        acc = 0.0
        for dof in range(decomposition.shape[1]):
            row = 0.0
            for j in range(synthesis.shape[1]):
                row += synthesis[dof, j] * u_act[j]
            acc += decomposition[i, dof] * row
        out[i] = u_act[i] - acc


def friction_force(velocity: np.ndarray, coulomb: float, stribeck: float,
                   stribeck_velocity: float, friction_velocity: float) -> np.ndarray:
    """F_n(v) = (F_c + F_s exp(-v^2/v_s^2)) tanh(v/v_f) (N): friction beyond the viscous part.

    ``velocity`` in m/s; forces in N; the two velocity scales in m/s.
    """
    v = np.asarray(velocity, dtype=float)
    return (coulomb + stribeck * np.exp(-(v / stribeck_velocity) ** 2)) * np.tanh(
        v / friction_velocity)



def friction_feedforward_current(v_start: np.ndarray, v_mid: np.ndarray, v_end: np.ndarray,
                                 h: float, *, coulomb: float, stribeck: float,
                                 stribeck_velocity: float, friction_velocity: float,
                                 area: float, flow_gain: float, leakage: float,
                                 compliance: float) -> np.ndarray:
    """i_f (A) per actuator held over a step ``h`` (s) that builds the friction F_n.

    Velocities (m/s) at the start, middle and end of the step; ``compliance`` = V_t/(4 beta)
    in m^3/Pa, ``leakage`` C_tl in m^3/(s Pa), ``area`` in m^2, ``flow_gain`` K_q in
    m^3/(s A); friction levels in N, velocity scales in m/s.
    """
    def force(v):
        return friction_force(v, coulomb, stribeck, stribeck_velocity, friction_velocity)

    rate = (force(v_end) - force(v_start)) / h
    return (compliance * rate + leakage * force(v_mid)) / (area * flow_gain)


def friction_dof_current(params, scaling: np.ndarray, lead: float, h: float, ref_vel,
                         ref_acc, ref_jerk) -> np.ndarray:
    """DOF current (6,) A held over the step ``h`` (s) that feeds the nominal friction forward.

    The reference (SI, (6,)) is put in paper units by ``scaling``, mapped to actuator motion
    by J and extrapolated (Taylor, to the jerk) to the start, middle and end of
    [t + lead, t + lead + h], ``lead`` (s) being the lag the spool still has behind the
    command; the per-actuator current of :func:`friction_feedforward_current` goes back
    through J's pseudo-inverse (the internal-force part, which J u cannot make, is dropped).
    ``params`` is the nominal :class:`~ehst.physics.parameters.PlantParameters`.
    """
    p = params
    vel, acc, jerk = (PAPER_DECOMPOSITION @ (scaling * np.asarray(x, dtype=float))
                      for x in (ref_vel, ref_acc, ref_jerk))

    def at(dt):
        return vel + acc * dt + 0.5 * jerk * dt * dt

    i_act = friction_feedforward_current(
        at(lead), at(lead + 0.5 * h), at(lead + h), h, coulomb=p.coulomb_friction,
        stribeck=p.stribeck_friction, stribeck_velocity=p.stribeck_velocity,
        friction_velocity=p.friction_velocity, area=p.area, flow_gain=p.no_load_flow_gain,
        leakage=p.leakage_coefficient, compliance=p.total_volume / (4.0 * p.bulk_modulus))
    return PAPER_SYNTHESIS @ i_act
