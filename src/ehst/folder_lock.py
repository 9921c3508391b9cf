"""One writer per output folder: an exclusive OS lock on the folder itself.

``with folder_lock(out):`` takes ``flock(LOCK_EX | LOCK_NB)`` on an open descriptor of the
folder (no lock file: a refused process writes nothing, and no stale file is ever left). The
kernel drops the lock when its holder ends, however it ends (SIGKILL too), so a lock never
outlives its process. A second ``ehst`` process that wants the folder gets
:class:`FolderBusy`, one line naming the folder and the pid that holds it (read from
``/proc/locks`` on Linux).
"""

from __future__ import annotations

import fcntl
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import EhstError

__all__ = ["FolderBusy", "folder_lock", "holder_pid"]


class FolderBusy(EhstError):
    """Another process holds the folder's lock (reported as one line, exit code 2)."""


@contextmanager
def folder_lock(folder: Path) -> Iterator[None]:
    """Hold the exclusive lock of the existing folder ``folder`` while the block runs."""
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = holder_pid(folder)
            who = f"process {pid}" if pid is not None else "another process"
            raise FolderBusy(f"{folder}: {who} is writing this folder (an ehst run, resume, "
                             "compare or sweep): wait for it to end, or choose another "
                             "folder") from None
        yield
    finally:
        os.close(fd)  # closing the only descriptor releases the lock


def holder_pid(folder: Path) -> int | None:
    """The pid holding a ``flock`` on ``folder`` according to /proc/locks, or None."""
    st = os.stat(folder)
    inode = f"{os.major(st.st_dev):02x}:{os.minor(st.st_dev):02x}:{st.st_ino}"
    try:
        lines = Path("/proc/locks").read_text().splitlines()
    except OSError:
        return None
    for line in lines:
        fields = line.split()
        if len(fields) >= 6 and fields[1] == "FLOCK" and "->" not in fields \
                and fields[5] == inode:
            return int(fields[4])
    return None
