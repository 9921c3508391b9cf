"""Ending an ehst process, and its one-line error messages."""

from __future__ import annotations

import os
import sys


def exit_without_teardown(code: int) -> None:
    """Flush stdout and stderr, then end the process with ``code`` at once.

    Every ehst command has closed its files when it returns. After PythonFMU libraries were
    loaded and freed, pythonfmu 0.7's native teardown at interpreter exit sometimes aborts
    with "corrupted double-linked list" (measured: about 1 exit in 10 under load, and
    reproducibly after fmpy's simulate_fmu followed by a build), turning a finished command's
    status into 134. Skipping that teardown keeps the real status.
    """
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(int(code))


def print_error(line: str) -> None:
    """One ``ehst: error: ...`` line on stderr."""
    print(f"ehst: error: {line}", file=sys.stderr)


def report_input_error(error: Exception) -> int:
    """Print a user-input error (one line per problem, no traceback); return exit code 2."""
    if isinstance(error, OSError):
        print_error(f"{error.filename or ''}: {error.strerror or error}".lstrip(": "))
    else:
        for line in str(error).splitlines() or [type(error).__name__]:
            print_error(line)
    return 2
