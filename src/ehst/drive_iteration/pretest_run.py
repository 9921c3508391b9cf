"""The pre-test as a co-simulation of the scenario: DIR/pretest/, and the first drive from it.

Before pass 1 the scenario plays a low-level pink noise (:mod:`.pretest_signal`) on the
iterated axes instead of its records, checked first like any drive (the record check against
the plant's limits and the scenario's interlocks: a drive the interlocks would stop is
refused with one line before anything runs). ``DIR/pretest/`` holds the drive
(``drive/``, as the Reference plays it), the run (results.csv, run.json, metrics.json: also
valid data for ``ehst identify``), the FRF and coherence (``frf.csv``) and their figure
(``frf.png``). The estimate then seeds the passes' (:mod:`.pretest_frf`) and the first pass
plays the inverse-corrected target (:mod:`.first_drive`).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

import numpy as np

from ..cosim.result import Outcome
from ..runs.preparing import prepare_scenario
from ..runs.record_check import record_check, refusal
from ..runs.single import run_into
from ..scenario.model import VariableRef
from .drive_files import write_drive
from .first_drive import inverse_corrected_target
from .frf import FrfEstimate
from .passes import IterationStopped
from .pretest_frf import plot_frf, pretest_estimate, write_frf_csv
from .pretest_signal import PretestSettings, pretest_drive
from .targets import drive_base, pass_samples, target_of

#: the FRF's summary band in iteration.json (Hz): the pre-test's default band
SUMMARY_BANDS_HZ = ((0.5, 10.0), (10.0, 20.0), (20.0, 40.0))


class PretestStopped(IterationStopped):
    """A pre-test that cannot be played (``outcome`` None) or did not complete: the iteration
    stops before pass 1, as for a pass (the message says why)."""


class Pretest(NamedTuple):
    """The pre-test's estimate and what iteration.json says of it."""

    frf: FrfEstimate
    summary: dict


#: the plant's signals ``ehst identify`` reads from a recorded test (ehst.identify.data)
IDENTIFY_SIGNALS = ("i_valve", "i_offset", "x_act", "a_act", "p_load", "f_act")


def with_identification_record(scenario):
    """``scenario`` recording, beside its own ``[record]``, what ``ehst identify`` reads of
    its built-in EhstPlant (valve currents, strokes, accelerations, pressures, forces), so
    that the pre-test's results.csv is also an identification test; unchanged without one."""
    plant = next((c for c in scenario.components if c.builtin == "EhstPlant"), None)
    if plant is None:
        return scenario
    recorded = {str(v) for v in scenario.record.variables}
    extra = tuple(VariableRef(plant.name, name) for name in IDENTIFY_SIGNALS
                  if f"{plant.name}.{name}" not in recorded and f"{plant.name}.*" not in recorded)
    record = dataclasses.replace(scenario.record, variables=scenario.record.variables + extra)
    return dataclasses.replace(scenario, record=record)


def with_reference(scenario, name: str, parameters: dict, stop_time: float | None = None):
    """``scenario`` with component ``name``'s parameters replaced (and the stop time)."""
    components = tuple(dataclasses.replace(c, parameters=MappingProxyType(parameters))
                       if c.name == name else c for c in scenario.components)
    changed = dataclasses.replace(scenario, components=components)
    if stop_time is None:
        return changed
    sim = dataclasses.replace(scenario.simulation, stop_time=scenario.simulation.start_time
                              + stop_time)
    return dataclasses.replace(changed, simulation=sim)


def _refusal_line(demand, settings: PretestSettings) -> str | None:
    """One line if the record check refuses the pre-test drive: what it needs against which
    limit (the record check's own words) and the largest level that fits."""
    line = refusal(demand) if demand is not None else None
    if line is None:
        return None
    needs = line.partition(" needs ")[2].partition(": the largest scale")[0]
    fits = settings.level * demand.largest_scale
    return (f"the pre-test drive (pink noise at {settings.level * 1e3:g} mm RMS on "
            f"{settings.band_hz[0]:g}-{settings.band_hz[1]:g} Hz) cannot be played: it needs "
            f"{needs}; the largest level that fits is {fits * 1e3:.3g} mm (set --pretest-level)")


def run_pretest(passes, settings: PretestSettings, out: Path, progress_for=None) -> Pretest:
    """Play the pre-test of ``passes`` (a ScenarioPasses) into ``out/pretest``."""
    folder = out / "pretest"
    drive = pretest_drive(settings, passes.dt, len(passes.axes))
    base = dict(passes.reference.parameters, duration=settings.duration)
    played_parameters = write_drive(folder / "drive", drive, passes.dt, passes.axes, base)
    scenario = with_identification_record(with_reference(
        passes.scenario, passes.reference.name, played_parameters, settings.duration))
    line = _refusal_line(record_check(scenario), settings)
    if line is not None:
        raise PretestStopped(line)
    system = prepare_scenario(scenario).system
    progress = (progress_for("pre-test", settings.duration)
                if progress_for is not None else None)
    finished = run_into(system, folder, progress=progress)  # results.csv, run.json, metrics
    with finished.result as result:
        if result.outcome is not Outcome.COMPLETED:
            raise PretestStopped(f"the pre-test: {finished.message()}", result.outcome,
                                 result.stopped_by)
        played = np.column_stack([result.column(c) for c in passes.played_columns])
        achieved = np.column_stack([result.column(c) for c in passes.achieved_columns])
    frf = pretest_estimate(played, achieved, passes.dt)
    write_frf_csv(folder / "frf.csv", frf, passes.axes)
    plot_frf(folder / "frf.png", frf, passes.axes)
    return Pretest(frf, pretest_summary(frf, settings, passes.axes))


def pretest_summary(frf: FrfEstimate, settings: PretestSettings, axes) -> dict:
    """iteration.json's ``"pretest"``: the settings, the files, and per axis and band the
    mean |H| and coherence."""
    bands = {}
    for low, high in SUMMARY_BANDS_HZ:
        inside = (frf.frequencies >= low) & (frf.frequencies < high)
        bands[f"{low:g}-{high:g} Hz"] = {
            axis: {"gain": float(np.mean(np.abs(frf.response()[inside, i]))),
                   "coherence": float(np.mean(frf.coherence()[inside, i]))}
            for i, axis in enumerate(axes)}
    return {"level_m": settings.level, "band_hz": list(settings.band_hz),
            "duration_s": settings.duration, "fade_s": settings.fade, "seed": settings.seed,
            "folder": "pretest", "frf": "pretest/frf.csv", "figure": "pretest/frf.png",
            "bands": bands}


class PretestStart(NamedTuple):
    """What the passes start from after a pre-test."""

    pretest: Pretest
    target: np.ndarray  # (samples, axes) m/s^2, the scenario's reference acceleration
    first_drive: np.ndarray  # (samples + pad, axes) m/s^2: the drive base (targets.py)
    # plus the inverse's correction of the target


def pretest_start(passes, settings: PretestSettings, iteration, out: Path,
                  progress_for=None) -> PretestStart:
    """Run the pre-test of ``passes`` and make pass 1's drive from it with the
    IterationSettings ``iteration`` (floor, coherence gate, band) and the Reference's fade
    window."""
    pretest = run_pretest(passes, settings, out, progress_for)
    samples = pass_samples(passes)
    target, base = target_of(passes, samples), drive_base(passes, samples)
    corrected = inverse_corrected_target(target, pretest.frf, iteration.floor,
                                         iteration.min_coherence, iteration.band_hz,
                                         passes.correction_window(samples))
    first = base.copy()
    first[:samples] += corrected - target  # the correction, on the drive base
    return PretestStart(pretest, target, first)
