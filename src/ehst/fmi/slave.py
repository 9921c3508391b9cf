"""Base class of every ehst FMU slave: typed vector ports with units, checked steps, full state.

A slave script subclasses :class:`EhstSlave`, declares its ports in ``__init__`` with
:meth:`add_parameter`, :meth:`add_input` and :meth:`add_output`, and implements the hooks
``initialize`` (parameters are set), ``compute_outputs`` (direct-feedthrough outputs from the
current inputs; or one method per group of them, :attr:`EhstSlave.feedthrough_groups`),
``advance(t, h)`` (one communication step) and ``get_internal_state`` /
``set_internal_state`` (everything that is not a registered variable).

What this adds to pythonfmu 0.7 (measured facts in docs/architecture.md):

* the model description gets units with UnitDefinitions, descriptions, ModelStructure outputs
  with true ``dependencies``, InitialUnknowns and a DefaultExperiment (:meth:`to_xml`);
* non-finite inputs reject a step (fmi2Discard) with a log message naming the port, and an FMU
  never returns non-finite outputs silently;
* an out-of-range parameter is logged at fmi2Error level with its name and allowed range at
  initialization, and every doStep then returns fmi2Discard with that message. No Python
  exception ever reaches pythonfmu 0.7, whose fmi2Fatal path corrupts the host's heap;
* get/set FMU state covers the internal state, so save/step/restore/step is exact.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from ..errors import EhstError
from ..physics.parameters import PARAMETER_SPECS, PlantParameters, validate
from .description import complete_model_description
from .feedthrough import FeedthroughGroups
from .ports import Pool, Port, RealSlot


class SlaveParameterError(ValueError, EhstError):
    """A parameter value outside its declared range (the message names it)."""


class EhstSlave(FeedthroughGroups, Fmi2Slave):
    """pythonfmu slave with declared, documented, checked ports. See the module docstring."""


    #: Communication step (s) and stop time (s) written as the DefaultExperiment.
    default_step_size = 5e-4
    default_stop_time = 10.0

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.ports: dict[str, Port] = {}
        self._inputs: list[Port] = []
        self._outputs: list[Port] = []
        self._init_feedthrough()
        self._configured = False
        self._params_dirty = True
        self._refusal = None  # why this instance refuses to step, if it does
        # Real port values live in three pools (inputs, outputs computed by advance, and
        # feedthrough outputs): consecutive ports of one pool are consecutive slices of one
        # array, so a request for several ports is one slice and a finite check is one call.
        self._pools = {"input": Pool(), "output": Pool(), "feedthrough": Pool()}
        self._real_slots: dict[int, RealSlot] = {}  # value reference -> where its value is
        self._get_plans: dict[tuple, tuple | None] = {}
        self._set_plans: dict[tuple, tuple | None] = {}
        self.default_experiment = DefaultExperiment(
            start_time=0.0, stop_time=self.default_stop_time, step_size=self.default_step_size
        )

    # ------------------------------------------------------------------ declaration
    def add_parameter(self, name, default, unit="1", description="", low=None, high=None):
        """Declare a fixed parameter; its type follows ``default`` (float, int, str, bool)."""
        self._check_new_name(name)
        setattr(self, name, default)
        port = Port(name, "parameter", None, (unit,), description, low=low, high=high)
        self.ports[name] = port
        kind = {bool: Boolean, int: Integer, float: Real, str: String}[type(default)]
        cast = {Boolean: bool, Integer: int, Real: float, String: str}[kind]

        def setter(value, name=name, cast=cast):
            setattr(self, name, cast(value))
            self._params_dirty = True

        self.register_variable(
            kind(
                name,
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                description=description,
                getter=lambda name=name: getattr(self, name),
                setter=setter,
            )
        )

    def add_plant_parameters(self, description_prefix=""):
        """Declare every PlantParameters field as a parameter, with its default and unit."""
        defaults = PlantParameters()
        for field in dataclasses.fields(PlantParameters):
            spec = PARAMETER_SPECS[field.name]
            self.add_parameter(field.name, float(getattr(defaults, field.name)), spec.unit,
                               description_prefix + spec.description)

    def plant_parameters(self) -> PlantParameters:
        """The plant parameters as set on this FMU; ParameterError names a bad one."""
        return validate(PlantParameters(**{f.name: float(getattr(self, f.name))
                                           for f in dataclasses.fields(PlantParameters)}))

    def add_input(self, name, size=None, unit="1", description="", start=0.0):
        """Declare a Real input port; ``self.<name>`` becomes a float array."""
        port = self._add_real_port(name, "input", size, unit, description, (), start)
        self._inputs.append(port)

    def add_output(self, name, size=None, unit="1", description="", depends_on=()):
        """Declare a Real output port with the inputs it feeds through from.

        ``depends_on`` is a tuple of input names (each output element depends on every element
        of them) or a dict ``{input: bool matrix (output size x input size)}`` for a sparse
        dependency such as a constant matrix (its non-zero pattern).
        """
        if not isinstance(depends_on, dict):
            depends_on = {dep: None for dep in depends_on}
        for dep in depends_on:
            if dep not in self.ports or self.ports[dep].causality != "input":
                raise ValueError(f"output '{name}' depends on '{dep}', which is no input")
        port = self._add_real_port(name, "output", size, unit, description, tuple(depends_on))
        port.pattern = {dep: None if m is None else np.asarray(m, dtype=bool)
                        for dep, m in depends_on.items()}
        self._outputs.append(port)

    def _add_real_port(self, name, causality, size, unit, description, depends_on, start=0.0):
        self._check_new_name(name)
        n = 1 if size is None else size
        units = (unit,) * n if isinstance(unit, str) else tuple(unit)
        if len(units) != n:
            raise ValueError(f"port '{name}': {len(units)} units for {n} elements")
        pool = "input" if causality == "input" else "feedthrough" if depends_on else "output"
        values, store, offset = self._pools[pool].take(n)
        values[:] = float(start)
        setattr(self, name, values)
        port = Port(name, causality, size, units, description, depends_on)
        self.ports[name] = port
        fmi_causality = Fmi2Causality.input if causality == "input" else Fmi2Causality.output
        for k, scalar in enumerate(port.scalar_names()):
            text = description if size is None else f"{description} [{k + 1}]"
            if causality == "input":
                getter = self._input_getter(values, k)
                setter = self._input_setter(values, k, name)
            else:
                getter = self._output_getter(values, k, name if depends_on else None)
                setter = None
            variable = Real(scalar, causality=fmi_causality,
                            variability=Fmi2Variability.continuous, description=text,
                            getter=getter, setter=setter)
            self.register_variable(variable)
            self._real_slots[variable.value_reference] = RealSlot(store, offset + k, name,
                                                                  causality == "input")
        self._get_plans.clear()
        self._set_plans.clear()
        return port

    def _check_new_name(self, name):
        if name in self.ports:
            raise ValueError(f"port or parameter '{name}' is declared twice")

    @staticmethod
    def _input_getter(values, k):
        return lambda: values[k]

    def _input_setter(self, values, k, name):
        def setter(value):
            values[k] = value
            self.mark_stale(self._feeding(name))

        return setter

    def _output_getter(self, values, k, feedthrough_name):
        if feedthrough_name is None:
            return lambda: values[k]

        def getter():
            self._refresh_feedthrough(self._groups_computing((feedthrough_name,)))
            return values[k]

        return getter

    # ------------------------------------------------------------------ hooks
    def initialize(self) -> None:
        """Build models from the parameters (called at initialization, parameters set)."""

    def compute_outputs(self) -> None:
        """Compute the direct-feedthrough outputs from the current inputs (the one group
        when :attr:`feedthrough_groups` is None)."""

    def advance(self, t: float, h: float) -> None:
        """Advance the internal state from t to t + h (s)."""
        raise NotImplementedError

    def get_internal_state(self) -> dict:
        """State that is not a registered variable, as JSON-able lists and floats."""
        return {}

    def set_internal_state(self, state: dict) -> None:
        """Restore what get_internal_state returned."""

    # ------------------------------------------------------------------ fmi2Get/SetReal
    # pythonfmu 0.7 calls one Python getter/setter per scalar. For requests that touch only
    # declared ports, a plan made once per distinct list of value references copies whole
    # slices of the pool arrays instead (same values, same feedthrough refresh): a read's
    # plan holds the feedthrough groups it needs fresh, a write's the groups it makes stale.

    def _plan(self, vrs, plans, inputs_only):
        key = tuple(vrs)
        try:
            return plans[key]
        except KeyError:
            pass
        segments, names = [], set()
        for vr in key:
            slot = self._real_slots.get(vr)
            if slot is None or (inputs_only and not slot.is_input):
                plans[key] = None  # not all ports (or a write to a non-input): pythonfmu's
                return None
            values, k = slot.values, slot.index
            names.add(slot.port)
            if segments and segments[-1][0] is values and segments[-1][2] == k:
                segments[-1][2] = k + 1
            else:
                segments.append([values, k, k + 1])
        groups = self._feeding(names) if inputs_only else self._groups_computing(names)
        plans[key] = plan = (groups, tuple(v[a:b] for v, a, b in segments))
        return plan

    def get_real(self, vrs):
        plan = self._plan(vrs, self._get_plans, False)
        if plan is None:
            return super().get_real(vrs)
        groups, segments = plan
        stale = self._stale
        for group in groups:
            if stale[group]:
                self._refresh_feedthrough(groups)
                break
        if len(segments) == 1:
            return segments[0].tolist()
        out = []
        for values in segments:
            out += values.tolist()
        return out

    def set_real(self, vrs, values):
        plan = self._plan(vrs, self._set_plans, True)
        if plan is None:
            return super().set_real(vrs, values)
        groups, segments = plan
        if len(segments) == 1:
            segments[0][:] = values
        else:
            offset = 0
            for target in segments:
                target[:] = values[offset:offset + len(target)]
                offset += len(target)
        stale = self._stale
        for group in groups:
            stale[group] = True
        return None

    # ------------------------------------------------------------------ FMI callbacks
    # No Python exception may leave a callback: pythonfmu 0.7 turns it into fmi2Fatal after
    # releasing the slave's Python objects, and the host's mandatory fmi2FreeInstance then
    # releases them again and corrupts the heap (measured: a later crash of the host). So a
    # refused configuration is logged at fmi2Error level and every later doStep returns
    # fmi2Discard with the same message.

    def _refuse(self, reason: str) -> None:
        self._refusal = reason
        self.log(f"{self.instance_name}: {reason}", Fmi2Status.error)

    def _ensure_configured(self) -> bool:
        """Validate parameters and build the models once; False (and logged) if refused."""
        if self._configured and not self._params_dirty:
            return True
        self._resolve_groups()
        try:
            self._check_parameter_ranges()
            self.initialize()
        except Exception as error:  # must not reach pythonfmu (see above)
            self._configured = False
            self._refuse(f"{error}; initialization refused, every step will be rejected")
            return False
        self._refusal = None
        self._configured = True
        self._params_dirty = False
        self.mark_stale()
        return True

    def _check_parameter_ranges(self) -> None:
        for port in self.ports.values():
            if port.causality != "parameter" or (port.low is None and port.high is None):
                continue
            given = getattr(self, port.name)
            value = float(given)
            low = -math.inf if port.low is None else port.low
            high = math.inf if port.high is None else port.high
            if not (math.isfinite(value) and low <= value <= high):
                unit = "" if port.units[0] == "1" else f" {port.units[0]}"
                kind = "an integer" if isinstance(given, int) else "a finite value"
                raise SlaveParameterError(
                    f"parameter '{port.name}' = {given!r} is out of range: expected {kind} "
                    f"in [{low:g}, {high:g}]{unit}"
                )

    def enter_initialization_mode(self):
        self._ensure_configured()

    def exit_initialization_mode(self):
        self._ensure_configured()

    def do_step(self, current_time, step_size):
        if not self._ensure_configured() or self._refusal:
            self.log(f"{self.instance_name}: step at t = {current_time:.6g} s rejected: "
                     f"{self._refusal}", Fmi2Status.error)
            return False
        for port in self._inputs if not self._pools["input"].all_finite() else ():
            values = getattr(self, port.name)
            if not np.isfinite(values).all():
                k = int(np.flatnonzero(~np.isfinite(values))[0])
                self.log(f"{self.instance_name}: input '{port.scalar_names()[k]}' is {values[k]} "
                         f"at t = {current_time:.6g} s: expected a finite value; step rejected",
                         Fmi2Status.error)
                return False
        try:
            self.advance(current_time, step_size)
        except Exception as error:  # must not reach pythonfmu
            self.log(f"{self.instance_name}: step at t = {current_time:.6g} s failed: {error}",
                     Fmi2Status.error)
            return False
        self.mark_stale()
        if self._pools["output"].all_finite():
            return True
        for port in self._outputs:
            if port.depends_on:
                continue
            values = getattr(self, port.name)
            if not np.isfinite(values).all():
                self.log(f"{self.instance_name}: output '{port.name}' became non-finite at "
                         f"t = {current_time + step_size:.6g} s; step rejected", Fmi2Status.error)
                return False
        return True

    def _get_fmu_state(self):
        ports = {}
        for port in self.ports.values():
            value = getattr(self, port.name)
            ports[port.name] = value.tolist() if isinstance(value, np.ndarray) else value
        return {"ports": ports, "internal": self.get_internal_state()}

    def _set_fmu_state(self, state):
        try:
            self._restore_ports(state["ports"])  # parameters first: configuring reads them
            self._params_dirty = True
            if self._ensure_configured():
                # again: initialize() may have set outputs (e.g. a delay's initial value)
                self._restore_ports(state["ports"])
                self.set_internal_state(state["internal"])
        except Exception as error:  # must not reach pythonfmu
            self._refuse(f"restoring the FMU state failed: {error}")
        self.mark_stale()

    def _restore_ports(self, ports: dict) -> None:
        for name, value in ports.items():
            current = getattr(self, name)
            if isinstance(current, np.ndarray):
                current[:] = value
            else:
                setattr(self, name, value)

    # ------------------------------------------------------------------ model description
    def to_xml(self, model_options=None):
        """pythonfmu's description plus units, ModelStructure dependencies, InitialUnknowns."""
        return complete_model_description(super().to_xml(model_options or {}), self.ports,
                                          self._outputs)
