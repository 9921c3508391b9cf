"""Sizes and counts of untrusted input are bounded: each refusal is one line naming the file,
the key, the limit and the EHST_MAX_* variable that raises it, before any FMU is loaded."""

from __future__ import annotations

import pytest
from cosim_testkit import COUNTER_GAIN_SCENARIO

from ehst.control.records import MAX_RECORD_BYTES, read_at2, read_csv_record
from ehst.control.validation import RecordError
from ehst.scenario.errors import ScenarioError
from ehst.scenario.loader import load_scenario
from ehst.sweep.spec import SweepError, parse_distribution, run_table

BASE = COUNTER_GAIN_SCENARIO


def problems_of(path, overrides=()):
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path, overrides)
    return [str(p) for p in caught.value.problems]


def test_a_trillion_steps_are_refused_naming_the_limit_and_its_variable(scenario_file):
    path = scenario_file(BASE.replace("stop_time = 0.01", "stop_time = 1e6")
                         .replace("step_size = 0.001", "step_size = 1e-6"))
    assert problems_of(path) == [
        f"{path}: simulation.step_size: (stop_time - start_time) / step_size = 1e+12 "
        "communication steps: more than the limit of 10000000 (set EHST_MAX_STEPS to allow "
        "more)"]


def test_the_step_limit_can_be_raised_by_the_operator(scenario_file, monkeypatch):
    path = scenario_file(BASE.replace("stop_time = 0.01", "stop_time = 20.0")
                         .replace("step_size = 0.001", "step_size = 1e-6"))  # 2e7 steps
    assert "EHST_MAX_STEPS" in problems_of(path)[0]
    monkeypatch.setenv("EHST_MAX_STEPS", "20_000_000")
    assert load_scenario(path).simulation.n_steps == 20_000_000


def test_overflowing_times_are_refused_not_crashed(scenario_file):
    path = scenario_file(BASE.replace("stop_time = 0.01", "stop_time = 1.7e308\n"
                                      "start_time = -1.7e308"))
    assert problems_of(path) == [
        f"{path}: simulation.step_size: (stop_time - start_time) / step_size = (1.7e+308 - "
        "-1.7e+308) / 0.001 is not a finite number of steps"]
    path = scenario_file(BASE.replace("[record]", "[record]\ninterval = 1e308"))  # / 0.001
    assert any("record.interval: expected a positive whole multiple" in p
               for p in problems_of(path))


def test_the_recorder_size_is_bounded_before_a_run(scenario_file, monkeypatch):
    from ehst.cosim.system import resolve_system

    monkeypatch.setenv("EHST_MAX_RECORD_VALUES", "20")
    path = scenario_file(BASE)  # 11 rows x (time + g.y) = 22 values
    with pytest.raises(ScenarioError) as caught:
        resolve_system(load_scenario(path))
    assert str(caught.value) == (
        f"{path}: record: 11 rows x 2 columns = 22 recorded values (rows x columns): more "
        "than the limit of 20 (set EHST_MAX_RECORD_VALUES to allow more)")


def test_the_scenario_file_size_is_bounded(tmp_path, monkeypatch):
    path = tmp_path / "big.toml"
    path.write_text("# padding\n" * 200, encoding="utf-8")
    monkeypatch.setenv("EHST_MAX_SCENARIO_BYTES", "1000")
    assert problems_of(path) == [
        f"{path}: (file): 2000 bytes in the scenario file: more than the limit of 1000 (set "
        "EHST_MAX_SCENARIO_BYTES to allow more)"]


def test_binary_and_deeply_nested_files_are_one_line(tmp_path):
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"[simulation]\nstop_time = \xff\xfe\n")
    assert problems_of(binary) == [f"{binary}: (file): not UTF-8 text: byte 0xff at offset 25"]
    nested = tmp_path / "nested.toml"
    nested.write_text("a = " + "[" * 5000 + "]" * 5000, encoding="utf-8")
    assert problems_of(nested) == [f"{nested}: (file): arrays or inline tables nested too "
                                   "deeply"]
    dotted = tmp_path / "dotted.toml"  # tomllib reads it; the copy of the dict would recurse
    dotted.write_text("[" + ".".join(["t"] * 3000) + "]\n", encoding="utf-8")
    (problem,) = problems_of(dotted)
    assert problem.startswith(f"{dotted}: t.t.t.t.") and problem.endswith(
        ": tables and arrays nested more than 32 deep")


@pytest.mark.parametrize("edit,key,message", [
    (lambda t: t.replace('variables = ["g.y"]', 'variables = ["g.y"]\nx = "' + "a" * 5000
                         + '"'), "record.x", "a string of 5000 characters: more than the limit "
     "of 4096 (set EHST_MAX_STRING_LENGTH to allow more)"),
    (lambda t: t + "[components.g.parameters]\nk = [" + "1," * 100_001 + "]\n",
     "components.g.parameters.k", "an array of 100001 array elements: more than the limit of "
     "100000 (set EHST_MAX_ARRAY_LENGTH to allow more)"),
    (lambda t: t + "".join(f"[components.c{i}]\nfmu = 'x'\n" for i in range(1001)),
     "components", "1003 components: more than the limit of 1000 (set EHST_MAX_COMPONENTS to "
     "allow more)"),
], ids=["string", "array", "components"])
def test_lengths_and_counts_are_bounded(scenario_file, edit, key, message):
    path = scenario_file(edit(BASE))
    assert problems_of(path) == [f"{path}: {key}: {message}"]


def test_a_hostile_key_stays_one_short_line(scenario_file):
    path = scenario_file(BASE + '[components."evil\\nline' + "x" * 3000 + '"]\nfmu = "y"\n')
    (problem,) = problems_of(path)
    assert "\n" not in problem and "evil\\nline" in problem and len(problem) < 600


def test_many_problems_are_shown_capped(scenario_file):
    path = scenario_file(BASE.replace("[simulation]", "[simulation]\n" + "".join(
        f"k{i} = 1\n" for i in range(80))))
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    assert len(caught.value.problems) == 80
    lines = str(caught.value).splitlines()
    assert len(lines) == 51 and lines[-1] == f"{path}: (30 more problems not shown)"


# ---------------------------------------------------------------------- records
def write(tmp_path, text, name="r.AT2"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


HEADER = "PEER\ntest\nACCELERATION IN G\n"


@pytest.mark.parametrize("line4,message", [
    ("NPTS= 2000000, DT= .01 SEC", r"line 4: 2000000 samples: more than the limit of 1000000"),
    ("NPTS= 2, DT= 1e-9 SEC", r"line 4: sample interval 1e-09 s: expected 0.0001 s <= dt <= "
     r"1 s"),
    ("NPTS= 2, DT= 10 SEC", r"sample interval 10.0 s: expected"),
    ("NPTS= 2, DT= 1.2.3 SEC", r"line 4: DT '1.2.3' is not a number"),
    ("NPTS= " + "9" * 5000 + ", DT= .01", r"line 4: 1000001 samples: more than the limit"),
], ids=["npts", "tiny-dt", "huge-dt", "bad-dt", "npts-digits"])
def test_absurd_at2_headers_are_refused(tmp_path, line4, message):
    path = write(tmp_path, HEADER + line4 + "\n1 2\n")
    with pytest.raises(RecordError, match=message) as caught:
        read_at2(path)
    assert str(caught.value).startswith(f"{path}: ") and "\n" not in str(caught.value)


def test_record_file_size_and_quoted_tokens_are_bounded(tmp_path):
    big = tmp_path / "big.csv"
    with open(big, "wb") as handle:
        handle.truncate(MAX_RECORD_BYTES + 1)  # sparse: no real disk use
    with pytest.raises(RecordError, match=rf"big.csv: more than {MAX_RECORD_BYTES} bytes"):
        read_csv_record(big)
    path = write(tmp_path, HEADER + "NPTS= 2, DT= .01\n1 " + "x" * 10_000 + "\n")
    with pytest.raises(RecordError, match=r"line 5: 'xxx+\.\.\. is not a number") as caught:
        read_at2(path)
    assert len(str(caught.value)) < 200
    path = write(tmp_path, "time,acc\n0,1\n1e-9,2\n", "fast.csv")
    with pytest.raises(RecordError, match=r"sample interval 1e-09 s: expected 0.0001 s"):
        read_csv_record(path)


# ---------------------------------------------------------------------- sweeps
def test_sweep_size_is_bounded_before_any_sample_is_drawn(monkeypatch):
    grid = [("g.k", tuple(range(1000))), ("g.m", tuple(range(1000)))]
    with pytest.raises(SweepError, match=r"the sweep asks for 1000000 runs: more than the "
                       r"limit of 100000 \(set EHST_MAX_SWEEP_RUNS to allow more\)"):
        run_table(grid=grid)
    vary = [("g.k", parse_distribution("uniform(1,2)"))]
    with pytest.raises(SweepError, match=r"asks for 1000000000000 runs"):
        run_table(vary=vary, samples=10**12)  # refused before drawing 1e12 numbers
    monkeypatch.setenv("EHST_MAX_SWEEP_RUNS", "3")
    assert len(run_table(grid=[("g.k", (1, 2, 3))])) == 3
