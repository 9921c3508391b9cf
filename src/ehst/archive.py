"""Zip archives from untrusted sources (FMUs, SSP files): member checks, bounded extraction.

:func:`check_archive` refuses, before anything is written, an archive with a member whose
name leaves the target folder (``../x``, ``/x``, ``C:x``, backslashes, NUL), a symbolic link,
an encrypted or duplicated member, more members than ``EHST_MAX_ARCHIVE_MEMBERS`` or more
uncompressed bytes in total than ``EHST_MAX_ARCHIVE_BYTES`` (a zip bomb). :func:`safe_extract`
then writes member by member, counting the bytes actually decompressed, so a member that
inflates past its declared size is stopped too. A corrupt or truncated archive is one
:class:`ArchiveError` line naming the file.
"""

from __future__ import annotations

import stat
import zipfile
import zlib
from pathlib import Path, PurePosixPath

from . import limits
from .errors import EhstError

MAX_NAME_CHARS = 1024  # a member name longer than this is refused
_CHUNK = 1 << 20  # bytes copied at a time
_CORRUPT = (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, zlib.error, OSError,
            NotImplementedError, RuntimeError, ValueError)


class ArchiveError(ValueError, EhstError):
    """An archive that is refused (unsafe, too large, corrupt): ``str()`` is one line
    ``'<path>': <detail>``; ``path`` and ``detail`` are also kept apart."""

    def __init__(self, path, detail: str, message: str | None = None):
        self.path, self.detail = Path(path), detail
        super().__init__(message or f"'{path}': {detail}")


def check_archive(path) -> list[zipfile.ZipInfo]:
    """The members of the zip archive ``path`` after every safety check (see module doc).

    Raises
    ------
    ArchiveError
        For an unreadable, corrupt, unsafe or oversized archive.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            infos = archive.infolist()
    except _CORRUPT as error:
        raise ArchiveError(path, _corrupt(error)) from None
    count = limits.ARCHIVE_MEMBERS.exceeded(len(infos), "it has")
    if count:
        raise ArchiveError(path, count)
    seen: set[str] = set()
    for info in infos:
        problem = _unsafe(info)
        if problem is None and info.filename in seen:
            problem = "a second member of the same name"
        if problem:
            raise ArchiveError(path, f"member {_shown(info.filename)}: {problem}: refused")
        seen.add(info.filename)
    total = sum(info.file_size for info in infos)
    size = limits.ARCHIVE_BYTES.exceeded(total, "its members hold")
    if size:
        raise ArchiveError(path, size)
    return infos


def safe_extract(path, target) -> Path:
    """Check ``path`` (:func:`check_archive`) and extract it into the folder ``target``
    (created if needed); return ``target``. Nothing is extracted from a refused archive."""
    path, target = Path(path), Path(target)
    infos = check_archive(path)
    budget = sum(info.file_size for info in infos)
    root = target.resolve()
    root.mkdir(parents=True, exist_ok=True)
    try:
        with zipfile.ZipFile(path) as archive:
            for info in infos:
                dest = root.joinpath(*PurePosixPath(info.filename).parts)
                if root not in dest.resolve().parents:  # unreachable after _unsafe; kept
                    raise ArchiveError(path, f"member {_shown(info.filename)}: outside "
                                       "the target folder: refused")
                if info.is_dir():
                    dest.mkdir(parents=True, exist_ok=True)
                    continue
                dest.parent.mkdir(parents=True, exist_ok=True)
                budget = _copy(archive, info, dest, budget, path)
    except _CORRUPT as error:
        if isinstance(error, ArchiveError):
            raise
        raise ArchiveError(path, _corrupt(error)) from None
    return target


def read_member(path, name: str, limit: limits.Limit = limits.XML_BYTES) -> bytes:
    """The bytes of member ``name`` of the checked archive ``path`` (at most ``limit``)."""
    path = Path(path)
    infos = {info.filename: info for info in check_archive(path)}
    info = infos.get(name)
    if info is None:
        raise ArchiveError(path, f"no member {name!r}")
    too_big = limit.exceeded(info.file_size, f"member {name} holds")
    if too_big:
        raise ArchiveError(path, too_big)
    try:
        with zipfile.ZipFile(path) as archive, archive.open(info) as handle:
            data = handle.read(info.file_size + 1)
    except _CORRUPT as error:
        raise ArchiveError(path, _corrupt(error)) from None
    if len(data) > info.file_size:
        raise ArchiveError(path, f"member {name} inflates past its declared size")
    return data


def check_fmu(path) -> list[zipfile.ZipInfo]:
    """:func:`check_archive`, and a ``modelDescription.xml`` within the XML size limit."""
    infos = check_archive(path)
    md = next((info for info in infos if info.filename == "modelDescription.xml"), None)
    if md is None:
        detail = "no modelDescription.xml in the archive"
        raise ArchiveError(path, detail, f"'{path}' is not an FMU: {detail}")
    too_big = limits.XML_BYTES.exceeded(md.file_size, "its modelDescription.xml holds")
    if too_big:
        raise ArchiveError(path, too_big)
    return infos


def _unsafe(info: zipfile.ZipInfo) -> str | None:
    """Why member ``info`` is unsafe to extract, or None."""
    name = info.filename
    if not name or len(name) > MAX_NAME_CHARS:
        return f"expected a name of 1 to {MAX_NAME_CHARS} characters"
    if "\x00" in name or "\\" in name or ":" in name:
        return "a NUL, backslash or colon in the name"
    if name.startswith("/"):
        return "an absolute name"
    if ".." in PurePosixPath(name).parts:
        return "a name that leaves the archive's folder ('..')"
    if stat.S_ISLNK(info.external_attr >> 16):
        return "a symbolic link"
    if info.flag_bits & 0x1:
        return "an encrypted member"
    return None


def _copy(archive: zipfile.ZipFile, info: zipfile.ZipInfo, dest: Path, budget: int,
          path: Path) -> int:
    """Write member ``info`` to ``dest``, at most ``budget`` bytes; return what is left."""
    with archive.open(info) as source, open(dest, "wb") as out:
        while chunk := source.read(min(_CHUNK, budget + 1)):
            budget -= len(chunk)
            if budget < 0:
                raise ArchiveError(path, f"member {_shown(info.filename)} inflates past "
                                   "the archive's declared size: refused")
            out.write(chunk)
    return budget


def _corrupt(error: BaseException) -> str:
    if isinstance(error, OSError) and not isinstance(error, zipfile.BadZipFile) \
            and error.strerror:
        return f"cannot read the archive: {error.strerror}"
    first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    return f"not a readable zip archive (corrupt or truncated): {_shown(first)}"


def _shown(text: str, limit: int = 120) -> str:
    text = repr(text)
    return text if len(text) <= limit else text[:limit - 3] + "..."
