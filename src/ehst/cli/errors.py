"""The exit codes of ``ehst``, the one table from a run's outcome to its exit code, and the
usage error (kept out of the module ``python -m ehst.cli`` runs as ``__main__``, so there is
one copy of each class)."""

from __future__ import annotations

from ..cosim.result import Outcome
from ..errors import EhstError
from ..runs.single import signal_exit_code

EXIT_OK = 0
EXIT_FAILED = 1  # a run (or build, or validation) that failed
EXIT_USAGE = 2  # a usage or input error
EXIT_INTERLOCK = 3  # a run stopped by an interlock

#: a run's outcome -> the exit code of the command that ran it (an interrupted run: 128 + the
#: signal's number, :func:`exit_code`)
OUTCOME_EXIT = {Outcome.COMPLETED: EXIT_OK, Outcome.FAILED: EXIT_FAILED,
                Outcome.INTERLOCK: EXIT_INTERLOCK}


def exit_code(result) -> int:
    """The exit code of a command whose run ended with ``result`` (a RunResult)."""
    if result.outcome is Outcome.INTERRUPTED:
        return signal_exit_code(result.stopped_by)
    return OUTCOME_EXIT[result.outcome]


class UsageError(ValueError, EhstError):
    """A command-line option that cannot be used (the message says what was expected)."""
