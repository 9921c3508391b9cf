"""Interlocks on small test FMUs with closed-form outputs (tests/cosim/fmus).

The counter outputs exactly ``y = k`` and ``y6 = k * (1..6)`` at ``t_k``; gains of 2 and 0.5
are exact in floating point, so trip steps and values are compared exactly. Under
gauss-seidel a gain adds no delay; under jacobi every feedthrough link adds one step.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from cosim_testkit import template_text
from numpy.testing import assert_array_equal

from ehst.cosim.errors import InterlockError
from ehst.cosim.interlocks import Interlocks
from ehst.cosim.master import simulate
from ehst.cosim.plan import Plan
from ehst.cosim.recorder import read_results_csv
from ehst.cosim.system import resolve_system
from ehst.scenario.errors import ScenarioError
from ehst.scenario.loader import load_scenario

H = 0.001  # s
N = 10  # steps

METRICS = ['metrics.reference_pose="src.y6"', 'metrics.pose="g.y6"',
           'metrics.reference_acc="src.y6"', 'metrics.acc="g.y6"']


def system_of(scenario_file, template, overrides=()):
    return resolve_system(load_scenario(scenario_file(template, overrides)))


def run(run_scenario, overrides=(), algorithm="gauss-seidel", gain=2.0, **kwargs):
    """The counter into a gain (tests/scenarios/counter_gain_pair.toml) with ``overrides``."""
    return run_scenario("counter_gain_pair", [f"simulation.algorithm={algorithm}",
                                              f"g.k={gain}", *overrides], **kwargs)


def assert_stopped_at(result, k: int) -> None:
    """Tripped at t_k: k steps done, the rows t_0 .. t_k kept (exactly k h each)."""
    assert result.interlock is not None and not result.ok and not result.complete
    assert result.failure is None and result.stopped_by is None
    assert result.steps == k and result.interlock.time == k * H
    assert_array_equal(result.time, np.arange(k + 1) * H)


# ---------------------------------------------------------------------------- (b) limits
@pytest.mark.parametrize("algorithm,step", [("gauss-seidel", 4), ("jacobi", 5)])
def test_limit_on_an_output_trips_at_the_first_point_beyond_it(run_scenario, tmp_path,
                                                                algorithm, step):
    # g.y = 2 k under gauss-seidel (first beyond 7.5 at k = 4), 2 (k - 1) under jacobi (k = 5)
    result = run(run_scenario, ['interlocks.limit=[{variable = "g.y", max_abs = 7.5}]'],
                 algorithm=algorithm, csv_path=tmp_path / "results.csv")
    assert_stopped_at(result, step)
    trip = result.interlock
    assert (trip.interlock, trip.key, trip.variable) == ("limit", "interlocks.limit[0]", "g.y")
    assert (trip.value, trip.low, trip.high, trip.component, trip.model) == (
        8.0, -7.5, 7.5, "g", "CosimGain")
    assert result.column("g.y")[-1] == 8.0  # the row at the trip is kept
    assert trip.describe() == (f"interlock interlocks.limit[0] tripped at t = {step * H:g} s: "
                               "g.y = 8 m, beyond +-7.5 m")
    columns, rows = read_results_csv(tmp_path / "results.csv")  # every row reached the file
    assert_array_equal(rows, result.rows)
    with pytest.raises(InterlockError, match="interlock interlocks.limit.0. tripped"):
        result.raise_for_failure()


def test_a_value_exactly_on_its_bound_is_within_it(run_scenario):
    # g.y = 2 k: 8.0 at k = 4 is on the bound max_abs = 8 (within, inclusive), 10 at k = 5 not
    result = run(run_scenario, ['interlocks.limit=[{variable = "g.y", max_abs = 8.0}]'])
    assert_stopped_at(result, 5)
    assert result.interlock.value == 10.0


@pytest.mark.parametrize("gain,bound", [(2.0, "max = 6.0"), (-2.0, "min = -6.0")])
def test_a_value_on_its_bound_while_another_is_beyond_is_within_it(run_scenario, gain,
                                                                    bound):
    # at k = 3, src.y = 3 is beyond 2.5 and g.y = 2 k (or -2 k) is exactly on its bound 6 (or
    # -6), listed first: the trip names src.y, the only quantity beyond
    result = run(run_scenario, [f'interlocks.limit=[{{variable = "g.y", {bound}}}, '
                                '{variable = "src.y", max_abs = 2.5}]'], gain=gain)
    assert_stopped_at(result, 3)
    assert (result.interlock.variable, result.interlock.value) == ("src.y", 3.0)


@pytest.mark.parametrize("limit,step,variable,value", [
    # a vector element, one-sided: src.y6[3] = 3 k > 10 first at k = 4
    ('{variable = "src.y6[3]", max = 10.0}', 4, "src.y6[3]", 12.0),
    # a whole vector: the largest element y6[6] = 6 k > 20 first at k = 4, before y6[5] (k=5)
    ('{variable = "src.y6", min = -1.0, max = 20.0}', 4, "src.y6[6]", 24.0),
    # an input driven by a connection is read as its source: g.u = k > 2.5 first at k = 3
    ('{variable = "g.u", max_abs = 2.5}', 3, "g.u", 3.0),
    # a lower bound: src.y = k is below min = 0.5 at k = 0 already
    ('{variable = "src.y", min = 0.5}', 0, "src.y", 0.0),
])
def test_limits_on_elements_vectors_inputs_and_lower_bounds(run_scenario, limit, step,
                                                            variable, value):
    result = run(run_scenario, [f"interlocks.limit=[{limit}]"])
    assert_stopped_at(result, step)
    assert (result.interlock.variable, result.interlock.value) == (variable, value)


def test_a_limit_on_a_variable_neither_connected_nor_recorded_is_read_every_step(
        run_scenario):
    # g.y6 = 2 k (1..6) is not connected and not recorded: the plan reads it for the interlock
    result = run(run_scenario, ['interlocks.limit=[{variable = "g.y6[1]", max_abs = 5.0}]'])
    assert_stopped_at(result, 3)
    assert (result.interlock.variable, result.interlock.value) == ("g.y6[1]", 6.0)


def test_hold_time_delays_the_trip_by_whole_steps(run_scenario):
    # src.y = k is beyond 2.5 from k = 3 on; hold_time 3 ms = 3 steps: trip at k = 6
    result = run(run_scenario, ['interlocks.limit=[{variable = "src.y", max_abs = 2.5, '
                                'hold_time = 0.003}]'])
    assert_stopped_at(result, 6)
    trip = result.interlock
    assert (trip.value, trip.hold_time) == (6.0, 0.003)
    assert math.isclose(trip.held, 0.003, rel_tol=1e-12)  # 3 h, computed as 3 * 0.001
    assert "(beyond it for 0.003 s, hold_time 0.003 s)" in trip.describe()


def test_the_last_point_is_checked_too(run_scenario):
    # src.y = k first exceeds 9.5 at k = 10 = N, the stop time: a trip, not a complete run
    result = run(run_scenario, ['interlocks.limit=[{variable = "src.y", max_abs = 9.5}]'])
    assert_stopped_at(result, N)


# ---------------------------------------------------------------------------- (a) pose error
@pytest.mark.parametrize("hold,step,value", [(0.0, 3, 7.5), (0.002, 5, 12.5)])
def test_pose_error_trips_on_the_first_axis_beyond_its_bound(run_scenario, hold, step, value):
    # pose = 0.5 * reference: error on axis i (1..6) is 0.5 k i; beyond 7 first at k = 3 on
    # Ry (7.5) and Rz (9): Ry is reported (axis order). With hold_time 2 ms (2 steps) the trip
    # comes 2 steps later, k = 5, Ry's error then 0.5 * 5 * 5 = 12.5.
    result = run(run_scenario, METRICS + ["interlocks.pose_error_max=7.0",
                                          f"interlocks.hold_time={hold}"], gain=0.5)
    assert_stopped_at(result, step)
    trip = result.interlock
    assert (trip.interlock, trip.key, trip.variable, trip.value) == (
        "pose_error", "interlocks.pose_error_max", "pose_error[Ry]", value)
    assert (trip.low, trip.high, trip.unit) == (-7.0, 7.0, "rad")
    assert trip.describe().startswith(
        f"interlock interlocks.pose_error_max tripped at t = {step * H:g} s: pose_error[Ry] = "
        f"src.y6[5] - g.y6[5] = {value:g} rad, beyond +-7 rad")


def test_pose_error_bounds_per_axis(run_scenario):
    # errors 0.5 k (1..6): X's bound 1.2 is passed first, at k = 3 (1.5)
    result = run(run_scenario, METRICS + ["interlocks.pose_error_max=[1.2, 100, 100, 100, 100, "
                                          "100]"], gain=0.5)
    assert_stopped_at(result, 3)
    assert (result.interlock.variable, result.interlock.value) == ("pose_error[X]", 1.5)


# ---------------------------------------------------------------------------- (c) non-finite
def spike(algorithm: str, kind: str) -> list[str]:
    """Overrides of tests/scenarios/spike.toml: the algorithm and the spike's kind."""
    return [f"simulation.algorithm={algorithm}", f'spike.kind="{kind}"']


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("kind", ["nan", "inf", "-inf"])
def test_a_non_finite_value_on_a_connection_trips_naming_the_fmu(scenario_file, tmp_path,
                                                                  algorithm, kind):
    # spike.y turns non-finite from t = 4 h on (under jacobi it is read after the step to t_4
    # too: spike.y has no state, the spike depends on time only). Without the interlock the
    # delay would reject its next step (fmi2Discard, naming the delay, not the source).
    system = system_of(scenario_file, "spike", spike(algorithm, kind))
    result = simulate(system, csv_path=tmp_path / "results.csv")
    assert_stopped_at(result, 4)
    trip = result.interlock
    assert (trip.interlock, trip.key, trip.component, trip.model, trip.variable) == (
        "non_finite", "non_finite", "spike", "CosimSpike", "spike.y")
    assert str(trip.value) == str(float(kind)) and trip.detail == "spike.y -> d.u"
    assert (trip.low, trip.high, trip.hold_time, trip.held) == (-math.inf, math.inf, 0.0, 0.0)
    assert trip.describe() == (f"interlock non_finite tripped at t = 0.004 s: component 'spike' "
                               f"(CosimSpike) reported spike.y = {float(kind)} on connection "
                               "spike.y -> d.u: expected a finite value")
    spiked = result.column("spike.y")
    assert not np.isfinite(spiked[-1]) and np.isfinite(spiked[:-1]).all()  # rows kept
    _, rows = read_results_csv(tmp_path / "results.csv")
    assert_array_equal(rows, result.rows)  # NaN == NaN here (assert_array_equal)
    assert not any(m.status >= 2 for m in result.messages)  # no FMU was asked to step on it


# ---------------------------------------------------------------------------- unaffected
WITHIN = ["interlocks.pose_error_max=1000.0", "interlocks.hold_time=0.002",
          'interlocks.limit=[{variable = "g.y6", max_abs = 1000.0}, {variable = "g.u", '
          'min = -1.0}]']


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_a_run_within_its_limits_is_bit_identical_to_one_without_interlocks(run_scenario,
                                                                           algorithm):
    # g.y6 is read only for the interlock (neither connected nor recorded): the plan gains a
    # read, the recorded values must not change at all
    plain = run(run_scenario, METRICS, algorithm=algorithm, gain=0.5)
    guarded = run(run_scenario, METRICS + WITHIN, algorithm=algorithm, gain=0.5)
    off = run(run_scenario, METRICS + WITHIN + ["interlocks.enabled=false"], algorithm=algorithm,
              gain=0.5)
    for result in (plain, guarded, off):
        assert result.complete and result.interlock is None and result.steps == N
    assert guarded.columns == plain.columns
    assert_array_equal(guarded.rows, plain.rows)
    assert_array_equal(off.rows, plain.rows)


def test_enabled_false_switches_bounds_and_limits_off(run_scenario):
    # gain 0.5: pose error 0.5 k (1..6) is beyond 1.0 on Rz at k = 1; src.y = k beyond 0.5 at
    # k = 1: each trips when on (checked first), neither when enabled = false
    bound = METRICS + ["interlocks.pose_error_max=1.0"]
    limit = ['interlocks.limit=[{variable = "src.y", max_abs = 0.5}]']
    for on in (bound, limit):
        assert_stopped_at(run(run_scenario, on, gain=0.5), 1)
    plain = run(run_scenario, METRICS, gain=0.5)
    off = run(run_scenario, bound + limit + ["interlocks.enabled=false"], gain=0.5)
    assert off.complete and off.interlock is None and off.steps == N
    assert_array_equal(off.rows, plain.rows)


def test_hold_counter_restarts_when_the_quantity_comes_back_within_its_limit(scenario_file):
    # Library level: the checker on a resolved plan, values written by hand
    system = system_of(scenario_file, "counter_gain_pair", [
        'interlocks.limit=[{variable = "src.y", max_abs = 1.0, hold_time = 0.002}]'])
    plan = Plan(system)
    checker = Interlocks(system, plan)
    slot = plan.slot[(system.index("src"), system.watched[0].vrs[0])]
    answers = []
    for k, value in enumerate([2.0, 2.0, 0.0, 2.0, 2.0, 2.0]):  # beyond, beyond, back, ...
        plan.values[slot] = value
        answers.append(checker.check(k))
    # 2 steps of hold: due on the third point beyond in a row (k = 5), not at k = 2 or k = 4
    assert answers == [None] * 5 + ["interlock"]
    assert checker.trip.time == 5 * H and checker.trip.held == pytest.approx(2 * H, rel=1e-12)


def test_the_hold_counters_restore_from_their_state_and_refuse_another_shape(scenario_file):
    # two points beyond, saved; a fresh checker restored from it trips at the next one, as the
    # first would (what a resumed run relies on); a state of another size is refused
    system = system_of(scenario_file, "counter_gain_pair", [
        'interlocks.limit=[{variable = "src.y", max_abs = 1.0, hold_time = 0.002}]'])
    plan = Plan(system)
    first = Interlocks(system, plan)
    slot = plan.slot[(system.index("src"), system.watched[0].vrs[0])]
    plan.values[slot] = 2.0
    assert [first.check(0), first.check(1)] == [None, None]
    counts, onset = first.state()
    assert counts.tolist() == [2] and onset.shape == (1, 8)
    again = Interlocks(system, plan)
    again.set_state(counts, onset)
    assert again.check(2) == "interlock" and again.trip.time == 2 * H
    for bad in ((np.zeros(2, dtype=np.int64), onset), (counts, np.zeros((1, 9)))):
        with pytest.raises(ValueError, match="interlock state of .* counters: expected 1"):
            Interlocks(system, plan).set_state(*bad)


# ---------------------------------------------------------------------------- scenario errors
@pytest.mark.parametrize("override,expected", [
    ("interlocks.pose_max=1.0",
     # the allowed keys cut to the five closest to the one given, with the count of the rest
     "interlocks.pose_max: unknown key: expected one of pose_error_max, hold_time, on_trip, "
     "settle_time, hold_rates (and 3 more)"),
    ("interlocks.pose_error_max='big'",
     "interlocks.pose_error_max: expected a positive number (m for X Y Z, rad for Rx Ry Rz) or "
     "an array of 6 (X Y Z Rx Ry Rz), got a string 'big'"),
    ("interlocks.pose_error_max=[1.0, 2.0]",
     "interlocks.pose_error_max: expected a positive number"),
    ("interlocks.pose_error_max=1.0",
     "interlocks.pose_error_max: bounds |reference_pose - pose| of the [metrics] signals: "
     "expected a [metrics] table naming them"),
    ("interlocks.hold_time=-1.0",
     "interlocks.hold_time: expected a time >= 0 (s), got -1.0"),
    ("interlocks.enabled=1", "interlocks.enabled: expected true or false, got an integer"),
    ("interlocks.limit=3", "interlocks.limit: expected an array of tables "
     "[[interlocks.limit]] with 'variable' and 'max_abs' (or 'min'/'max'), got an integer"),
    ("interlocks.limit=[{max_abs = 1.0}]",
     "interlocks.limit[0].variable: missing: expected 'component.variable'"),
    ("interlocks.limit=[{variable = 'pump.p', max_abs = 1.0}]",
     "interlocks.limit[0].variable: no component 'pump' in the scenario (components: src, g)"),
    ("interlocks.limit=[{variable = 'src.y', max_abs = 1.0, max = 2.0}]",
     "interlocks.limit[0]: expected either 'max_abs' or one or both of 'min' and 'max', got "
     "max_abs, max"),
    ("interlocks.limit=[{variable = 'src.y'}]",
     "interlocks.limit[0]: expected either 'max_abs' or one or both of 'min' and 'max', got "
     "none of them"),
    ("interlocks.limit=[{variable = 'src.y', min = 2.0, max = 1.0}]",
     "interlocks.limit[0].max: expected max > min = 2.0, got 1.0"),
    ("interlocks.limit=[{variable = 'src.y', max_abs = -1.0}]",
     "interlocks.limit[0].max_abs: expected a positive number, got -1.0"),
    ("interlocks.limit=[{variable = 'src.y', max_abs = '1'}]",
     "interlocks.limit[0].max_abs: expected a number, got a string '1'"),
    ("interlocks.limit=[{variable = 'src.y', max_abs = 1.0, unit = 'm'}]",
     "interlocks.limit[0].unit: unknown key: expected one of variable, max_abs, min, max, "
     "hold_time"),
    ("interlocks.on_trip='park'", "interlocks.on_trip: expected one of stop, hold, got 'park'"),
    ("interlocks.ramp_time=0", "interlocks.ramp_time: expected a time > 0 (s), got 0"),
    ("interlocks.settle_time=-1", "interlocks.settle_time: expected a time >= 0 (s), got -1"),
])
def test_interlock_table_problems_name_file_key_and_expectation(scenario_file, override,
                                                              expected):
    path = scenario_file("counter_gain_pair", [override])
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    assert f"{path}: {expected}" in str(error.value)


@pytest.mark.parametrize("limit,expected", [
    ("g.z", "interlocks.limit[0].variable: 'g.z': CosimGain ('CosimGain.fmu') has no variable "
     "'z'; its outputs: y, y6"),
    ("g.k", "interlocks.limit[0].variable: 'g.k' is a parameter: an interlock reads an output, "
     "or an input driven by a connection, at every communication point; CosimGain "
     "('CosimGain.fmu') outputs: y, y6"),
    ("src.label", "interlocks.limit[0].variable: 'src.label' is String: an interlock watches "
     "Real variables only"),
])
def test_interlock_variables_are_checked_against_the_fmus(scenario_file, limit, expected):
    path = scenario_file("counter_gain_pair",
                         [f"interlocks.limit=[{{variable = '{limit}', max_abs = 1.0}}]"])
    with pytest.raises(ScenarioError) as error:
        resolve_system(load_scenario(path))
    assert str(error.value) == f"{path}: {expected}"


def test_an_input_no_connection_drives_cannot_be_watched(scenario_file):
    text = template_text("counter_gain_pair").replace(
        '[[connections]]\nfrom = "src.y6"\nto = "g.u6"\n', "")
    path = scenario_file(text, ["interlocks.limit=[{variable = 'g.u6', max_abs = 1.0}]"])
    with pytest.raises(ScenarioError, match=r"'g.u6' is an input no connection drives"):
        resolve_system(load_scenario(path))


def test_a_set_option_reports_against_itself(scenario_file):
    path = scenario_file("counter_gain_pair", METRICS)
    with pytest.raises(ScenarioError) as error:
        load_scenario(path, ["interlocks.pose_error_max=-1"])
    assert str(error.value).startswith("--set interlocks.pose_error_max: "
                                       "interlocks.pose_error_max: expected a positive number")
    scenario = load_scenario(path, ["interlocks.pose_error_max=0.25",
                                    "interlocks.hold_time=0.01"])
    assert scenario.interlocks.pose_error_max == (0.25,) * 6
    assert scenario.interlocks.hold_time == 0.01


@pytest.mark.filterwarnings("error")  # no RuntimeWarning (inf - inf) on the way to the trip
@pytest.mark.parametrize("kind", ["nan", "inf", "-inf"])
@pytest.mark.parametrize("bounds", ["min = -1.0", "max_abs = 100.0"])
def test_a_non_finite_watched_variable_off_the_connections_trips_its_limit(scenario_file, kind,
                                                                           bounds):
    # spike.y drives nothing: (c) does not see it, its limit does (NaN is beyond any limit)
    text = template_text("spike").replace('[[connections]]\nfrom = "spike.y"\nto = "d.u"\n', "")
    result = simulate(system_of(scenario_file, text, spike("gauss-seidel", kind) + [
        f"interlocks.limit=[{{variable = 'spike.y', {bounds}}}]"]))
    assert_stopped_at(result, 4)
    assert (result.interlock.interlock, result.interlock.variable) == ("limit", "spike.y")
    assert str(result.interlock.value) == str(float(kind))


def test_the_paper_scenario_lab_limits_change_no_result():
    # scenarios/paper_random.toml has [interlocks] (pose error 5 mm, actuator stroke 45 mm);
    # 0.05 s of it (100 steps) with them on and off: the same rows, bit for bit
    from pathlib import Path

    paper = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"
    runs = {}
    for enabled in ("true", "false"):
        scenario = load_scenario(paper, ["simulation.stop_time=0.05",
                                         f"interlocks.enabled={enabled}"])
        runs[enabled] = simulate(resolve_system(scenario))
    assert load_scenario(paper).interlocks.active
    assert runs["true"].complete and runs["false"].complete
    assert_array_equal(runs["true"].rows, runs["false"].rows)


def test_hold_needs_a_reference_pose_output_of_six(scenario_file):
    # counter_gain_pair has no [metrics]: nothing to bring to rest
    path = scenario_file("counter_gain_pair", ["interlocks.on_trip='hold'"])
    with pytest.raises(ScenarioError, match="interlocks.on_trip: 'hold' brings the \\[metrics\\] "
                       "reference_pose to rest: expected it to name an output of 6"):
        resolve_system(load_scenario(path))


def test_hold_rates_come_from_the_scenario(tmp_path):
    # the paper loop's Reference outputs vel_ref, acc_ref and jerk_ref: held by default; a
    # scenario that names other rates is checked against the model description
    paper = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"
    hold = [("interlocks.limit", [{"variable": "plant.x_act", "max_abs": 1e-3}]),
            ("interlocks.on_trip", "hold")]
    default = load_scenario(paper, hold)
    assert [str(r) for r in default.interlocks.hold_rates] == [
        "reference.vel_ref", "reference.acc_ref", "reference.jerk_ref"]
    watched = {w.ref for w in resolve_system(default).watched}
    assert {"reference.vel_ref", "reference.acc_ref", "reference.jerk_ref"} <= watched
    only_velocity = load_scenario(paper, hold + [("interlocks.hold_rates",
                                                  ["reference.vel_ref"])])
    watched = {w.ref for w in resolve_system(only_velocity).watched}
    assert "reference.vel_ref" in watched and "reference.jerk_ref" not in watched
    wrong = load_scenario(paper, hold + [("interlocks.hold_rates", ["mapping.vel"])])
    with pytest.raises(ScenarioError, match=r"interlocks\.hold_rates\[0\]: 'mapping\.vel': "
                       r"expected an output of 6 of the reference pose's component "
                       r"'reference'"):
        resolve_system(wrong)
