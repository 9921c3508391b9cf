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
import signal
import threading

from ..errors import EhstError
from ..process import print_error, report_input_error
from ..runs.single import RunInterrupted
from . import compare, identify, interop, iterate, report, run, scenarios, sweep
from .errors import EXIT_FAILED, EXIT_INTERLOCK, EXIT_OK, EXIT_USAGE, UsageError
from .version import VersionAction

__all__ = ["EXIT_FAILED", "EXIT_INTERLOCK", "EXIT_OK", "EXIT_USAGE", "UsageError",
           "build_parser", "entry_point", "main"]


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, no usage dump
        raise UsageError(f"{message} (see 'ehst {self.prog.split(' ', 1)[-1]} --help')"
                         if " " in self.prog else f"{message} (see 'ehst --help')")


def build_parser() -> argparse.ArgumentParser:
    """The argparse parser of ``ehst`` (build, run, compare, export-ssp, info, validate, sweep,
    report);
    every subcommand sets ``args.handler(args) -> exit code``."""
    parser = _Parser(prog="ehst", description="FMI 2.0 co-simulation of a 6-DOF "
                     "electro-hydraulic shaking table")
    parser.add_argument("--version", action=VersionAction)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    interop.register_build(sub)
    run.register(sub)
    compare.register(sub)
    interop.register(sub)
    sweep.register(sub)
    iterate.register(sub)
    report.register(sub)
    scenarios.register(sub)
    identify.register(sub)
    return parser


def entry_point() -> None:
    """The ``ehst`` console script: :func:`main`, then exit without native teardown."""
    from ..process import exit_without_teardown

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


def _raise_terminated(number, frame):
    raise RunInterrupted(signal.Signals(number).name)


def _main(argv) -> int:
    try:
        args = build_parser().parse_args(argv)
        return args.handler(args)
    except SystemExit as done:  # --help
        return int(done.code or 0)
    except KeyboardInterrupt:
        print_error("interrupted; results.csv keeps the rows recorded so far")
        return 130
    except RunInterrupted as stopped:
        print_error(f"stopped by {stopped.name}{stopped.detail}")
        return stopped.exit_code
    except BrokenPipeError:  # stdout's reader stopped early (ehst scenarios | head): quietly
        return 128 + signal.SIGPIPE
    except (EhstError, OSError) as error:  # every ehst error: its lines, exit code 2
        return report_input_error(error)
