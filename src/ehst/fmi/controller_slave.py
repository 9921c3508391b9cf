"""Base of the controller FMUs: the common ports, the nominal-plant parameters, the timing.

Every controller reads the references and the synthesised measurements and writes ``u_dof``
(A). ``u_dof`` is direct feedthrough: it is computed from the current inputs and the current
internal state when it is read, and ``doStep`` then advances the internal state (integrals,
adaptive gains, filters) with those same inputs. So ``u_k = f(state_k, inputs_k)`` and
``state_{k+1} = g(state_k, inputs_k)``: the sampled-data controller with no extra delay.

One ``update`` call gives both: reading ``u_dof`` runs it on a copy of ``state_k`` kept aside
(the controller object then holds ``state_{k+1}``, "pending"), and ``doStep`` just keeps that
result. Only when the inputs change again before the step is the kept ``state_k`` restored
and the update run again; the FMU state (get/set/serialize) is always ``state_k``.

A controller object offers ``update(h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc)
-> u_dof`` (which also advances its state), ``get_state()``, ``set_state(array)``.
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np

from ..control.sliding_mode import SlidingModeController, SlidingModeGains
from .slave import EhstSlave
from .units import pose_units

REFERENCE_INPUTS = ("pose_ref", "vel_ref", "acc_ref", "jerk_ref")
MEASURED_INPUTS = ("pose", "vel", "acc")
_SUFFIX = {"pose": "", "vel": "/s", "acc": "/s2", "jerk": "/s3"}


class ControllerSlave(EhstSlave):
    """Common ports and nominal-plant parameters of ThreeState, Smc, Asmc, Ismc and Aismc."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_plant_parameters("Nominal plant model: ")
        self.add_parameter("sample_time", self.default_step_size, "s", "Fixed controller "
                           "sample time; every communication step must equal it",
                           low=1e-6, high=1.0)
        for name in REFERENCE_INPUTS:
            kind = name.split("_")[0]
            self.add_input(name, 6, pose_units(_SUFFIX[kind]), f"Reference {kind} X Y Z Rx Ry "
                           "Rz")
        for name in MEASURED_INPUTS:
            self.add_input(name, 6, pose_units(_SUFFIX[name]), f"Synthesised table {name} "
                           "X Y Z Rx Ry Rz")
        self.add_output("u_dof", 6, "A", "Control current per DOF (decomposed by J into the "
                        "valve currents)", depends_on=REFERENCE_INPUTS + MEASURED_INPUTS)
        self.controller = None
        self._state_now = None  # state_k while the controller object is ahead (pending)

    def make_controller(self):
        """Build the controller object from the parameters (subclass hook)."""
        raise NotImplementedError

    def initialize(self):
        self.controller = self.make_controller()
        self._state_now = None

    def _inputs_now(self):
        return [getattr(self, name) for name in REFERENCE_INPUTS + MEASURED_INPUTS]

    def compute_outputs(self):
        if self._state_now is None:
            self._state_now = self.controller.get_state()
        else:  # inputs changed after an update: start again from state_k
            self.controller.set_state(self._state_now)
        self.u_dof[:] = self.controller.update(self.sample_time, *self._inputs_now())
        self.publish_diagnostics()

    def publish_diagnostics(self):
        """Copy diagnostic outputs from the controller right after an update (subclass hook)."""

    def advance(self, t, h):
        if abs(h - self.sample_time) > 1e-9 * self.sample_time:
            raise ValueError(f"communication step {h:g} s differs from the controller's "
                             f"sample_time {self.sample_time:g} s")
        if self._feedthrough_dirty or self._state_now is None:
            self.compute_outputs()
        self._state_now = None  # the controller object's state_{k+1} is the state now

    def get_internal_state(self):
        state = self.controller.get_state() if self._state_now is None else self._state_now
        return {"controller": np.asarray(state, dtype=float).tolist()}

    def set_internal_state(self, state):
        self.controller.set_state(np.array(state["controller"], dtype=float))
        self._state_now = None


#: FMI unit and description of each SlidingModeGains field (rotations in paper stroke units)
SLIDING_MODE_GAIN_SPECS = {
    "c1": ("1/s", "Sliding-surface coefficient C1 on the velocity error"),
    "c2": ("1/s2", "Sliding-surface coefficient C2 on the pose error"),
    "c3": ("1/s3", "Sliding-surface coefficient C3 on the integral of the pose error "
                   "(integral variants)"),
    "gamma": ("1/s", "Exponential reaching gain Gamma (Eq. 19)"),
    "eps": ("m/s2", "Boundary-layer half width on s"),
    "k0": ("m/s3", "Switching gain K (fixed variants) and initial adaptive gain"),
    "adapt_rate": ("1", "Adaptation rate kbar of Eq. 20, (m/s3)/s per (m/s2)^gamma"),
    "adapt_exponent": ("1", "Exponent gamma of Eq. 20, in (0, 1)"),
    "leakage": ("1/s", "Leakage (sigma-modification) rate of the adaptive gain"),
    "k_floor": ("m/s3", "Floor beta of the adaptive gain"),
    "k_max": ("m/s3", "Cap of the adaptive gain"),
    "valve_compensation": ("1", "Invert the servo-valve lag on the command"),
    "lead_frequency": ("Hz", "Roll-off frequency of the valve-lag inverse"),
    "lead_damping": ("1", "Damping of the roll-off of the valve-lag inverse"),
    "dead_zone_compensation": ("1", "Apply the valve dead-zone inverse"),
    "dead_zone_smoothing": ("1", "Smoothing width of the dead-zone inverse, over the dead band"),
    "friction_compensation": ("1", "Feed the nominal plant's Coulomb/Stribeck friction forward "
                              "from the reference velocity"),
}
#: gains whose None default means "the nominal plant's value": on the FMU they are the plant
#: parameters ``dead_zone`` (fraction of rated current) and ``current_limit`` (A) themselves
_FROM_PLANT = ("dead_zone", "current_limit")


class SlidingModeSlave(ControllerSlave):
    """Smc, Asmc, Ismc, Aismc: one law; subclasses set ``adaptive`` and ``integral``."""

    adaptive = False
    integral = False

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        defaults = SlidingModeGains()
        for field in fields(SlidingModeGains):
            if field.name in _FROM_PLANT:
                continue
            unit, text = SLIDING_MODE_GAIN_SPECS[field.name]
            self.add_parameter(field.name, getattr(defaults, field.name), unit, text)
        depends = REFERENCE_INPUTS + MEASURED_INPUTS
        self.add_output("s", 6, "m/s2", "Sliding variable per DOF", depends_on=depends)
        self.add_output("k_hat", 6, "m/s3", "Switching gain per DOF (adapted in the adaptive "
                        "variants)", depends_on=depends)

    def make_controller(self):
        values = {f.name: getattr(self, f.name) for f in fields(SlidingModeGains)
                  if f.name not in _FROM_PLANT}
        return SlidingModeController(self.plant_parameters(), SlidingModeGains(**values),
                                     adaptive=self.adaptive, integral=self.integral)

    def publish_diagnostics(self):
        self.s[:] = self.controller.s
        self.k_hat[:] = self.controller.k_hat
