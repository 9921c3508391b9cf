"""A pass of the drive iteration as a co-simulation of the scenario: DIR/pass_k/.

The scenario's Reference must play records (``signal = "record"``); the iterated axes are
those it has records for. A pass runs the scenario with that pass's drive (drive_files) into
``pass_k/`` through the run service (:mod:`ehst.runs`: results.csv, run.json, metrics.json
scored as ``ehst run`` scores) and returns the [metrics] reference and achieved accelerations
of the iterated axes; a pass that does not complete (an interlock, a failure, a signal) stops
the iteration with its outcome.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..control.reference import ReferenceSignal
from ..cosim.result import Outcome
from ..errors import EhstError
from ..physics.kinematics import AXES
from ..runs.preparing import prepare_scenario
from ..runs.record_check import record_check, reference_parameters, refusal
from ..runs.single import run_into
from .drive_files import RECORD_KEYS, write_drive, write_first_drive
from .passes import IterationStopped, PassRun


class IterationError(ValueError, EhstError):
    """A scenario the drive iteration cannot work on (the message says why)."""


def record_reference(scenario):
    """The component whose parameters play records (``signal = "record"``); IterationError
    if there is none or more than one."""
    found = [c for c in scenario.components if c.parameters.get("signal") == "record"]
    if len(found) != 1:
        raise IterationError(f"{scenario.source}: the drive iteration needs one Reference "
                             f"playing records (signal = \"record\"); found {len(found)}")
    if not scenario.metrics.enabled:
        raise IterationError(f"{scenario.source}: the drive iteration needs a [metrics] "
                             "table (which signals are the reference and the achieved motion)")
    return found[0]


class ScenarioPasses:
    """``run_pass(k, drive)`` for :func:`passes.iterate` on ``scenario``, into ``out``."""

    def __init__(self, scenario, out: Path, progress_for=None):
        self.scenario, self.out, self.progress_for = scenario, Path(out), progress_for
        self.reference = record_reference(scenario)
        self.axes = tuple(a for a, key in RECORD_KEYS.items() if self.reference.parameters.get(key))
        columns = [AXES.index(a) + 1 for a in self.axes]
        spec = scenario.metrics
        self.played_columns = [f"{spec.reference_acc}[{c}]" for c in columns]
        self.achieved_columns = [f"{spec.acc}[{c}]" for c in columns]
        sim = scenario.simulation
        self.dt = scenario.record.interval or sim.step_size
        self._window = None  # correction_window's, once made
        self.fmus: dict[str, str] = {}  # component -> FMU path of the last pass (provenance)

    def correction_window(self, samples: int) -> np.ndarray:
        """The Reference's fade window (0..1) at the first ``samples`` sample times of a pass:
        what :func:`passes.iterate` multiplies each correction by (made once per length)."""
        if self._window is None or self._window.size != samples:
            signal = ReferenceSignal(reference_parameters(self.reference.parameters))
            self._window = signal.window_values(np.arange(samples) * self.dt)
        return self._window

    def _with_reference(self, parameters: dict):
        spec = dataclasses.replace(self.reference, parameters=MappingProxyType(parameters))
        components = tuple(spec if c.name == spec.name else c
                           for c in self.scenario.components)
        return dataclasses.replace(self.scenario, components=components)

    def __call__(self, k: int, drive: np.ndarray | None) -> PassRun:
        folder = self.out / f"drive_{k}"
        base = dict(self.reference.parameters)
        parameters = (write_first_drive(folder, base) if drive is None
                      else write_drive(folder, drive, self.dt, self.axes, base))
        scenario = self._with_reference(parameters)
        demand = record_check(scenario)
        line = refusal(demand) if demand is not None else None
        if line is not None:
            raise IterationStopped(f"the drive of iteration {k} cannot be played: {line}")
        system = prepare_scenario(scenario).system
        self.fmus = {c.name: str(c.interface.path) for c in system.components}
        sim = scenario.simulation
        progress = (self.progress_for(f"iteration {k}", sim.stop_time - sim.start_time)
                    if self.progress_for is not None else None)
        finished = run_into(system, self.out / f"pass_{k}", progress=progress)
        with finished.result as result:
            if result.outcome is not Outcome.COMPLETED:
                raise IterationStopped(f"iteration {k}: {finished.message()}",
                                       result.outcome, result.stopped_by)
            played = np.column_stack([result.column(c) for c in self.played_columns])
            achieved = np.column_stack([result.column(c) for c in self.achieved_columns])
        return PassRun(played, achieved)
