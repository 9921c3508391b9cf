"""A stop request ends a run cleanly under both algorithms; SignalStop turns signals into one.

Library level (no child process): ``simulate(..., stop=...)`` with a stop callable that
answers after a fixed number of communication points, and :class:`SignalStop` receiving a
signal this process sends itself.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
from reliability_kit import PAPER_SCENARIO

from ehst.cosim import resolve_system, simulate
from ehst.cosim.recorder import read_results_csv
from ehst.cosim.stopping import SignalStop
from ehst.scenario import load_scenario

H = 0.0005  # s, the scenario's step_size
ASKED = 20  # the stop request comes at the 20th question, i.e. after 20 steps


class StopAfter:
    """A stop callable: None for the first ``n`` questions, then ``'test stop'``."""

    def __init__(self, n: int):
        self.n, self.asked = n, 0

    def __call__(self) -> str | None:
        self.asked += 1
        return "test stop" if self.asked > self.n else None


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_stop_request_ends_the_run_after_its_last_row(tmp_path, algorithm):
    system = resolve_system(load_scenario(PAPER_SCENARIO, [
        "simulation.stop_time=0.05", f'simulation.algorithm="{algorithm}"']))
    csv = tmp_path / "results.csv"
    result = simulate(system, csv_path=csv, stop=StopAfter(ASKED))
    assert result.ok and not result.complete and result.stopped_by == "test stop"
    assert result.steps == ASKED  # asked before each step: ASKED steps done
    # rows at t_0 .. t_ASKED, t_k = k h computed from the step count
    np.testing.assert_array_equal(result.time, np.arange(ASKED + 1) * H)
    columns, rows = read_results_csv(csv)
    assert columns == result.columns
    # The CSV keeps 15 significant digits: relative 1e-14 covers its rounding (~5e-16).
    np.testing.assert_allclose(rows, result.rows, rtol=1e-14, atol=0.0)


def test_a_run_without_stop_request_is_complete():
    system = resolve_system(load_scenario(PAPER_SCENARIO, ["simulation.stop_time=0.005"]))
    result = simulate(system, stop=StopAfter(10 ** 6))
    assert result.complete and result.stopped_by is None and result.steps == 10


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_signal_stop_records_the_signal_and_restores_the_handler(number):
    before = signal.getsignal(number)
    with SignalStop() as stop:
        assert stop() is None
        os.kill(os.getpid(), number)  # handled at once, in this (main) thread: no exception
        assert stop() == signal.Signals(number).name
    assert signal.getsignal(number) is before
