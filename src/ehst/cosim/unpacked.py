"""FMUs unpacked once: one folder per FMU content, kept between runs.

fmpy loads an FMU from its unpacked folder. Unpacking the five FMUs of the paper loop into a
fresh folder and removing it afterwards cost about 0.5 s of every run (measured with cProfile
on a 0.01-s run: the extraction 0.31 s, the removal 0.27 s). So :func:`unpacked_fmu` unpacks
an archive once, checked by :func:`ehst.archive.safe_extract`, into
``$EHST_UNPACKED_CACHE`` (default ``~/.cache/ehst/unpacked``) under the SHA-256 of its bytes,
and later runs of the same archive load that folder. An entry is complete before it is
visible: it is unpacked into a temporary sibling and renamed into place (a run that loses
that race to a concurrent one uses the winner's). Each use touches the entry; entries unused
for :data:`KEEP_DAYS` days are removed when a new one is made. Where the cache folder cannot be
written, the archive is unpacked into the caller's temporary folder instead, as before.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

from ..archive import safe_extract
from ..files import file_sha256

KEEP_DAYS = 7  # days an unused entry is kept


def cache_root() -> Path:
    """Folder of the unpacked FMUs: $EHST_UNPACKED_CACHE, else ~/.cache/ehst/unpacked."""
    root = os.environ.get("EHST_UNPACKED_CACHE")
    return Path(root) if root else Path.home() / ".cache" / "ehst" / "unpacked"


def unpacked_fmu(path, fallback) -> str:
    """The folder of the unpacked FMU ``path``: its cache entry, made now if missing, or,
    if the cache cannot be written, ``fallback`` (a folder of the caller's, unpacked into).
    Raises :class:`ehst.archive.ArchiveError` for an archive that is refused."""
    root = cache_root()
    entry = root / file_sha256(path)
    if entry.is_dir():
        _touch(entry)
        return str(entry)
    try:
        root.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".unpacking-", dir=root))
    except OSError:
        return str(safe_extract(path, fallback))
    try:
        safe_extract(path, staging)
        try:
            os.rename(staging, entry)
        except OSError:  # another run made the entry meanwhile: use that one
            if not entry.is_dir():
                raise
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    _remove_unused(root, keep=entry)
    return str(entry)


def _touch(entry: Path) -> None:
    try:
        os.utime(entry)
    except OSError:
        pass  # a read-only cache: the entry is still good


def _remove_unused(root: Path, keep: Path) -> None:
    """Remove the entries (and abandoned staging folders) unused for KEEP_DAYS days."""
    oldest = time.time() - KEEP_DAYS * 86400.0
    for entry in root.iterdir():
        try:
            if entry != keep and entry.is_dir() and entry.stat().st_mtime < oldest:
                shutil.rmtree(entry, ignore_errors=True)
        except OSError:
            continue
