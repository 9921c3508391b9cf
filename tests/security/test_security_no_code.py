"""Nothing from a scenario, --set, --vary or --param value is ever evaluated as code: hostile
values are refused or kept as plain strings, and no source file can call an evaluator."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from ehst.scenario.loader import parse_override
from ehst.sweep.spec import SweepError, parse_distribution, parse_param, parse_vary

ROOT = Path(__file__).resolve().parents[2]
PAYLOAD = "__import__('os').system('touch PWNED')"


def test_a_set_value_that_is_code_stays_a_plain_string():
    assert parse_override(f"g.k={PAYLOAD}") == ("g.k", PAYLOAD)
    assert parse_override("g.k=eval('1+1')") == ("g.k", "eval('1+1')")
    assert parse_override("g.k=1+1") == ("g.k", "1+1")  # not 2: nothing is computed


def test_ehst_run_refuses_code_as_a_parameter_value(tmp_path, scenario_file, ehst_cli,
                                                    monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = scenario_file('[simulation]\nstop_time = 0.01\nstep_size = 0.001\n'
                         '[components.g]\nfmu = "{CosimGain}"\n')
    ran = ehst_cli("run", path, "--set", f"g.k={PAYLOAD}", "--out", tmp_path / "out")
    code, err = ran.code, ran.lines
    assert code == 2
    assert len(err) == 1 and err[0].startswith("ehst: error: --set g.k: "
                                               "components.g.parameters.k: ")
    assert repr(PAYLOAD) in err[0]  # quoted back as the string it is
    assert not (tmp_path / "PWNED").exists() and not (tmp_path / "out").exists()


@pytest.mark.parametrize("text,message", [
    (PAYLOAD, "expected uniform"),
    (f"uniform({PAYLOAD},1)", "expected numbers"),
    ("uniform(1e999,2)", "expected finite numbers"),
    ("normal(0,__class__)", "expected numbers"),
    ("exec(print(1))", "expected uniform"),
], ids=["call", "argument", "inf", "dunder", "exec"])
def test_a_distribution_that_is_code_is_refused(text, message):
    with pytest.raises(SweepError, match=message):
        parse_distribution(text)


def test_choice_and_param_values_that_are_code_stay_strings(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    dist = parse_distribution(f"choice(1,{PAYLOAD})")
    assert dist.args == (1, PAYLOAD)
    assert parse_param(f"g.k=1,{PAYLOAD}") == ("g.k", (1, PAYLOAD))
    name, dist = parse_vary(f"g.k=choice({PAYLOAD})")
    assert dist.args == (PAYLOAD,)
    assert not (tmp_path / "PWNED").exists()


#: Calls that run or deserialize code: (module or None for a builtin, name).
EVALUATORS = {(None, "eval"), (None, "exec"), (None, "compile"), (None, "__import__"),
              ("os", "system"), ("os", "popen"), ("pickle", "load"), ("pickle", "loads"),
              ("marshal", "loads"), ("yaml", "load"), ("yaml", "unsafe_load"),
              ("shelve", "open"), ("importlib", "import_module")}


def evaluator_calls(tree: ast.AST):
    """(line, text) of each call in ``tree`` that runs or deserializes code, or passes
    shell=True."""
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        if isinstance(func, ast.Name):
            key = (None, func.id)
        elif isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
            key = (func.value.id, func.attr)
        else:
            key = None
        if key in EVALUATORS:
            yield node.lineno, ast.unparse(func)
        for keyword in node.keywords:
            if keyword.arg == "shell" and not (isinstance(keyword.value, ast.Constant)
                                               and keyword.value.value is False):
                yield node.lineno, f"{ast.unparse(func)}(shell=...)"


def test_the_checker_finds_every_kind_of_evaluator():
    sample = ("eval(x)\nexec(y)\n__import__(z)\nos.system(c)\npickle.loads(b)\n"
              "yaml.load(s)\nsubprocess.run(c, shell=True)\nimportlib.import_module(m)\n"
              "subprocess.run([c], shell=False)\nliteral = 'eval(x)'\n")
    assert [line for line, _ in evaluator_calls(ast.parse(sample))] == [1, 2, 3, 4, 5, 6, 7, 8]


def test_no_source_file_calls_an_evaluator():
    files = sorted((ROOT / "src" / "ehst").rglob("*.py")) + sorted((ROOT / "fmus").glob("*.py"))
    assert len(files) > 40  # the package and the FMU scripts were found
    found = [f"{path.relative_to(ROOT)}:{line}: {text}" for path in files
             for line, text in evaluator_calls(ast.parse(path.read_text(encoding="utf-8")))]
    assert found == []
