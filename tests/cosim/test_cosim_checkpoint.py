"""Checkpoint and resume in the master (library level), under both algorithms.

A run of delays and an integrator (states inside the FMUs) recording every 2nd step is
stopped at step 17 with a checkpoint every 10 steps: its last checkpoint is at step 10. A
fresh ``simulate(..., resume=checkpoint)`` on the same CSV and spool must give exactly the
rows and CSV bytes of a run that was never stopped (``assert_array_equal``: the same
arithmetic on restored states gives the same doubles), and step only the 40 steps left
(``steps_run``: a run that ignored the checkpoint and started again at t_0 would write the
same rows but step 50).

A restart cannot pass for a resume in the second test either: the checkpoint's FMU states
are replaced by those of a run whose gain is 1.0 instead of 0.5 (the gain's parameter is part
of its serialised state), so the resumed rows must show g.y = d1.y from the checkpoint's step
on, and g.y = 0.5 d1.y before it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_array_equal

from ehst.cosim import resolve_system, simulate
from ehst.cosim.checkpoint import Checkpointing, fingerprint, latest_checkpoint
from ehst.scenario import load_scenario


class StopAt:
    """A stop request at step ``k`` (asked once per communication point)."""

    def __init__(self, k: int):
        self.k, self.asked = k, 0

    def __call__(self):
        self.asked += 1
        return "test" if self.asked > self.k else None


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_resume_from_a_checkpoint_gives_the_uninterrupted_rows(scenario_file, tmp_path,
                                                               algorithm):
    path = scenario_file("delay_gain_integrator", [f"simulation.algorithm={algorithm}"])
    system = resolve_system(load_scenario(path))
    with simulate(system, csv_path=tmp_path / "full.csv") as full:
        assert full.complete
        expected = full.rows
    assert expected.shape == (26, 4) and np.all(expected[-1, 1:] != 0)

    folder = tmp_path / "checkpoints"
    policy = Checkpointing(folder, 10, fingerprint(system))
    csv = tmp_path / "results.csv"
    stopped = simulate(system, csv_path=csv, stop=StopAt(17), spool_dir=folder / "rows",
                       checkpoint_policy=policy)
    assert stopped.stopped_by == "test" and stopped.steps == 17
    checkpoint = latest_checkpoint(folder)
    assert checkpoint.step == 10 and len(list(folder.glob("checkpoint-*.npz"))) == 1
    # rows before t_10: t_0..t_8 under both algorithms (the row of t_10 is taken after the
    # checkpoint; jacobi's checkpoint comes after the transfer of t_10, before its observers)
    assert checkpoint.rows == 5

    resumed = simulate(system, csv_path=csv, spool_dir=folder / "rows", checkpoint_policy=policy,
                       resume=checkpoint)
    assert resumed.complete and resumed.steps == 50 and resumed.steps_run == 40
    assert full.steps_run == 50
    assert_array_equal(resumed.rows, expected)
    assert csv.read_bytes() == (tmp_path / "full.csv").read_bytes()
    assert latest_checkpoint(folder).step == 40


def test_a_resumed_run_keeps_the_interlock_hold_counter(scenario_file, tmp_path):
    # i.x grows: beyond max from t = 6 ms on, trip once held 10 ms; the checkpoint at step 10
    # falls inside the hold. A resume that restarted the counter there would trip 4 ms late.
    overrides = ["interlocks.limit=[{variable = 'i.x', max = 1e-6, hold_time = 0.01}]"]
    system = resolve_system(load_scenario(scenario_file("delay_gain_integrator", overrides)))
    with simulate(system) as full:
        assert full.interlock is not None
        expected_time, expected_held = full.interlock.time, full.interlock.held
        beyond = full.time[full.column("i.x") > 1e-6]
    assert beyond[0] < 0.010 < expected_time  # the checkpoint is inside the hold
    folder = tmp_path / "checkpoints"
    policy = Checkpointing(folder, 10, fingerprint(system))
    stopped = simulate(system, stop=StopAt(12), spool_dir=folder / "rows",
                       checkpoint_policy=policy)
    assert stopped.stopped_by == "test" and stopped.interlock is None
    checkpoint = latest_checkpoint(folder)
    assert checkpoint.step == 10 and checkpoint.parts["interlocks"]["counts"].max() > 0
    resumed = simulate(system, spool_dir=folder / "rows", resume=checkpoint)
    assert resumed.interlock is not None
    assert resumed.interlock.time == pytest.approx(expected_time, abs=1e-12)
    assert resumed.interlock.held == pytest.approx(expected_held, abs=1e-12)


def test_a_resume_goes_on_from_the_checkpointed_states(scenario_file, tmp_path):
    algorithm = "gauss-seidel"  # restore() is the same for both (the test above runs both)
    def runs(gain, name):
        """(system, checkpoint at step 10 of a run stopped at 17, rows of an uninterrupted run)"""
        path = scenario_file("delay_gain_integrator", [f"simulation.algorithm={algorithm}",
                                                       f"g.k={gain}"],
                             name=f"{name}.toml")
        system = resolve_system(load_scenario(path))
        with simulate(system) as full:
            rows = full.rows
        folder = tmp_path / name
        policy = Checkpointing(folder, 10, fingerprint(system))
        simulate(system, csv_path=tmp_path / f"{name}.csv", stop=StopAt(17),
                 spool_dir=folder / "rows", checkpoint_policy=policy).close()
        return system, latest_checkpoint(folder), rows

    system, checkpoint, half = runs(0.5, "half")
    _, other, whole = runs(1.0, "whole")
    assert checkpoint.step == other.step == 10 and checkpoint.states != other.states
    resumed = simulate(system, csv_path=tmp_path / "half.csv", spool_dir=tmp_path / "half" / "rows",
                       resume=dataclasses.replace(checkpoint, states=other.states))
    assert resumed.complete and resumed.steps_run == 40
    rows = resumed.rows
    k = np.rint(rows[:, 0] / 0.001).astype(int)
    before, after = k < 10, k > 10
    assert before.sum() == 5 and after.sum() == 20
    assert_array_equal(rows[before], half[before])  # cut back to the checkpoint's row
    assert_array_equal(rows[after], whole[after])  # then the checkpointed states ran on
    g = 1 + resumed.columns.index("g.y")
    assert np.all(whole[after, g] != half[after, g])  # which a restart at t_0 cannot give


def test_a_checkpoint_of_another_system_is_refused(scenario_file):
    from ehst.cosim.checkpoint import Checkpoint
    from ehst.cosim.plan import Plan

    system = resolve_system(load_scenario(scenario_file("delay_gain_integrator")))
    shape = Plan(system).values.shape
    at_start = {"recorder": {"rows": np.array([0]), "csv_bytes": np.array([0])}}
    fits = Checkpoint(0, np.zeros(shape), (b"",) * len(system.components), {}, at_start)
    for wrong in (dataclasses.replace(fits, states=fits.states[1:]),  # a component fewer
                  dataclasses.replace(fits, values=np.zeros(shape[0] + 1))):  # other buffer
        with pytest.raises(ValueError, match="the checkpoint does not fit this system"):
            simulate(system, resume=wrong)
