"""Frozen, typed scenario objects (what a scenario TOML file loads into).

See ``docs/scenarios.md`` for the file format; :func:`ehst.scenario.loader.load_scenario` builds
these objects and reports every problem as a :class:`~ehst.scenario.errors.ScenarioError`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

#: A parameter value as written in a scenario: a scalar, or a list for a vector parameter.
ParameterValue = bool | int | float | str | tuple

ALGORITHMS = ("gauss-seidel", "jacobi")
#: Top-level names that ``--set NAME.KEY=VALUE`` reads as scenario sections, not components.
RESERVED_NAMES = ("simulation", "record", "metrics", "interlocks", "components", "connections")


@dataclass(frozen=True)
class VariableRef:
    """``component.variable``: a whole vector port (``pose``), one element (``pose[2]``),
    a scalar, or ``*`` (every output of the component, for recording)."""

    component: str
    variable: str

    def __str__(self) -> str:
        return f"{self.component}.{self.variable}"

    @classmethod
    def parse(cls, text: str) -> VariableRef:
        """Split ``"component.variable"`` at the first dot; raise ValueError if malformed."""
        component, dot, variable = text.partition(".")
        if not dot or not component or not variable or component != component.strip():
            raise ValueError(f"expected 'component.variable', got {text!r}")
        return cls(component, variable)


@dataclass(frozen=True)
class SimulationSettings:
    """Fixed-step run from ``start_time`` to ``stop_time`` (s) with ``step_size`` (s)."""

    stop_time: float
    step_size: float
    start_time: float = 0.0
    algorithm: str = "gauss-seidel"

    @property
    def n_steps(self) -> int:
        """Number of communication steps, (stop - start) / step rounded to an integer."""
        return round((self.stop_time - self.start_time) / self.step_size)


@dataclass(frozen=True)
class ComponentSpec:
    """One FMU instance: a built-in model name or an .fmu path, and its parameter values."""

    name: str
    fmu: str  # as written (or as swapped in)
    builtin: str | None  # built-in model name, or None for a file
    path: Path | None  # resolved .fmu path for a file, or None for a built-in
    parameters: Mapping[str, ParameterValue] = field(
        default_factory=lambda: MappingProxyType({})
    )


@dataclass(frozen=True)
class ConnectionSpec:
    """An output (``source``) wired to an input (``target``), both of the same size."""

    source: VariableRef
    target: VariableRef
    check_units: bool = True


@dataclass(frozen=True)
class RecordSpec:
    """Variables recorded to ``results.csv`` every ``every`` communication steps."""

    variables: tuple[VariableRef, ...] = ()
    interval: float | None = None  # s; None: every step


@dataclass(frozen=True)
class MetricsSpec:
    """Which 6-DOF signals the tracking metrics compare, over which band and time window."""

    enabled: bool = False
    reference_pose: VariableRef = VariableRef("reference", "pose_ref")
    pose: VariableRef = VariableRef("mapping", "pose")
    reference_acc: VariableRef = VariableRef("reference", "acc_ref")
    acc: VariableRef = VariableRef("mapping", "acc")
    band_hz: tuple[float, float] = (0.1, 10.0)
    start_time: float = 0.0  # s: statistics from here to the end of the run
    # response spectra of X, Y, Z (off unless the scenario asks: they cost ~0.1 s per axis
    # and 10^5 samples)
    response_spectrum: bool = False
    response_spectrum_damping: float = 0.05  # fraction of critical, in (0, 1)
    response_spectrum_frequencies: tuple[float, float] = (1.0, 33.0)  # Hz, min < max
    response_spectrum_band: tuple[float, float] = (-10.0, 30.0)  # %, TRS/RRS - 1 allowed

    def variables(self) -> tuple[VariableRef, ...]:
        """The four 6-DOF signals, in the order reference_pose, pose, reference_acc, acc."""
        return (self.reference_pose, self.pose, self.reference_acc, self.acc)


@dataclass(frozen=True)
class LimitSpec:
    """``[[interlocks.limit]]``: trip when a variable leaves ``[low, high]`` (its SI unit).

    ``max_abs = m`` is ``low = -m, high = m``; a one-sided limit has an infinite other bound.
    The limit applies to every element of a vector port. ``key`` (e.g.
    ``interlocks.limit[0]``) names it in messages.
    """

    variable: VariableRef
    low: float
    high: float
    hold_time: float = 0.0  # s: beyond the limit at every point over this long before a trip
    key: str = "interlocks.limit"


#: the rates of the reference pose a hold brings to rest when ``[interlocks] hold_rates`` is
#: not given: the built-in Reference's velocity, acceleration and jerk outputs
DEFAULT_HOLD_RATES = ("vel_ref", "acc_ref", "jerk_ref")


@dataclass(frozen=True)
class InterlockSpec:
    """What stops a run like a lab's interlocks (see ``docs/scenarios.md``).

    ``pose_error_max`` (6 values in m, m, m, rad, rad, rad, or None: off) bounds
    ``|reference_pose - pose|`` per axis of the ``[metrics]`` signals, tripping after
    ``hold_time`` (s) beyond it; ``limits`` bound other variables. A non-finite value on a
    connection always trips, whatever this says. ``on_trip``: ``"stop"`` ends the run at the
    trip; ``"hold"`` brings the reference to rest at its pose at the trip over ``ramp_time``
    (s), holds it ``settle_time`` (s) more, then ends the run; ``hold_rates`` names the
    velocity, acceleration and jerk of the reference pose it brings to rest with it (outputs
    of 6 of the same component; fewer, or none), ``hold_rates_given`` whether the scenario
    named them: by default they are :data:`DEFAULT_HOLD_RATES` of the reference pose's
    component, each where that component outputs it.
    """

    enabled: bool = True
    pose_error_max: tuple[float, ...] | None = None
    hold_time: float = 0.0  # s, for pose_error_max
    limits: tuple[LimitSpec, ...] = ()
    on_trip: str = "stop"
    ramp_time: float = 0.5  # s
    settle_time: float = 0.5  # s
    hold_rates: tuple[VariableRef, ...] = ()
    hold_rates_given: bool = False

    @property
    def active(self) -> bool:
        """True if a pose-error bound or a limit is configured and enabled."""
        return self.enabled and (self.pose_error_max is not None or bool(self.limits))


@dataclass(frozen=True)
class Scenario:
    """A whole scenario: components, connections, what to record and how to score it."""

    simulation: SimulationSettings
    components: tuple[ComponentSpec, ...]
    connections: tuple[ConnectionSpec, ...] = ()
    record: RecordSpec = RecordSpec()
    metrics: MetricsSpec = MetricsSpec()
    path: Path | None = None  # the file it came from, for messages
    origins: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    interlocks: InterlockSpec = InterlockSpec()

    def component(self, name: str) -> ComponentSpec:
        """The component called ``name``; KeyError if there is none."""
        for spec in self.components:
            if spec.name == name:
                return spec
        raise KeyError(name)

    @property
    def steps_per_row(self) -> int:
        """Communication steps between two recorded rows (``[record] interval``; 1: every
        step)."""
        interval = self.record.interval
        return 1 if interval is None else max(1, round(interval / self.simulation.step_size))

    @property
    def source(self) -> str:
        """The file name used in messages."""
        return str(self.path) if self.path is not None else "<scenario>"

    def source_of(self, key: str) -> str:
        """Where the value at ``key`` came from: a ``--set``/``--swap`` option, or the file."""
        return self.origins.get(key, self.source)
