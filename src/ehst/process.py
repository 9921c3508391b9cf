"""Ending an ehst process, and its one-line error messages."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

#: key -> callable run by exit_without_teardown before os._exit (temporary folders of runs)
_EXIT_CLEANUPS: dict[str, Callable[[], object]] = {}


def add_exit_cleanup(key: str, cleanup: Callable[[], object]) -> None:
    """Have :func:`exit_without_teardown` call ``cleanup()`` (e.g. remove a temporary folder).

    ``os._exit`` skips ``atexit`` and ``weakref.finalize``; what must not outlive the process
    registers here. A cleanup that has already run should call :func:`discard_exit_cleanup`.
    """
    _EXIT_CLEANUPS[key] = cleanup


def discard_exit_cleanup(key: str) -> None:
    """Forget the cleanup registered under ``key`` (no error if there is none)."""
    _EXIT_CLEANUPS.pop(key, None)


def run_exit_cleanups() -> None:
    """Call every registered cleanup once (errors are ignored: the process is ending)."""
    for key, cleanup in list(_EXIT_CLEANUPS.items()):
        try:
            cleanup()
        except Exception:  # noqa: BLE001 - best effort at exit, nothing may stop the exit
            pass
        _EXIT_CLEANUPS.pop(key, None)


def exit_without_teardown(code: int) -> None:
    """Flush stdout and stderr, then end the process with ``code`` at once.

    Every ehst command has closed its files when it returns. pythonfmu 0.7's Linux library
    writes into freed heap memory at process exit, which sometimes aborts the exit with
    "corrupted double-linked list" (docs/reliability.md). FMUs built by ehst carry a repair,
    but a scenario may load FMUs built elsewhere with the library as pythonfmu writes it;
    skipping the native teardown keeps a finished command's real status either way. The
    cleanups registered with :func:`add_exit_cleanup` (the temporary row spools of runs) run
    first.
    """
    run_exit_cleanups()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except BrokenPipeError:  # a reader that stopped early (| head): nothing to tell it
            pass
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
