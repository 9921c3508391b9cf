"""Writing ehst's output files: atomic JSON, reproducible zip archives; TOML reading and a
file's SHA-256.

Every writer goes through a ``<name>.part`` file renamed over the target, so a reader (or an
interrupted run) never sees half a file.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import zipfile
from collections.abc import Iterable
from pathlib import Path

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["ZIP_TIME", "file_sha256", "tomllib", "write_json", "write_reproducible_zip"]

#: the timestamp of every entry of a reproducible archive (the earliest a zip can hold)
ZIP_TIME = (1980, 1, 1, 0, 0, 0)


def write_json(path: Path, data) -> None:
    """Write ``data`` as indented JSON (NaN allowed) to ``path``, atomically."""
    path = Path(path)
    partial = path.with_suffix(path.suffix + ".part")
    partial.write_text(json.dumps(data, indent=2, allow_nan=True) + "\n", encoding="utf-8")
    partial.replace(path)


def write_reproducible_zip(path: Path, entries: Iterable[tuple[str, bytes, int]]) -> Path:
    """Write a zip of ``(name, data, compression)`` entries in the given order, each with
    :data:`ZIP_TIME` and mode 0644, so the same entries give the same bytes; atomically."""
    path = Path(path)
    partial = path.with_name(path.name + ".part")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data, compression in entries:
            info = zipfile.ZipInfo(name, date_time=ZIP_TIME)
            info.compress_type = compression
            info.external_attr = 0o644 << 16
            archive.writestr(info, data)
    os.replace(partial, path)
    return path


def file_sha256(path) -> str:
    """SHA-256 (hex) of the file's bytes, read a MiB at a time."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
