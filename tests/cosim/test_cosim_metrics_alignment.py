"""The metrics' alignment comes from the wiring: under jacobi the DofMapping's pose is one
step older than the plant (one direct-feedthrough hop), the Reference's outputs are of its
own state; under gauss-seidel nothing is aligned."""

from __future__ import annotations

from pathlib import Path

import pytest

from ehst.cosim import resolve_system
from ehst.runs.scoring import metrics_alignment
from ehst.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"


@pytest.mark.parametrize(("overrides", "expected"), [
    ((), None),
    (("simulation.algorithm=jacobi",),
     {"pose_steps": 1, "acc_steps": 1, "pose_rows": 1, "acc_rows": 1, "source": "wiring"}),
    # rows every 2 steps: a lag of 1 step is no whole row: nothing aligned
    (("simulation.algorithm=jacobi", "record.interval=0.001"), None),
], ids=["gauss-seidel", "jacobi", "jacobi-coarse-rows"])
def test_paper_loop_alignment(overrides, expected):
    system = resolve_system(load_scenario(PAPER, overrides))
    assert metrics_alignment(system) == expected
