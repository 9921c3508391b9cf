"""``ehst sweep``: a parameter grid or Monte Carlo study of a scenario on Dask
(:mod:`ehst.sweep`). Exit codes: 0 every run completed; 1 some run failed (its row holds the
error); 2 a usage or input error (reported before any run starts); 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import EhstError
from ..folder_lock import folder_lock
from ..process import print_error, report_input_error
from ..scenario.shipped import scenario_file
from ..sweep import sweep
from .errors import EXIT_FAILED, EXIT_OK
from .progress import ProgressBar, SweepProgress


def register(subparsers) -> argparse.ArgumentParser:
    """Add the ``sweep`` subcommand to an argparse ``subparsers`` object; return its parser."""
    parser = subparsers.add_parser(
        "sweep", help="run a scenario over a parameter grid or Monte Carlo samples (Dask)",
        description="Each run is a co-simulation in a Dask worker process. Writes "
                    "DIR/sweep.csv, DIR/sweep.json and DIR/runs/<key>/; re-running with the "
                    "same --out skips completed runs.")
    parser.add_argument("scenario", type=scenario_file, help="scenario TOML file, or a shipped "
                        "scenario's name")
    parser.add_argument("--param", action="append", default=[], metavar="NAME.PARAM=V1,V2,...",
                        help="values of a parameter; the full grid of all --param is run")
    parser.add_argument("--swap", action="append", default=[], metavar="COMPONENT=FMU1,FMU2",
                        help="FMU alternatives of a component (a grid dimension)")
    parser.add_argument("--vary", action="append", default=[], metavar="NAME.PARAM=DIST",
                        help="Monte Carlo: uniform(a,b), normal(mu,sigma), loguniform(a,b), "
                             "choice(v1,v2,...)")
    parser.add_argument("--samples", type=int, default=None, help="Monte Carlo sample count")
    parser.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")
    parser.add_argument("--set", action="append", default=[], dest="overrides",
                        metavar="NAME.KEY=VALUE", help="override a value for every run")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=2,
                       help="processes of the embedded Dask LocalCluster (default 2; 0 runs "
                            "in this process, one run after the other)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="an existing Dask scheduler, e.g. tcp://head:8786")
    parser.add_argument("--connect-timeout", type=float, default=10.0, metavar="SECONDS",
                        help="how long to wait for --scheduler (default 10 s)")
    parser.add_argument("--no-results", action="store_true",
                        help="do not keep each run's results.csv (metrics only)")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    parser.set_defaults(handler=handle)
    return parser


def handle(args) -> int:
    """Run ``ehst sweep`` with parsed ``args``; return the exit code."""
    bar = SweepProgress(ProgressBar(sys.stderr))
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        with folder_lock(args.out):  # one writer per folder
            table = _sweep(args, bar)
    except KeyboardInterrupt:
        print_error(f"interrupted; {args.out / 'runs'} keeps the completed runs (re-run to resume)")
        return 130
    except (EhstError, OSError) as error:
        return report_input_error(error)
    finally:
        bar.close()
    for row in table.failed:
        print_error(f"run {row['run']} failed: {row['error']}")
    print(args.out / "sweep.csv")
    print(args.out / "sweep.json")
    return EXIT_FAILED if table.failed else EXIT_OK


def _sweep(args, bar):
    return sweep(args.scenario, args.out, params=args.param, vary=args.vary,
                 samples=args.samples, seed=args.seed, swaps=args.swap,
                 overrides=args.overrides, workers=args.workers, scheduler=args.scheduler,
                 connect_timeout=args.connect_timeout, keep_results=not args.no_results,
                 progress=bar, warn=lambda note: print(f"ehst: warning: {note}",
                                                       file=sys.stderr))
