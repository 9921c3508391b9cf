"""``ehst run`` writes the loop delay the master used to run.json (computed or given)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ehst.cli import main

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"


@pytest.mark.parametrize(("extra", "steps", "source"), [
    ([], 3, "computed"), (["controller.loop_delay_steps=2"], 2, "scenario")])
def test_run_json_says_which_loop_delay_the_controller_compensated(tmp_path, extra, steps,
                                                                  source):
    out = tmp_path / "run"
    settings = ["simulation.stop_time=0.005", "simulation.algorithm=jacobi", *extra]
    assert main(["run", str(PAPER), "--out", str(out),
                 *[a for s in settings for a in ("--set", s)]]) == 0
    recorded = json.loads((out / "run.json").read_text())["loop_delay_steps"]
    assert recorded["controller"]["steps"] == steps
    assert recorded["controller"]["source"] == source
    assert recorded["controller"]["algorithm"] == "jacobi"
    assert recorded["controller"]["feedthrough_hops"] == ["mapping", "mapping", "controller"]
