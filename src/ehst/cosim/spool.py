"""Recorded rows on disk: one raw float64 file per column, read back one column at a time.

A run's rows (column 0 time in s, then one column per recorded scalar) are appended by the
:class:`~ehst.cosim.recorder.Recorder` in blocks to ``c0000.f64``, ``c0001.f64``, ... in a
spool folder (native-endian doubles, no header). A column of ``n`` rows is ``n * 8`` bytes of
its file, so reading one costs that column only, and the memory of a run no longer grows with
its length. A folder made by :class:`TemporaryFolder` is removed when its owner is closed or
garbage-collected, at interpreter exit, and by :func:`ehst.process.exit_without_teardown`.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import weakref
from pathlib import Path

import numpy as np

from .. import process

ITEM = 8  # bytes per recorded value (float64)


def column_file(folder: Path, j: int) -> Path:
    """The spool file of column ``j`` (0: time)."""
    return Path(folder) / f"c{j:04d}.f64"


class TemporaryFolder:
    """A folder removed with its owner: on :meth:`remove`, on garbage collection, at exit.

    Registered with :func:`ehst.process.add_exit_cleanup` so that ``os._exit`` through
    :func:`ehst.process.exit_without_teardown` removes it too.
    """

    def __init__(self, prefix: str = "ehst_rows_"):
        self.path = Path(tempfile.mkdtemp(prefix=prefix))
        key = str(self.path)
        self._finalizer = weakref.finalize(self, _remove_folder, key)
        process.add_exit_cleanup(key, self._finalizer)

    def remove(self) -> None:
        """Remove the folder now (safe to call twice)."""
        self._finalizer()


def _remove_folder(path: str) -> None:
    shutil.rmtree(path, ignore_errors=True)
    process.discard_exit_cleanup(path)


class SpoolWriter:
    """Appends blocks of rows to the column files of ``folder`` (``width`` columns).

    ``rows`` > 0 continues an earlier spool of that many rows (the files are cut there).
    """

    def __init__(self, folder: Path, width: int, chunk_rows: int, rows: int = 0):
        self.folder, self.width, self.rows = Path(folder), width, rows
        self.folder.mkdir(parents=True, exist_ok=True)
        self._scratch = np.empty((width, chunk_rows))  # a block, column-major
        self._files = []
        try:
            for j in range(width):
                path = column_file(self.folder, j)
                if rows:
                    handle = open(path, "r+b", buffering=0)
                    handle.truncate(rows * ITEM)
                    handle.seek(rows * ITEM)
                else:
                    handle = open(path, "wb", buffering=0)
                self._files.append(handle)
        except BaseException:
            self.close()
            raise

    def write(self, block: np.ndarray) -> None:
        """Append ``block`` (n <= chunk_rows rows of ``width`` values)."""
        n = block.shape[0]
        scratch = self._scratch[:, :n]
        np.copyto(scratch, block.T)
        for j, handle in enumerate(self._files):
            handle.write(self._scratch[j, :n].data)
        self.rows += n

    def sync(self) -> None:
        """Make the rows written so far durable (``fsync`` every column file)."""
        for handle in self._files:
            os.fsync(handle.fileno())

    def close(self) -> None:
        for handle in self._files:
            handle.close()
        self._files = []


class ColumnSpool:
    """Read access to ``rows`` spooled rows of ``width`` columns in ``folder``.

    ``owner`` (a :class:`TemporaryFolder` or None) is kept alive with the spool and removed
    by :meth:`close`.
    """

    def __init__(self, folder: Path, width: int, rows: int, owner: TemporaryFolder | None = None):
        self.folder, self.width, self.row_count = Path(folder), width, rows
        self._owner = owner

    def read(self, indices) -> np.ndarray:
        """Columns ``indices`` as a (rows, len(indices)) array (one column file each)."""
        indices = list(indices)
        out = np.empty((self.row_count, len(indices)))
        column = out[:, 0] if len(indices) == 1 else np.empty(self.row_count)
        for k, j in enumerate(indices):
            path = column_file(self.folder, j)
            with open(path, "rb") as handle:
                got = handle.readinto(memoryview(column).cast("B"))
            if got != self.row_count * ITEM:
                raise OSError(f"{path}: {got} bytes, expected {self.row_count * ITEM} "
                              "(the spool was cut)")
            if len(indices) > 1:
                out[:, k] = column
        return out

    def read_column(self, j: int) -> np.ndarray:
        """Column ``j`` as a contiguous (rows,) array."""
        return self.read([j])[:, 0]

    def close(self) -> None:
        if self._owner is not None:
            self._owner.remove()


class ArrayRows:
    """The same read access over rows already in memory (e.g. read back from a CSV)."""

    def __init__(self, rows: np.ndarray):
        self.data = np.asarray(rows, dtype=float)
        self.width, self.row_count = self.data.shape[1], self.data.shape[0]

    def read(self, indices) -> np.ndarray:
        return self.data[:, list(indices)]

    def read_column(self, j: int) -> np.ndarray:
        return self.data[:, j].copy()

    def close(self) -> None:
        pass
