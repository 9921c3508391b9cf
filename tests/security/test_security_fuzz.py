"""Property-based fuzzing (hypothesis) of the scenario loader, the record readers and
``ehst run``: whatever the input, the only exceptions are the project's input-error types,
each problem one line naming the file (or option) and the key; the CLI exits 2 with
``ehst: error:`` lines and no traceback.

Deterministic and bounded: ``derandomize=True`` (the same examples on every run, so CI is
reproducible), no example database, a fixed number of examples per test.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ehst.control.records import read_at2, read_csv_record, read_record
from ehst.control.validation import RecordError
from ehst.scenario.errors import ScenarioError
from ehst.scenario.loader import load_scenario, scenario_from_dict

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[2]
REAL_TEXTS = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "scenarios").glob("*.toml"))]
REAL_AT2 = sorted((ROOT / "tests" / "data" / "elcentro-1940").glob("*.AT2"))


def fuzz(examples: int) -> settings:
    """Deterministic, bounded settings: ``examples`` examples, the same on every run."""
    return settings(max_examples=examples, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow, HealthCheck.filter_too_much])


#: Values a TOML file can hold (tomllib's data model), nested a little.
TOML_SCALARS = (st.booleans() | st.integers(-(2**63), 2**63 - 1) | st.floats()
                | st.text(max_size=40) | st.dates() | st.datetimes() | st.times())
TOML_VALUES = st.recursive(TOML_SCALARS, lambda inner: st.lists(inner, max_size=4)
                           | st.dictionaries(st.text(max_size=12), inner, max_size=4),
                           max_leaves=12)


def assert_clean_problems(error: ScenarioError, source: str) -> None:
    """Every problem of ``error`` is one line that names ``source`` (or an option) and a key."""
    assert error.problems
    for problem in error.problems:
        line = str(problem)
        assert line.splitlines() == [line], line
        assert line.startswith(f"{source}: ") or problem.source.startswith("--"), line
        key, _, message = line[len(problem.source) + 2:].partition(": ")
        assert key and message, line  # '""' for TOML's empty key


def load_or_refuse(path: Path) -> None:
    try:
        load_scenario(path)
    except ScenarioError as error:
        assert_clean_problems(error, str(path))


def mutate_text(data, text: str) -> str:
    """``text`` with a few random slices deleted, replaced or duplicated."""
    for _ in range(data.draw(st.integers(1, 3), label="edits")):
        start = data.draw(st.integers(0, len(text)), label="start")
        end = data.draw(st.integers(start, min(len(text), start + 40)), label="end")
        kind = data.draw(st.sampled_from(["delete", "replace", "duplicate"]), label="kind")
        if kind == "delete":
            text = text[:start] + text[end:]
        elif kind == "replace":
            text = text[:start] + data.draw(st.text(max_size=20), label="new") + text[end:]
        else:
            text = text[:end] + text[start:end] + text[end:]
    return text


def mutate_structure(data, raw: dict) -> dict:
    """``raw`` with one node (reached by a random walk) replaced, deleted or extended."""
    parent, key, node = None, None, raw
    for _ in range(6):
        children = (list(node) if isinstance(node, dict) else
                    list(range(len(node))) if isinstance(node, list) else [])
        if not children or data.draw(st.booleans(), label="stop here"):
            break
        parent, key = node, data.draw(st.sampled_from(children), label="child")
        node = parent[key]
    action = data.draw(st.sampled_from(["replace", "delete", "add"]), label="action")
    if action == "add" and isinstance(node, dict):
        node[data.draw(st.text(max_size=12), label="new key")] = data.draw(TOML_VALUES)
    elif action == "add" and isinstance(node, list):
        node.append(data.draw(TOML_VALUES, label="new item"))
    elif action == "delete" and parent is not None:
        del parent[key]
    elif parent is not None:
        parent[key] = data.draw(TOML_VALUES, label="new value")
    return raw


# ---------------------------------------------------------------------- scenario loader
@fuzz(150)
@given(text=st.text(max_size=300))
def test_random_text_is_loaded_or_refused_cleanly(tmp_path, text):
    path = tmp_path / "random.toml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    load_or_refuse(path)


@fuzz(60)
@given(data=st.binary(max_size=300))
def test_random_bytes_are_loaded_or_refused_cleanly(tmp_path, data):
    path = tmp_path / "bytes.toml"
    path.write_bytes(data)
    load_or_refuse(path)


@fuzz(200)
@given(data=st.data(), which=st.integers(0, len(REAL_TEXTS) - 1))
def test_mutated_real_scenario_text_is_loaded_or_refused_cleanly(tmp_path, data, which):
    path = tmp_path / "mutated.toml"
    path.write_text(mutate_text(data, REAL_TEXTS[which]), encoding="utf-8",
                    errors="surrogatepass")
    load_or_refuse(path)


@fuzz(250)
@given(data=st.data(), which=st.integers(0, len(REAL_TEXTS) - 1))
def test_mutated_real_scenario_structures_are_checked_cleanly(tmp_path, data, which):
    raw = mutate_structure(data, tomllib.loads(REAL_TEXTS[which]))
    try:
        scenario_from_dict(raw, source="fuzz.toml", base_dir=tmp_path)
    except ScenarioError as error:
        assert_clean_problems(error, "fuzz.toml")


# ---------------------------------------------------------------------- record readers
def read_or_refuse(path: Path, reader=read_record) -> None:
    try:
        reader(path)
    except RecordError as error:
        line = str(error)
        assert line.splitlines() == [line] and line.startswith(f"{path}: "), line


@fuzz(120)
@given(data=st.binary(max_size=400), suffix=st.sampled_from([".AT2", ".csv"]))
def test_random_bytes_as_a_record_are_read_or_refused_cleanly(tmp_path, data, suffix):
    path = tmp_path / f"record{suffix}"
    path.write_bytes(data)
    read_or_refuse(path)


@fuzz(120)
@given(data=st.data())
def test_mutated_at2_headers_are_read_or_refused_cleanly(tmp_path, data):
    lines = REAL_AT2[0].read_text(encoding="utf-8").splitlines()[:40]  # 4 header + 36 rows
    npts = data.draw(st.integers(-5, 10**7) | st.just(36 * 5), label="npts")
    dt = data.draw(st.floats() | st.sampled_from(["0.01", "1.2.3", "1D-2", "-0", ".", "e5"]),
                   label="dt")
    lines[3] = data.draw(st.sampled_from([
        f"NPTS= {npts}, DT= {dt} SEC", f"NPTS={npts} DT={dt}", f"npts = {npts}, dt = {dt}",
        mutate_text(data, lines[3])]), label="line 4")
    if data.draw(st.booleans(), label="mutate body"):
        lines[4:] = mutate_text(data, "\n".join(lines[4:])).splitlines()
    path = tmp_path / "mutated.AT2"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8", errors="surrogatepass")
    read_or_refuse(path, read_at2)


@fuzz(80)
@given(rows=st.lists(st.tuples(st.floats(), st.floats()), max_size=12),
       header=st.sampled_from(["", "time,acc\n", "# comment\n"]))
def test_random_csv_records_are_read_or_refused_cleanly(tmp_path, rows, header):
    path = tmp_path / "record.csv"
    path.write_text(header + "".join(f"{t!r},{a!r}\n" for t, a in rows), encoding="utf-8")
    read_or_refuse(path, read_csv_record)


# ---------------------------------------------------------------------- ehst run
BASE = """[simulation]
stop_time = 0.01
step_size = 0.001
[components.src]
fmu = "{CosimCounter}"
[components.g]
fmu = "{CosimGain}"
parameters = {{ k = 3.0 }}
[[connections]]
from = "src.y"
to = "g.u"
[record]
variables = ["g.y"]
"""
MARKER = "\n[fuzz_marker]\n"  # an unknown top-level table: no fuzzed file ever runs


def fuzzed_scenario(data, test_fmus, folder: Path) -> Path:
    text = BASE.format(**{k: v.as_posix() for k, v in test_fmus.items()})
    path = folder / "fuzzed.toml"
    path.write_text(mutate_text(data, text) + MARKER, encoding="utf-8", errors="surrogatepass")
    return path


def assert_refused(code: int, err: str, path: Path) -> None:
    assert code == 2, err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert lines and all(line.startswith(f"ehst: error: {path}: ") for line in lines), err


@fuzz(30)
@given(data=st.data())
def test_ehst_run_on_a_fuzzed_file_exits_2_with_error_lines(tmp_path, test_fmus, ehst_cli,
                                                            data):
    path = fuzzed_scenario(data, test_fmus, tmp_path)
    ran = ehst_cli("run", path, "--out", tmp_path / "out")
    assert_refused(ran.code, ran.err, path)
    assert not (tmp_path / "out").exists()


@fuzz(3)
@given(data=st.data())
@pytest.mark.subprocess
def test_the_ehst_process_on_a_fuzzed_file_exits_2_without_traceback(tmp_path, test_fmus,
                                                                     data):
    path = fuzzed_scenario(data, test_fmus, tmp_path)
    done = subprocess.run([sys.executable, "-m", "ehst.cli", "run", str(path), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert_refused(done.returncode, done.stderr, path)
    assert done.stdout == ""


# ---------------------------------------------------------------------- ehst run, reaching runs
#: the fuzzed runs' length, held by --set whatever the fuzz did to these keys: at most 10 steps
BOUNDED = ["--set", "simulation.stop_time=0.01", "--set", "simulation.step_size=0.001"]


def test_ehst_run_on_fuzzed_unmarked_files_runs_or_refuses_cleanly(tmp_path, test_fmus,
                                                                   ehst_cli):
    # The same edits of the base scenario as above but without the marker table, so an edit
    # that leaves a valid scenario (a changed gain or record interval, a deleted record
    # list, an edit inside a comment-free value) goes through resolve_system and the master.
    # Exit 0 (ran), 2 (refused, every line "ehst: error:") or 3 (an interlock, e.g. a
    # non-finite gain) are all clean; a traceback or any other code is not.
    text = BASE.format(**{k: v.as_posix() for k, v in test_fmus.items()})
    codes, examples = [], iter(range(10**6))

    @fuzz(25)
    @given(data=st.data())
    def run_one(data):
        folder = tmp_path / str(next(examples))
        folder.mkdir()
        path = folder / "fuzzed.toml"
        path.write_text(mutate_text(data, text), encoding="utf-8", errors="surrogatepass")
        ran = ehst_cli("run", path, "--out", folder / "out", *BOUNDED)
        codes.append(ran.code)
        assert ran.code in (0, 2, 3), ran.err
        assert "Traceback" not in ran.err
        if ran.code == 0:
            rows = (folder / "out" / "results.csv").read_text().splitlines()
            assert len(rows) == 1 + 11 and rows[0].startswith("time")  # t = 0 .. 0.01 s
        else:
            lines = ran.err.splitlines()
            assert lines and all(line.startswith("ehst: error: ") for line in lines), ran.err

    run_one()
    assert len(codes) >= 25
    assert codes.count(0) >= 3 and codes.count(2) >= 3, codes  # both sides were reached
