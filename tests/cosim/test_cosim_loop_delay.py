"""The master's loop-delay computation (ehst.cosim.loop_delay) for each algorithm and wiring.

Closed forms, from the model descriptions (scenarios/paper_random.toml and the fault
scenarios' wiring): under gauss-seidel the loop adds nothing; under jacobi each
direct-feedthrough hop round the controller's loop adds one step: mapping (u_dof -> u_act),
the plant (none: its outputs depend on its inputs only through its state), the Sensor
(strokes -> measurements), the mapping again (strokes -> pose) and the controller itself.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ehst.cosim import resolve_system
from ehst.cosim.loop_delay import loop_delay
from ehst.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "scenarios" / "paper_random.toml"
SENSOR = ROOT / "scenarios" / "faults" / "sensor_noise.toml"


def delay_of(path, algorithm, overrides=(), swaps=(), controller="controller"):
    system = resolve_system(load_scenario(path, [("simulation.algorithm", algorithm),
                                                 *overrides], swaps))
    return loop_delay(system, system.index(controller))


@pytest.mark.parametrize(("path", "algorithm", "steps"), [
    (PAPER, "gauss-seidel", 0), (PAPER, "jacobi", 3),
    (SENSOR, "gauss-seidel", 0), (SENSOR, "jacobi", 4)])
def test_delay_per_algorithm_and_wiring(path, algorithm, steps):
    assert delay_of(path, algorithm).steps == steps


def test_the_paper_loop_under_jacobi_names_its_hops():
    delay = delay_of(PAPER, "jacobi")
    assert delay.path == ("controller", "mapping", "plant", "mapping", "controller")
    assert delay.feedthrough == ("mapping", "mapping", "controller")
    assert (delay.latency, delay.given, delay.algorithm) == (0, False, "jacobi")


def test_the_sensor_is_on_the_loop_and_the_truth_mapping_is_not():
    delay = delay_of(SENSOR, "jacobi")
    # the truth mapping reads the plant's own strokes for the metrics only
    assert "truth" in [c.name for c in resolve_system(load_scenario(SENSOR)).components]
    assert delay.path == ("controller", "mapping", "plant", "sensor", "mapping", "controller")
    assert delay.feedthrough == ("mapping", "sensor", "mapping", "controller")


def test_the_computation_reads_structure_not_names(tmp_path):
    """The paper loop with every component renamed, and another controller swapped in."""
    text = PAPER.read_text(encoding="utf-8")
    for old, new in (("controller", "ctl"), ("mapping", "kin"), ("plant", "rig"),
                     ("reference", "src"), ("stabilizer", "stab")):
        text = text.replace(f"components.{old}]", f"components.{new}]")
        text = text.replace(f'"{old}.', f'"{new}.')
    renamed = tmp_path / "renamed.toml"
    renamed.write_text(text, encoding="utf-8")
    delay = delay_of(renamed, "jacobi", controller="ctl", swaps=[("ctl", "Smc")])
    assert delay.steps == 3
    assert delay.path == ("ctl", "kin", "rig", "kin", "ctl")


def test_a_controller_off_the_loop_sees_only_its_latency(tmp_path):
    """Its command drives nothing: no path back to its inputs, no jacobi steps."""
    text = PAPER.read_text(encoding="utf-8").replace(
        'from = "controller.u_dof"\nto = "mapping.u_dof"\n', 'from = "reference.acc_ref"\n'
        'to = "mapping.u_dof"\ncheck_units = false\n')
    open_loop = tmp_path / "open.toml"
    open_loop.write_text(text, encoding="utf-8")
    delay = delay_of(open_loop, "jacobi")
    assert (delay.steps, delay.path) == (0, ())


@pytest.mark.parametrize(("algorithm", "latency", "steps"), [
    ("gauss-seidel", 1, 1), ("gauss-seidel", 2, 2), ("jacobi", 1, 3), ("jacobi", 2, 4)])
def test_a_controller_with_latency_has_no_feedthrough_hop(algorithm, latency, steps):
    """L >= 1: the controller's outputs are held, it no longer adds jacobi's step; the
    mapping's two hops remain."""
    delay = delay_of(PAPER, algorithm, [("controller.latency_steps", latency)])
    assert (delay.steps, delay.latency) == (steps, latency)
    if algorithm == "jacobi":
        assert delay.feedthrough == ("mapping", "mapping")


def test_the_sensor_loop_with_latency_under_jacobi():
    delay = delay_of(SENSOR, "jacobi", [("controller.latency_steps", 1)])
    assert delay.steps == 1 + 3  # mapping, sensor, mapping


def test_the_master_sets_the_delay_only_where_the_scenario_leaves_it_unset():
    system = resolve_system(load_scenario(PAPER, [("simulation.algorithm", "jacobi")]))
    controller = system.components[system.index("controller")]
    assert [p.values for p in controller.parameters if p.name == "loop_delay_steps"] == [(3,)]
    (delay,) = system.loop_delays
    assert not delay.given and delay.as_dict()["source"] == "computed"
    given = resolve_system(load_scenario(PAPER, [("simulation.algorithm", "jacobi"),
                                                 ("controller.loop_delay_steps", 1)]))
    controller = given.components[given.index("controller")]
    assert [p.values for p in controller.parameters if p.name == "loop_delay_steps"] == [(1,)]
    (delay,) = given.loop_delays
    assert delay.given and delay.steps == 1 and delay.as_dict()["source"] == "scenario"


@pytest.mark.parametrize(("path", "algorithm", "latency", "age"), [
    (PAPER, "gauss-seidel", 0, 0), (PAPER, "jacobi", 0, 1), (PAPER, "jacobi", 1, 1),
    (SENSOR, "gauss-seidel", 0, 0), (SENSOR, "jacobi", 0, 2)])
def test_the_measurement_is_older_than_the_reference_by_its_own_hops(path, algorithm,
                                                                      latency, age):
    """Under jacobi the measurement passes the mapping (and the Sensor) after the plant; the
    reference comes straight from the Reference: the difference is its age."""
    delay = delay_of(path, algorithm, [("controller.latency_steps", latency)])
    assert delay.measurement == age
    system = resolve_system(load_scenario(path, [("simulation.algorithm", algorithm)]))
    controller = system.components[system.index("controller")]
    assert [p.values for p in controller.parameters
            if p.name == "measurement_delay_steps"] == [(age,)]
