"""Sliding-mode family SMC, ASMC, ISMC, AISMC: one implementation with two flags.

Per DOF, in paper units (rotations as equivalent stroke, see :mod:`nominal`), with
e = ref - measured:

    s = e'' + C1 e' + C2 e (+ C3 int e  if integral)                         (Eq. 16)
    u = g0^-1 [ r''' + a2 q' + a3 q'' + C1 e'' + C2 e' (+ C3 e) + Gamma s + K sat(s/eps) ]

which makes the nominal model (Eq. 13, rho = 0) obey s' = -Gamma s - K sat(s/eps)
(Eq. 19 with a boundary layer; derivation in docs/control.md). K is fixed (= k0) unless
``adaptive``; then, per DOF (Eq. 20 with sigma-modification leakage and floor beta):

    k' = kbar |s|^gamma sign(|s| - eps) - sigma (k - beta),    beta <= k <= k_max.

The wanted current then goes through the valve-lag inverse and the dead-zone inverse (in
actuator space, around the loop's bias current; the plant's dead band acts on the current
before the spool dynamics), see :mod:`compensation`; both are on by default and shared.
``friction_compensation`` (off by default, shared when on) adds the current that builds the
nominal plant's Coulomb/Stribeck friction, computed from the reference velocity.
Anti-windup: while a DOF's command saturates an actuator (|J u| >= current limit), its
integral of e and the rise of its adaptive gain are frozen (conditional integration).
``switching = "sign"`` puts K sign(s) (Eqs. 18-19) in place of K sat(s/eps). The law runs
on the state predicted over the loop delay (:mod:`predictor`, shared by every controller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.kinematics import PAPER_DECOMPOSITION, PAPER_SYNTHESIS
from ..physics.parameters import PlantParameters
from .compensation import friction_dof_current, valve_inverse_biquad
from .nominal import nominal_model
from .predictor import DelayCompensator, DelaySettings
from .sliding_mode_kernel import (
    INTEGRAL,
    K_HAT,
    LAW_MODEL,
    LAW_SETTINGS,
    LAW_SIZE,
    PRIMED,
    SATURATED,
    U_LINEAR,
    Z1,
    Z2,
    S,
    U,
    equivalent_current,
    update_law,
)
from .validation import ControlParameterError, check_range

SWITCHING_LAWS = ("boundary", "sign")  # K sat(s/eps), and the discontinuous K sign(s)


@dataclass(frozen=True)
class SlidingModeGains:
    """Gains common to SMC, ASMC, ISMC and AISMC (units for the paper-unit DOFs, m).

    ``k0`` is the fixed switching gain of SMC/ISMC and the initial adaptive gain of
    ASMC/AISMC; the adaptive fields are used only when adaptive, ``c3`` only when integral.
    """

    c1: float = 540.0  # 1/s      } surface poles: e'' + C1 e' + C2 e -> 312 rad/s, zeta 0.87
    c2: float = 97200.0  # 1/s^2  }
    c3: float = 3.0e6  # 1/s^3, integral variants (c1 c2 > c3: Hurwitz surface)
    gamma: float = 500.0  # 1/s, Gamma of the exponential reaching term
    eps: float = 0.05  # m/s^2, boundary-layer half width on s
    k0: float = 5.0  # m/s^3, switching gain K (fixed, or the initial k_hat)
    adapt_rate: float = 1000.0  # kbar, (m/s^3)/s per (m/s^2)^gamma
    adapt_exponent: float = 0.5  # gamma of Eq. 20, in (0, 1)
    leakage: float = 1.0  # sigma, 1/s
    k_floor: float = 0.5  # beta, m/s^3
    k_max: float = 20.0  # m/s^3, cap: Gamma + k_max/eps = 900 1/s, half the stable limit
    valve_compensation: bool = True
    lead_frequency: float = 1000.0  # Hz, analog w_f of the valve-lag inverse (> valve's)
    lead_damping: float = 0.5  # xi_f
    dead_zone_compensation: bool = True
    dead_zone: float | None = None  # A; None: the plant's dead_zone * rated_current
    dead_zone_smoothing: float = 0.1  # w / d of the dead-zone inverse
    friction_compensation: bool = False  # feed the nominal friction forward (ref velocity)
    current_limit: float | None = None  # A, anti-windup threshold; None: the plant's
    switching: str = "boundary"  # "boundary": K sat(s/eps); "sign": K sign(s) (Eqs. 18-19)
    k_initial: float = 0.0  # m/s^3, initial k_hat of the adaptive variants; 0: k0

    def __post_init__(self) -> None:
        pos = {"c1": "1/s", "c2": "1/s^2", "c3": "1/s^3", "gamma": "1/s", "eps": "m/s^2",
               "k0": "m/s^3", "k_floor": "m/s^3", "lead_frequency": "Hz",
               "lead_damping": "-", "dead_zone_smoothing": "-"}
        for name, unit in pos.items():
            check_range(name, getattr(self, name), 0.0, unit=unit)
        check_range("adapt_rate", self.adapt_rate, 0.0, low_inclusive=True,
                    unit="(m/s^3)/s/(m/s^2)^gamma")
        check_range("adapt_exponent", self.adapt_exponent, 0.0, 1.0, high_inclusive=False,
                    unit="-")
        check_range("leakage", self.leakage, 0.0, low_inclusive=True, unit="1/s")
        check_range("k_max", self.k_max, self.k0, low_inclusive=True, unit="m/s^3 (>= k0)")
        check_range("k0", self.k0, self.k_floor, low_inclusive=True,
                    unit="m/s^3 (>= k_floor)")
        check_range("c3", self.c3, 0.0, self.c1 * self.c2, high_inclusive=False,
                    unit="1/s^3 (below c1*c2: Hurwitz integral surface)")
        if self.dead_zone is not None:
            check_range("dead_zone", self.dead_zone, 0.0, low_inclusive=True, unit="A")
        if self.current_limit is not None:
            check_range("current_limit", self.current_limit, 0.0, unit="A")
        if self.switching not in SWITCHING_LAWS:
            raise ControlParameterError(f"parameter 'switching' = {self.switching!r}: expected "
                                        f"one of {', '.join(SWITCHING_LAWS)}")
        if self.k_initial != 0.0:
            check_range("k_initial", self.k_initial, self.k_floor, self.k_max,
                        low_inclusive=True, unit="m/s^3 (0, or in [k_floor, k_max])")


class SlidingModeController:
    """SMC / ASMC / ISMC / AISMC for the six DOFs (flags ``adaptive``, ``integral``).

    Parameters
    ----------
    params : plant parameters for the nominal model (default ``PlantParameters()``).
    gains : :class:`SlidingModeGains` (default ``SlidingModeGains()``).
    adaptive : adapt the switching gain per DOF (Eq. 20 with leakage).
    integral : add C3 * int(e) to the sliding surface (Eq. 16).
    bias_current : (8,) A added to J u at the valves by the loop (e.g. the plant's holding
        current), default zeros; the dead-zone inverse and the saturation test use the total.
    delay : :class:`~ehst.control.predictor.DelaySettings` (default: none, identify on).

    ``update`` returns u_dof (6,) in A; after it, ``s`` (6,) m/s^2 holds the surface of that
    step, ``k_hat`` (6,) m/s^3 the (adapted) switching gain of the next (paper units) and
    ``internal_current`` (8,) A the part of the dead-zone inverse that J u_dof cannot carry
    (add it at the valves: ``J u_dof + internal_current`` is the per-valve inverse).
    """

    LAW_SIZE = LAW_SIZE
    #: the parts of the law's state (the kernel's offsets, :mod:`.sliding_mode_kernel`)
    _SLICES = {"integral": slice(INTEGRAL, INTEGRAL + 6), "k_hat": slice(K_HAT, K_HAT + 6),
               "z1": slice(Z1, Z1 + 6), "z2": slice(Z2, Z2 + 6),
               "saturated": slice(SATURATED, SATURATED + 6), "s": slice(S, S + 6),
               "u": slice(U, U + 6), "primed": slice(PRIMED, PRIMED + 1),
               "u_linear": slice(U_LINEAR, U_LINEAR + 6)}

    def __init__(self, params: PlantParameters | None = None,
                 gains: SlidingModeGains | None = None, *, adaptive: bool = False,
                 integral: bool = False, bias_current: np.ndarray | None = None,
                 delay: DelaySettings | None = None) -> None:
        self.params = params if params is not None else PlantParameters()
        self.gains = gains if gains is not None else SlidingModeGains()
        self.adaptive, self.integral = bool(adaptive), bool(integral)
        model = nominal_model(self.params)
        self.model = model
        self._scale = model.scaling
        self._g0_inv = np.linalg.inv(model.g0)
        g = self.gains
        self._dead_zone = (self.params.dead_zone * self.params.rated_current
                           if g.dead_zone is None else g.dead_zone)
        self._limit = self.params.current_limit if g.current_limit is None else g.current_limit
        self._c3 = g.c3 if self.integral else 0.0
        bias = np.zeros(8) if bias_current is None else np.asarray(bias_current, float)
        if bias.shape != (8,) or not np.all(np.isfinite(bias)):
            raise ControlParameterError(f"parameter 'bias_current': expected 8 finite "
                                        f"currents (A), got shape {bias.shape}")
        self._bias = bias.copy()
        # the part of the bias the dead band lets through
        self._effective_bias = np.sign(bias) * np.maximum(np.abs(bias) - self._dead_zone, 0.0)
        dead_zone = self._dead_zone if g.dead_zone_compensation else 0.0
        # the law's settings and model, as the kernel takes them (fixed: the gains are frozen)
        self._settings = np.zeros(1, LAW_SETTINGS)
        for name, value in (("c1", g.c1), ("c2", g.c2), ("c3", self._c3), ("gamma", g.gamma),
                            ("eps", g.eps), ("adapt_rate", g.adapt_rate),
                            ("adapt_exponent", g.adapt_exponent), ("leakage", g.leakage),
                            ("k_floor", g.k_floor), ("k_max", g.k_max),
                            ("dead_zone", dead_zone),
                            ("width", g.dead_zone_smoothing * dead_zone),
                            ("limit", self._limit), ("integral", self.integral),
                            ("adaptive", self.adaptive), ("valve", g.valve_compensation),
                            ("sign_law", g.switching == "sign")):
            self._settings[0][name] = value
        self._model = np.zeros(1, LAW_MODEL)
        for name, value in (("scaling", self._scale), ("a2", model.a2), ("a3", model.a3),
                            ("g0_inv", self._g0_inv), ("bias", self._bias),
                            ("effective_bias", self._effective_bias),
                            ("decomposition", PAPER_DECOMPOSITION),
                            ("synthesis", PAPER_SYNTHESIS)):
            self._model[0][name] = value
        self._filter_h = None
        self._b = self._a = None
        self._state = np.zeros(self.LAW_SIZE)
        self._internal = np.zeros(8)  # output of the last update, not state
        lag = ((2 * math.pi * g.lead_frequency, g.lead_damping) if g.valve_compensation else
               (self.params.valve_omega, self.params.valve_damping))
        self.delay = DelayCompensator(model, *lag, delay)  # its state follows the law's
        self.STATE_SIZE = self.LAW_SIZE + self.delay.get_state().size
        self.reset()

    # --- state -------------------------------------------------------------------------
    def reset(self) -> None:
        """Initial state: zero integral, k_hat = k0 (or k_initial), no filter, no history."""
        g = self.gains
        self._state[:] = 0.0
        self._state[self._SLICES["k_hat"]] = (g.k_initial if self.adaptive and g.k_initial
                                              else g.k0)
        self.delay.reset()

    def get_state(self) -> np.ndarray:
        """A copy of the whole internal state as one flat float array (STATE_SIZE,): the
        law's (LAW_SIZE) then the delay compensation's."""
        return np.concatenate((self._state, self.delay.get_state()))

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state from :meth:`get_state` (exactly; raises on a wrong size)."""
        arr = np.asarray(state, dtype=float).ravel()
        if arr.size != self.STATE_SIZE or not np.all(np.isfinite(arr)):
            raise ControlParameterError(
                f"state: expected {self.STATE_SIZE} finite values, got {arr.size}")
        self.delay.set_state(arr[self.LAW_SIZE:])
        self._state[:] = arr[:self.LAW_SIZE]

    @property
    def s(self) -> np.ndarray:
        """Sliding variable of the last update (6,), m/s^2 (paper units)."""
        return self._state[self._SLICES["s"]].copy()

    @property
    def k_hat(self) -> np.ndarray:
        """Switching gain for the next update (6,), m/s^3: k0 after reset, then adapted."""
        return self._state[self._SLICES["k_hat"]].copy()

    @property
    def internal_current(self) -> np.ndarray:
        """Valve currents (8,) A of the last update along the internal-force patterns: the
        per-valve dead-zone inverse's part that J u_dof cannot make (zeros without it)."""
        return self._internal.copy()

    def diagnostics_into(self, s: np.ndarray, k_hat: np.ndarray, internal: np.ndarray) -> None:
        """Write :attr:`s`, :attr:`k_hat` and :attr:`internal_current` into the given (6,),
        (6,) and (8,) arrays (no copies made)."""
        s[:] = self._state[self._SLICES["s"]]
        k_hat[:] = self._state[self._SLICES["k_hat"]]
        internal[:] = self._internal

    @property
    def integral_of_error(self) -> np.ndarray:
        """int(e) dt (6,), m s (paper units); stays zero unless ``integral``."""
        return self._state[self._SLICES["integral"]].copy()

    # --- law ---------------------------------------------------------------------------
    def _coefficients(self, h: float) -> None:
        if self._filter_h != h:
            check_range("h", h, 0.0, unit="s")
            g = self.gains
            # prewarp at the valve frequency, or below Nyquist if the valve is faster
            prewarp = min(self.params.valve_omega, 0.5 * math.pi / h)
            self._b, self._a = valve_inverse_biquad(
                self.params.valve_omega, self.params.valve_damping,
                2.0 * math.pi * g.lead_frequency, g.lead_damping, h, prewarp)
            self._model[0]["filter_b"] = self._b
            self._model[0]["filter_a"] = self._a
            self._filter_h = h

    def equivalent_current(self, e, e_d, e_dd, ref_jerk, vel, acc, s, k_hat) -> np.ndarray:
        """g0^-1 [r''' + a2 q' + a3 q'' + C1 e'' + C2 e' + C3 e + Gamma s + K sat(s/eps)] (A).

        All arguments (6,) in paper units (m and derivatives); ``k_hat`` in m/s^3.
        """
        g, m = self.gains, self.model
        return equivalent_current(*(np.ascontiguousarray(v, dtype=float) for v in (
            e, e_d, e_dd, ref_jerk, vel, acc, s, k_hat)), m.a2, m.a3, self._g0_inv, g.c1, g.c2,
            self._c3, g.gamma, g.eps, g.switching == "sign")

    def friction_lead(self) -> float:
        """Lag (s) of the spool behind the command, which the friction feedforward leads by.

        With the valve-lag inverse the spool follows through 1/F(s), whose low-frequency
        delay is 2 xi_f / omega_f; without it through the valve's own 2 xi_v / omega_v.
        """
        g, p = self.gains, self.params
        if g.valve_compensation:
            return 2.0 * g.lead_damping / (2.0 * math.pi * g.lead_frequency)
        return 2.0 * p.valve_damping / p.valve_omega

    def friction_current(self, h, ref_vel, ref_acc, ref_jerk) -> np.ndarray:
        """DOF current (6,) A held over the step ``h`` (s) that feeds the nominal friction,
        led by :meth:`friction_lead` (:func:`~.compensation.friction_dof_current`)."""
        return friction_dof_current(self.params, self._scale, self.friction_lead(), h,
                                    ref_vel, ref_acc, ref_jerk)

    def update(self, h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc) -> np.ndarray:
        """Advance one control step of ``h`` (s); return u_dof (6,) A.

        References and measurements are SI (m, rad and their derivatives), (6,) each. The
        law runs on the state predicted over the loop delay and on the reference at the time
        the command acts (:class:`~ehst.control.predictor.DelayCompensator`).
        """
        g = self.gains
        ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc = self.delay.prepare(
            h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc)
        valve = bool(g.valve_compensation)
        friction = (self.friction_current(h, ref_vel, ref_acc, ref_jerk)
                    if g.friction_compensation else _NO_FRICTION)
        if valve:
            self._coefficients(h)
        inputs = [np.ascontiguousarray(v, dtype=float)
                  for v in (ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc)]
        u = update_law(self._state, float(h), *inputs, self._model, self._settings, friction,
                       self._internal)
        self.delay.record(self._state[self._SLICES["u_linear"]])
        return u


_NO_FRICTION = np.zeros(6)


class Smc(SlidingModeController):
    """Conventional SMC: fixed switching gain k0, no integral term."""

    def __init__(self, params=None, gains=None, bias_current=None, delay=None) -> None:
        super().__init__(params, gains, adaptive=False, integral=False,
                         bias_current=bias_current, delay=delay)


class Asmc(SlidingModeController):
    """Adaptive SMC: switching gain adapted from k0, no integral term."""

    def __init__(self, params=None, gains=None, bias_current=None, delay=None) -> None:
        super().__init__(params, gains, adaptive=True, integral=False,
                         bias_current=bias_current, delay=delay)


class Ismc(SlidingModeController):
    """Integral SMC: fixed switching gain k0, integral sliding surface."""

    def __init__(self, params=None, gains=None, bias_current=None, delay=None) -> None:
        super().__init__(params, gains, adaptive=False, integral=True,
                         bias_current=bias_current, delay=delay)


class Aismc(SlidingModeController):
    """Adaptive integral SMC (the paper's proposal): both parts."""

    def __init__(self, params=None, gains=None, bias_current=None, delay=None) -> None:
        super().__init__(params, gains, adaptive=True, integral=True,
                         bias_current=bias_current, delay=delay)


CONTROLLERS = {"smc": Smc, "asmc": Asmc, "ismc": Ismc, "aismc": Aismc}
