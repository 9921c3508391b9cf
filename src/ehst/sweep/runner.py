"""One run of a sweep, as executed in a Dask worker process: load the scenario with the run's
overrides and swaps, check it, co-simulate, score, and write the run's folder."""

from __future__ import annotations

import json
import time as _time
import traceback
from pathlib import Path

from ..files import write_json

ROW_FILE = "row.json"


def flatten(data, prefix: str = "") -> dict:
    """Nested dicts as one level with dotted keys (``pose_error.X.rms``); lists are kept whole
    as JSON text, ``None`` stays ``None``."""
    flat = {}
    if isinstance(data, dict):
        for key, value in data.items():
            flat.update(flatten(value, f"{prefix}.{key}" if prefix else str(key)))
    elif isinstance(data, (list, tuple)):
        flat[prefix] = json.dumps(list(data))
    else:
        flat[prefix] = data
    return flat


def prepare_system(scenario_path, overrides, swaps):
    """The prepared run of one sweep run (:func:`ehst.runs.preparing.prepare`: the checked
    system and the warnings of its swaps; raises ScenarioError)."""
    from ..runs.preparing import prepare

    return prepare(scenario_path, list(overrides), list(swaps))


def run_one(scenario_path: str, overrides, swaps, run_dir: str, keep_results: bool = True) -> dict:
    """Run one co-simulation and return its row (also written to ``run_dir/row.json``).

    Parameters
    ----------
    scenario_path : str
        Scenario TOML file (absolute: workers may run elsewhere).
    overrides : sequence of (str, value)
        ``--set``-style overrides: the sweep's base ones followed by the run's values.
    swaps : sequence of (str, str)
        ``--swap``-style FMU replacements.
    run_dir : str
        The run's folder: ``row.json``, ``run.json``, ``metrics.json``, ``results.csv`` (if
        ``keep_results``), ``traceback.txt`` (an unexpected error).

    Returns
    -------
    dict
        ``status`` ("completed" or "failed"), ``error`` (text or None), ``wall_time_s`` (s),
        ``metrics`` (nested dict of :func:`ehst.analysis.metrics.run_metrics` or None).
        It never raises for a failing run: a failed run is a row with its error.
    """
    from ..cosim.result import Outcome
    from ..runs.single import run_into

    out = Path(run_dir)
    out.mkdir(parents=True, exist_ok=True)
    started = _time.perf_counter()
    row = {"status": "failed", "error": None, "wall_time_s": None, "metrics": None,
           "steps_done": 0}
    # The worker boundary: whatever goes wrong in this run (bad value, FMU failure, a bug)
    # becomes this run's row and never reaches the other runs of the sweep.
    try:
        system = prepare_system(scenario_path, overrides, swaps).system
        finished = run_into(system, out, csv=keep_results)
        with finished.result as result:
            row["steps_done"] = result.steps
            row["sim_wall_time_s"] = result.wall_time
            if result.outcome is Outcome.COMPLETED:
                row["metrics"], row["status"] = finished.metrics, "completed"
            else:
                row["error"] = finished.reason()
    except Exception as error:  # noqa: BLE001 - see the comment above the try
        row["error"] = f"{type(error).__name__}: {error}".strip()
        (out / "traceback.txt").write_text(traceback.format_exc(), encoding="utf-8")
    row["wall_time_s"] = _time.perf_counter() - started
    write_json(out / ROW_FILE, row)
    return row


def finished_row(run_dir: Path) -> dict | None:
    """The row of a completed earlier run in ``run_dir``, or None (missing, failed, corrupt)."""
    try:
        row = json.loads((run_dir / ROW_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return row if isinstance(row, dict) and row.get("status") == "completed" else None


