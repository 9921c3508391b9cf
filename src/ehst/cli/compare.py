"""``ehst compare SCENARIO --controllers a,b,...``: one run per controller (the runs are made by
:mod:`ehst.runs.compare`), the paper's tables on stdout, ``comparison.json`` and the figures."""

from __future__ import annotations

import sys
from contextlib import nullcontext
from pathlib import Path

from ..analysis.paper_tables import markdown_tables
from ..cosim.result import Outcome
from ..files import write_json
from ..folder_lock import folder_lock
from ..process import print_error
from ..runs.compare import (
    Controller,
    WorkerPool,
    check_comparable,
    controller_system,
    run_controllers,
)
from ..runs.loading import load_any
from ..scenario.paths import is_fmu_path
from .errors import EXIT_FAILED, EXIT_INTERLOCK, EXIT_OK, UsageError
from .progress import run_progress
from .report import add_report_option, report_after_run
from .run import add_scenario_options, check_record, out_dir, print_notes

PAPER_CONTROLLERS = ("smc", "asmc", "ismc", "aismc")


def register(subparsers) -> None:
    """Add ``compare`` to an argparse subparsers object."""
    compare = subparsers.add_parser("compare", help="run a scenario once per controller")
    add_scenario_options(compare)
    compare.add_argument("--jobs", type=int, default=1, help="runs in parallel processes "
                         "(default 1; FMU calls hold the GIL, so threads would not help)")
    compare.add_argument("--controllers", required=True,
                         help="comma-separated built-in controllers (e.g. smc,asmc,ismc,aismc)"
                              " or .fmu paths, swapped into the 'controller' component")
    add_report_option(compare)
    compare.set_defaults(handler=compare_command)


def compare_command(args) -> int:
    """The exit code: 1 if a run failed, 3 if none failed and one tripped an interlock."""
    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    if not names:
        raise UsageError("--controllers: expected a comma-separated list such as "
                         + ",".join(PAPER_CONTROLLERS))
    if args.jobs < 1:
        raise UsageError(f"--jobs: expected a positive number of processes, got {args.jobs}")
    check_comparable(load_any(args.scenario, args.overrides))
    jobs = min(args.jobs, len(names))
    with WorkerPool(jobs) if jobs > 1 else nullcontext() as pool:  # they start meanwhile
        return _check_and_compare(args, names, pool)


def _check_and_compare(args, names: list[str], pool) -> int:
    """Check every controller, then run and compare them (in ``pool`` if not None)."""
    controllers: dict[str, Controller] = {}
    for given in names:  # check every controller before the first run
        name = Path(given).stem if is_fmu_path(given) else given
        if name in controllers:
            raise UsageError(f"--controllers: '{given}' appears twice")
        prepared = controller_system(args.scenario, args.overrides, given)
        system = prepared.system
        label = system.components[system.index("controller")].interface.model_name
        print_notes(prepared, label)
        controllers[name] = Controller(given, system, label)
    # the record against the table and its interlocks, as ehst run checks it
    check_record(next(iter(controllers.values())).system.scenario)
    out = out_dir(args)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):  # one writer per folder: the runs, comparison.json, the figures
        return _compare_into(args, controllers, out, pool)


def _compare_into(args, controllers: dict[str, Controller], out: Path, pool) -> int:
    """Run every controller into ``out`` and write the comparison; the exit code."""
    runs = run_controllers(args.scenario, args.overrides, controllers, out, args.jobs,
                           progress_for=run_progress, pool=pool)
    comparison, results, labels, failed, tripped = {}, {}, {}, [], []
    for name, run in runs.items():
        label = controllers[name].label
        if not run.completed:  # failed, interlock, or a worker stopped by a signal
            print_error(f"{label}: {run.message}")
            (tripped if run.outcome is Outcome.INTERLOCK else failed).append(name)
            continue
        comparison[name], labels[name], results[label] = run.metrics, label, run.result
    if comparison:
        write_json(out / "comparison.json", comparison)
        print(markdown_tables({labels[k]: v for k, v in comparison.items()}))
        from ..analysis.plots import save_run_plots, save_spectrum_plots

        spec = next(iter(controllers.values())).system.scenario.metrics
        alignments = {labels[k]: v["settings"].get("alignment") for k, v in comparison.items()}
        paths = save_run_plots(out, results, spec, jobs=args.jobs, alignments=alignments)
        if spec.response_spectrum:
            paths += save_spectrum_plots(
                out, {labels[k]: v.get("response_spectrum") for k, v in comparison.items()},
                spec.response_spectrum_band, spec.response_spectrum_damping)
        for path in paths:
            print(path, file=sys.stderr)
        print(out / "comparison.json", file=sys.stderr)
        if args.report:
            report_after_run(out)
    return EXIT_FAILED if failed else EXIT_INTERLOCK if tripped else EXIT_OK
