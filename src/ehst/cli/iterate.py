"""``ehst iterate SCENARIO --iterations N [--gain G] --out DIR``: offline drive iteration.

The first pass plays the scenario's records; each next pass plays the drive corrected through
the FRF estimated from the passes so far (:mod:`ehst.drive_iteration`). Writes, in DIR,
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
from ..runs.swapping import swapped_scenario
from .errors import EXIT_FAILED, EXIT_OK, UsageError
from .pretest_options import add_pretest_options, pretest_settings
from .progress import run_progress
from .run import add_scenario_options, check_record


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


def load_iterated(path: Path, overrides, swaps):
    """The scenario with ``swaps`` applied and each swapped component's undeclared
    parameters dropped (listed on stderr)."""
    scenario, notes = swapped_scenario(path, overrides, swaps)
    for note in notes:
        print(f"ehst: warning: {note}", file=sys.stderr)
    return scenario


def _progress_line(k: int, measures: dict) -> str:
    parts = [f"{axis} {m['rms_acc_error_pct']:.3g} % rms, TRS {m['trs_worst_pct']:+.3g} % "
             f"({'pass' if m['passed'] else 'FAIL'})" for axis, m in measures.items()]
    return f"iteration {k}: " + "; ".join(parts)


def _start(passes, pretest, settings, out: Path) -> tuple[dict, dict]:
    """(iterate()'s keyword arguments, iteration.json's extra entries) of a pre-test's
    start: its target, first drive and estimate, and the "pretest" entry; ({}, {})
    without one."""
    if pretest is None:
        return {}, {}
    from ..drive_iteration.pretest_run import pretest_start

    start = pretest_start(passes, pretest, settings, out, run_progress)
    print("pre-test: " + "; ".join(
        f"{axis} |H| {v['gain']:.3g}, coherence {v['coherence']:.2f}" for axis, v in
        start.pretest.summary["bands"]["0.5-10 Hz"].items()) + " (0.5-10 Hz)", flush=True)
    return ({"target": start.target, "first_drive": start.first_drive,
             "frf": start.pretest.frf}, {"pretest": start.pretest.summary})


def iterate_command(args) -> int:
    """``ehst iterate``; the exit code (0: the passes ran, whether or not every axis passed;
    1: a pass could not be run or failed)."""
    from ..drive_iteration.passes import IterationSettings, iterate
    from ..drive_iteration.plots import convergence_plot, trs_plot
    from ..drive_iteration.scenario_passes import ScenarioPasses

    _checked_options(args)
    scenario = load_iterated(args.scenario, args.overrides, args.swap)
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
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        start, summary = _start(passes, pretest, settings, out)
        record = iterate(passes, args.iterations, settings,
                         on_pass=lambda k, m: print(_progress_line(k, m), flush=True),
                         window=passes.correction_window, **start)
        if not record.passes:
            raise UsageError(record.stopped)
        write_json(out / "iteration.json", dict(record.iteration_json(), **summary))
        figures = [convergence_plot(out / "iteration_convergence.png", record.passes),
                   trs_plot(out / "iteration_trs.png", record.passes, settings.tolerance_pct,
                            settings.damping)]
    print(f"ehst: {record.stopped}", file=sys.stderr)
    for path in [out / "iteration.json", *figures]:
        print(path)
    return EXIT_FAILED if record.failed else EXIT_OK
