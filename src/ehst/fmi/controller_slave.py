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

With ``latency_steps`` = L >= 1 the outputs have no feedthrough: ``doStep`` from t_k runs
the update on the inputs of t_k and queues its outputs (u_dof and the diagnostics), which
are presented from t_{k+L} on (:class:`~ehst.control.latency.OutputLatency`); reading them
never runs the law. (The model description is fixed when the FMU is built, so it declares
the dependencies of the default L = 0, a superset.)

Delay compensation (``loop_delay_steps``, ``measurement_delay_steps``,
``delay_identification``) is the controller object's own (:mod:`ehst.control.predictor`);
the Integer output ``loop_delay_estimate`` is the delay it compensates, and a change away
from ``loop_delay_steps`` is logged (fmi2Warning category).

A controller object offers ``update(h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc)
-> u_dof`` (which also advances its state), ``get_state()``, ``set_state(array)`` and
``delay`` (its :class:`~ehst.control.predictor.DelayCompensator`).
"""

from __future__ import annotations

from dataclasses import fields

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Variability, Integer
from pythonfmu.enums import Fmi2Status

from ..control.latency import MAX_LATENCY, OutputLatency
from ..control.predictor import MAX_DELAY, DelaySettings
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
        self.add_parameter("latency_steps", 0, "1", "Controller computer latency, steps: the "
                           "output computed from the inputs at t_k is presented from "
                           "t_k+latency_steps on (0: direct feedthrough)", low=0,
                           high=MAX_LATENCY)
        self.add_parameter("loop_delay_steps", 0, "1", "Round-trip loop delay, steps, from "
                           "the sampling of a measurement to the step whose valve current it "
                           "changes; compensated by the state predictor", low=0,
                           high=MAX_DELAY)
        self.add_parameter("measurement_delay_steps", 0, "1", "Steps by which the measurement "
                           "is older than the reference input (the reference is extrapolated "
                           "over loop_delay_steps minus this)", low=0, high=MAX_DELAY)
        self.add_parameter("delay_identification", True, "1", "Identify the loop delay online "
                           "(bank of predictors) and compensate the identified delay")
        for name in REFERENCE_INPUTS:
            kind = name.split("_")[0]
            self.add_input(name, 6, pose_units(_SUFFIX[kind]), f"Reference {kind} X Y Z Rx Ry "
                           "Rz")
        for name in MEASURED_INPUTS:
            self.add_input(name, 6, pose_units(_SUFFIX[name]), f"Synthesised table {name} "
                           "X Y Z Rx Ry Rz")
        self.add_output("u_dof", 6, "A", "Control current per DOF (decomposed by J into the "
                        "valve currents)", depends_on=REFERENCE_INPUTS + MEASURED_INPUTS)
        self.add_output("u_internal", 8, "A", "Valve current along the internal-force "
                        "patterns that u_dof cannot carry: the per-valve dead-zone inverse's "
                        "part (wire to mapping.u_internal; zeros without that inverse)",
                        depends_on=REFERENCE_INPUTS + MEASURED_INPUTS)
        self.loop_delay_estimate = 0
        self.register_variable(Integer(
            "loop_delay_estimate", causality=Fmi2Causality.output,
            variability=Fmi2Variability.discrete, description="Loop delay the controller "
            "compensates, steps: loop_delay_steps, or what its identification found",
            getter=self._estimate_now))
        self.controller = None
        self.latency = None
        self._state_now = None  # state_k while the controller object is ahead (pending)
        self._reported_delay = 0

    def make_controller(self):
        """Build the controller object from the parameters (subclass hook)."""
        raise NotImplementedError

    def delay_settings(self) -> DelaySettings:
        """The delay parameters as set on this FMU (ControlParameterError names a bad one)."""
        return DelaySettings(loop_delay_steps=self.loop_delay_steps,
                             measurement_delay_steps=self.measurement_delay_steps,
                             identify=bool(self.delay_identification))

    def initialize(self):
        self.controller = self.make_controller()
        self.latency = OutputLatency(self.latency_steps, 6 + self.diagnostic_size)
        self._state_now = None
        self._reported_delay = self.loop_delay_estimate = self.loop_delay_steps
        if self.latency_steps:  # nothing computed yet: present the initial (zero) outputs
            self.present(self.latency.presented())

    def _inputs_now(self):
        return [getattr(self, name) for name in REFERENCE_INPUTS + MEASURED_INPUTS]

    def _estimate_now(self):
        if not self.latency_steps:
            self._refresh_feedthrough()
        return int(self.loop_delay_estimate)

    def _update(self):
        """Run the law on the inputs now; return its output vector: u_dof, diagnostics."""
        return np.concatenate((self._run_law(), *self.diagnostics()))

    def _run_law(self):
        """Run the law on the inputs now; return u_dof (the diagnostics are the
        controller's state right after)."""
        u = self.controller.update(self.sample_time, *self._inputs_now())
        used = self.controller.delay.delay_in_use
        self.loop_delay_estimate = used
        if used != self._reported_delay:
            self._reported_delay = used
            if used != self.loop_delay_steps:
                self.log(f"{self.instance_name}: the loop delay identified is {used} steps, "
                         f"loop_delay_steps = {self.loop_delay_steps}: compensating {used}",
                         Fmi2Status.warning)
        return u

    def compute_outputs(self):
        if self.latency_steps:  # no feedthrough: the outputs are the queue's
            return
        if self._state_now is None:
            self._state_now = self.controller.get_state()
        else:  # inputs changed after an update: start again from state_k
            self.controller.set_state(self._state_now)
        self.u_dof[:] = self._run_law()  # straight to the ports: no output vector to split
        self.write_diagnostics()

    #: number of diagnostic output values after u_dof (subclass)
    diagnostic_size = 0

    def diagnostics(self) -> tuple:
        """Diagnostic output arrays of the controller right after an update (subclass hook)."""
        return ()

    def present_diagnostics(self, values: np.ndarray) -> None:
        """Write ``diagnostic_size`` values to the diagnostic ports (subclass hook)."""

    def write_diagnostics(self) -> None:
        """Write the controller's diagnostics right after an update to their ports (a
        subclass may write them without the copies of :meth:`diagnostics`)."""
        if self.diagnostic_size:
            self.present_diagnostics(np.concatenate(self.diagnostics()))

    def present(self, values: np.ndarray) -> None:
        """Write an output vector (u_dof, then the diagnostics) to the ports."""
        self.u_dof[:] = values[:6]
        self.present_diagnostics(values[6:])

    def advance(self, t, h):
        if abs(h - self.sample_time) > 1e-9 * self.sample_time:
            raise ValueError(f"communication step {h:g} s differs from the controller's "
                             f"sample_time {self.sample_time:g} s")
        if self.latency_steps:
            self.present(self.latency.push(self._update()))
            return
        if self._stale[0] or self._state_now is None:
            self.compute_outputs()
        self._state_now = None  # the controller object's state_{k+1} is the state now

    def holds_step_output(self) -> bool:
        """True with latency_steps = 0: the output computed in a step is held until an input
        is written, as a sampled-data controller holds it, instead of being evaluated again
        on the state after the step with the old inputs (what a Jacobi master reads before it
        writes). So the commands the loop receives are the ones the predictor records as in
        flight. (A gauss-seidel master writes the inputs before it reads: no change there.)"""
        return not self.latency_steps and self.controller is not None

    def do_step(self, current_time, step_size):
        ok = super().do_step(current_time, step_size)
        if ok and self.holds_step_output():
            self._stale[0] = False
        return ok

    def _set_fmu_state(self, state):
        super()._set_fmu_state(state)
        if state.get("internal", {}).get("held") and not self._refusal:
            self._stale[0] = False  # the restored ports hold the step's output

    def get_internal_state(self):
        state = self.controller.get_state() if self._state_now is None else self._state_now
        return {"controller": np.asarray(state, dtype=float).tolist(),
                "latency": self.latency.get_state().tolist(),
                "held": bool(self.holds_step_output() and not self._stale[0])}

    def set_internal_state(self, state):
        self.controller.set_state(np.array(state["controller"], dtype=float))
        self.latency.set_state(np.array(state.get("latency", []), dtype=float))
        self._state_now = None
        if self.latency_steps:
            self.present(self.latency.presented())
        self.loop_delay_estimate = self.controller.delay.delay_in_use

    def to_xml(self, model_options=None):
        """The base description plus ``loop_delay_estimate`` in ModelStructure (it depends
        on the measured inputs as ``u_dof`` does)."""
        root = super().to_xml(model_options)
        variables = list(root.find("ModelVariables"))
        index = {v.get("name"): k for k, v in enumerate(variables, start=1)}
        deps = sorted(index[n] for name in REFERENCE_INPUTS + MEASURED_INPUTS
                      for n in self.ports[name].scalar_names())
        structure = root.find("ModelStructure")
        attrib = {"index": str(index["loop_delay_estimate"]),
                  "dependencies": " ".join(map(str, deps)),
                  "dependenciesKind": " ".join(["dependent"] * len(deps))}
        for parent in ("Outputs", "InitialUnknowns"):
            node = structure.find(parent)
            element = type(node)("Unknown", attrib)
            node.append(element)
            node[:] = sorted(node, key=lambda e: int(e.get("index")))
        return root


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
    "switching": ("1", "Switching term: 'boundary' (K sat(s/eps)) or 'sign' (K sign(s), "
                  "Eqs. 18-19)"),
    "k_initial": ("m/s3", "Initial switching gain of the adaptive variants (0: k0)"),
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
                                     adaptive=self.adaptive, integral=self.integral,
                                     delay=self.delay_settings())

    diagnostic_size = 20

    def diagnostics(self):
        return self.controller.s, self.controller.k_hat, self.controller.internal_current

    def present_diagnostics(self, values):
        self.s[:] = values[:6]
        self.k_hat[:] = values[6:12]
        self.u_internal[:] = values[12:20]

    def write_diagnostics(self):
        self.controller.diagnostics_into(self.s, self.k_hat, self.u_internal)
