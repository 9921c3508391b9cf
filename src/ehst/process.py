"""Ending an ehst process."""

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
