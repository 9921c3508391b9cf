"""``ehst iterate SCENARIO --iterations N [--gain G] [--pretest] --out DIR``: offline drive
iteration.

The first pass plays the scenario's records (with ``--pretest``: the target corrected by the
inverse of a pink-noise pre-test's FRF, DIR/pretest/); each next pass plays the drive
corrected through the FRF estimated so far (:mod:`ehst.drive_iteration`). Writes, in DIR,
``drive_k/`` (the drive of pass k as files the Reference plays), ``pass_k/`` (results.csv,
run.json, metrics.json), ``iteration.json`` and two figures; a line per pass on stdout.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from ..drive_iteration.correction import MIN_COHERENCE
from ..files import write_json
from ..folder_lock import folder_lock
from ..process import print_error
from ..provenance import run_provenance, started_now
from ..runs.preparing import prepare
from ..runs.single import signal_exit_code
from .errors import EXIT_FAILED, EXIT_OK, EXIT_USAGE, OUTCOME_EXIT, UsageError
from .pretest_options import add_pretest_options, pretest_settings
from .progress import run_progress
from .run import add_scenario_options, check_record, print_notes


def register(subparsers) -> None:
    """Add ``iterate`` to an argparse subparsers object."""
    cmd = subparsers.add_parser("iterate", help="offline drive iteration of a record "
                                "scenario until its response spectra pass")
    add_scenario_options(cmd)
    cmd.add_argument("--swap", action="append", default=[], metavar="NAME=FMU",
                     help="replace a component's FMU (built-in name or .fmu path); the "
                     "component's parameters the new FMU lacks are dropped")
    cmd.add_argument("--iterations", type=int, required=True, metavar="N",
                     help="at most N passes (the first plays the scenario's records)")
    cmd.add_argument("--gain", type=float, default=0.7, metavar="G",
                     help="correction gain in (0, 1] (default 0.7)")
    cmd.add_argument("--min-coherence", type=float, default=MIN_COHERENCE, metavar="C",
                     help="no correction where the drive-to-response coherence is below C, "
                     f"in (0, 1) (default {MIN_COHERENCE:g})")
    add_pretest_options(cmd)
    cmd.set_defaults(handler=iterate_command)


def _checked_options(args) -> None:
    if args.iterations < 1:
        raise UsageError(f"--iterations: expected N >= 1, got {args.iterations}")
    if not (math.isfinite(args.gain) and 0.0 < args.gain <= 1.0):
        raise UsageError(f"--gain: expected G in (0, 1], got {args.gain:g}")
    if not (math.isfinite(args.min_coherence) and 0.0 < args.min_coherence < 1.0):
        raise UsageError(f"--min-coherence: expected C in (0, 1), got {args.min_coherence:g}")


def _check_pass_length(scenario, iterations: int) -> None:
    """UsageError if a correction is asked of passes shorter than the FRF's one segment."""
    from ..drive_iteration.frf import SEGMENT_SECONDS

    sim = scenario.simulation
    seconds = sim.stop_time - sim.start_time
    if iterations > 1 and seconds < SEGMENT_SECONDS:
        raise UsageError(f"--iterations {iterations}: a pass of {seconds:g} s is shorter than "
                         f"the FRF estimate's segment of {SEGMENT_SECONDS:g} s: expected "
                         f"simulation.stop_time - start_time >= {SEGMENT_SECONDS:g} s (or "
                         "--iterations 1)")


def load_iterated(path: Path, overrides, swaps):
    """The scenario with ``swaps`` applied as ``ehst run`` applies them (what a swapped-in
    FMU lacks dropped, listed on stderr), checked."""
    return print_notes(prepare(path, overrides, swaps)).scenario


def _progress_line(k: int, measures: dict) -> str:
    parts = [f"{axis} {m['rms_acc_error_pct']:.3g} % rms, TRS {m['trs_worst_pct']:+.3g} % "
             f"({'pass' if m['passed'] else 'FAIL'})" for axis, m in measures.items()]
    return f"iteration {k}: " + "; ".join(parts)


def _start(passes, pretest, settings, out: Path) -> tuple[dict, dict]:
    """(iterate()'s keyword arguments, iteration.json's extra entries): the drive base
    (the record's motion padded past its end: drive_iteration.targets), or with a pre-test
    its target, first drive and estimate and the "pretest" entry."""
    from ..drive_iteration.targets import drive_base, pass_samples

    if pretest is None:
        return {"base": drive_base(passes, pass_samples(passes))}, {}
    from ..drive_iteration.pretest_run import pretest_start

    start = pretest_start(passes, pretest, settings, out, run_progress)
    print("pre-test: " + "; ".join(
        f"{axis} |H| {v['gain']:.3g}, coherence {v['coherence']:.2f}" for axis, v in
        start.pretest.summary["bands"]["0.5-10 Hz"].items()) + " (0.5-10 Hz)", flush=True)
    return ({"target": start.target, "first_drive": start.first_drive,
             "frf": start.pretest.frf}, {"pretest": start.pretest.summary})


def iterate_command(args) -> int:
    """``ehst iterate``; the exit code: 0 when the passes ran (whether or not every axis
    passed); for a pass that did not complete, ``ehst run``'s code for the same cause (1
    failed, 3 interlock, 128 + the signal's number), 2 for a drive the table cannot play.
    iteration.json is written after every pass and when the iteration stops."""
    from ..drive_iteration.passes import (
        IterationRecord,
        IterationSettings,
        IterationStopped,
        iterate,
    )
    from ..drive_iteration.plots import convergence_plot, trs_plot
    from ..drive_iteration.scenario_passes import ScenarioPasses

    _checked_options(args)
    scenario = load_iterated(args.scenario, args.overrides, args.swap)
    _check_pass_length(scenario, args.iterations)
    out = args.out if args.out is not None else Path("out") / f"{args.scenario.stem}_iterate"
    passes = ScenarioPasses(scenario, out, progress_for=run_progress)  # checks the reference
    check_record(scenario)
    spec = scenario.metrics
    settings = IterationSettings(axes=passes.axes, dt=passes.dt, gain=args.gain,
                                 min_coherence=args.min_coherence,
                                 damping=spec.response_spectrum_damping,
                                 spectrum_hz=tuple(spec.response_spectrum_frequencies),
                                 tolerance_pct=tuple(spec.response_spectrum_band))
    pretest = pretest_settings(args, passes.dt)
    started_at = started_now()
    out.mkdir(parents=True, exist_ok=True)

    def after_pass(k, measures, record):
        if measures is not None:
            print(_progress_line(k, measures), flush=True)
        provenance = run_provenance(str(scenario.source), passes.fmus, started_at)
        write_json(out / "iteration.json", record.iteration_json() | summary | {
            "scenario": scenario.source, "provenance": provenance})

    with folder_lock(out):
        try:
            start, summary = _start(passes, pretest, settings, out)
        except IterationStopped as stop:  # the pre-test: refused, or did not complete
            print_error(str(stop))
            return _exit_code(IterationRecord(stopped=str(stop), stop=stop))
        record = iterate(passes, args.iterations, settings, on_pass=after_pass,
                         window=passes.correction_window, **start)
        figures = [] if not record.passes else [
            convergence_plot(out / "iteration_convergence.png", record.passes),
            trs_plot(out / "iteration_trs.png", record.passes, settings.tolerance_pct,
                     settings.damping)]
    if record.failed:
        print_error(record.stopped)
    else:
        print(f"ehst: {record.stopped}", file=sys.stderr)
    for path in [out / "iteration.json", *figures]:
        print(path)
    return _exit_code(record)


def _exit_code(record) -> int:
    """0 unless a pass stopped the iteration: then ``ehst run``'s code for its outcome."""
    if not record.failed:
        return EXIT_OK
    outcome = record.stop.outcome if record.stop is not None else None
    if outcome is None:
        return EXIT_USAGE  # a drive the table cannot play: refused as ehst run refuses it
    if record.stop.stopped_by:
        return signal_exit_code(record.stop.stopped_by)
    return OUTCOME_EXIT.get(outcome, EXIT_FAILED)
