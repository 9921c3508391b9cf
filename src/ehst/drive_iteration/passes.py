"""The pass loop of the drive iteration, independent of how a pass is run.

``run_pass(k, drive)`` plays the drive of pass k (``drive`` None for the first pass: the
scenario's own) and returns what was played and achieved; :func:`iterate` measures each pass
against the target, updates the FRF estimate and corrects the drive, until every axis
passes or the passes run out.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .correction import (
    DEFAULT_BAND_HZ,
    DEFAULT_FLOOR,
    MIN_COHERENCE,
    correction,
    regularised_inverse,
)
from .frf import FrfEstimate
from .measures import axis_measures


class IterationStopped(Exception):
    """A pass that cannot be run or did not complete: the loop ends with what it has (the
    message says why). ``outcome``: the pass's run outcome (an
    :class:`~ehst.cosim.result.Outcome`; None: the pass could not be started, e.g. a drive
    the table cannot play); ``stopped_by``: the signal that interrupted it, if one did."""

    def __init__(self, message: str, outcome=None, stopped_by: str | None = None):
        super().__init__(message)
        self.outcome, self.stopped_by = outcome, stopped_by


class PassRun(NamedTuple):
    """One pass as run: (samples, axes) arrays sampled every dt, m/s^2."""

    played: np.ndarray  # the reference acceleration the loop was given
    achieved: np.ndarray  # the table's measured acceleration


@dataclass(frozen=True)
class IterationSettings:
    """How the passes are judged and corrected."""

    axes: tuple[str, ...]  # names of the columns, e.g. ("X", "Y", "Z")
    dt: float  # s, sample step of the runs
    gain: float = 0.7  # G, in (0, 1]
    floor: float = DEFAULT_FLOOR  # the regularised inverse's |H| floor (-)
    min_coherence: float = MIN_COHERENCE  # no correction below this coherence (-)
    band_hz: tuple[float, float] = DEFAULT_BAND_HZ  # corrected band
    damping: float = 0.05  # response-spectrum damping ratio
    spectrum_hz: tuple[float, float] = (1.0, 33.0)  # response-spectrum frequencies
    tolerance_pct: tuple[float, float] = (-10.0, 30.0)  # TRS/RRS - 1 band


@dataclass
class IterationRecord:
    """What the loop did: per pass the measures of each axis, and the drives."""

    passes: list[dict] = field(default_factory=list)  # {"iteration", "axes": {axis: {...}}}
    drives: list[np.ndarray] = field(default_factory=list)  # the drive each pass played
    stopped: str = ""  # why the loop ended
    stop: IterationStopped | None = None  # what stopped it, if a pass did

    @property
    def failed(self) -> bool:
        """A pass could not be run or did not complete (:attr:`stop` says why)."""
        return self.stop is not None

    def iteration_json(self) -> dict:
        """``{"iterations": [{"iteration": k, "axes": {axis: measures}}], "stopped": ...}``
        without spectra; ``"stopped"`` (once the loop has ended) says why: ``reason``, and for
        a pass that stopped it, ``iteration`` and its ``outcome``."""
        record = {"iterations": [
            {"iteration": p["iteration"],
             "axes": {a: {k: v for k, v in m.items() if k != "spectra"}
                      for a, m in p["axes"].items()}}
            for p in self.passes]}
        if self.stopped:
            stop = self.stop
            record["stopped"] = {"reason": self.stopped, "failed": self.failed} | (
                {} if stop is None else {
                    "iteration": len(self.passes) + 1,
                    "outcome": stop.outcome.value if stop.outcome is not None else None,
                    "stopped_by": stop.stopped_by})
        return record


def measure_pass(target, achieved, settings: IterationSettings) -> dict:
    """axis -> :func:`axis_measures` of one pass."""
    return {axis: axis_measures(target[:, i], achieved[:, i], settings.dt, settings.damping,
                                settings.spectrum_hz, settings.tolerance_pct)
            for i, axis in enumerate(settings.axes)}


def iterate(run_pass: Callable[[int, np.ndarray | None], PassRun], iterations: int,
            settings: IterationSettings, on_pass=None,
            target: np.ndarray | None = None,
            window: Callable[[int], np.ndarray] | None = None,
            first_drive: np.ndarray | None = None,
            frf: FrfEstimate | None = None,
            base: np.ndarray | None = None) -> IterationRecord:
    """Up to ``iterations`` passes; the target is the first pass's played reference unless
    given. ``on_pass(k, measures, record)`` is called after each pass and once more when the
    loop ends (``measures`` None), with the record so far (progress, iteration.json).
    ``window(n)``, an array (n,) of 0..1 for a pass of n samples: each correction is
    multiplied by it before it joins the drive (the Reference's fade window: no correction is
    asked where the test fades in or out, and the inverse's non-causal response cut at the
    record's ends does not pile up there). ``first_drive``: pass 1's drive (None: the
    scenario's own), e.g. the pre-test's inverse-corrected target (give ``target`` with it);
    ``frf``: an estimate the passes add theirs to (the pre-test's; None: a fresh one);
    ``base``: without a first drive, what pass 2's correction is added to (None: pass 1's
    played reference), e.g. the record's unfaded motion padded past the end
    (drive_iteration.targets). A drive may be longer than a pass: the corrections act on its
    first samples."""
    record, drive = IterationRecord(), first_drive
    for k in range(1, iterations + 1):
        try:
            run = run_pass(k, drive)
        except IterationStopped as stop:
            record.stopped, record.stop = str(stop), stop
            return _ended(record, on_pass)
        played, achieved = np.asarray(run.played, float), np.asarray(run.achieved, float)
        if target is None:
            target = played
        record.drives.append(played if drive is None else drive)
        if drive is None:  # pass 1 played the scenario's own records
            drive = played if base is None else base
        measures = measure_pass(target, achieved, settings)
        record.passes.append({"iteration": k, "axes": measures})
        if on_pass is not None:
            on_pass(k, measures, record)
        if all(m["passed"] for m in measures.values()):
            record.stopped = f"every axis passed at iteration {k}"
            return _ended(record, on_pass)
        if k == iterations:
            break
        if frf is None:
            frf = FrfEstimate(settings.dt, played.shape[1])
        frf.add(played, achieved)
        inverse = regularised_inverse(frf.response(), frf.coherence(), settings.floor,
                                      settings.min_coherence)
        step = correction(target - achieved, settings.dt, frf.frequencies, inverse,
                          settings.gain, settings.band_hz)
        step = step if window is None else window(step.shape[0])[:, None] * step
        drive = drive + np.pad(step, ((0, drive.shape[0] - step.shape[0]), (0, 0)))
    record.stopped = f"{iterations} iterations done, not every axis passed"
    return _ended(record, on_pass)


def _ended(record: IterationRecord, on_pass) -> IterationRecord:
    """The record of a loop that has ended, told to ``on_pass`` (measures None)."""
    if on_pass is not None:
        on_pass(len(record.passes), None, record)
    return record
