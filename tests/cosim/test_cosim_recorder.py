"""The bounded-memory recorder: chunk buffer, column spool, CSV, and where the spool goes.

The recorder keeps ``chunk_rows`` rows in memory and appends them to one raw float64 file
per column (``ehst.cosim.spool``) and to the CSV. Checked: what is read back is exactly what
was appended (bit for bit: raw doubles), the CSV is byte for byte what one ``np.savetxt`` of
all rows gives (the format before the spool), ``append`` allocates no array, and a result's
temporary spool is removed on close, on garbage collection and on ``exit_without_teardown``.
"""

from __future__ import annotations

import gc
import io
import subprocess
import sys
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from ehst.cosim.master import RunResult
from ehst.cosim.recorder import CSV_FORMAT, Recorder
from ehst.cosim.spool import ColumnSpool, TemporaryFolder

COLUMNS = ("a.y", "b.y[1]", "b.y[2]")
PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"


def _rows(n: int) -> np.ndarray:
    rng = np.random.default_rng(3)
    rows = rng.standard_normal((n, 1 + len(COLUMNS)))
    rows[:, 0] = np.arange(n) * 0.0005
    return rows


def _record(tmp_path, rows, chunk_rows, flush_every=None):
    spool = tmp_path / "spool"
    recorder = Recorder(COLUMNS, spool, tmp_path / "results.csv", chunk_rows=chunk_rows)
    index = np.arange(len(COLUMNS))
    for k, row in enumerate(rows):
        recorder.append(row[0], row[1:], index)
        if flush_every and k % flush_every == 0:
            recorder.flush()  # a wall-time flush in the middle of a chunk
    recorder.close()
    return ColumnSpool(spool, 1 + len(COLUMNS), recorder.count)


@pytest.mark.parametrize("chunk_rows, flush_every", [(7, None), (7, 5), (4096, 13)])
def test_spool_and_csv_hold_exactly_the_appended_rows(tmp_path, chunk_rows, flush_every):
    rows = _rows(100)  # 100 = 14 chunks of 7 + 2: full chunks and a partial last one
    spool = _record(tmp_path, rows, chunk_rows, flush_every)
    result = RunResult(COLUMNS, spool, steps=99, wall_time=0.0)
    assert result.row_count == 100
    assert_array_equal(result.rows, rows)  # raw doubles: no tolerance
    assert_array_equal(result.time, rows[:, 0])
    assert_array_equal(result.column("b.y[2]"), rows[:, 3])
    assert_array_equal(result.vector("b.y"), rows[:, 2:4])
    expected = io.BytesIO()
    expected.write(("time," + ",".join(COLUMNS) + "\n").encode())
    np.savetxt(expected, rows, fmt=CSV_FORMAT, delimiter=",")
    assert (tmp_path / "results.csv").read_bytes() == expected.getvalue()


def test_unknown_column_is_a_key_error(tmp_path):
    result = RunResult(COLUMNS, _record(tmp_path, _rows(3), 8), steps=2, wall_time=0.0)
    with pytest.raises(KeyError, match="'c.y' was not recorded"):
        result.column("c.y")
    with pytest.raises(KeyError, match="'c.y' was not recorded"):
        result.vector("c.y")


def test_append_allocates_no_array(tmp_path):
    # Rows of 8000 columns (64 kB) make any per-row temporary stand out of the interpreter's
    # own small allocations (about 10 kB of peak here, independent of the row width).
    width, chunk = 8000, 64
    recorder = Recorder([f"c{j}" for j in range(width)], tmp_path / "spool",
                        tmp_path / "results.csv", chunk_rows=chunk)
    values, index = np.arange(width + 10.0), np.arange(width)[::-1].copy()
    recorder.append(0.0, values, index)  # warm-up
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for k in range(1, chunk - 1):  # inside one chunk: no write-out
            recorder.append(k * 0.0005, values, index)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
        recorder.close()
    # half a row: np.take's buffering in its default mode="raise" (a 64-kB copy per call,
    # measured 26 kB of peak at 2000 columns vs 10.5 kB with mode="clip") would exceed it
    assert peak - before < width * 8 // 2
    spool = ColumnSpool(tmp_path / "spool", 1 + width, recorder.count)
    assert_array_equal(spool.read_column(1), np.full(chunk - 1, values[index[0]]))


def test_a_result_removes_its_temporary_spool_on_close_and_on_garbage_collection(tmp_path):
    owner = TemporaryFolder()
    folder = _record_into(owner.path, _rows(10))
    with RunResult(COLUMNS, ColumnSpool(folder, 4, 10, owner), 9, 0.0) as result:
        assert result.row_count == 10 and folder.is_dir()
    assert not folder.exists()

    owner = TemporaryFolder()
    folder = _record_into(owner.path, _rows(10))
    result = RunResult(COLUMNS, ColumnSpool(folder, 4, 10, owner), 9, 0.0)
    assert folder.is_dir()
    del owner, result
    gc.collect()
    assert not folder.exists()


def _record_into(folder, rows):
    recorder = Recorder(COLUMNS, folder, chunk_rows=4)
    for row in rows:
        recorder.append(row[0], row[1:], np.arange(len(COLUMNS)))
    recorder.close()
    return folder


CHILD = """
import sys
from pathlib import Path
from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario
from ehst.process import exit_without_teardown
system = resolve_system(load_scenario(sys.argv[1], [("simulation.stop_time", 0.002)]))
result = simulate(system)
folder = result._store.folder
assert folder.is_dir() and result.row_count == 5, (folder, result.row_count)
print(folder, flush=True)
exit_without_teardown(0)  # os._exit: no atexit, no finalizers; the spool must still go
"""


@pytest.mark.subprocess
def test_exit_without_teardown_removes_the_spool_of_a_live_result(tmp_path):
    done = subprocess.run([sys.executable, "-c", CHILD, str(PAPER)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    folder = done.stdout.strip().splitlines()[-1]
    assert "ehst_rows_" in folder
    assert not Path(folder).exists()
