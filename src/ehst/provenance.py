"""What a run was made with, recorded in its ``run.json`` (``"provenance"``): the ehst
version and git commit where known (a clone's, or the one a wheel was built from), each FMU's
SHA-256, the versions of Python and of the libraries a run goes through, the command line, the
start time and the scenario's text.
"""

from __future__ import annotations

import platform
import subprocess
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path

from .files import file_sha256
from .shipped import built_from_commit

__all__ = ["LIBRARIES", "SCENARIO_TEXT_LIMIT", "ehst_release", "run_provenance", "started_now"]

#: the distributions whose versions are recorded
LIBRARIES = ("numpy", "scipy", "fmpy", "pythonfmu", "matplotlib")
#: a scenario file larger than this (bytes) is recorded by its SHA-256 only
SCENARIO_TEXT_LIMIT = 256 * 1024


def started_now() -> str:
    """The current time as ISO 8601 UTC to the second (``2026-12-21T18:07:00+00:00``)."""
    return datetime.now(timezone.utc).replace(microsecond=0).isoformat()


def ehst_release() -> dict:
    """``{"ehst_version": ..., "ehst_commit": ...}`` of the running ehst: the commit of the git
    checkout it runs from, else the one an installed package was built from, else None."""
    from . import __version__

    commit = _git_commit(Path(__file__).resolve().parent) or built_from_commit()
    return {"ehst_version": __version__, "ehst_commit": commit}


def run_provenance(scenario_source: str, fmu_paths: dict[str, str], started_at: str) -> dict:
    """The ``provenance`` entry of run.json.

    Parameters
    ----------
    scenario_source : str
        The scenario file as given (TOML, SSP or SSD).
    fmu_paths : dict
        Component name -> path of its FMU.
    started_at : str
        ISO 8601 start time of the run (:func:`started_now`).
    """
    return {
        **ehst_release(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "libraries": {name: _version(name) for name in LIBRARIES},
        "command_line": list(sys.argv),
        "started_at": started_at,
        "fmu_sha256": {name: _sha256_or_none(path) for name, path in fmu_paths.items()},
        "scenario": _scenario_record(Path(scenario_source)),
    }


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def _git_commit(folder: Path) -> str | None:
    """HEAD of the git checkout ehst is imported from (``+dirty`` with local changes), or
    None where ehst is installed from a wheel (also into a venv inside some other checkout:
    its files are not tracked there) or git is missing."""
    if not any((parent / ".git").exists() for parent in (folder, *folder.parents)):
        return None
    try:
        subprocess.run(["git", "-C", str(folder), "ls-files", "--error-unmatch", "--",
                        Path(__file__).name], capture_output=True, timeout=10, check=True)
        head = subprocess.run(["git", "-C", str(folder), "rev-parse", "HEAD"],
                              capture_output=True, text=True, timeout=10, check=True)
        status = subprocess.run(["git", "-C", str(folder), "status", "--porcelain",
                                 "--untracked-files=no", "--", "."],
                                capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if status.stdout.strip() else "")


def _sha256_or_none(path: str) -> str | None:
    try:
        return file_sha256(path)
    except OSError:
        return None


def _scenario_record(path: Path) -> dict:
    """The scenario file's path, SHA-256 and, for a text file under the limit, its text."""
    record = {"path": str(path), "sha256": _sha256_or_none(path), "text": None}
    try:
        if path.suffix.lower() in (".toml", ".ssd") and path.stat().st_size <= \
                SCENARIO_TEXT_LIMIT:
            record["text"] = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        pass
    return record
