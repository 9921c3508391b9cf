"""Three-state (three-variable) controller: feedforward plus feedback of pose, vel, acc.

Eqs. 1-4 of the paper, with the gains derived here (docs/control.md gives the derivation):
per DOF the open loop of Eq. 1 is W(s) = K / D(s), D(s) = s V(s) H(s), with the valve
V(s) = s^2/w_v^2 + 2 xi_v s/w_v + 1 and the hydraulic mode H(s) = s^2/w_n^2 + 2 xi_n s/w_n + 1.
With u = (K_dr + K_vr s + K_ar s^2) r - (K_df + K_vf s + K_af s^2) y the closed loop is

    y/r = K N(s) / (D(s) + K F(s)),   N = K_dr + K_vr s + K_ar s^2,  F = K_df + K_vf s + K_af s^2.

Asking it to equal G'(s) = 1/P(s), P(s) = (s/w_b + 1)(s^2/w_h^2 + 2 xi_h s/w_h + 1) (Eq. 2),
means D + K F = P Q and K N = Q for a quadratic Q = q0 + q1 s + q2 s^2 (its roots are closed-
loop poles cancelled by the feedforward zeros). Matching the s^5, s^4, s^3 coefficients
(which F cannot change) fixes Q; the s^2, s^1, s^0 ones give F.

The paper's law has no compensation; two can be switched on (:class:`ThreeStateCompensation`,
both off by default), as a lab runs a three-variable controller on valves with a dead band:
the per-valve dead-zone inverse about the valves' static opening
(:mod:`.actuator_compensation`), and the nominal friction fed forward at the velocity the
designed loop gives the table (the reference through 1/P(s), :mod:`.designed_response`; the
table lags the reference by some 14 ms, and Coulomb friction reverses with the table, not
with the reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.parameters import PlantParameters
from .actuator_compensation import DeadZoneInverse
from .compensation import friction_dof_current
from .designed_response import DesignedResponse
from .nominal import nominal_model
from .predictor import DelayCompensator, DelaySettings
from .validation import check_range


@dataclass(frozen=True)
class ThreeStateGains:
    """Per-DOF gains (6,) in paper units: A/m, A/(m/s), A/(m/s^2)."""

    k_dr: np.ndarray  # feedforward displacement
    k_vr: np.ndarray  # feedforward velocity
    k_ar: np.ndarray  # feedforward acceleration
    k_df: np.ndarray  # feedback displacement (= k_dr)
    k_vf: np.ndarray  # feedback velocity
    k_af: np.ndarray  # feedback acceleration


@dataclass(frozen=True)
class ThreeStateCompensation:
    """Which compensations ThreeState applies to its command (all off: the paper's law)."""

    dead_zone_compensation: bool = False  # the per-valve dead-zone inverse
    dead_zone_smoothing: float = 0.1  # its smoothing width over the dead band (-)
    friction_compensation: bool = False  # the nominal friction fed forward (designed response)


def open_loop_coefficients(omega_v, xi_v, omega_n, xi_n):
    """Coefficients (d5, d4, d3, d2, d1, d0) of D(s) = s V(s) H(s) (s^5 first)."""
    v2, v1 = 1.0 / omega_v**2, 2.0 * xi_v / omega_v
    h2, h1 = 1.0 / omega_n**2, 2.0 * xi_n / omega_n
    one = np.ones_like(np.asarray(omega_n, dtype=float))
    return (v2 * h2, v2 * h1 + v1 * h2, v2 + h2 + v1 * h1, v1 + h1, one, 0.0 * one)


def three_state_gains_for_loop(gain, omega_v, xi_v, omega_n, xi_n, omega_b, omega_h, xi_h):
    """Gains making K/D(s) with three-state control equal to Eq. 2 (arrays broadcast).

    Parameters
    ----------
    gain : K, open-loop velocity gain (m/s per A).
    omega_v, xi_v : valve natural frequency (rad/s) and damping (-).
    omega_n, xi_n : plant hydraulic natural frequency (rad/s) and damping (-).
    omega_b : desired first-order bandwidth w_b (rad/s).
    omega_h, xi_h : desired second-order frequency (rad/s) and damping (-).
    """
    d5, d4, d3, d2, _, _ = open_loop_coefficients(omega_v, xi_v, omega_n, xi_n)
    p3 = 1.0 / (omega_b * omega_h**2)
    p2 = 1.0 / omega_h**2 + 2.0 * xi_h / (omega_h * omega_b)
    p1 = 2.0 * xi_h / omega_h + 1.0 / omega_b
    q2 = d5 / p3
    q1 = (d4 - p2 * q2) / p3
    q0 = (d3 - p1 * q2 - p2 * q1) / p3
    k_dr, k_vr, k_ar = q0 / gain, q1 / gain, q2 / gain
    k_af = (q2 + p1 * q1 + p2 * q0 - d2) / gain
    k_vf = (q1 + p1 * q0 - 1.0) / gain
    return ThreeStateGains(k_dr=np.asarray(k_dr), k_vr=np.asarray(k_vr),
                           k_ar=np.asarray(k_ar), k_df=np.asarray(k_dr),
                           k_vf=np.asarray(k_vf), k_af=np.asarray(k_af))


class ThreeState:
    """Three-state controller for the six DOFs; its only state is the delay compensation's.

    Parameters
    ----------
    params : plant parameters (default ``PlantParameters()``); K, w_n, xi_n per DOF come
        from the diagonal of :func:`nominal_model`, w_v and xi_v from the valve.
    omega_b : desired bandwidth (rad/s), default 2 pi 20 Hz (twice the 10 Hz band edge).
    omega_h : desired second-order frequency (rad/s), default 2 pi 30 Hz (paper).
    xi_h : desired second-order damping (-), default 0.6 (paper).
    delay : :class:`~ehst.control.predictor.DelaySettings` (default: no delay, identification
        on); the predictor's spool follows the command through the valve (no valve inverse).
    compensation : :class:`ThreeStateCompensation` (default: none).

    ``update(...)`` returns u_dof (6,) in A (valve current per DOF through the paper's J);
    after it ``internal_current`` (8,) A holds the dead-zone inverse's part that J u_dof
    cannot carry (zeros without it).
    """

    def __init__(self, params: PlantParameters | None = None, omega_b: float = 2 * math.pi * 20,
                 omega_h: float = 2 * math.pi * 30, xi_h: float = 0.6,
                 delay: DelaySettings | None = None,
                 compensation: ThreeStateCompensation | None = None) -> None:
        self.params = params if params is not None else PlantParameters()
        check_range("omega_b", omega_b, 0.0, unit="rad/s")
        check_range("omega_h", omega_h, 0.0, unit="rad/s")
        check_range("xi_h", xi_h, 0.0, unit="-")
        self.omega_b, self.omega_h, self.xi_h = float(omega_b), float(omega_h), float(xi_h)
        model = nominal_model(self.params)
        self._scale = model.scaling
        self.gains = three_state_gains_for_loop(
            model.velocity_gain, self.params.valve_omega, self.params.valve_damping,
            model.hydraulic_frequency(), model.hydraulic_damping(),
            self.omega_b, self.omega_h, self.xi_h)
        self.delay = DelayCompensator(model, self.params.valve_omega,
                                      self.params.valve_damping, delay)
        c = compensation if compensation is not None else ThreeStateCompensation()
        self.compensation = c
        self.valves_compensated = bool(c.dead_zone_compensation and self.params.dead_zone > 0)
        self._inverse = (DeadZoneInverse(self.params, c.dead_zone_smoothing)
                         if self.valves_compensated else None)
        # the spool follows the command through the valve itself: 2 xi_v / w_v behind it
        self._friction_lead = 2.0 * self.params.valve_damping / self.params.valve_omega
        # the table's velocity, acceleration and jerk as the design has them (18 channels)
        self._response = (DesignedResponse(self.omega_b, self.omega_h, self.xi_h, 18)
                          if c.friction_compensation else None)

    def update(self, h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc) -> np.ndarray:
        """u_dof (6,) A from references and measurements (SI: m, rad and derivatives).

        ``ref_jerk`` serves only the reference's extrapolation over a loop delay. The law runs
        on the state predicted over the loop delay (:mod:`~ehst.control.predictor`).
        """
        g, sc = self.gains, self._scale
        ref_pose, ref_vel, ref_acc, _, pose, vel, acc = self.delay.prepare(
            h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc)
        feedforward = g.k_dr * ref_pose + g.k_vr * ref_vel + g.k_ar * ref_acc
        feedback = g.k_df * pose + g.k_vf * vel + g.k_af * acc
        u = sc * (feedforward - feedback)
        self.delay.record(u)
        if self._response is not None:
            motion = self._response.step(h, np.concatenate((ref_vel, ref_acc, ref_jerk)))
            u = u + friction_dof_current(self.params, sc, self._friction_lead, h,
                                         motion[:6], motion[6:12], motion[12:])
        if self.valves_compensated:
            u = self._inverse.apply(u)
        return u

    @property
    def internal_current(self) -> np.ndarray:
        """Valve currents (8,) A of the last update along the internal-force patterns (the
        dead-zone inverse's part J u_dof cannot make; zeros without it)."""
        return self._inverse.internal if self._inverse is not None else np.zeros(8)

    def get_state(self) -> np.ndarray:
        """The internal state: the delay compensation's, then the designed response's (with
        the friction feedforward; the law itself is static)."""
        if self._response is None:
            return self.delay.get_state()
        return np.concatenate((self.delay.get_state(), self._response.get_state()))

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state from :meth:`get_state`; raises ControlParameterError on a wrong
        size."""
        if self._response is None:
            self.delay.set_state(state)
            return
        arr = np.asarray(state, dtype=float).ravel()
        split = arr.size - self._response.STATE_SIZE
        self.delay.set_state(arr[:max(split, 0)])
        self._response.set_state(arr[split:])

    def reset(self) -> None:
        """Empty the delay history; the designed response starts again at rest."""
        self.delay.reset()
        if self._response is not None:
            self._response.reset()

