"""The ``ehst`` command run by the tests: in this process, or as a child process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import NamedTuple

REPO = Path(__file__).resolve().parents[1]


class CliRun(NamedTuple):
    """What one ``ehst`` command did: its exit code and printed text."""

    code: int
    out: str
    err: str

    @property
    def lines(self) -> list[str]:
        """stderr, line by line."""
        return self.err.splitlines()


def ehst_command(*args: str) -> list[str]:
    """The argv of ``ehst ARGS`` run by this interpreter (no dependence on PATH)."""
    return [sys.executable, "-m", "ehst.cli", *args]


def child_env(hash_seed: str | None = None) -> dict[str, str]:
    """The environment of a child ``ehst``; ``hash_seed`` sets PYTHONHASHSEED."""
    env = dict(os.environ)
    if hash_seed is not None:
        env["PYTHONHASHSEED"] = hash_seed
    return env


def run_ehst(*args: str, hash_seed: str | None = None, cwd=REPO,
             timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run ``ehst ARGS`` to its end in a child process (from the repository root unless
    ``cwd`` is given)."""
    return subprocess.run(ehst_command(*args), capture_output=True, text=True, cwd=cwd,
                          timeout=timeout, env=child_env(hash_seed))
