"""``ehst`` command line: build the FMUs, run a scenario, compare controllers.

Exit codes: 0 success; 1 a run (or build) that failed; 2 a usage or input error (bad option,
scenario, parameter, FMU missing/corrupt/wrong ports, algebraic loop); 3 a run stopped by an
interlock (``compare``: no run failed and at least one tripped); 128 + the signal number
when stopped by a signal (130 SIGINT, 143 SIGTERM). A signal during a run stops it cleanly at
the next communication point: ``results.csv`` keeps every row up to there, ``run.json`` says
``interrupted``, and ``metrics.json`` (scenarios with ``[metrics]``) holds the statistics of
the rows so far with ``"complete": false`` and ``"stopped_at"`` (s); ``compare --jobs N``
relays the signal to every run it has started and waits for them all. ``ehst run
--checkpoint-every T`` writes checkpoints that ``ehst run --resume DIR`` goes on from
(docs/scenarios.md). An interlock trip
(``[interlocks]``, or a non-finite value on a connection) ends a run the same way, with
``run.json`` status ``interlock`` and the trip in both files. Every
error is reported on stderr as ``ehst: error: ...`` lines naming the file/key/port and what was
expected, never as a traceback. A scenario is fully checked before anything is written; a run
that fails midway keeps its partial ``results.csv`` and writes ``run.json`` saying why, and never
removes other files of ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import shutil
import signal
import sys
import threading
import time as _time
from pathlib import Path
from types import MappingProxyType

from .cosim.errors import CosimError, ScenarioError
from .cosim.loader import is_fmu_path, load_scenario
from .cosim.loop_delay import loop_delay_record
from .cosim.master import RunResult, plan_order, simulate
from .cosim.report import markdown_tables
from .cosim.stopping import SignalStop
from .cosim.system import builtin_or_file, resolve_system
from .process import print_error, report_input_error

PAPER_CONTROLLERS = ("smc", "asmc", "ismc", "aismc")
EXIT_INTERLOCK = 3  # a run stopped by an interlock
CHECKPOINTS = "checkpoints"  # folder of --out holding the checkpoints and the row spool


class UsageError(ValueError):
    """A command-line option that cannot be used (the message says what was expected)."""


class _Interrupted(BaseException):
    """A signal stopped ``ehst`` (a BaseException, like KeyboardInterrupt: never swallowed)."""

    def __init__(self, name: str, detail: str = ""):
        super().__init__(name, detail)
        self.name, self.detail = name, detail

    @property
    def exit_code(self) -> int:
        return 128 + int(getattr(signal, self.name, signal.SIGINT))


class _InterlockTripped(Exception):
    """A run stopped by an interlock (run.json and metrics.json already written)."""

    def __init__(self, message: str):
        super().__init__(message)
        self.message = message


def _raise_terminated(number, frame):
    raise _Interrupted(signal.Signals(number).name)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, no usage dump
        raise UsageError(f"{message} (see 'ehst {self.prog.split()[-1]} --help')"
                         if " " in self.prog else f"{message} (see 'ehst --help')")


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of ``ehst`` (build, run, compare, export-ssp, info, validate, sweep)."""
    parser = _Parser(prog="ehst", description="FMI 2.0 co-simulation of a 6-DOF "
                     "electro-hydraulic shaking table")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    build = sub.add_parser("build", help="build every FMU of fmus/")
    build.add_argument("--out", default="build/fmus", type=Path,
                       help="output folder (default build/fmus)")
    build.add_argument("--cross-check", default=None, type=Path, metavar="DIR",
                       help="also write FMI cross-check references (<Model>_ref.csv, _in.csv, "
                            "_ref.opt) into DIR")
    run = sub.add_parser("run", help="run one scenario (or resume an interrupted run)")
    _common(run, scenario_optional=True)
    run.add_argument("--swap", action="append", default=[], metavar="NAME=FMU",
                     help="replace a component's FMU (built-in name or .fmu path)")
    run.add_argument("--plot", action="store_true", help="write PNG figures")
    run.add_argument("--checkpoint-every", type=float, default=None, metavar="T",
                     help="write a checkpoint into OUT/checkpoints every T simulated seconds "
                          "(a whole number of steps)")
    run.add_argument("--resume", type=Path, default=None, metavar="DIR",
                     help="continue the stopped run of DIR from its last checkpoint (scenario "
                          "and options as recorded in DIR/run.json)")
    compare = sub.add_parser("compare", help="run a scenario once per controller")
    _common(compare)
    compare.add_argument("--jobs", type=int, default=1, help="runs in parallel processes "
                         "(default 1; FMU calls hold the GIL, so threads would not help)")
    compare.add_argument("--controllers", required=True,
                         help="comma-separated built-in controllers (e.g. smc,asmc,ismc,aismc)"
                              " or .fmu paths, swapped into the 'controller' component")
    from . import interop_cli, sweep_cli

    interop_cli.register(sub)
    sweep_cli.register(sub)
    return parser


def _common(parser: argparse.ArgumentParser, scenario_optional: bool = False) -> None:
    parser.add_argument("scenario", type=Path, nargs="?" if scenario_optional else None,
                        help="scenario TOML file, or an SSP archive (.ssp) or system "
                        "description (.ssd)")
    parser.add_argument("--out", default=None, type=Path,
                        help="output folder (default out/<scenario name>)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME.KEY=VALUE",
                        dest="overrides", help="override a value, e.g. plant.mass=3000 or "
                        "simulation.stop_time=20")


def entry_point() -> None:
    """The ``ehst`` console script: :func:`main`, then exit without native teardown."""
    from .process import exit_without_teardown

    exit_without_teardown(main())


def main(argv=None) -> int:
    """Run the ``ehst`` command with ``argv`` (default ``sys.argv[1:]``); return the exit code."""
    on_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_terminated) if on_main_thread else None
    try:
        return _main(argv)
    finally:
        if on_main_thread:
            signal.signal(signal.SIGTERM, previous)


def _main(argv) -> int:
    try:
        args = build_parser().parse_args(argv)
        if getattr(args, "handler", None):
            return args.handler(args)
        if args.command == "build":
            return _build(args)
        if args.command == "run":
            return _run(args)
        return _compare(args)
    except SystemExit as done:  # --help
        return int(done.code or 0)
    except KeyboardInterrupt:
        print_error("interrupted; results.csv keeps the rows recorded so far")
        return 130
    except _Interrupted as stopped:
        print_error(f"stopped by {stopped.name}{stopped.detail}")
        return stopped.exit_code
    except _InterlockTripped as tripped:
        print_error(tripped.message)
        return EXIT_INTERLOCK
    except (UsageError, ScenarioError, CosimError, OSError) as error:
        return report_input_error(error)


def _build(args) -> int:
    from .fmi.build import BuildError, build_all
    from .interop_cli import cross_check

    try:
        paths = build_all(args.out)
        folders = cross_check(args.cross_check, paths) if args.cross_check else []
    except BuildError as error:
        print_error(str(error))
        return 1
    for path in [*paths, *folders]:
        print(path)
    return 0


def _out_dir(args) -> Path:
    return args.out if args.out is not None else Path("out") / args.scenario.stem


def _prepare(path: Path, overrides, swaps):
    """Load and check everything a run needs (algebraic loops too); nothing is written yet."""
    system = resolve_system(load_scenario(path, overrides, swaps))
    plan_order(system)
    return system


def _run(args) -> int:
    if args.resume is not None:
        return _resume(args)
    if args.scenario is None:
        raise UsageError("expected a SCENARIO file (or --resume DIR) (see 'ehst run --help')")
    system = _prepare(args.scenario, args.overrides, args.swap)
    out = _out_dir(args)
    options = {"scenario": str(args.scenario.resolve()), "overrides": list(args.overrides),
               "swaps": list(args.swap), "checkpoint_every": args.checkpoint_every,
               "plot": bool(args.plot)}
    checkpointing = None
    if args.checkpoint_every is not None:
        checkpointing = _checkpointing(system, args.checkpoint_every, out, options)
        shutil.rmtree(out / CHECKPOINTS, ignore_errors=True)  # an earlier run's: stale
    result = _simulate(system, out, label=args.scenario.name, options=options,
                       checkpointing=checkpointing)
    return _finish_run(system, out, result, args.plot, checkpointing is not None)


def _checkpointing(system, every: float, out: Path, options: dict):
    """The checkpoint policy of ``--checkpoint-every`` (checked: UsageError if unusable)."""
    from .cosim.checkpoint import Checkpointing, fingerprint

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
    from .cosim.checkpoint import differences, fingerprint, latest_checkpoint

    out = args.resume
    if args.scenario is not None or args.overrides or args.swap or args.out is not None \
            or args.checkpoint_every is not None:
        raise UsageError(f"--resume {out}: the scenario and its options come from "
                         f"{out / 'run.json'}: give no SCENARIO, --out, --set, --swap or "
                         "--checkpoint-every")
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
    system = _prepare(Path(options["scenario"]), options["overrides"], options["swaps"])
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
    result = _simulate(system, out, label=Path(options["scenario"]).name, options=options,
                       checkpointing=checkpointing, resume=checkpoint)
    return _finish_run(system, out, result, args.plot or options.get("plot", False), True)


def _finish_run(system, out: Path, result: RunResult, plot: bool, checkpoints: bool) -> int:
    """After a run that ended (completed or failed): metrics, figures, the list of files."""
    if not result.ok:
        print_error(f"run failed {result.failure.describe()}; {out / 'results.csv'} keeps "
               f"{result.row_count} rows up to t = {result.time[-1]:.6g} s"
               if result.row_count else f"run failed {result.failure.describe()}")
        return 1
    written = [out / "results.csv", out / "run.json"]
    spec = system.scenario.metrics
    if spec.enabled:
        from .cosim.metrics import run_metrics

        metrics = run_metrics(result, spec)
        _write_json(out / "metrics.json", metrics)
        written.append(out / "metrics.json")
        if plot:
            from .cosim.plots import save_run_plots

            written += save_run_plots(out, {"Response": result}, spec)
    elif plot:
        print("ehst: note: no [metrics] table in the scenario: no figures", file=sys.stderr)
    result.close()
    if checkpoints:  # the run is complete: its checkpoints and row spool are of no more use
        shutil.rmtree(out / CHECKPOINTS, ignore_errors=True)
    for path in written:
        print(path)
    return 0


def _simulate(system, out: Path, label: str, progress: bool = True, options=None,
              checkpointing=None, resume=None, relayed=None) -> RunResult:
    """Run into ``out``; raise _Interrupted or _InterlockTripped (after writing run.json and
    metrics.json) if a signal or an interlock stopped the run. ``relayed()``: a signal name
    relayed by a parent process (``compare --jobs``), or None."""
    out.mkdir(parents=True, exist_ok=True)
    sim = system.scenario.simulation
    progress = (_Progress(label, sim.stop_time - sim.start_time)
                if progress and sys.stderr.isatty() else None)
    spool = checkpointing.folder / "rows" if checkpointing is not None else None
    if checkpointing is not None:  # what --resume needs, even if this process is killed
        _write_json(out / "run.json", {"status": "running", "scenario": system.scenario.source,
                                       "options": options})
    try:
        with SignalStop() as signals:
            stop = signals if relayed is None else (lambda: signals() or relayed())
            result = simulate(system, csv_path=out / "results.csv", progress=progress,
                              stop=stop, spool_dir=spool, checkpoint=checkpointing,
                              resume=resume)
    finally:
        if progress is not None:
            progress.close()
    outcome = _outcome(system, result)
    if options is not None:
        outcome["options"] = options
    if resume is not None:
        outcome["resumed_at"] = sim.start_time + resume.step * sim.step_size
    _write_json(out / "run.json", outcome)
    if result.interlock is not None:
        detail = _write_incomplete_metrics(system, result, out)
        raise _InterlockTripped(f"{result.interlock.describe()}; {out / 'results.csv'} keeps "
                                f"{result.row_count} rows{detail}")
    if result.ok and not result.complete:
        detail = _write_incomplete_metrics(system, result, out)
        raise _Interrupted(result.stopped_by, f" at t = {_stopped_at(system, result):.6g} s; "
                           f"{out / 'results.csv'} keeps {result.row_count} rows{detail}")
    return result


def _stopped_at(system, result: RunResult) -> float:
    sim = system.scenario.simulation
    return sim.start_time + result.steps * sim.step_size


def _write_incomplete_metrics(system, result: RunResult, out: Path) -> str:
    """metrics.json of the rows so far, marked ``"complete": false``; '' or a note on it."""
    spec = system.scenario.metrics
    if not spec.enabled:
        return ""
    from .cosim.metrics import run_metrics

    marks = {"complete": False, "stopped_at": _stopped_at(system, result),
             "stopped_by": result.stopped_by, "rows": result.row_count,
             "interlock": _trip_json(result)}
    try:
        metrics = run_metrics(result, spec) if result.row_count > 1 else {}
    except (ValueError, IndexError):  # too few rows for the spectral estimates
        metrics = {}
    _write_json(out / "metrics.json", {**marks, **metrics})
    return f", {out / 'metrics.json'} is marked incomplete"


def _outcome(system, result: RunResult) -> dict:
    sim = system.scenario.simulation
    simulated = result.steps * sim.step_size
    failure = None if result.failure is None else {**dataclasses.asdict(result.failure),
                                                   "message": result.failure.describe()}
    status = ("failed" if result.failure is not None else "interlock" if result.interlock
              else "completed" if result.complete else "interrupted")
    return {
        "status": status,
        "stopped_by": result.stopped_by,
        "interlock": _trip_json(result),
        "stopped_at": sim.start_time + simulated,
        "scenario": system.scenario.source,
        "algorithm": sim.algorithm,
        "loop_delay_steps": loop_delay_record(system),
        "start_time": sim.start_time, "stop_time": sim.stop_time, "step_size": sim.step_size,
        "steps_done": result.steps, "steps": sim.n_steps,
        "components": {c.name: {"model": c.interface.model_name, "fmu": str(c.interface.path)}
                       for c in system.components},
        "origins": dict(system.scenario.origins),
        "wall_time_s": result.wall_time,
        "real_time_factor": simulated / result.wall_time if result.wall_time > 0 else None,
        "failure": failure,
        "warnings": [str(m) for m in result.messages if m.status == 1][:100],
    }


def _trip_json(result: RunResult) -> dict | None:
    trip = result.interlock
    return None if trip is None else {**dataclasses.asdict(trip), "message": trip.describe()}


def _write_json(path: Path, data) -> None:
    partial = path.with_suffix(path.suffix + ".part")
    partial.write_text(json.dumps(data, indent=2, allow_nan=True) + "\n", encoding="utf-8")
    partial.replace(path)


def _compare(args) -> int:
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    if not names:
        raise UsageError("--controllers: expected a comma-separated list such as "
                         + ",".join(PAPER_CONTROLLERS))
    if args.jobs < 1:
        raise UsageError(f"--jobs: expected a positive number of processes, got {args.jobs}")
    base = load_scenario(args.scenario, args.overrides)
    if not any(c.name == "controller" for c in base.components):
        raise ScenarioError([_problem(base, "components.controller", "compare swaps each "
                                      "controller into the component 'controller': expected "
                                      "one in the scenario")])
    if not base.metrics.enabled:
        raise ScenarioError([_problem(base, "metrics", "compare needs a [metrics] table "
                                      "(which signals to score)")])
    variants = {}
    for given in names:  # check every variant before the first run
        name = Path(given).stem if is_fmu_path(given) else given
        if name in variants:
            raise UsageError(f"--controllers: '{given}' appears twice")
        system, dropped = _variant_system(args.scenario, args.overrides, given)
        label = system.components[system.index("controller")].interface.model_name
        if dropped:
            print(f"ehst: note: {label} does not declare controller parameter(s) "
                  f"{', '.join(dropped)}: not applied", file=sys.stderr)
        variants[name] = (given, system, label)
    out = _out_dir(args)
    outcomes = _run_variants(args, variants, out)
    comparison, runs, labels, failed, tripped = {}, {}, {}, [], []
    for name, (status, message, metrics, result) in outcomes.items():
        label = variants[name][2]
        if status != "completed":  # failed, interlock, or a worker stopped by its own signal
            print_error(f"{label}: run failed {message}" if status == "failed"
                        else f"{label}: {message}")
            (tripped if status == "interlock" else failed).append(name)
            continue
        comparison[name], labels[name], runs[label] = metrics, label, result
    if comparison:
        _write_json(out / "comparison.json", comparison)
        print(markdown_tables({labels[k]: v for k, v in comparison.items()}))
        from .cosim.plots import save_run_plots

        spec = next(iter(variants.values()))[1].scenario.metrics
        for path in save_run_plots(out, runs, spec):
            print(path, file=sys.stderr)
        print(out / "comparison.json", file=sys.stderr)
    return 1 if failed else EXIT_INTERLOCK if tripped else 0


def _variant_system(scenario_path: Path, overrides, given: str):
    """The scenario with ``given`` swapped into 'controller', checked; and dropped params."""
    scenario = load_scenario(scenario_path, overrides, [("controller", given)])
    scenario, dropped = _keep_declared_parameters(scenario, "controller")
    system = resolve_system(scenario)
    plan_order(system)
    return system, dropped


def _run_variants(args, variants: dict, out: Path) -> dict:
    """name -> (status, message, metrics, RunResult); in --jobs processes if more than 1.

    status is "completed", "failed" or "interlock" (message: why). A signal stops every run at
    its next communication point (each keeps its files) and raises _Interrupted once all ended.
    """
    jobs = min(args.jobs, len(variants))
    if jobs == 1:
        outcomes = {}
        for name, (_given, system, label) in variants.items():
            try:
                result = _simulate(system, out / name, label=f"{args.scenario.name} [{label}]")
            except _InterlockTripped as trip:
                outcomes[name] = ("interlock", trip.message, None, None)
                continue
            outcomes[name] = _score(system, result, out / name) + (result,)
        return outcomes
    import multiprocessing
    from concurrent.futures import CancelledError, ProcessPoolExecutor
    from concurrent.futures.process import BrokenProcessPool

    from .cosim.master import RunResult
    from .cosim.recorder import read_results_csv
    from .cosim.stopping import SignalRelay, start_relayed_worker

    context = multiprocessing.get_context("spawn")
    relay = SignalRelay(context)
    outcomes = {}
    with relay, ProcessPoolExecutor(max_workers=jobs, mp_context=context,
                                    initializer=start_relayed_worker,
                                    initargs=(relay.shared,)) as pool:
        with relay.spawning():  # the workers start with SIGINT and SIGTERM ignored
            futures = {name: pool.submit(_variant_worker, str(args.scenario),
                                         list(args.overrides), given, str(out / name))
                       for name, (given, _system, _label) in variants.items()}
        for name, future in futures.items():
            try:
                status, message, metrics = future.result()
            except CancelledError:  # not started when a signal came
                status, message, metrics = "not started", "", None
            except BrokenProcessPool as error:
                status, message, metrics = "failed", f"(its worker process died: {error})", None
            if relay() is not None:  # no new run after a signal
                for waiting in futures.values():
                    waiting.cancel()
            result = None
            if status == "completed":
                columns, rows = read_results_csv(out / name / "results.csv")
                result = RunResult(columns, rows, 0, 0.0)
            outcomes[name] = (status, message, metrics, result)
            if relay() is None:
                print(f"ehst: {variants[name][2]}: "
                      f"{'done' if status == 'completed' else status}", file=sys.stderr)
    if relay() is not None:
        stopped = sum(o[0] == "interrupted" for o in outcomes.values())
        raise _Interrupted(relay(), f": {stopped} of {len(variants)} runs stopped early, each "
                           "keeping its results.csv, run.json and metrics.json (marked "
                           f"incomplete) in {out}/<controller>")
    return outcomes


def _variant_worker(scenario_path: str, overrides: list, given: str, out_dir: str):
    """One compare run in a worker process: (status, message, metrics or None), status
    "completed", "failed", "interlock" or "interrupted" (by a signal its parent relayed)."""
    from .cosim.stopping import relayed_signal

    system, _ = _variant_system(Path(scenario_path), overrides, given)
    try:
        result = _simulate(system, Path(out_dir), label=given, progress=False,
                           relayed=relayed_signal)
    except _InterlockTripped as trip:
        return "interlock", trip.message, None
    except _Interrupted as stopped:
        return "interrupted", f"stopped by {stopped.name}{stopped.detail}", None
    return _score(system, result, Path(out_dir))


def _score(system, result: RunResult, out: Path):
    """(status, failure text, metrics) of a run; metrics.json written for a completed run."""
    if not result.ok:
        return "failed", result.failure.describe(), None
    from .cosim.metrics import run_metrics

    metrics = run_metrics(result, system.scenario.metrics)
    _write_json(out / "metrics.json", metrics)
    return "completed", "", metrics


def _problem(scenario, key: str, message: str):
    from .cosim.errors import Problem

    return Problem(scenario.source, key, message)


def _keep_declared_parameters(scenario, name: str):
    """Drop the parameters of component ``name`` its (swapped-in) FMU does not declare."""
    from .cosim.interface import FmuInterface

    spec = scenario.component(name)
    try:
        interface = FmuInterface.read(builtin_or_file(spec))
    except ValueError:
        return scenario, []  # resolve_system reports it with the key
    declared = {p.name for p in interface.ports_of("parameter")}
    kept = {k: v for k, v in spec.parameters.items() if k in declared}
    dropped = sorted(set(spec.parameters) - set(kept))
    if not dropped:
        return scenario, []
    spec = dataclasses.replace(spec, parameters=MappingProxyType(kept))
    components = tuple(spec if c.name == name else c for c in scenario.components)
    return dataclasses.replace(scenario, components=components), dropped


class _Progress:
    """A one-line progress bar on stderr (only made when stderr is a terminal)."""

    def __init__(self, label: str, duration: float, width: int = 30):
        self.label, self.duration, self.width = label, duration, width
        self.started = _time.monotonic()
        self.last = 0.0

    def __call__(self, done: int, total: int) -> None:
        now = _time.monotonic()
        if now - self.last < 0.1 and done < total:
            return
        self.last = now
        fraction = done / total if total else 1.0
        bar = "#" * int(fraction * self.width)
        sys.stderr.write(f"\r{self.label} [{bar:<{self.width}}] {100 * fraction:5.1f} % "
                         f"t = {fraction * self.duration:.3f} s, {now - self.started:.1f} s")
        sys.stderr.flush()

    def close(self) -> None:
        sys.stderr.write("\n")
        sys.stderr.flush()


if __name__ == "__main__":  # pragma: no cover
    entry_point()
