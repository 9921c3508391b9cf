"""Reading an output folder of ``ehst run``, ``compare``, ``sweep``, ``iterate`` or
``identify``: which kind it is and its JSON files, checked enough that the report can rely
on them."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from .model import NotAnOutputFolder

#: the file that marks each kind of output folder, most specific first
MARKERS = (("identification", "identification.json"), ("iteration", "iteration.json"),
           ("sweep", "sweep.json"), ("comparison", "comparison.json"), ("run", "run.json"))


_JSON_NAMES = {dict: "object", list: "array", str: "string", int: "number", float: "number",
               bool: "boolean", type(None): "null"}


@dataclass(frozen=True)
class RunFiles:
    """One run's folder: its label, ``run.json`` (dict) and ``metrics.json`` (dict or None)."""

    label: str
    folder: Path
    outcome: dict
    metrics: dict | None


@dataclass(frozen=True)
class OutputFolder:
    """An output folder: its ``kind`` (see :data:`MARKERS`), its runs (label -> RunFiles;
    a comparison's in ``--controllers`` order), and the comparison, sweep or iteration
    record of its kind (or None)."""

    kind: str
    path: Path
    runs: dict[str, RunFiles]
    record: dict | None


def read_folder(path: Path) -> OutputFolder:
    """The output folder at ``path``; NotAnOutputFolder (one line) if it is none."""
    path = Path(path)
    if not path.is_dir():
        raise NotAnOutputFolder(f"{path}: no such folder (expected the --out folder of an "
                                "ehst run, compare, sweep, iterate or identify)")
    kind = next((kind for kind, name in MARKERS if (path / name).is_file()), None)
    if kind is None:
        raise NotAnOutputFolder(f"{path}: not an ehst output folder (no run.json, "
                                "comparison.json, sweep.json, iteration.json or "
                                "identification.json in it)")
    record = None if kind == "run" else read_json(path / dict(MARKERS)[kind], dict)
    if kind == "comparison":
        runs = _comparison_runs(path, record)
    elif (path / "run.json").is_file():
        runs = {"Response": read_run(path, "Response")}
    else:
        runs = {}
    return OutputFolder(kind, path, runs, record)


def read_run(folder: Path, label: str) -> RunFiles:
    """The run in ``folder`` (its run.json must exist)."""
    outcome = read_json(folder / "run.json", dict)
    if "status" not in outcome:
        raise NotAnOutputFolder(f"{folder / 'run.json'}: not the run.json of an ehst run "
                                "(no 'status')")
    metrics_path = folder / "metrics.json"
    metrics = read_json(metrics_path, dict) if metrics_path.is_file() else None
    return RunFiles(label, folder, outcome, metrics)


def read_json(path: Path, expected: type):
    """The JSON value in ``path``, of type ``expected``; NotAnOutputFolder otherwise."""
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as error:
        raise NotAnOutputFolder(f"{path}: not readable as JSON ({error})") from None
    if not isinstance(value, expected):
        raise NotAnOutputFolder(f"{path}: expected a JSON {_JSON_NAMES[expected]}, got "
                                f"{_JSON_NAMES.get(type(value), type(value).__name__)}")
    return value


def _comparison_runs(path: Path, comparison: dict) -> dict[str, RunFiles]:
    """The runs of a comparison: its sub-folders holding a run.json, those of
    comparison.json first (in its order), labelled by their controller's model name."""
    names = [name for name in comparison if (path / name / "run.json").is_file()]
    names += sorted(p.name for p in path.iterdir() if (p / "run.json").is_file()
                    and p.name not in comparison)
    runs = {}
    for name in names:
        run = read_run(path / name, name)
        label = _controller_model(run.outcome) or name
        runs[name] = RunFiles(label, run.folder, run.outcome, run.metrics)
    return runs


def _controller_model(outcome: dict) -> str | None:
    component = (outcome.get("components") or {}).get("controller") or {}
    return component.get("model") if isinstance(component, dict) else None
