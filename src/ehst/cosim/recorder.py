"""Recorded results: streamed to a row spool on disk and to CSV while the run goes.

Memory stays flat whatever the run's length: rows are gathered in a chunk buffer of
``chunk_rows`` rows, then appended to the column files of a spool folder
(:mod:`ehst.cosim.spool`: raw float64, read back lazily by
:class:`~ehst.cosim.result.RunResult`) and, if asked, to the CSV.

The CSV has a header ``time,<column>,...`` with columns ``component.variable`` (vector
elements as ``component.port[i]``), one row per recorded communication point, numbers with 15
significant digits. Rows are written in chunks and the file is flushed at least every
``flush_seconds`` of wall time and when the recorder closes, so a run that fails or is
interrupted keeps every row it recorded.
"""

from __future__ import annotations

import os
import time as _time
from pathlib import Path

import numpy as np

from .participants import Observer, Stateful
from .spool import SpoolWriter
from .stepping import run_calls

CSV_FORMAT = "%.15g"
CHUNK_ROWS = 4096  # rows buffered in memory (paper scenario: 43 columns -> 1.4 MB)


class Recorder(Observer, Stateful):
    """Rows of ``time`` + ``columns``, streamed to ``spool_dir`` and optionally a CSV.

    An observer (:mod:`ehst.cosim.participants`) once :meth:`bind` has given it the run's value
    buffer: it takes a row at every ``every``-th point (the last one too, where it is one of
    them). It is stateful: its checkpoint state is its position (:meth:`state`), which a
    resumed run's recorder gets as ``resume`` when it is made (it cuts the CSV and the spool
    back to it before anything is written).

    Parameters
    ----------
    columns : sequence of str
        Column names (without ``time``).
    spool_dir : Path
        Folder for the column files (see :mod:`ehst.cosim.spool`).
    csv_path : Path, optional
        File to stream to (created or overwritten when the recorder is made).
    flush_seconds : float
        Longest wall time (s) between two flushes of the CSV file.
    chunk_rows : int
        Rows kept in memory before they are written out.
    resume : (int, int), optional
        ``(rows, csv_bytes)`` of a checkpoint: continue the spool and the CSV cut back to
        that many rows and bytes instead of starting them anew.
    """

    def __init__(self, columns, spool_dir: Path, csv_path: Path | None = None,
                 flush_seconds: float = 1.0, chunk_rows: int = CHUNK_ROWS,
                 resume: tuple[int, int] | None = None):
        self.columns = tuple(columns)
        width = 1 + len(self.columns)
        self._buffer = np.zeros((chunk_rows, width))
        # one view per buffer row, made once: append builds no array objects
        self._row_views = [self._buffer[i] for i in range(chunk_rows)]
        self._value_views = [self._buffer[i, 1:] for i in range(chunk_rows)]
        self._chunk = chunk_rows
        self._fill = 0  # rows in the buffer
        self._pending = 0  # first buffer row not written out yet
        rows, csv_bytes = resume if resume is not None else (0, 0)
        self._base = rows  # rows before the buffer
        self._flush_seconds = flush_seconds
        self._last_flush = _time.monotonic()
        self._file = None
        self._csv_line = ",".join([CSV_FORMAT] * width) + "\n"  # np.savetxt's row format
        self.spool = SpoolWriter(spool_dir, width, chunk_rows, rows)
        if csv_path is not None:
            try:
                if resume is not None:
                    self._file = open(csv_path, "r+b")
                    self._file.truncate(csv_bytes)
                    self._file.seek(csv_bytes)
                else:
                    self._file = open(csv_path, "wb")
                    self._file.write((",".join(("time",) + self.columns) + "\n").encode())
                    self._file.flush()
            except BaseException:
                self.spool.close()
                raise

    def bind(self, values: np.ndarray, index: np.ndarray, extra: list, t0: float, h: float,
             every: int) -> None:
        """Record ``values[index]`` at ``t_k = t0 + k*h`` every ``every`` steps, after the
        plan's ``extra`` reads (recorded variables no connection reads;
        :func:`ehst.cosim.stepping.flat` calls)."""
        self._point = (values, index, extra, t0, h, every)

    def observe(self, k: int) -> None:
        """The row at ``t_k`` if one is due (never a reason to stop)."""
        values, index, extra, t0, h, every = self._point
        if k % every == 0:
            run_calls(extra)
            self.append(t0 + k * h, values, index)

    finish = observe  # the last point's row, if one is due there

    @property
    def count(self) -> int:
        """Rows recorded so far."""
        return self._base + self._fill

    def append(self, t: float, values: np.ndarray, index: np.ndarray) -> None:
        """Add the row ``t, values[index]`` (hot path: no array is allocated)."""
        fill = self._fill
        self._row_views[fill][0] = t
        # mode="clip": "raise" would buffer into a temporary (index is valid by construction)
        np.take(values, index, out=self._value_views[fill], mode="clip")
        fill += 1
        self._fill = fill
        if fill == self._chunk:
            self._write_out()
        elif self._file is not None and (fill & 63) == 0:
            now = _time.monotonic()
            if now - self._last_flush >= self._flush_seconds:
                self.flush()

    def _write_out(self) -> None:
        """Write the buffered rows not written yet; start a new chunk if this one is full."""
        if self._fill > self._pending:
            block = self._buffer[self._pending:self._fill]
            if self._file is not None:
                # the bytes np.savetxt(fmt=CSV_FORMAT, delimiter=",") writes, formatted in one
                # operation on Python floats instead of one per row on numpy scalars
                text = (self._csv_line * block.shape[0]) % tuple(block.ravel().tolist())
                self._file.write(text.encode())
            self.spool.write(block)
            self._pending = self._fill
        if self._fill == self._chunk:
            self._base += self._fill
            self._fill = self._pending = 0

    def flush(self) -> None:
        """Write the rows not written yet and flush the CSV file."""
        self._write_out()
        if self._file is not None:
            self._file.flush()
        self._last_flush = _time.monotonic()

    def position(self) -> tuple[int, int]:
        """``(rows, csv_bytes)`` after a :meth:`flush`: where a checkpoint cuts back to."""
        self.flush()
        return self.count, (self._file.tell() if self._file is not None else 0)

    key = "recorder"

    def state(self) -> dict[str, np.ndarray]:
        """``rows`` and ``csv_bytes`` (one integer each), made durable on disk first."""
        self.sync()
        rows, csv_bytes = self.position()
        return {"rows": np.array([rows]), "csv_bytes": np.array([csv_bytes])}

    def sync(self) -> None:
        """Flush, then make the CSV and the spool durable on disk (``fsync``)."""
        self.flush()
        if self._file is not None:
            os.fsync(self._file.fileno())
        self.spool.sync()

    def close(self) -> None:
        """Write out, flush and close the CSV and spool files (safe to call twice)."""
        try:
            if self._file is not None:
                try:
                    self.flush()
                finally:
                    self._file.close()
                    self._file = None
            else:
                self._write_out()
        finally:
            self.spool.close()


def read_results_csv(path) -> tuple[tuple[str, ...], np.ndarray]:
    """Read a ``results.csv``: (column names without time, array with time in column 0)."""
    path = Path(path)
    with open(path, encoding="utf-8") as handle:
        header = handle.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return tuple(header[1:]), data
