"""EhstPlant FMU: the nonlinear 8-actuator, 6-DOF electro-hydraulic shaking table.

Inputs are valve currents (A) and the wrench a specimen exerts on the table (N, N m; zero when
unconnected); outputs are actuator and table signals computed from the integrated state (and
the wrench held over the step that led to it): the plant has no direct feedthrough. Every
physical parameter of :class:`~ehst.physics.parameters.PlantParameters` is an FMI parameter
with its default, and so is every actuator fault of
:class:`~ehst.physics.faults.FaultSettings` (default: none).
"""

import dataclasses
import math

import numpy as np
from pythonfmu.enums import Fmi2Status

from ehst.fmi.ports import all_finite, any_nonzero
from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import WRENCH_UNITS, pose_units
from ehst.physics.actuator import update_end_stop_flags
from ehst.physics.faults import FAULT_SPECS, FaultSettings
from ehst.physics.kinematics import ACTUATORS
from ehst.physics.plant import PlantModel


class EhstPlant(EhstSlave):
    """Eight valve-controlled cylinders driving a coupled 6-DOF rigid table."""

    description = ("Nonlinear 6-DOF electro-hydraulic shaking table: 8 servo valves, orifice "
                   "flow, oil compressibility, leakage, friction, dead zone, rigid coupled table")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_plant_parameters()
        self.add_parameter("substeps", 0, "1", "Least RK4 substeps per communication step; "
                           "0 = the default (2); more are taken whenever stability needs them",
                           low=0, high=10000)
        defaults = FaultSettings()
        for field in dataclasses.fields(FaultSettings):
            spec = FAULT_SPECS[field.name]
            unit = "1" if spec.unit == "-" else spec.unit
            self.add_parameter(field.name, getattr(defaults, field.name), unit,
                               "Fault: " + spec.description)
        self.add_input("i_valve", 8, "A", "Valve control current, x1 x2 y1 y2 z1 z2 z3 z4")
        self.add_input("i_offset", 8, "A", "Valve null offset current (pressure stabilizer), "
                       "summed with i_valve")
        self.add_output("x_act", 8, "m", "Actuator stroke from mid position")
        self.add_output("v_act", 8, "m/s", "Actuator velocity")
        self.add_output("a_act", 8, "m/s2", "Actuator acceleration")
        self.add_output("p_load", 8, "Pa", "Load pressure P_L of each actuator")
        self.add_output("f_act", 8, "N", "Actuator force on the table")
        self.add_output("pose_true", 6, pose_units(), "True table pose X Y Z Rx Ry Rz")
        self.add_output("end_stop", 8, "1", "1 while the actuator is beyond its stroke (in "
                        "contact with an end stop), else 0")
        self.add_output("p_supply", None, "Pa", "Supply pressure in effect (falls with the "
                        "supply_sag fault)")
        # after the original ports, so that their value references stay as they were
        self.add_input("f_ext", 6, WRENCH_UNITS, "Wrench on the table at its reference "
                       "point, table frame (a specimen's reaction), Fx Fy Fz Mx My Mz; held "
                       "over each step, zero when unconnected")
        self.add_output("vel_true", 6, pose_units("/s"), "True table velocity (pose rates) "
                        "X Y Z Rx Ry Rz")
        self._held_wrench = None  # the f_ext of the last step (None: zero)
        self.model = None
        self.state = None
        self._current = np.zeros(8)  # A, i_valve + i_offset of the step
        self.faults = FaultSettings()
        self.start_time = 0.0
        self.time = 0.0

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.start_time = start_time

    def initialize(self):
        self.faults = FaultSettings(**{f.name: getattr(self, f.name)
                                       for f in dataclasses.fields(FaultSettings)})
        self.model = PlantModel(self.plant_parameters())
        # the actuator faults before and after the stuck time (the others hold throughout)
        self._faults_free = self.faults.faults_at(-math.inf)
        self._faults_stuck = self.faults.faults_at(math.inf)
        self.model.apply_faults(self._faults_free)
        self.state = self.model.initial_state()
        self._held_wrench = None
        self.time = self.start_time
        self._publish()

    def _apply_faults(self, t, h):
        """Put the faults of the step from t to t + h (s) into effect: the actuator faults of
        t (a fault time on the communication grid counts from that point: tolerance 1e-9 h),
        the supply pressure of the step's midpoint."""
        settings = self.faults
        stuck = settings.stuck_valve and t + 1e-9 * h >= settings.stuck_time
        faults = self._faults_stuck if stuck else self._faults_free
        if faults is not self.model.faults:  # two precomputed states: no per-step checks
            self.model.apply_faults(faults)
        if stuck:
            self.state = self.model.arrest_spools(self.state)
        if settings.supply_sag:
            self.model.set_supply_pressure(settings.supply_pressure(
                t + 0.5 * h, self.model.params.supply_pressure))

    def _publish(self, t=None):
        """Outputs of self.state (the values of PlantModel.outputs, written in place)."""
        state, stroke = self.state, self.model.params.stroke
        self.model.outputs_into(state, self.x_act, self.v_act, self.a_act, self.f_act,
                                self._held_wrench)
        self.p_load[:] = state[16:24]
        self.pose_true[:] = state[24:30]
        self.vel_true[:] = state[30:36]
        new = update_end_stop_flags(self.x_act, stroke, self.end_stop)
        if t is not None and new:
            names = ", ".join(a for i, a in enumerate(ACTUATORS) if new >> i & 1)
            self.log(f"{self.instance_name}: end stop hit by {names} at t = {t:.6g} s "
                     f"(stroke beyond +-{stroke:g} m)", Fmi2Status.warning)
        nominal = self.model.params.supply_pressure
        # without the sag fault the supply is the nominal one (the sag formula gives it too)
        self.p_supply[:] = (self.faults.supply_pressure(self.time, nominal)
                            if self.faults.supply_sag else nominal)

    def advance(self, t, h):
        self._apply_faults(t, h)
        current = np.add(self.i_valve, self.i_offset, out=self._current)
        # unconnected (all zero): no wrench at all, the plant exactly as without the port
        self._held_wrench = self.f_ext.copy() if any_nonzero(self.f_ext) else None
        new_state = self.model.step(self.state, current, h, self.substeps or None,
                                    self._held_wrench)
        if not all_finite(new_state):
            raise ValueError("the plant state became non-finite (integrator diverged)")
        self.state = new_state
        self.time = t + h
        self._publish(t + h)

    def get_internal_state(self):
        held = None if self._held_wrench is None else self._held_wrench.tolist()
        return {"state": self.state.tolist(), "time": self.time, "held_wrench": held}

    def set_internal_state(self, state):
        self.state = np.array(state["state"], dtype=float)
        self.time = float(state["time"])
        held = state.get("held_wrench")
        self._held_wrench = None if held is None else np.array(held, dtype=float)
        self._publish()
