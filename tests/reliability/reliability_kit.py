"""Helpers of the reliability tests: the paper scenario and ``ehst`` in a child process."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PAPER_SCENARIO = REPO / "scenarios" / "paper_random.toml"


def ehst_command(*args: str) -> list[str]:
    """The argv of ``ehst ARGS`` run by this interpreter (no dependence on PATH)."""
    return [sys.executable, "-m", "ehst.cli", *args]


def child_env(hash_seed: str | None = None) -> dict[str, str]:
    """The environment of a child ``ehst``; ``hash_seed`` sets PYTHONHASHSEED."""
    env = dict(os.environ)
    if hash_seed is not None:
        env["PYTHONHASHSEED"] = hash_seed
    return env


def run_ehst(*args: str, hash_seed: str | None = None,
             timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run ``ehst ARGS`` to its end in a child process from the repository root."""
    return subprocess.run(ehst_command(*args), capture_output=True, text=True, cwd=REPO,
                          timeout=timeout, env=child_env(hash_seed))


def import_fmu_harness():
    """``tests/fmus/fmu_harness.FmuHarness``: one FMU driven through fmpy, ports by name."""
    folder = str(REPO / "tests" / "fmus")
    if folder not in sys.path:
        sys.path.insert(0, folder)
    from fmu_harness import FmuHarness

    return FmuHarness
