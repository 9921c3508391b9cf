"""Unpacking an SSP archive for a run: checked (:mod:`ehst.archive`), once per content, into
the FMU cache folder (or a given folder)."""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
import zipfile
from pathlib import Path

from ..archive import ArchiveError, check_archive, safe_extract
from ..scenario.errors import Problem, ScenarioError

SSD_NAME = "SystemStructure.ssd"


def unpack_ssp(path: Path, source: str, extract_dir) -> Path:
    """Unpack the archive (once per content) and return its SystemStructure.ssd."""
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ScenarioError([Problem(source, "(file)", f"cannot read the archive: "
                                     f"{error.strerror or error}")]) from None
    if extract_dir is None:
        from ..fmi.build import cache_dir

        extract_dir = cache_dir() / "ssp" / hashlib.sha256(data).hexdigest()[:16]
    target = Path(extract_dir)
    if (target / SSD_NAME).is_file():
        return target / SSD_NAME
    if not zipfile.is_zipfile(path):
        raise ScenarioError([Problem(source, "(file)", "not an SSP archive (not a zip "
                                     "file)")])
    try:
        names = [info.filename for info in check_archive(path)]
        if SSD_NAME not in names:
            raise ScenarioError([Problem(source, SSD_NAME, "missing: an SSP archive "
                                         f"holds its system in {SSD_NAME} at its root")])
        target.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".ssp_", dir=target.parent))
        try:
            safe_extract(path, staging)
        except ArchiveError:
            shutil.rmtree(staging, ignore_errors=True)
            raise
    except ArchiveError as error:
        raise ScenarioError([Problem(source, "(file)", error.detail)]) from None
    try:
        os.replace(staging, target)
    except OSError:  # another process unpacked the same archive meanwhile
        shutil.rmtree(staging, ignore_errors=True)
    return target / SSD_NAME
