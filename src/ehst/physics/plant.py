"""The EHST plant: 8 valve-controlled cylinders driving a coupled 6-DOF rigid table.

State layout (36,), slices exported as module constants (and PlantModel attributes):

=========  ==========  ========  =====================================================
slice      name        unit      content
=========  ==========  ========  =====================================================
0:8        SPOOL       -         normalised spool positions xv, actuators x1 .. z4
8:16       SPOOL_RATE  1/s       spool velocities xv'
16:24      PRESSURE    Pa        load pressures P_L
24:30      POSE        m, rad    table pose X Y Z Rx Ry Rz
30:36      POSE_RATE   m/s, r/s  pose rates (rotations: rates of the angles of R)
=========  ==========  ========  =====================================================

Inputs: the total valve current (8,) in A (i_valve + i_offset) and, optionally, an external
wrench (6,) on the table (N, N m: a specimen's reaction), both held over a step. The plant has
no direct feedthrough: every output is a function of the state (and of the wrench held over
the step that led to it). Equations and parameter sources are in docs/model.md.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import EhstError
from . import _plant_kernel as _kernel
from ._plant_constants import (
    POSE,
    POSE_RATE,
    PRESSURE,
    SPOOL,
    SPOOL_RATE,
    STATE_SIZE,
    Constants,
    constants,
    linear_part,
)
from .actuator import beyond_stroke
from .faults import ActuatorFaults
from .geometry import actuator_geometry
from .kinematics import decomposition_matrix
from .orifice import LAMINAR_SLOPE_FACTOR, orifice_area_coefficient, spool_for_flow
from .parameters import ParameterError, PlantParameters, validate
from .rigid_body import mass_matrix, payload_offset, static_gravity_force
from .valve import holding_current

__all__ = ["STATE_SIZE", "SPOOL", "SPOOL_RATE", "PRESSURE", "POSE", "POSE_RATE",
           "DEFAULT_SUBSTEPS", "RK4_STABLE_STEP", "IntegrationError", "PlantOutputs", "PlantModel"]

#: the substeps step() uses at least: the accuracy choice (docs/model.md, "Integrator")
DEFAULT_SUBSTEPS = 2

#: RK4 stability bound used to size the substep: h_sub * stiffest_rate <= this. Classical
#: RK4 is stable on the negative real axis up to 2.785; the margin covers the valve's
#: complex pole pair (RK4's region reaches 2.6-2.8 in the directions of those poles).
RK4_STABLE_STEP = 2.5


#: the Constants fields that apply_faults rewrites (from nominal copies)
_FAULTED_CONSTANTS = ("gain_full", "gain_slope", "gain_cap", "omega2_per_amp")


class IntegrationError(ValueError, EhstError):
    """A step request that the explicit integrator cannot carry out stably."""


class PlantOutputs(NamedTuple):
    """Measured signals of the plant, all from the state alone (SI units)."""

    x_act: np.ndarray  # (8,) m, actuator stroke from mid position
    v_act: np.ndarray  # (8,) m/s
    a_act: np.ndarray  # (8,) m/s^2
    p_load: np.ndarray  # (8,) Pa
    f_act: np.ndarray  # (8,) N, net actuator force on the table
    pose_true: np.ndarray  # (6,) m, rad


class PlantModel:
    """Nonlinear plant with every constant precomputed from ``params``.

    ``exact_geometry=False`` replaces the exact stroke geometry by the small-angle Jacobian
    (strokes = J0 q, constant gravity moment): for error budgets, and 40 % cheaper.
    """

    STATE_SIZE = STATE_SIZE
    SPOOL = SPOOL
    SPOOL_RATE = SPOOL_RATE
    PRESSURE = PRESSURE
    POSE = POSE
    POSE_RATE = POSE_RATE

    def __init__(self, params: PlantParameters | None = None, *, exact_geometry: bool = True):
        p = validate(PlantParameters() if params is None else params)
        if p.laminar_pressure >= p.supply_pressure:
            raise ParameterError(
                f"parameter 'laminar_pressure' = {p.laminar_pressure!r} Pa must be below "
                f"supply_pressure = {p.supply_pressure!r} Pa")
        self.params = p
        self.exact_geometry = bool(exact_geometry)
        self.geometry = actuator_geometry(p)
        self.jacobian0 = decomposition_matrix(p.rotation_scale)
        self.mass_matrix = mass_matrix(p)
        self.mass_matrix_inverse = np.linalg.inv(self.mass_matrix)
        self.pressure_gain = 4.0 * p.bulk_modulus / p.total_volume  # c_h, Pa/m^3
        self.area_coefficient = orifice_area_coefficient(p.rated_flow, p.rated_pressure_drop,
                                                         p.oil_density)
        self._flow_coeff = self.area_coefficient * math.sqrt(2.0 / p.oil_density)
        self._const = constants(p, self.pressure_gain, self._flow_coeff)
        self._linked_const = self._table = None
        self._const_table()
        self._linear = linear_part(p, self.pressure_gain)
        # nominal copies: apply_faults rewrites _const and _linear in place from these
        self._nominal_const = self._const._replace(**{
            name: getattr(self._const, name).copy() for name in _FAULTED_CONSTANTS})
        self._nominal_linear = self._linear.copy()
        self.faults = ActuatorFaults()
        # geometry: platform hinges b_i (3, 8), base hinges a_i (3, 8), small-angle J^T (6, 8)
        self._platform = np.array(self.geometry.platform)
        self._base = np.array(self.geometry.base)
        self._jt0 = np.ascontiguousarray(self.jacobian0.T)
        offset = payload_offset(p)
        self._scalars = (float(self.geometry.length), float(offset[0]), float(offset[1]),
                         float(offset[2]), float(p.total_mass * p.gravity),
                         float(p.payload_mass * p.gravity), float(p.stroke),
                         float(p.end_stop_stiffness), float(p.end_stop_damping))
        self._static_gravity = static_gravity_force(p)
        self._stuck = np.zeros(8, dtype=bool)
        self._pressure_pole, self._other_poles, self._leak_pole = self._pole_bounds()
        self._omega2 = p.valve_omega**2
        self._inv_omega = 1.0 / p.valve_omega
        self.last_substeps = 0
        self._no_forcing = np.zeros(STATE_SIZE)  # outputs() without an external wrench
        self._equilibrium()

    # ----------------------------------------------------------------- equilibrium
    def _equilibrium(self) -> None:
        p = self.params
        jac = self.jacobian0
        # minimum-norm actuator forces against gravity: free of internal force (Eq. 10)
        force = jac @ np.linalg.solve(jac.T @ jac, -self._static_gravity)
        pressure = force / p.area
        if np.any(np.abs(pressure) >= p.supply_pressure - p.laminar_pressure):
            raise ParameterError(
                "parameter 'payload_mass' (or 'mass', 'area', 'supply_pressure'): the static "
                f"load pressures {pressure!r} Pa reach the supply pressure")
        spool = spool_for_flow(p.leakage_coefficient * pressure, pressure,
                               self.area_coefficient, p.oil_density, p.supply_pressure,
                               p.laminar_pressure)
        current = holding_current(spool, p.rated_current, p.dead_zone * p.rated_current)
        if np.any(np.abs(current) > p.current_limit):
            raise ParameterError(
                f"parameter 'current_limit' = {p.current_limit!r} A is below the holding "
                f"current {np.max(np.abs(current))!r} A needed against leakage")
        state = np.zeros(STATE_SIZE)
        state[SPOOL] = spool
        state[PRESSURE] = pressure
        self._initial_state = state
        self._holding_current = current
        self.static_forces = force  # (8,) N at initial_state()

    def initial_state(self) -> np.ndarray:
        """Static equilibrium at mid stroke (36,): pressures hold the weight, spools supply
        the leakage, all rates zero (a fresh copy)."""
        return self._initial_state.copy()

    def holding_current(self) -> np.ndarray:
        """Total valve current (8,), A, that holds initial_state() (includes the dead band)."""
        return self._holding_current.copy()

    # ----------------------------------------------------------------- faults
    def apply_faults(self, faults: ActuatorFaults) -> None:
        """Put the actuator faults ``faults`` into effect (replacing any earlier ones).

        Only constants change, in place: a stuck valve gets a zero current gain
        (omega2_per_amp) and zero spool rows in the linear part (xv' = 0, xv'' = 0: the spool
        stays where it is; call :meth:`arrest_spools` on the state to zero its rate); a weak
        valve's flow gains gain_full/gain_slope/gain_cap are scaled by its flow_factor; a leak
        adds c_h * extra_leakage to the pressure row's diagonal. The stability bounds follow.
        """
        if not isinstance(faults, ActuatorFaults):
            raise TypeError(f"expected ActuatorFaults, got {type(faults).__name__}")
        c, nominal = self._const, self._nominal_const
        stuck = np.array(faults.stuck, dtype=bool)
        factor = np.array(faults.flow_factor, dtype=float)
        for name in ("gain_full", "gain_slope", "gain_cap"):
            getattr(c, name)[:] = getattr(nominal, name) * factor
        c.omega2_per_amp[:] = np.where(stuck, 0.0, nominal.omega2_per_amp)
        linear = self._linear
        linear[:] = self._nominal_linear
        for k in np.flatnonzero(stuck):
            linear[SPOOL.start + k, :] = 0.0
            linear[SPOOL_RATE.start + k, :] = 0.0
        rows = np.arange(PRESSURE.start, PRESSURE.stop)
        linear[rows, rows] -= self.pressure_gain * np.array(faults.extra_leakage, dtype=float)
        self.faults = faults
        self._stuck = stuck
        self._pressure_pole, self._other_poles, self._leak_pole = self._pole_bounds()

    def arrest_spools(self, x) -> np.ndarray:
        """A copy of state x with the spool rates of the stuck valves set to zero."""
        y = np.array(x, dtype=float)
        y[SPOOL_RATE][self._stuck] = 0.0
        return y

    def set_supply_pressure(self, pressure) -> None:
        """Set the supply pressure (Pa), a scalar or one per actuator (8,), in place."""
        pressure = np.broadcast_to(np.asarray(pressure, dtype=float), (8,))
        if not (np.isfinite(pressure).all() and (pressure > self.params.laminar_pressure).all()):
            raise ParameterError(f"supply pressure {pressure!r} Pa: expected finite values "
                                 f"above laminar_pressure = {self.params.laminar_pressure!r} Pa")
        self._const.supply[:] = pressure

    def supply_pressure(self) -> np.ndarray:
        """The supply pressure (8,) in effect, Pa."""
        return self._const.supply.copy()

    # ----------------------------------------------------------------- right-hand side
    # The equations live in _plant_kernel (compiled); these methods pass the model's arrays,
    # read at every call (a fault may change the constant arrays or the linear part).
    def _const_table(self):
        """The constants (18, 8) whose rows are the arrays of ``self._const``.

        In-place changes of those arrays are seen at once; if ``self._const`` is replaced by
        another Constants, its values are copied into a new table and ``self._const`` is
        rebound to that table's rows (so later in-place changes are seen as well)."""
        const = self._const
        if const is not self._linked_const:
            table = np.array(const, dtype=float)
            self._const = self._linked_const = Constants(*table)
            self._table = table
        return self._table

    def _mats(self):
        return (self._linear, self.mass_matrix_inverse, self._platform, self._base, self._jt0)

    def _rates(self, x, forcing):
        """(dx/dt (36,), actuator forces (8,)) for state x; forcing (36,) holds omega^2 u."""
        dx, force = np.empty(STATE_SIZE), np.empty(8)
        _kernel.rates(x, forcing, self._const_table(), self._mats(), self._scalars,
                      self.exact_geometry, dx, force, np.empty(8), np.empty(8),
                      np.empty((6, 8)), np.empty((12, 8)))
        return dx, force

    def _forcing(self, current, wrench=None):
        """(36,) constant part of dx/dt: omega^2 u in the spool-rate rows, u from the current;
        M^-1 wrench in the pose-rate rows (wrench None: zero, exactly)."""
        current = np.asarray(current, dtype=float)
        if current.shape != (8,) or not current.flags.c_contiguous:
            current = np.ascontiguousarray(np.broadcast_to(current, 8))
        forcing = np.empty(STATE_SIZE)
        _kernel.fill_forcing(current, self._const_table(), forcing)
        if wrench is not None:
            forcing[POSE_RATE] = self.external_acceleration(wrench)
        return forcing

    def external_acceleration(self, wrench) -> np.ndarray:
        """q'' (6,) that an external wrench (6,) on the table (N, N, N, N m, N m, N m at the
        reference point) adds: M^-1 wrench."""
        wrench = np.asarray(wrench, dtype=float)
        if wrench.shape != (6,):
            raise ValueError(f"expected an external wrench of 6 values, got shape "
                             f"{wrench.shape}")
        return self.mass_matrix_inverse @ wrench

    def derivatives(self, x, current, wrench=None) -> np.ndarray:
        """dx/dt (36,) for state x (36,), total valve current (8,) in A and external wrench
        (6,) in N and N m (None: none)."""
        return self._rates(np.ascontiguousarray(x, dtype=float),
                           self._forcing(current, wrench))[0]

    # ----------------------------------------------------------------- integration
    def _pole_bounds(self) -> tuple[float, float, float]:
        """(pressure-pole bound per unit spool opening, bound of every other pole, leak pole),
        1/s.

        The orifice pressure pole is c_h (k_q |xv| dg/ddp + C_tl) with dg/ddp at most
        1.25/sqrt(p_l) (the laminar band); the others: the valve natural frequency, the
        friction slope ((F_c + F_s)/v_f + B) and the end-stop spring-damper, each on the
        lightest actuator-space mass. The leak pole c_h C_tl (the largest over the actuators,
        read from the linear part, so a leaking cylinder counts) adds to both.
        """
        p = self.params
        per_opening = self.pressure_gain * self._flow_coeff * LAMINAR_SLOPE_FACTOR / math.sqrt(
            p.laminar_pressure)
        jac = self.jacobian0
        inv_mass = float(np.max(np.linalg.eigvalsh(jac @ self.mass_matrix_inverse @ jac.T)))
        friction_slope = (p.coulomb_friction + p.stribeck_friction) / p.friction_velocity
        friction_pole = (friction_slope + p.viscous_damping) * inv_mass
        stop = 0.5 * p.end_stop_damping * inv_mass
        stop_pole = stop + math.sqrt(stop * stop + p.end_stop_stiffness * inv_mass)
        leak_pole = float(np.max(-np.diag(self._linear[PRESSURE, PRESSURE])))
        return per_opening, float(max(p.valve_omega, friction_pole, stop_pole)), leak_pole

    def stiffest_rate(self, spool_bound: float = 1.0) -> float:
        """Upper bound (1/s) of the plant's fastest eigenvalue magnitude over every state
        whose spool opening stays below ``spool_bound`` (-, at most 1: the stops)."""
        return (max(self._pressure_pole * min(spool_bound, 1.0), self._other_poles)
                + self._leak_pole)

    def min_substeps(self, h: float) -> int:
        """RK4 substeps that keep a step h (s) stable in any state (spool fully open)."""
        return max(1, math.ceil(h * self.stiffest_rate() / RK4_STABLE_STEP - 1e-9))

    def stable_substeps(self, x, current, h: float) -> int:
        """RK4 substeps that keep the step h (s) from state x under ``current`` (A) stable.

        With u held over the step the spool error e = xv - u obeys e'' = -w^2 e - 2 zeta w e',
        whose energy e^2 + (e'/w)^2 never grows (its rate is -4 zeta e'^2 / w), so
        |xv(t)| <= |u| + sqrt(e^2 + (e'/w)^2) over the whole step. This bounds the orifice
        pressure pole, and (h/n) stiffest_rate(bound) <= 2.5 fixes n.
        """
        x = np.ascontiguousarray(x, dtype=float)
        command = self._forcing(current)[8:16] / self._omega2
        return self._stable_substeps(x, command, h)

    def _stable_substeps(self, x, command, h):
        bound = _kernel.spool_bound(x, command, self._inv_omega)
        return max(1, math.ceil(h * self.stiffest_rate(bound) / RK4_STABLE_STEP - 1e-9))

    @staticmethod
    def derivative_evaluations(substeps: int) -> int:
        """Calls of the right-hand side per step (RK4: 4 per substep)."""
        return 4 * int(substeps)

    def step(self, x, current, h: float, substeps: int | None = None,
             wrench=None) -> np.ndarray:
        """State after h (s) with the total valve current (8,) A and the external wrench (6,)
        N, N m (None: none) held constant.

        Classical RK4 with n equal substeps (4 derivative evaluations each), where
        n = max(substeps, stable_substeps(x, current, h)); ``substeps`` None or 0 means
        DEFAULT_SUBSTEPS (2). ``last_substeps`` records the n used.
        """
        if not (h > 0.0 and math.isfinite(h)):
            raise IntegrationError(f"step size h must be positive and finite, got {h!r} s")
        requested = DEFAULT_SUBSTEPS if not substeps else int(substeps)
        if requested < 0:
            raise IntegrationError(f"substeps must be positive, got {substeps!r}")
        y = np.ascontiguousarray(x, dtype=float)
        forcing = self._forcing(current, wrench)
        n = max(requested, self._stable_substeps(y, forcing[8:16] / self._omega2, h))
        self.last_substeps = n
        return self._integrate(y, forcing, h, n)

    def _integrate(self, y, forcing, h, n):
        """n RK4 substeps of h/n without the stability check (y is not modified)."""
        return _kernel.integrate(y, forcing, h, n, self._const_table(), self._mats(),
                                 self._scalars, self.exact_geometry)

    # ----------------------------------------------------------------- outputs
    def outputs(self, x, wrench=None) -> PlantOutputs:
        """Measured signals for state x (no current input: no direct feedthrough).

        a_act = J(q) q'' + (velocity-product terms of the exact geometry), with q'' from the
        state's forces and the external wrench (6,) N, N m (None: none) through the mass
        matrix.
        """
        x = np.ascontiguousarray(x, dtype=float)
        stroke, velocity, acceleration, force = (np.empty(8), np.empty(8), np.empty(8),
                                                 np.empty(8))
        self.outputs_into(x, stroke, velocity, acceleration, force, wrench)
        return PlantOutputs(x_act=stroke, v_act=velocity, a_act=acceleration,
                            p_load=x[16:24].copy(), f_act=force, pose_true=x[24:30].copy())

    def outputs_into(self, x, stroke, velocity, acceleration, force, wrench=None) -> None:
        """Write the x_act, v_act, a_act and f_act of :meth:`outputs` into the given
        contiguous float64 (8,) arrays (x: contiguous float64 (36,)); no allocation without
        a wrench."""
        forcing = self._no_forcing
        if wrench is not None:
            forcing = np.zeros(STATE_SIZE)
            forcing[POSE_RATE] = self.external_acceleration(wrench)
        _kernel.outputs(x, forcing, self._const_table(), self._mats(), self._scalars,
                        self.exact_geometry, stroke, velocity, acceleration, force)

    def end_stop_hit(self, x) -> np.ndarray:
        """Bool (8,): actuator beyond its stroke (in contact with an end stop)."""
        return beyond_stroke(self.outputs(x).x_act, self.params.stroke)

