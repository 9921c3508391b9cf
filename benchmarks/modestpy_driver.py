"""ModestPy's side of benchmarks/identify_vs_modestpy.py: runs in ModestPy's own venv
(benchmarks/modestpy_env.sh), never in ehst's, and imports nothing from ehst.

    python modestpy_driver.py JOB.json

JOB.json holds ``fmu`` (EhstPlant.fmu), ``data`` (the recorded test's CSV: ``time``,
``i_valve[k]``, ``i_offset[k]`` and the readings), ``inputs`` and ``outputs`` (column
names: the FMU's input and output ports), ``est`` ({name: [initial, low, high]}),
``workdir``, ``methods``, ``modestga_opts``, ``ps_opts`` and ``ftype``. ModestPy simulates
the FMU open loop on the recorded inputs (fmpy.simulate_fmu, one communication step per
sample) and fits the outputs.

Writes into ``workdir``: ModestPy's own files (final.csv, summary_1.csv, figures),
``evaluations.jsonl`` (one line per simulation, from every GA worker: pid, start and end
time, the parameters and, once computed, the cost; a ``{"phase": "PS"}`` line where the
pattern search starts), and ``modestpy_result.json`` with the
final estimates, the estimates at the end of the GA, the wall time and the simulation count.
The evaluation log is what the benchmark reads when it stops ModestPy at its wall budget.

    python modestpy_driver.py REPLAY.json

REPLAY.json holds ``fmu``, ``data``, ``inputs``, ``workdir`` and ``replay`` ({label:
{parameter: value}}), optionally ``outputs`` and ``ftype``: each set is simulated open loop
on the recorded inputs, as ModestPy does, and ``replay.json`` gets, per label, the stroke
and load-pressure error against the recorded readings (RMS over the record and all
actuators, and the largest at its end) and, given ``outputs``, ModestPy's cost.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import modestpy.estim.ga_parallel.ga_parallel as ga_parallel  # noqa: E402
import modestpy.estim.ps.ps as pattern_search  # noqa: E402
import pandas as pd  # noqa: E402  (after the backend is chosen)
from modestpy import Estimation  # noqa: E402
from modestpy.estim.error import calc_err  # noqa: E402
from modestpy.fmi.model import Model  # noqa: E402

#: the parameters of the simulation in progress in this process (set by the simulate hook)
_LAST = {}


def _log_path() -> Path:
    return Path(os.environ["EHST_MODESTPY_LOG"])


def _append(record: dict) -> None:
    """One line to the evaluation log (O_APPEND: lines of several processes do not mix)."""
    with _log_path().open("a") as handle:
        handle.write(json.dumps(record) + "\n")


def _install_hooks() -> None:
    """Log each simulation and its cost; the optimisation itself is ModestPy's, untouched."""
    simulate = Model.simulate

    def logged_simulate(self, reset=True):
        start = time.time()
        result = simulate(self, reset)
        _LAST.clear()
        _LAST.update(pid=os.getpid(), start=start, end=time.time(),
                     parameters={name: float(pd.Series(value).iloc[0])
                                 for name, value in self.parameters.items()})
        return result

    def logging_cost(module):
        calc_err = module.calc_err

        def logged_calc_err(result, ideal, *args, **kwargs):
            error = calc_err(result, ideal, *args, **kwargs)
            if _LAST:
                _append(dict(_LAST, cost=float(error["tot"])))
                _LAST.clear()
            return error

        module.calc_err = logged_calc_err

    search = pattern_search.PS._search

    def marked_search(self):
        _append({"phase": "PS", "pid": os.getpid(), "start": time.time()})
        return search(self)

    Model.simulate = logged_simulate
    pattern_search.PS._search = marked_search
    logging_cost(ga_parallel)
    logging_cost(pattern_search)


def _frames(job: dict) -> tuple[pd.DataFrame, pd.DataFrame]:
    """ModestPy's ``inp`` and ``ideal``: DataFrames indexed by ``time`` (s)."""
    table = pd.read_csv(job["data"]).set_index("time")
    return table[job["inputs"]], table[job["outputs"]]


def _ga_estimates(workdir: Path, names: list[str]) -> dict | None:
    """The estimates at the GA's last generation, from ModestPy's summary_1.csv."""
    summary_file = workdir / "summary_1.csv"
    if not summary_file.exists():
        return None
    summary = pd.read_csv(summary_file)
    ga_rows = summary[summary["_method_"] == "MODESTGA"]
    if ga_rows.empty:
        return None
    last = ga_rows.iloc[-1]
    return {"estimates": {name: float(last[name]) for name in names},
            "cost": float(last["_error_"])}


def replay(job: dict) -> dict:
    """Open-loop error of each parameter set of ``job["replay"]`` against the readings."""
    model = Model(job["fmu"])
    readings = pd.read_csv(job["data"]).set_index("time")
    model.inputs_from_df(readings[job["inputs"]])
    strokes = [f"x_act[{k}]" for k in range(1, 9)]
    pressures = [f"p_load[{k}]" for k in range(1, 9)]
    fitted = job.get("outputs", [])
    model.specify_outputs(strokes + pressures + fitted)
    errors = {}
    for label, parameters in job["replay"].items():
        model.parameters = {}
        model.parameters_from_df(pd.DataFrame({n: [v] for n, v in parameters.items()}))
        result = model.simulate()
        stroke = result[strokes].to_numpy() - readings[strokes].to_numpy()
        pressure = result[pressures].to_numpy() - readings[pressures].to_numpy()
        errors[label] = {
            "stroke_error_rms_m": float((stroke**2).mean() ** 0.5),
            "stroke_error_end_max_m": float(abs(stroke[-1]).max()),
            "pressure_error_rms_pa": float((pressure**2).mean() ** 0.5),
            "stroke_reading_rms_m": float((readings[strokes].to_numpy() ** 2).mean() ** 0.5),
        }
        if fitted:  # ModestPy's own cost of this parameter set
            errors[label]["cost"] = float(calc_err(result[fitted], readings[fitted],
                                                   ftype=job["ftype"])["tot"])
    return errors


def main(job_file: str) -> int:
    job = json.loads(Path(job_file).read_text())
    workdir = Path(job["workdir"]).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    os.chdir(workdir)  # ModestPy's Model writes tmp_dirs.txt into the working directory
    if "replay" in job:
        errors = replay(job)
        (workdir / "replay.json").write_text(json.dumps(errors, indent=2) + "\n")
        print(json.dumps(errors))
        return 0
    os.environ["EHST_MODESTPY_LOG"] = str(workdir / "evaluations.jsonl")
    _log_path().write_text("")
    _install_hooks()
    inp, ideal = _frames(job)
    est = {name: tuple(bounds) for name, bounds in job["est"].items()}
    started = time.time()
    estimation = Estimation(
        str(workdir), job["fmu"], inp, {}, est, ideal,
        methods=tuple(job["methods"]), modestga_opts=job["modestga_opts"],
        ps_opts=job["ps_opts"], ftype=job["ftype"], default_log=True,
        logfile=str(workdir / "modestpy.log"))
    final = estimation.estimate()
    wall = time.time() - started
    result = {
        "estimates": {name: float(final[name]) for name in est},
        "after_ga": _ga_estimates(workdir, list(est)),
        "wall_time_s": wall,
        "started": started,
        "simulations": sum('"cost"' in line for line in _log_path().open()),
    }
    (workdir / "modestpy_result.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
