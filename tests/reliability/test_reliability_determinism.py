"""Determinism: one scenario and one seed give a bit-identical ``results.csv``.

Checked in one process (two runs of :func:`ehst.cosim.simulate`) and across two separate
``ehst run`` processes, on the paper scenario (6 FMUs, AISMC, random reference) with a short
stop time. The comparison is byte for byte: no tolerance, because nothing in the loop may
depend on wall time, hash order, memory addresses or uninitialised memory. A different seed
must change the file, so the comparison can fail.
"""

from __future__ import annotations

import pytest
from reliability_kit import PAPER_SCENARIO, run_ehst

from ehst.cosim import resolve_system, simulate
from ehst.scenario import load_scenario

STOP = "simulation.stop_time=0.05"  # 100 steps of 0.5 ms: every FMU steps, the loop closes


def _simulate_to_csv(scenario, path, seed: int) -> bytes:
    system = resolve_system(load_scenario(scenario, [STOP, f"reference.seed={seed}"]))
    result = simulate(system, csv_path=path)
    result.raise_for_failure()
    return path.read_bytes()


def test_two_runs_in_one_process_are_bit_identical(tmp_path):
    first = _simulate_to_csv(PAPER_SCENARIO, tmp_path / "a.csv", seed=3)
    second = _simulate_to_csv(PAPER_SCENARIO, tmp_path / "b.csv", seed=3)
    other_seed = _simulate_to_csv(PAPER_SCENARIO, tmp_path / "c.csv", seed=4)
    assert first.count(b"\n") == 1 + 101  # header + rows at t = 0, 0.5 ms, ..., 50 ms
    assert first == second
    assert first != other_seed  # the seed reaches the reference: the check has teeth


@pytest.mark.subprocess
@pytest.mark.slow
def test_two_cli_processes_give_bit_identical_results(tmp_path):
    seed = 11
    outputs = []
    # Different string-hash seeds: set or dict order must not reach the numbers.
    for name, hash_seed in (("first", "1"), ("second", "2")):
        out = tmp_path / name
        done = run_ehst("run", str(PAPER_SCENARIO), "--out", str(out), "--set", STOP,
                        "--set", f"reference.seed={seed}", hash_seed=hash_seed)
        assert done.returncode == 0, done.stderr
        outputs.append((out / "results.csv").read_bytes())
        outputs.append((out / "metrics.json").read_bytes())
    csv_a, metrics_a, csv_b, metrics_b = outputs
    assert csv_a.count(b"\n") == 1 + 101
    assert csv_a == csv_b
    assert metrics_a == metrics_b  # derived from the rows: identical too
    # The CLI writes the same file as the library in this process.
    assert csv_a == _simulate_to_csv(PAPER_SCENARIO, tmp_path / "library.csv", seed=seed)
