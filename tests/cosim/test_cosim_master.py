"""The master on small test FMUs, against closed-form answers.

The counter outputs exactly k at t_k, gains and delays are exact in floating point for these
integers, so most comparisons are exact (rtol 0); where a tolerance appears it says why.
"""

from __future__ import annotations

import dataclasses
import gc
import tempfile
import time

import numpy as np
import pytest
from fmpy.fmi2 import FMU2Slave
from numpy.testing import assert_allclose, assert_array_equal

from ehst.cosim.errors import AlgebraicLoopError, SimulationError
from ehst.cosim.master import plan_order, simulate
from ehst.cosim.recorder import read_results_csv
from ehst.cosim.stepping import StepFailed, run_calls
from ehst.cosim.system import resolve_system
from ehst.scenario.errors import ScenarioError
from ehst.scenario.loader import load_scenario

H = 0.001  # s
N = 10  # steps

def steps_ago(k: np.ndarray, n: int) -> np.ndarray:
    """The counter's value n steps before step k (it holds 0 before its first step)."""
    return np.maximum(k - n, 0).astype(float)


K = np.arange(N + 1)


@pytest.mark.parametrize("template,port,scale", [("chain", "y", [1.0]),
                                                 ("chain_vector6", "y6", [1, 2, 3, 4, 5, 6])],
                         ids=["scalar", "vector6"])
def test_gauss_seidel_feedthrough_adds_no_delay(run_scenario, template, port, scale):
    result = run_scenario(template)
    assert result.ok and result.steps == N
    assert_array_equal(result.time, K * H)
    scale = np.asarray(scale, dtype=float)
    # src -> x2 -> x3 with no delay; the unit delay then shows exactly one step
    assert_array_equal(result.vector(f"src.{port}"), np.outer(K, scale))
    assert_array_equal(result.vector(f"g1.{port}"), np.outer(2 * K, scale))
    assert_array_equal(result.vector(f"g2.{port}"), np.outer(6 * K, scale))
    assert_array_equal(result.vector(f"d.{port}"), np.outer(6 * steps_ago(K, 1), scale))


def test_jacobi_delays_every_feedthrough_link_by_one_step(run_scenario):
    result = run_scenario("chain", ["simulation.algorithm=jacobi"])
    assert result.ok
    assert_array_equal(result.time, K * H)
    assert_array_equal(result.column("src.y"), K)
    assert_array_equal(result.column("g1.y"), 2 * steps_ago(K, 1))
    assert_array_equal(result.column("g2.y"), 6 * steps_ago(K, 2))
    assert_array_equal(result.column("d.y"), 6 * steps_ago(K, 3))


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_chain_of_delays_and_integrator(run_scenario, algorithm):
    result = run_scenario("delays", [f"simulation.algorithm={algorithm}"])
    assert result.ok
    # each unit delay holds its input for exactly one step, under both algorithms
    assert_array_equal(result.column("d1.y"), steps_ago(K, 1))
    assert_array_equal(result.column("d2.y"), steps_ago(K, 2))
    # integral of the held counter: x(t_k) = h * sum_{j<k} j = h k (k - 1) / 2
    # rtol 1e-12: the FMU sums h * j step by step, rounding at each addition
    assert_allclose(result.column("i.x"), H * K * (K - 1) / 2, rtol=1e-12, atol=1e-15)


def test_feedback_through_a_delay_is_no_algebraic_loop(run_scenario):
    result = run_scenario("feedback")
    # d.y(t_k) = 2^k (d starts at 1, g doubles what d outputs at the same time point)
    assert_array_equal(result.column("d.y"), 2.0 ** K)
    assert_array_equal(result.column("g.y"), 2.0 ** (K + 1))


def test_algebraic_loop_is_refused_naming_the_cycle(scenario_file):
    system = resolve_system(load_scenario(scenario_file("gain_loop")))
    with pytest.raises(AlgebraicLoopError) as caught:
        plan_order(system)
    cycle = caught.value.cycle
    assert cycle[0] == cycle[-1] and len(cycle) == 5
    # the same cycle, whatever port it starts from
    ring = ["g1.u", "g1.y", "g2.u", "g2.y"]
    start = ring.index(cycle[0])
    assert list(cycle[:-1]) == ring[start:] + ring[:start]
    with pytest.raises(AlgebraicLoopError, match=r"g1\.y -> g2\.u -> g2\.y -> g1\.u"):
        simulate(system)


def test_jacobi_runs_a_feedthrough_loop_with_one_step_delay(run_scenario, scenario_file):
    # the two gains form a feedthrough loop (gauss-seidel refuses it) fed by the counter
    looped = resolve_system(load_scenario(scenario_file("element_loop", [
        "simulation.algorithm=gauss-seidel"])))
    with pytest.raises(AlgebraicLoopError):
        plan_order(looped)
    result = run_scenario("element_loop")
    assert result.ok and result.steps == N
    # each link around the loop delays by exactly one step: 2 src(k-1), src(k-2), 2 src(k-3)
    assert_array_equal(result.column("src.y"), K)
    assert_array_equal(result.column("g1.y6[1]"), 2 * steps_ago(K, 1))
    assert_array_equal(result.column("g2.y"), steps_ago(K, 2))
    assert_array_equal(result.column("g1.y6[2]"), 2 * steps_ago(K, 3))
    # the zero-input loop of two gains runs too, and stays exactly 0
    quiet = run_scenario("gain_loop", ["simulation.algorithm=jacobi"])
    assert quiet.ok
    assert_array_equal(quiet.column("g1.y"), np.zeros(N + 1))


def test_sparse_dependencies_make_no_false_loop(run_scenario):
    # g1.y -> g2.u and g2.y6 -> g1.u6: a loop at component level, but y depends only on u
    # and y6 only on u6, so there is no cycle of feedthrough scalars.
    result = run_scenario("sparse_loop")
    assert_array_equal(result.column("g1.y6[1]"), 4.0 * np.arange(3))  # 2 * 2 * k


def test_parameters_of_every_type_are_applied(run_scenario):
    parameters = ["src.scale=0.5", "src.offset_steps=2", "src.negate=true", 'src.label="x"']
    recorded = 'record.variables=["src.y", "src.scale"'
    with pytest.raises(ScenarioError, match="only Real"):  # Integer parameters: not recorded
        run_scenario("counter", parameters + [recorded + ', "src.offset_steps"]'])
    result = run_scenario("counter", parameters + [recorded + "]"])
    k = np.arange(4)
    assert_array_equal(result.column("src.y"), -0.5 * (k + 2))
    assert_array_equal(result.column("src.scale"), np.full(4, 0.5))


def test_time_grid_is_t0_plus_k_h_and_interval_subsamples(run_scenario):
    result = run_scenario("counter", ["simulation.start_time=1.1", "simulation.stop_time=1.13",
                                      "record.interval=0.003"])
    k = np.arange(0, 31, 3)
    # exactly t0 + k*h from the integer k (an accumulated t += h drifts by ulps here)
    assert_array_equal(result.time, 1.1 + k * 0.001)
    assert_array_equal(result.column("src.y"), k)


def test_an_interval_of_one_step_records_every_point(run_scenario):
    result = run_scenario("counter", ["record.interval=0.001"])
    assert_array_equal(result.time, np.arange(4) * 0.001)
    assert_array_equal(result.column("src.y"), np.arange(4))


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("steps,every", [(3, 1), (300, 3)])
def test_progress_is_reported_every_hundredth_of_the_run_and_at_its_end(run_scenario, algorithm,
                                                                        steps, every):
    # about every 1 %: every max(1, n // 100) steps from step 0, then (n, n)
    calls = []
    run_scenario("counter", [f"simulation.algorithm={algorithm}",
                             f"simulation.stop_time={steps * 0.001}"],
                 progress=lambda done, total: calls.append((done, total)))
    assert calls == [(k, steps) for k in range(0, steps, every)] + [(steps, steps)]


def test_the_wall_time_is_the_calls_own(run_scenario):
    started = time.perf_counter()
    result = run_scenario("counter")
    assert 0.0 < result.wall_time <= time.perf_counter() - started


def test_an_exception_out_of_a_run_leaves_no_folder_behind(run_scenario, tmp_path,
                                                           monkeypatch):
    # the progress callback raises at the first step: the extracted FMUs and the row spool
    # the run owns are removed before the exception leaves simulate (its frame, kept alive
    # by the traceback, still references the spool's owner)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()

    def progress(done, total):
        raise RuntimeError("stopped by the callback")

    left = message = None
    try:
        run_scenario("counter", progress=progress)
    except RuntimeError as error:  # looked at while the traceback lives
        left, message = list((tmp_path / "tmp").iterdir()), str(error)
    assert (left, message) == ([], "stopped by the callback")


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_discard_at_half_a_second_stops_cleanly_and_keeps_the_rows(
        run_scenario, tmp_path, monkeypatch, algorithm):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    csv = tmp_path / "results.csv"
    result = run_scenario("failing", [f"simulation.algorithm={algorithm}"], csv_path=csv)
    failure = result.failure
    assert failure is not None and not result.ok
    assert (failure.component, failure.model) == ("bad", "CosimFailer")
    assert (failure.function, failure.status) == ("fmi2DoStep", "fmi2Discard")
    assert failure.time == pytest.approx(0.5, abs=1e-12)  # t_50 = 50 * 0.01
    # the failing FMU's warnings come with its error
    assert failure.messages[-2:] == ("bad: relief pressure reached", "bad: step at t = 0.5 s "
                                     "failed: pressure relief valve opened (test failure at "
                                     "0.5 s)")
    assert "t = 0.5 s" in failure.describe() and "'bad'" in failure.describe()
    # rows t_0 .. t_50 are kept, in memory and in the CSV
    assert_allclose(result.time, np.arange(51) * 0.01, rtol=0, atol=1e-15)
    columns, data = read_results_csv(csv)
    assert columns == ("src.y", "bad.y")
    assert_allclose(data[:, 0], np.arange(51) * 0.01, rtol=0, atol=1e-15)
    assert_array_equal(data[:, 1], np.arange(51))
    with pytest.raises(SimulationError, match="fmi2Discard"):
        result.raise_for_failure()
    # extracted FMUs removed; the result's row spool stays until the result is closed
    assert [p.name.startswith("ehst_rows_") for p in (tmp_path / "tmp").iterdir()] == [True]
    result.close()
    assert list((tmp_path / "tmp").iterdir()) == []


def test_the_failed_fmu_is_freed_without_terminate_the_others_terminated(run_scenario,
                                                                        monkeypatch):
    # fmi2Terminate is not called on an FMU whose step failed (FMI 2.0: after fmi2Error only
    # fmi2Reset or fmi2FreeInstance; the master treats a discard the same), every other
    # initialized FMU gets it before it is freed
    terminated = []
    original = FMU2Slave.terminate

    def terminate(self):
        terminated.append(self.instanceName)
        return original(self)

    monkeypatch.setattr(FMU2Slave, "terminate", terminate)
    result = run_scenario("failing")
    assert result.failure is not None and result.failure.component == "bad"
    assert terminated == ["src"]


@pytest.mark.parametrize("status,stops", [(0, False), (1, False), (2, True), (3, True),
                                          (4, True)])
def test_an_fmi_call_stops_the_run_from_discard_on_not_at_a_warning(status, stops):
    # fmi2OK 0, fmi2Warning 1, fmi2Discard 2, fmi2Error 3, fmi2Fatal 4
    calls = [(lambda: 0, (), 0, "fmi2GetReal"), (lambda: status, (), 1, "fmi2SetReal")]
    if not stops:
        run_calls(calls)
        return
    with pytest.raises(StepFailed) as failed:
        run_calls(calls)
    assert (failed.value.instance, failed.value.function, failed.value.status) == (
        1, "fmi2SetReal", status)


def test_an_fmu_failure_during_a_hold_is_the_runs_end(run_scenario):
    # the pose interlock trips at t = 0.26 s and the hold begins; the failer's step at 0.3 s
    # is discarded inside the hold: the run ends there with that failure and no trip
    result = run_scenario("hold_failing")
    failure = result.failure
    assert (failure.component, failure.function, failure.status) == (
        "bad", "fmi2DoStep", "fmi2Discard")
    assert failure.time == pytest.approx(0.3, abs=1e-12)
    assert result.interlock is None and result.stopped_by is None and result.steps == 30


def test_log_messages_are_captured_per_component(run_scenario):
    result = run_scenario("failing")
    errors = [m for m in result.messages if m.status >= 2]
    assert errors and all(m.component == "bad" for m in errors)


def test_initialization_propagates_feedthrough_values(run_scenario):
    # the gain reads the counter's initial value (offset 5) before any step
    result = run_scenario("counter_gain", ["simulation.stop_time=0.001",
                                           "simulation.algorithm=jacobi", "src.offset_steps=5",
                                           'record.variables=["g.y", "g.u"]'])
    assert_array_equal(result.column("g.u"), [5.0, 6.0])
    assert_array_equal(result.column("g.y"), [10.0, 10.0])  # jacobi: one step behind at t_1


def _with_value(system, component: str, name: str, value):
    """``system`` with parameter ``name`` of ``component`` set to ``value`` after its
    resolution (as a host that checks no min/max would pass it)."""
    index = system.index(component)
    comp = system.components[index]
    parameters = tuple(dataclasses.replace(p, values=(value,)) if p.name == name else p
                       for p in comp.parameters)
    components = list(system.components)
    components[index] = dataclasses.replace(comp, parameters=parameters)
    return dataclasses.replace(system, components=tuple(components))


def test_refusal_at_initialization_is_reported_and_the_process_survives(scenario_file):
    # an EhstSlave refuses a bad parameter by logging at fmi2Error level while initializing
    # (never by raising: pythonfmu 0.7's fmi2Fatal path corrupts the heap); the master stops
    # the run at initialization with that message. The master itself refuses a value outside
    # the declared min/max at resolution (tests/cli/test_cli_parameter_ranges.py): here the
    # value is put in after it, as a host that does not check would pass it.
    with pytest.raises(ScenarioError, match=r"'margin' = -1.0 is out of range"):
        resolve_system(load_scenario(scenario_file("failing", ["bad.margin=-1.0"])))
    for _ in range(2):  # a second run in the same process, then a full garbage collection
        system = resolve_system(load_scenario(scenario_file("failing", ["bad.margin=1.0"])))
        result = simulate(_with_value(system, "bad", "margin", -1.0))
        failure = result.failure
        assert (failure.component, failure.status) == ("bad", "fmi2Error")
        assert failure.function == "fmi2ExitInitializationMode"
        assert failure.time == 0.0 and len(result.rows) == 0
        assert result.steps == 0 and result.steps_run == 0  # nothing stepped
        # the slave's own reason, not pythonfmu's generic wrapper, on one line
        assert "parameter 'margin' = -1.0 is out of range" in failure.describe()
        assert "\n" not in failure.describe()
        gc.collect()
