"""The paper's loop (scenarios/paper_random.toml) on the real built-in FMUs, briefly.

What is checked is the master's part, independently of the physics: the gauss-seidel order
through the two feedthrough blocks (mapping, controller) and that every transferred value is
the one computed at the same time point, via the DOF matrices of ehst.physics.kinematics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.cli import main
from ehst.cosim import plan_order, resolve_system, simulate
from ehst.physics.kinematics import PAPER_DECOMPOSITION, synthesis_matrix
from ehst.scenario import load_scenario

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"
RECORD = ["plant.x_act", "mapping.pose", "controller.pose", "controller.u_dof",
          "plant.i_valve", "reference.pose_ref"]


@pytest.fixture(scope="module")
def fmu_cache(tmp_path_factory):
    """Build the built-in FMUs into a fresh cache for this module (not the user's)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("EHST_FMU_CACHE", str(tmp_path_factory.mktemp("builtin_fmus")))
        yield


@pytest.fixture(scope="module")
def paper_system(fmu_cache):
    scenario = load_scenario(PAPER, [("simulation.stop_time", 0.05),
                                     ("record.variables", RECORD)])
    return resolve_system(scenario)


def test_paper_scenario_is_wired_as_designed(paper_system):
    names = {c.name: c.interface.model_name for c in paper_system.components}
    assert names == {"reference": "Reference", "controller": "Aismc", "mapping": "DofMapping",
                     "plant": "EhstPlant", "stabilizer": "PressureStabilizer"}
    sim = paper_system.scenario.simulation
    assert (sim.step_size, sim.algorithm) == (0.0005, "gauss-seidel")
    order = plan_order(paper_system)
    chain = ["get plant.x_act[1]", "set mapping.x_act[1]", "get mapping.pose[1]",
             "set controller.pose[1]", "get controller.u_dof[1]", "set mapping.u_dof[1]",
             "get mapping.u_act[1]", "set plant.i_valve[1]"]
    positions = [order.index(step) for step in chain]
    assert positions == sorted(positions)


def test_each_step_transfers_in_one_call_per_fmu_and_direction_where_possible(paper_system):
    runs = []
    for step in plan_order(paper_system):
        kind, name = step.split(" ")
        key = (kind, name.split(".")[0])
        if not runs or runs[-1] != key:
            runs.append(key)
    # the mapping is visited twice (synthesis, then decomposition of the controller's
    # output); every other FMU is read once and written once per step
    assert runs == [("get", "reference"), ("get", "plant"), ("set", "mapping"),
                    ("get", "mapping"), ("set", "controller"), ("get", "controller"),
                    ("set", "mapping"), ("get", "mapping"), ("set", "stabilizer"),
                    ("get", "stabilizer"), ("set", "plant")]


def test_feedthrough_values_are_transferred_at_the_same_time_point(paper_system):
    result = simulate(paper_system)
    assert result.ok, result.failure and result.failure.describe()
    assert len(result.rows) == 101
    x_act = result.vector("plant.x_act")
    # DofMapping synthesises the pose from the plant's strokes of the same row (Eq. 6);
    # tolerance: one matrix product in double precision on strokes of ~1e-3 m
    assert_allclose(result.vector("mapping.pose"), x_act @ synthesis_matrix(0.32).T,
                    rtol=1e-12, atol=1e-18)
    assert_allclose(result.vector("controller.pose"), result.vector("mapping.pose"), rtol=0,
                    atol=0)
    # the valves receive J u_dof of the same row: no delay through the mapping
    assert_allclose(result.vector("plant.i_valve"),
                    result.vector("controller.u_dof") @ PAPER_DECOMPOSITION.T,
                    rtol=1e-12, atol=1e-18)
    assert np.abs(result.vector("controller.u_dof")).max() > 0  # the loop is doing something


@pytest.mark.slow
def test_compare_two_controllers_on_the_paper_loop(fmu_cache, tmp_path, capsys):
    out = tmp_path / "cmp"
    code = main(["compare", str(PAPER), "--controllers", "smc,aismc", "--out", str(out),
                 "--set", "simulation.stop_time=0.02"])
    assert code == 0, capsys.readouterr().err
    printed = capsys.readouterr().out
    for row in ("| Reference |", "| Smc |", "| Aismc |"):
        assert row in printed
    assert (out / "smc" / "results.csv").exists() and (out / "comparison.json").exists()
