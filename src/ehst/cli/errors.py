"""The exit codes of ``ehst`` and its usage error (kept out of the module ``python -m
ehst.cli`` runs as ``__main__``, so there is one copy of each class)."""

from __future__ import annotations

from ..errors import EhstError

EXIT_OK = 0
EXIT_FAILED = 1  # a run (or build, or validation) that failed
EXIT_USAGE = 2  # a usage or input error
EXIT_INTERLOCK = 3  # a run stopped by an interlock


class UsageError(ValueError, EhstError):
    """A command-line option that cannot be used (the message says what was expected)."""
