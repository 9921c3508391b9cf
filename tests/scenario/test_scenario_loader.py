"""Scenario loading and checking: every problem is a ScenarioError naming file, key, expectation."""

from __future__ import annotations

import pytest
from cosim_testkit import COUNTER_GAIN_SCENARIO

from ehst.cosim.system import resolve_system
from ehst.scenario.errors import ScenarioError
from ehst.scenario.loader import load_scenario, parse_override

BASE = COUNTER_GAIN_SCENARIO


def check(path, overrides=(), swaps=()):
    """Load and resolve: every check the CLI makes before a run."""
    return resolve_system(load_scenario(path, overrides, swaps))


def test_the_base_scenario_is_valid(scenario_file):
    system = check(scenario_file(BASE))
    assert [c.name for c in system.components] == ["src", "g"]
    assert system.scenario.simulation.n_steps == 10


@pytest.mark.parametrize("old,new,match", [
    ("[simulation]", "[simulation]\nduration = 3",
     r"simulation\.duration: unknown key: expected one of start_time, stop_time"),
    ('[record]', 'colour = "red"\n[record]', r"colour: unknown key"),
    ('fmu = "{CosimGain}"', 'fmu = "{CosimGain}"\nparams = {}',
     r"components\.g\.params: unknown key: expected one of fmu, parameters"),
    ('to = "g.u"', 'to = "g.u"\nvia = "x"', r"connections\[0\]\.via: unknown key"),
    ('variables = ["g.y"]', 'variables = ["g.y"]\nevery = 2', r"record\.every: unknown key"),
], ids=["simulation", "top-level", "component", "connection", "record"])
def test_unknown_keys_are_errors(scenario_file, old, new, match):
    with pytest.raises(ScenarioError, match=match):
        check(scenario_file(BASE.replace(old, new, 1)))


@pytest.mark.parametrize("old,new,match", [
    ("stop_time = 0.01", 'stop_time = "ten"',
     r"simulation\.stop_time: expected a number, got a string 'ten'"),
    ("step_size = 0.001", "step_size = -0.001",
     r"simulation\.step_size: expected a positive number \(s\)"),
    ("stop_time = 0.01", "stop_time = 0.0105",
     r"simulation\.stop_time: expected stop_time - start_time to be a whole number"),
    ("step_size = 0.001", 'step_size = 0.001\nalgorithm = "euler"',
     r"simulation\.algorithm: expected one of gauss-seidel, jacobi, got 'euler'"),
    ('fmu = "{CosimGain}"', 'fmu = "{CosimGain}"\nparameters = { k = "two" }',
     r"components\.g\.parameters\.k: expected a number for Real parameter 'k', got 'two'"),
    ('fmu = "{CosimCounter}"', 'fmu = "{CosimCounter}"\nparameters = { offset_steps = 1.5 }',
     r"offset_steps: expected an integer for Integer parameter"),
    ('fmu = "{CosimCounter}"', 'fmu = "{CosimCounter}"\nparameters = { negate = 1 }',
     r"negate: expected true or false for Boolean parameter"),
    ('fmu = "{CosimCounter}"', 'fmu = "{CosimCounter}"\nparameters = { label = 3 }',
     r"label: expected a string for String parameter"),
    ('fmu = "{CosimGain}"', 'fmu = "{CosimGain}"\nparameters = { k = [1.0, 2.0] }',
     r"parameters\.k: expected a single value \(Real\)"),
    ('variables = ["g.y"]', 'variables = "g.y"', r"record\.variables: expected an array"),
    ('variables = ["g.y"]', 'variables = ["g.y"]\ninterval = 0.0015',
     r"record\.interval: expected a positive whole multiple of simulation\.step_size"),
], ids=["number", "positive-step", "whole-steps", "algorithm", "real", "integer", "boolean",
        "string", "not-a-vector", "record-array", "record-interval"])
def test_wrong_types_and_values(scenario_file, old, new, match):
    with pytest.raises(ScenarioError, match=match):
        check(scenario_file(BASE.replace(old, new, 1)))


@pytest.mark.parametrize("old,new,match", [
    ('from = "src.y"', 'from = "source.y"',
     r"connections\[0\]\.from: no component 'source' in the scenario \(components: src, g\)"),
    ('variables = ["g.y"]', 'variables = ["gain.y"]',
     r"record\.variables\[0\]: no component 'gain'"),
    ("[components.src]", "[simulation2]\n[components.src]", r"simulation2: unknown key"),
], ids=["connection", "record", "section"])
def test_missing_component(scenario_file, old, new, match):
    with pytest.raises(ScenarioError, match=match):
        check(scenario_file(BASE.replace(old, new, 1)))


@pytest.mark.parametrize("old,new,match", [
    ('from = "src.y"', 'from = "src.z"',
     r"connections\[0\]\.from: 'src\.z': CosimCounter \('CosimCounter\.fmu'\) has no output 'z' "
     r"\(none\); its outputs: y, speed, y6"),
    ('to = "g.u"', 'to = "g.y"',
     r"connections\[0\]\.to: 'g\.y': .* has no input 'y' \(one is an output\)"),
    ('from = "src.y"', 'from = "srcy"', r"connections\[0\]\.from: expected 'component.variable'"),
    ('from = "src.y"', 'from = "src.scale"', r"has no output 'scale' \(one is an parameter\)"),
    ('fmu = "{CosimGain}"', 'fmu = "{CosimGain}"\nparameters = { gain = 2.0 }',
     r"components\.g\.parameters\.gain: CosimGain .* has no 'gain': expected a parameter, one "
     r"of k"),
], ids=["no-such-port", "input-is-output", "malformed", "parameter-as-output",
        "unknown-parameter"])
def test_bad_connections_and_parameters(scenario_file, old, new, match):
    with pytest.raises(ScenarioError, match=match):
        check(scenario_file(BASE.replace(old, new, 1)))


def test_unit_mismatch_names_both_ports_and_units(scenario_file):
    with pytest.raises(ScenarioError, match=r"connections\[0\]: unit mismatch: 'src\.speed' is "
                       r"in m/s, 'g\.u' expects m"):
        check(scenario_file(BASE.replace('from = "src.y"', 'from = "src.speed"')))
    # and check_units = false lets the user wire it anyway
    check(scenario_file(BASE.replace('from = "src.y"', 'from = "src.speed"\ncheck_units = false')))


def test_unit_mismatch_inside_a_vector_names_the_element(scenario_file):
    # y6 is m m m rad rad rad; connecting y6[4] (rad) to a scalar in m is refused
    with pytest.raises(ScenarioError, match=r"unit mismatch: 'src\.y6\[4\]' is in rad, 'g\.u' "
                       r"expects m"):
        check(scenario_file(BASE.replace('from = "src.y"', 'from = "src.y6[4]"')))


def test_size_mismatch(scenario_file):
    with pytest.raises(ScenarioError, match=r"connections\[0\]: size mismatch: 'src\.y6' has 6 "
                       r"element\(s\), 'g\.u' has 1"):
        check(scenario_file(BASE.replace('from = "src.y"', 'from = "src.y6"')))


def test_an_input_takes_one_connection(scenario_file):
    text = BASE.replace("[record]", '[[connections]]\nfrom = "src.y6[1]"\nto = "g.u"\n[record]')
    with pytest.raises(ScenarioError, match=r"connections\[1\]\.to: 'g\.u' is already driven by "
                       r"connections\[0\] \(src\.y -> g\.u\)"):
        check(scenario_file(text))


def test_missing_fmu_file_and_unknown_builtin(scenario_file, tmp_path):
    text = BASE.replace('fmu = "{CosimGain}"', 'fmu = "missing/Nothing.fmu"')
    with pytest.raises(ScenarioError, match=r"components\.g\.fmu: expected an FMU file, found "
                       r"none at '.*missing/Nothing\.fmu'"):
        check(scenario_file(text))
    text = BASE.replace('fmu = "{CosimGain}"', 'fmu = "NoSuchModel"')
    with pytest.raises(ScenarioError, match=r"components\.g\.fmu: unknown built-in FMU "
                       r"'NoSuchModel': expected one of .*EhstPlant|DofMapping"):
        check(scenario_file(text))


def test_corrupt_fmu_is_named(scenario_file, tmp_path):
    (tmp_path / "Broken.fmu").write_bytes(b"this is no zip archive")
    text = BASE.replace('fmu = "{CosimGain}"', 'fmu = "Broken.fmu"')
    with pytest.raises(ScenarioError, match=r"components\.g\.fmu: '.*Broken\.fmu' is not a "
                       r"readable FMU"):
        check(scenario_file(text))


def test_every_problem_is_reported_not_only_the_first(scenario_file):
    text = (BASE.replace("stop_time = 0.01", 'stop_time = "x"')
            .replace('from = "src.y"', 'from = "nope.y"')
            .replace('variables = ["g.y"]', 'variables = ["g.y"]\nspeed = 1'))
    path = scenario_file(text)
    with pytest.raises(ScenarioError) as caught:
        check(path)
    keys = [p.key for p in caught.value.problems]
    assert keys == ["simulation.stop_time", "connections[0].from", "record.speed"]
    assert all(p.source == str(path) for p in caught.value.problems)
    assert str(caught.value).count("\n") == 2  # one line per problem


def test_invalid_toml_and_missing_file(scenario_file, tmp_path):
    with pytest.raises(ScenarioError, match=r"\(file\): not valid TOML"):
        check(scenario_file("[simulation\nstop_time = 1"))
    with pytest.raises(ScenarioError, match=r"nothing\.toml: \(file\): cannot read the scenario"):
        check(tmp_path / "nothing.toml")


def test_missing_simulation_table(scenario_file):
    with pytest.raises(ScenarioError, match=r"simulation: missing: expected a table"):
        check(scenario_file(BASE.replace("[simulation]", "[simulation_]")))


def test_overrides_set_values_and_name_the_option(scenario_file):
    path = scenario_file(BASE)
    system = check(path, ["simulation.stop_time=0.02", "g.k=4"])
    assert system.scenario.simulation.stop_time == 0.02
    assert system.components[1].parameters[0].values == (4.0,)
    with pytest.raises(ScenarioError, match=r"^--set simulation\.stop_time: simulation\."
                       r"stop_time: expected a number, got a string 'soon'"):
        check(path, ["simulation.stop_time=soon"])
    with pytest.raises(ScenarioError, match=r"--set g\.k: components\.g\.parameters\.k: expected "
                       r"a number for Real parameter"):
        check(path, ["g.k=true"])
    with pytest.raises(ScenarioError, match=r"--set plant\.mass: plant: no component 'plant'"):
        check(path, ["plant.mass=3000"])
    with pytest.raises(ScenarioError, match=r"--set: stop_time=3: expected NAME\.KEY=VALUE"):
        check(path, ["stop_time=3"])


@pytest.mark.parametrize("text,value", [
    ("a.b=3000", 3000), ("a.b=3e3", 3000.0), ("a.b=true", True), ("a.b=random", "random"),
    ('a.b="1"', "1"), ("a.b=[1, 2]", [1, 2]), ("a.b=gauss-seidel", "gauss-seidel"),
], ids=["int", "float", "bool", "bare-string", "quoted", "array", "dash"])
def test_override_values_are_read_as_toml(text, value):
    key, parsed = parse_override(text)
    assert key == "a.b" and parsed == value and type(parsed) is type(value)


def test_swap_checks_the_ports_of_the_new_fmu(scenario_file, test_fmus):
    path = scenario_file(BASE)
    # a delay has u and y too: the swap is accepted
    system = check(path, swaps=[f"g={test_fmus['CosimDelay']}"])
    assert system.components[1].interface.model_name == "CosimDelay"
    # the integrator has no y: the connection end and the record entry are named
    with pytest.raises(ScenarioError) as caught:
        check(path, swaps=[f"g={test_fmus['CosimIntegrator']}"])
    text = str(caught.value)
    assert "record.variables[0]: 'g.y': CosimIntegrator" in text and "no variable 'y'" in text
    with pytest.raises(ScenarioError, match=r"--swap gain=X\.fmu: gain: no component 'gain'"):
        check(path, swaps=["gain=X.fmu"])


def test_record_star_expands_to_every_output(scenario_file):
    system = check(scenario_file(BASE.replace('variables = ["g.y"]', 'variables = ["src.*"]')))
    columns = [c for r in system.recorded for c in r.columns]
    assert columns == ["src.y", "src.speed"] + [f"src.y6[{i}]" for i in range(1, 7)]


def test_metrics_variables_must_be_6_vectors(scenario_file):
    text = BASE + '[metrics]\nreference_pose = "src.y6"\npose = "g.y6"\nreference_acc = ' \
                  '"src.y6"\nacc = "g.y"\n'
    with pytest.raises(ScenarioError, match=r"metrics\.acc: 'g\.y': expected a Real vector of 6"):
        check(scenario_file(text))
    with pytest.raises(ScenarioError, match=r"metrics\.reference_pose: the default "
                       r"reference\.pose_ref names no component 'reference'"):
        check(scenario_file(BASE + "[metrics]\n"))


def test_a_string_parameter_with_a_path_separator_is_relative_to_the_scenario(tmp_path):
    from ehst.scenario.loader import scenario_from_dict

    (tmp_path / "data").mkdir()
    record = tmp_path / "data" / "quake.AT2"
    record.write_text("header\n")
    (tmp_path / "record").write_text("a file named like a plain value\n")
    raw = {"simulation": {"stop_time": 1.0, "step_size": 0.001},
           "components": {"reference": {"fmu": "Reference", "parameters": {
               "record_x": "data/quake.AT2", "record_y": "data/absent.AT2",
               "signal": "record"}}}}
    scenario = scenario_from_dict(raw, base_dir=tmp_path)
    parameters = scenario.components[0].parameters
    assert parameters["record_x"] == str(record.resolve())  # next to the scenario
    # a file name whether the file exists or not (the FMU reports a missing one, by its
    # whole path), and a plain value whatever files exist: no guessing from the disk
    assert parameters["record_y"] == str((tmp_path / "data" / "absent.AT2").resolve())
    assert parameters["signal"] == "record"


def test_resolve_system_reports_an_fmu_it_cannot_load_and_no_other_error():
    from pathlib import Path

    paper = Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml"
    scenario = load_scenario(paper, swaps=[("controller", "NoSuchController")])
    with pytest.raises(ScenarioError, match=r"components\.controller\.fmu: unknown built-in "
                       r"FMU 'NoSuchController'"):
        resolve_system(scenario)

    def broken(spec):  # a resolver with a bug of its own: not a problem of the scenario
        raise ValueError("a bug in the resolver")

    with pytest.raises(ValueError, match="a bug in the resolver") as raised:
        resolve_system(scenario, broken)
    assert not isinstance(raised.value, ScenarioError)
