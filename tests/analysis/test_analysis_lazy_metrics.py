"""``run_metrics`` reading two spooled columns at a time gives the in-memory path's numbers.

Oracle: ``_in_memory_metrics`` below is the metrics code as it was before the row spool
(commit aeca64f: every row in memory, the four (samples, 6) signals sliced out of it), kept
verbatim. On a short recorded paper run both must agree bit for bit (``==`` on the nested
dicts and on their JSON text): the column values are the same doubles, and every statistic
is computed per column by the same numpy/scipy calls. (The one change: which axes are
"active" now compares a per-column mean instead of ``mean(axis=0)``; both sum the same
squares in another order, so they could differ only for an axis whose reference RMS is
within rounding of the 1e-9 threshold. The paper scenario's idle axes have exactly zero.)
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ehst.analysis.metrics import AXES, frf_in_band, psd_deviation_db, run_metrics, segment_length
from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"
_QUIET = 1e-9


def _peak_and_rms(values):
    values = np.asarray(values, dtype=float)
    return {axis: {"max": float(np.max(np.abs(values[:, i]))),
                   "rms": float(np.sqrt(np.mean(values[:, i] ** 2)))}
            for i, axis in enumerate(AXES)}


def _tracking_metrics(time, reference_pose, pose, reference_acc, acc, band_hz, start_time):
    time = np.asarray(time, dtype=float)
    keep = time >= start_time - 1e-12
    ref_p, res_p = np.asarray(reference_pose)[keep], np.asarray(pose)[keep]
    ref_a, res_a = np.asarray(reference_acc)[keep], np.asarray(acc)[keep]
    fs = 1.0 / float(np.median(np.diff(time[keep])))
    excitation = np.sqrt(np.mean(ref_p ** 2, axis=0))
    active = excitation > _QUIET * max(float(excitation.max()), np.finfo(float).tiny)
    frf, psd = {}, {}
    for i, axis in enumerate(AXES):
        frf[axis] = frf_in_band(ref_p[:, i], res_p[:, i], fs, band_hz) if active[i] else None
        psd[axis] = psd_deviation_db(ref_a[:, i], res_a[:, i], fs, band_hz) if active[
            i] else None
    return {
        "reference_pose": _peak_and_rms(ref_p),
        "pose": _peak_and_rms(res_p),
        "pose_error": _peak_and_rms(ref_p - res_p),
        "reference_acc": _peak_and_rms(ref_a),
        "acc": _peak_and_rms(res_a),
        "acc_error": _peak_and_rms(ref_a - res_a),
        "frf": frf,
        "acc_psd_deviation_db": psd,
        "settings": {"band_hz": list(band_hz), "start_time": float(start_time),
                     "sample_rate_hz": fs, "nperseg": segment_length(int(keep.sum())),
                     "samples": int(keep.sum()), "active_axes": [a for a, on in
                                                                 zip(AXES, active, strict=True)
                                                                 if on]},
    }


def _in_memory_metrics(result, spec):
    """The pre-spool ``run_metrics``: every row in memory, vectors sliced from it."""
    rows, columns = result.rows, result.columns

    def vector(ref):
        index, k = [], 1
        while f"{ref}[{k}]" in columns:
            index.append(1 + columns.index(f"{ref}[{k}]"))
            k += 1
        return rows[:, index]

    ref_p, pose, ref_a, acc = (vector(str(v)) for v in spec.variables())
    return _tracking_metrics(rows[:, 0], ref_p, pose, ref_a, acc, spec.band_hz,
                             spec.start_time)


@pytest.fixture(scope="module")
def paper_run():
    system = resolve_system(load_scenario(PAPER, [("simulation.stop_time", 1.0)]))
    result = simulate(system)
    assert result.ok, result.failure and result.failure.describe()
    yield result, system.scenario.metrics
    result.close()


@pytest.mark.parametrize("start_time", [0.0, 0.2])
def test_spooled_metrics_are_bit_identical_to_the_in_memory_path(paper_run, start_time):
    result, spec = paper_run
    spec = dataclasses.replace(spec, start_time=start_time)
    lazy, memory = run_metrics(result, spec), _in_memory_metrics(result, spec)
    assert memory["settings"]["active_axes"] == ["X", "Y", "Z"]  # FRF and PSD are exercised
    assert memory["frf"]["X"]["bins"] > 0
    assert all(math.isfinite(memory[q][a]["rms"]) for q in ("pose", "acc") for a in AXES)
    assert lazy == memory
    assert json.dumps(lazy) == json.dumps(memory)  # same keys in the same order too
