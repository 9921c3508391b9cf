"""``ehst run``: one scenario into ``--out`` (results.csv, run.json, metrics.json, figures),
with checkpoints every ``--checkpoint-every`` T, or ``--resume DIR`` from the last one."""

from __future__ import annotations

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

from ..cosim.result import Outcome
from ..folder_lock import folder_lock
from ..process import print_error
from ..runs.preparing import PreparedRun
from ..runs.preparing import prepare as prepare_run
from ..runs.single import FinishedRun, run_into
from ..scenario.shipped import scenario_file
from .errors import EXIT_OK, UsageError, exit_code
from .progress import run_progress
from .report import add_report_option, report_after_run

CHECKPOINTS = "checkpoints"  # folder of --out holding the checkpoints and the row spool


def add_scenario_options(parser: argparse.ArgumentParser, optional: bool = False) -> None:
    """SCENARIO, --out and --set (of ``run`` and ``compare``)."""
    parser.add_argument("scenario", type=scenario_file, nargs="?" if optional else None,
                        help="scenario TOML file, an SSP archive (.ssp) or system "
                        "description (.ssd), or a shipped scenario's name ('ehst scenarios')")
    parser.add_argument("--out", default=None, type=Path,
                        help="output folder (default out/<scenario name>)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME.KEY=VALUE",
                        dest="overrides", help="override a value, e.g. plant.mass=3000 or "
                        "simulation.stop_time=20")


def register(subparsers) -> None:
    """Add ``run`` to an argparse subparsers object."""
    run = subparsers.add_parser("run", help="run one scenario (or resume an interrupted run)")
    add_scenario_options(run, optional=True)
    run.add_argument("--swap", action="append", default=[], metavar="NAME=FMU",
                     help="replace a component's FMU (built-in name or .fmu path)")
    run.add_argument("--plot", action="store_true", help="write PNG figures")
    add_report_option(run)
    run.add_argument("--checkpoint-every", type=float, default=None, metavar="T",
                     help="write a checkpoint into OUT/checkpoints every T simulated seconds "
                          "(a whole number of steps)")
    run.add_argument("--resume", type=Path, default=None, metavar="DIR",
                     help="continue the stopped run of DIR from its last checkpoint (scenario "
                          "and options as recorded in DIR/run.json)")
    run.set_defaults(handler=run_command)


def out_dir(args) -> Path:
    """``--out``, or ``out/<scenario name>``."""
    return args.out if args.out is not None else Path("out") / args.scenario.stem


def prepare(path: Path, overrides, swaps, record_check: bool = False):
    """The checked system of a run (:func:`ehst.runs.preparing.prepare`; nothing is written
    yet), then its record against the table if ``record_check``; the warnings of the swaps
    and the resolution go to stderr."""
    prepared = prepare_run(path, overrides, swaps)
    if record_check:
        check_record(prepared.system.scenario)
    return print_notes(prepared)


def print_notes(prepared: PreparedRun, label: str = ""):
    """Print the warnings of ``prepared`` (each prefixed with ``label: `` if given); its
    system."""
    for note in prepared.notes:
        print(f"ehst: warning: {label}{': ' if label else ''}{note}", file=sys.stderr)
    return prepared.system


def run_command(args) -> int:
    """``ehst run SCENARIO`` (or ``--resume DIR``); the exit code."""
    if args.resume is not None:
        return _resume(args)
    if args.scenario is None:
        raise UsageError("expected a SCENARIO file (or --resume DIR) (see 'ehst run --help')")
    system = prepare(args.scenario, args.overrides, args.swap, record_check=True)
    out = out_dir(args)
    options = {"scenario": str(args.scenario.resolve()), "overrides": list(args.overrides),
               "swaps": list(args.swap), "checkpoint_every": args.checkpoint_every,
               "plot": bool(args.plot or args.report)}
    checkpointing = None
    if args.checkpoint_every is not None:
        checkpointing = _checkpointing(system, args.checkpoint_every, out, options)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):  # one writer per folder, until the last file is written
        if checkpointing is not None:
            shutil.rmtree(out / CHECKPOINTS, ignore_errors=True)  # an earlier run's: stale
        finished = run_into(system, out, progress=_progress(system, args.scenario.name),
                            options=options, checkpointing=checkpointing)
        return _finish_run(system, finished, options["plot"], checkpointing is not None,
                           args.report)


def check_record(scenario) -> None:
    """Before a record is played: print what it needs of the table against the table's
    limits (stderr) and refuse, with one line naming the limit, one the table cannot play."""
    from ..runs.record_check import carries_specimen, demand_lines, record_check, refusal

    try:
        demand = record_check(scenario)
        bare = (record_check(scenario, specimen=False)
                if demand is not None and carries_specimen(scenario) else None)
    except ValueError as error:  # an unreadable record or a bad reference parameter
        raise UsageError(f"reference: {error}") from None
    if demand is None:
        return
    for line in demand_lines(demand, bare):
        print(f"ehst: {line}", file=sys.stderr)
    line = refusal(demand)
    if line is not None:
        raise UsageError(line)


def _progress(system, label: str):
    sim = system.scenario.simulation
    return run_progress(label, sim.stop_time - sim.start_time)


def _checkpointing(system, every: float, out: Path, options: dict):
    """The checkpoint policy of ``--checkpoint-every`` (checked: UsageError if unusable)."""
    from ..cosim.checkpoint import Checkpointing, fingerprint

    h = system.scenario.simulation.step_size
    if not math.isfinite(every) or every <= 0:
        raise UsageError(f"--checkpoint-every: expected a positive time in s, got {every:g}")
    steps = round(every / h)
    if steps < 1 or abs(steps * h - every) > 1e-9 * max(every, h):
        raise UsageError(f"--checkpoint-every: {every:g} s is not a whole number of steps of "
                         f"{h:g} s (e.g. {max(steps, 1) * h:g})")
    for comp in system.components:
        if not comp.interface.can_serialize_state:
            raise UsageError(
                f"--checkpoint-every: component '{comp.name}' ({comp.interface.model_name}) "
                "cannot serialize its state: its modelDescription.xml does not declare "
                "canGetAndSetFMUstate and canSerializeFMUstate")
    return Checkpointing(out / CHECKPOINTS, steps,
                         fingerprint(system, options["overrides"], options["swaps"]))


def _resume(args) -> int:
    """``ehst run --resume DIR``: go on from DIR's last checkpoint with DIR's options."""
    out = args.resume
    if args.scenario is not None or args.overrides or args.swap or args.out is not None \
            or args.checkpoint_every is not None:
        raise UsageError(f"--resume {out}: the scenario and its options come from "
                         f"{out / 'run.json'}: give no SCENARIO, --out, --set, --swap or "
                         "--checkpoint-every")
    if not out.is_dir():
        raise UsageError(f"--resume {out}: no run.json there (no such folder): expected the "
                         "--out folder of an "
                         "'ehst run --checkpoint-every'")
    with folder_lock(out):  # the checkpoints are read and the files written by this one
        return _resume_locked(args, out)


def _resume_locked(args, out: Path) -> int:
    from ..cosim.checkpoint import differences, fingerprint, latest_checkpoint

    try:
        recorded = json.loads((out / "run.json").read_text(encoding="utf-8"))
        options = recorded["options"]
        every = options["checkpoint_every"]
    except FileNotFoundError:
        raise UsageError(f"--resume {out}: no run.json there: expected the --out folder of an "
                         "'ehst run --checkpoint-every'") from None
    except (ValueError, KeyError, TypeError):
        raise UsageError(f"--resume {out}: {out / 'run.json'} is not the run.json of an "
                         "'ehst run' of this version") from None
    if recorded.get("status") == "completed":
        raise UsageError(f"--resume {out}: the run completed: nothing to resume")
    if every is None:
        raise UsageError(f"--resume {out}: the run was made without --checkpoint-every: "
                         "no checkpoint to resume from")
    try:
        checkpoint = latest_checkpoint(out / CHECKPOINTS)
    except ValueError as error:
        raise UsageError(f"--resume {out}: {error}") from None
    if checkpoint is None:
        raise UsageError(f"--resume {out}: no checkpoint in {out / CHECKPOINTS} (the run "
                         f"stopped before its first one, at t = {every:g} s)")
    system = prepare(Path(options["scenario"]), options["overrides"], options["swaps"])
    sim = system.scenario.simulation
    at = sim.start_time + checkpoint.step * sim.step_size
    changes = differences(checkpoint.fingerprint,
                          fingerprint(system, options["overrides"], options["swaps"]))
    if changes:
        raise UsageError(f"--resume {out}: cannot resume the checkpoint at t = {at:.6g} s: "
                         f"{'; '.join(changes)} since")
    csv = out / "results.csv"
    if not csv.is_file() or csv.stat().st_size < checkpoint.csv_bytes:
        raise UsageError(f"--resume {out}: {csv} is missing or shorter than the "
                         f"{checkpoint.csv_bytes} bytes it had at the checkpoint")
    checkpointing = _checkpointing(system, every, out, options)
    finished = run_into(system, out, progress=_progress(system, Path(options["scenario"]).name),
                        options=options, checkpointing=checkpointing, resume=checkpoint)
    return _finish_run(system, finished, args.plot or args.report or options.get("plot", False),
                       True, args.report)


def _finish_run(system, finished: FinishedRun, plot: bool, checkpoints: bool,
                report: bool) -> int:
    """After a run: its line if it did not complete; else the figures and the list of files;
    the lab report (``report``) unless a signal stopped it; the exit code."""
    out, result = finished.out, finished.result
    if result.outcome is not Outcome.COMPLETED:
        print_error(finished.message())
        if report and result.outcome is not Outcome.INTERRUPTED:
            report_after_run(out)
        return exit_code(result)
    written = [out / "results.csv", out / "run.json"]
    spec = system.scenario.metrics
    if finished.metrics is not None:
        written.append(out / "metrics.json")
        if plot:
            written += _figures(out, result, finished.metrics, spec)
    elif plot:
        print("ehst: note: no [metrics] table in the scenario: no figures", file=sys.stderr)
    result.close()
    if checkpoints:  # the run is complete: its checkpoints and row spool are of no more use
        shutil.rmtree(out / CHECKPOINTS, ignore_errors=True)
    for path in written:
        print(path)
    if report:
        report_after_run(out)
    return EXIT_OK


def _figures(out: Path, result, metrics: dict, spec) -> list[Path]:
    """The run's PNG figures (time series, and response spectra where scored)."""
    from ..analysis.plots import save_run_plots, save_spectrum_plots

    written = save_run_plots(out, {"Response": result}, spec,
                             alignments={"Response": metrics["settings"].get("alignment")})
    if metrics.get("response_spectrum"):
        written += save_spectrum_plots(out, {"Response": metrics["response_spectrum"]},
                                       spec.response_spectrum_band,
                                       spec.response_spectrum_damping)
    return written
