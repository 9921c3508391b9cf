"""``ehst identify`` beside ModestPy, the generic FMI identification tool, on one recorded test.

The "real" table is EhstPlant with known, non-default parameters (TRUTH). Its lab test is
``ehst run scenarios/lab_random.toml`` (AISMC in the lab loop: one sample of latency, the
Sensor's noisy, quantised strokes and accelerations, the velocity estimator, the pressure
stabilizer) for the first DURATION s, recording the valve currents and the readings. A
differential-pressure transducer's reading is made from the plant's load pressure here
(white noise PRESSURE_NOISE_RMS, a 16-bit ADC over +-PRESSURE_FULL_SCALE), as the Sensor
FMU has no pressure channel. Both tools get the same CSV (OUT/data.csv: time, i_valve[k],
i_offset[k], x_act[k], a_act[k], p_load[k]) and start from the same nominal table
(SCENARIO's plant: the FMU's defaults).

* ehst: ``ehst identify OUT/data.csv --scenario SCENARIO --out OUT/ehst --parameters ...``.
* ModestPy: its default pipeline (the parallel GA ``MODESTGA``, then pattern search ``PS``),
  run by benchmarks/modestpy_driver.py in ModestPy's own venv (benchmarks/modestpy_env.sh),
  on EhstPlant.fmu simulated open loop on the recorded i_valve and i_offset, fitting
  x_act, p_load and a_act with its NRMSE cost (its docs' advice for several outputs of
  different units), bounds [initial/2, 2 initial] for every parameter. Budget: ModestPy's
  own defaults (GA: 50 generations of 30; PS: 500 iterations, relative step 0.02), on
  WORKERS processes, stopped at --budget-s of wall time if it has not finished; then its
  estimates are the best point it had evaluated (what its PS would return: it only ever
  moves to a better point), read from its evaluation log.

    bash benchmarks/modestpy_env.sh
    python benchmarks/identify_vs_modestpy.py --out out/identify_vs_modestpy
    python benchmarks/identify_vs_modestpy.py --generations 1 --pop-size 8 --ps-maxiter 1 \\
        --out out/ivm-smoke                                      # pipeline check only
    python benchmarks/identify_vs_modestpy.py --out out/identify_vs_modestpy --replay-only

Prints the table (truth, each tool's estimate and error, wall times) and the open-loop
replay of the initial, true and identified parameter sets as ModestPy simulates them (their
stroke and pressure errors and ModestPy's cost of each; ``--replay-only`` redoes that for
a finished OUT), and writes it all to OUT/benchmark.json. Run nothing else heavy beside
it: the wall times are the figures. Results measured: docs/identification.md, "Beside ModestPy".
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
LAB_SCENARIO = ROOT / "scenarios" / "lab_random.toml"
SCENARIO = ROOT / "scenarios" / "paper_random.toml"
DRIVER = Path(__file__).resolve().parent / "modestpy_driver.py"
MODESTPY_PYTHON = Path.home() / ".cache" / "ehst" / "modestpy-venv" / "bin" / "python"

#: the "real" table: every identified parameter off its nominal value (nominal in comments)
TRUTH = {
    "bulk_modulus": 6.3e8,          # 7e8 Pa: -10 %, warmer oil, more air
    "rated_flow": 6.0e-3,           # 6.667e-3 m3/s: -10 %, worn valves
    "leakage_coefficient": 3e-12,   # 2e-12 m3/(s Pa): +50 %, worn seals
    "dead_zone": 0.0065,            # 0.005: +30 %
    "viscous_damping": 2600.0,      # 2000 N s/m: +30 %
    "coulomb_friction": 195.0,      # 150 N: +30 %
    "stribeck_friction": 130.0,     # 100 N: +30 %
    "payload_mass": 1100.0,         # 1000 kg: +10 %
}
#: the lab's readings (recorded column of the lab scenario -> the signal's name in data.csv)
READINGS = {"i_valve": "plant.i_valve", "i_offset": "plant.i_offset",
            "x_act": "sensor.x_meas", "a_act": "sensor.a_meas", "p_load": "plant.p_load"}
#: a table that differs from the model in what is not identified: the truth, but one valve
#: (z1's) with 2 % less flow gain than the other seven (replayed only: what such a
#: difference does to the open-loop simulation)
MISMATCH = {"weak_valve": 5, "weak_flow_factor": 0.98}
MISMATCH_LABEL = "truth, z1's valve 2 % weaker"
PRESSURE_NOISE_RMS = 20e3        # Pa: a 35-MPa differential transducer's 0.06 % of range
PRESSURE_FULL_SCALE = 35e6       # Pa; the 16-bit ADC's step is 2 x 35 MPa / 2^16 = 1068 Pa
PRESSURE_SEED = 31
ACTUATORS = range(1, 9)
MODESTPY_OUTPUTS = ("x_act", "p_load", "a_act")


def _run(command: list[str], log: Path) -> float:
    """Run ``command`` (output to ``log``), return its wall time (s); exit on failure."""
    started = time.perf_counter()
    with log.open("w") as handle:
        code = subprocess.call(command, stdout=handle, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - started
    if code != 0:
        sys.exit(f"identify_vs_modestpy: {shlex.join(command)} failed ({code}); see {log}")
    return wall


def record_test(ehst: str, out: Path, duration: float) -> Path:
    """The lab test on the "real" table; returns OUT/data.csv (the readings, see above)."""
    record = out / "record"
    sets = [f"plant.{name}={value!r}" for name, value in TRUTH.items()]
    sets += [f"simulation.stop_time={duration}",
             "record.variables=" + json.dumps(sorted(set(READINGS.values())))]
    command = [ehst, "run", str(LAB_SCENARIO), "--out", str(record)]
    for item in sets:
        command += ["--set", item]
    _run(command, out / "record.log")
    recorded = np.genfromtxt(record / "results.csv", delimiter=",", names=True,
                             deletechars="")
    columns = {"time": recorded["time"]}
    noise = np.random.default_rng(PRESSURE_SEED)
    lsb = 2.0 * PRESSURE_FULL_SCALE / 2**16
    for signal_name, source in READINGS.items():
        for k in ACTUATORS:
            values = recorded[f"{source}[{k}]"]
            if signal_name == "p_load":
                values = np.round((values + noise.normal(0.0, PRESSURE_NOISE_RMS,
                                                         values.size)) / lsb) * lsb
            columns[f"{signal_name}[{k}]"] = values
    data = out / "data.csv"
    np.savetxt(data, np.column_stack(list(columns.values())), delimiter=",",
               header=",".join(columns), comments="", fmt="%.12g")
    return data


def initial_values(scenario: Path) -> dict[str, float]:
    """The identified parameters' values in ``scenario``'s plant (else the FMU defaults)."""
    from ehst.physics.parameters import PlantParameters
    from ehst.scenario.loader import load_scenario

    plant = load_scenario(scenario).component("plant").parameters
    defaults = PlantParameters()
    return {name: float(plant.get(name, getattr(defaults, name))) for name in TRUTH}


def run_ehst(ehst_identify: str, data: Path, out: Path) -> dict:
    """``ehst identify``: its estimates (None where it reports none) and wall time."""
    folder = out / "ehst"
    command = [ehst_identify, "identify", str(data), "--scenario", str(SCENARIO),
               "--out", str(folder), "--parameters", ",".join(TRUTH)]
    wall = _run(command, out / "ehst.log")
    found = json.loads((folder / "identification.json").read_text())["parameters"]
    return {"command": shlex.join(command), "wall_time_s": wall,
            "estimates": {name: found[name].get("estimate") for name in TRUTH},
            "notes": {name: found[name]["note"] for name in TRUTH if "note" in found[name]}}


def modestpy_job(fmu: Path, data: Path, out: Path, initial: dict, args) -> Path:
    """The driver's JOB.json: ModestPy's inputs, outputs, bounds and budget."""
    job = {
        "fmu": str(fmu), "data": str(data), "workdir": str(out / "modestpy"),
        "inputs": [f"{s}[{k}]" for s in ("i_valve", "i_offset") for k in ACTUATORS],
        "outputs": [f"{s}[{k}]" for s in MODESTPY_OUTPUTS for k in ACTUATORS],
        "est": {name: [value, value / 2.0, value * 2.0] for name, value in initial.items()},
        "methods": ["MODESTGA", "PS"], "ftype": "NRMSE",
        "modestga_opts": {"workers": args.workers, "generations": args.generations,
                          "pop_size": args.pop_size},
        "ps_opts": {"maxiter": args.ps_maxiter},
    }
    path = out / "modestpy_job.json"
    path.write_text(json.dumps(job, indent=2) + "\n")
    return path


def run_modestpy(python: Path, job: Path, out: Path, budget: float) -> dict:
    """The driver in ModestPy's venv, stopped (its process group) at ``budget`` s."""
    command = [str(python), str(DRIVER), str(job)]
    started = time.perf_counter()
    with (out / "modestpy.log").open("w") as handle:
        process = subprocess.Popen(command, stdout=handle, stderr=subprocess.STDOUT,
                                   start_new_session=True)
        try:
            code = process.wait(timeout=budget)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGTERM)
            process.wait()
            code = None
    wall = time.perf_counter() - started
    if code not in (None, 0):
        sys.exit(f"identify_vs_modestpy: ModestPy failed ({code}); see {out / 'modestpy.log'}")
    summary = evaluation_summary(out / "modestpy" / "evaluations.jsonl")
    result = {"command": shlex.join(command), "wall_time_s": wall,
              "finished": code == 0, **summary}
    if code == 0:
        finished = json.loads((out / "modestpy" / "modestpy_result.json").read_text())
        result["estimates"] = finished["estimates"]
    return result


def evaluation_summary(log: Path) -> dict:
    """From the driver's evaluation log: the best point (of all, and of the GA alone),
    the number of simulations, the PS iterations begun and the cost of one simulation."""
    lines = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    ps_start = next((e["start"] for e in lines if e.get("phase") == "PS"), float("inf"))
    evaluations = [e for e in lines if "cost" in e]
    ga = [e for e in evaluations if e["start"] < ps_start]
    ps = [e for e in evaluations if e["start"] >= ps_start]
    best = min(evaluations, key=lambda e: e["cost"])
    names = list(TRUTH)
    return {
        "estimates": {n: best["parameters"][n] for n in names},
        "best_cost": best["cost"],
        "after_ga": ({n: min(ga, key=lambda e: e["cost"])["parameters"][n] for n in names}
                     if ga else None),
        "simulations": len(evaluations), "ga_simulations": len(ga),
        "ps_simulations": len(ps),
        # the PS evaluates its start point, then each parameter +- one step per iteration
        "ps_iterations_begun": -(-max(len(ps) - 1, 0) // (2 * len(names))),
        "simulation_s_median": _median_duration(evaluations),
        "ga_simulation_s_median": _median_duration(ga),
        "ps_simulation_s_median": _median_duration(ps),
    }


def _median_duration(evaluations: list[dict]):
    """Median wall time (s) of one simulation in ``evaluations``, None if there are none."""
    return statistics.median(e["end"] - e["start"] for e in evaluations) if evaluations else None


def replay_errors(python: Path, job: Path, sets: dict[str, dict], out: Path) -> dict:
    """Open-loop replay (as ModestPy simulates) of each parameter set: errors per label."""
    replay = {key: value for key, value in json.loads(job.read_text()).items()
              if key in ("fmu", "data", "inputs", "outputs", "ftype", "workdir")}
    replay["replay"] = sets
    path = out / "replay_job.json"
    path.write_text(json.dumps(replay, indent=2) + "\n")
    _run([str(python), str(DRIVER), str(path)], out / "replay.log")
    return json.loads((Path(replay["workdir"]) / "replay.json").read_text())


def print_replay(errors: dict) -> None:
    print("\nopen-loop replay of the recorded currents (ModestPy's simulation) against the "
          "readings:\n| parameters | stroke error RMS | largest stroke error at the end | "
          "load-pressure error RMS | ModestPy's cost |\n| --- | ---: | ---: | ---: | ---: |")
    for label, e in errors.items():
        print(f"| {label} | {1e3 * e['stroke_error_rms_m']:.3f} mm | "
              f"{1e3 * e['stroke_error_end_max_m']:.3f} mm | "
              f"{e['pressure_error_rms_pa'] / 1e6:.3f} MPa | {e['cost']:.4g} |")
    reading = next(iter(errors.values()))["stroke_reading_rms_m"]
    print(f"(the stroke readings' own RMS: {1e3 * reading:.3f} mm)")


def error_percent(estimate, truth: float):
    """100 (estimate - truth) / truth, or None for no estimate."""
    return None if estimate is None else 100.0 * (estimate - truth) / truth


def table(initial: dict, ehst: dict, modestpy: dict) -> list[dict]:
    """One row per parameter: truth, initial, both estimates, their errors, who is closer."""
    rows = []
    for name, truth in TRUTH.items():
        ours, theirs = ehst["estimates"][name], modestpy["estimates"][name]
        ours_error, theirs_error = error_percent(ours, truth), error_percent(theirs, truth)
        rows.append({"parameter": name, "truth": truth, "initial": initial[name],
                     "ehst": ours, "ehst_error_pct": ours_error,
                     "modestpy": theirs, "modestpy_error_pct": theirs_error,
                     "ehst_closer": ours_error is not None
                     and abs(ours_error) < abs(theirs_error)})
    return rows


def _number(value, form: str) -> str:
    return "-" if value is None else format(value, form)


def print_report(rows: list[dict], ehst: dict, modestpy: dict, command: str) -> None:
    print("| parameter | truth | initial | ehst identify | error | ModestPy | error |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        print(f"| {r['parameter']} | {r['truth']:.4g} | {r['initial']:.4g} | "
              f"{_number(r['ehst'], '.4g')} | {_number(r['ehst_error_pct'], '+.2f')} % | "
              f"{_number(r['modestpy'], '.4g')} | {_number(r['modestpy_error_pct'], '+.2f')} % |")
    ratio = modestpy["wall_time_s"] / ehst["wall_time_s"]
    state = "finished" if modestpy["finished"] else "stopped at the budget"
    print(f"\nwall time: ehst identify {ehst['wall_time_s']:.1f} s, ModestPy "
          f"{modestpy['wall_time_s']:.1f} s ({state}; {ratio:.1f} x ehst's)")
    print(f"ModestPy: {modestpy['simulations']} simulations ({modestpy['ga_simulations']} GA, "
          f"{modestpy['ps_simulations']} PS in {modestpy['ps_iterations_begun']} iterations "
          f"begun); one simulation {modestpy['simulation_s_median']:.2f} s (median; GA, "
          f"{_number(modestpy['ga_simulation_s_median'], '.2f')} s in each worker; PS, "
          f"{_number(modestpy['ps_simulation_s_median'], '.2f')} s); best NRMSE cost "
          f"{modestpy['best_cost']:.4g}")
    closer = sum(r["ehst_closer"] for r in rows)
    print(f"ehst closer to the truth on {closer} of {len(rows)} parameters; ehst's wall time "
          f"{1.0 / ratio:.3f} of ModestPy's")
    for name, note in ehst["notes"].items():
        print(f"ehst on {name}: {note}")
    print(f"\nehst: {ehst['command']}\nModestPy: {modestpy['command']}\ncommand: {command}")


def _arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("out/identify_vs_modestpy"))
    parser.add_argument("--duration", type=float, default=2.0, help="recorded test (s)")
    parser.add_argument("--ehst", default="ehst", help="the ehst command recording the test "
                        "and building EhstPlant.fmu")
    parser.add_argument("--ehst-identify", default=None,
                        help="the ehst command that has 'identify' (default: --ehst)")
    parser.add_argument("--modestpy-python", type=Path, default=MODESTPY_PYTHON)
    parser.add_argument("--budget-s", type=float, default=1500.0,
                        help="ModestPy's wall-time budget (s)")
    parser.add_argument("--workers", type=int, default=2, help="MODESTGA processes")
    parser.add_argument("--generations", type=int, default=50, help="ModestPy's default")
    parser.add_argument("--pop-size", type=int, default=30, help="ModestPy's default")
    parser.add_argument("--ps-maxiter", type=int, default=500, help="ModestPy's default")
    parser.add_argument("--replay-only", action="store_true", help="only the open-loop "
                        "replay of OUT/benchmark.json's estimates, and the report again")
    return parser.parse_args()


def measure(args, out: Path, command: str) -> dict:
    """Record the test, build the FMU, run both tools; benchmark.json's content."""
    data = record_test(args.ehst, out, args.duration)
    _run([args.ehst, "build", "--out", str(out / "fmus")], out / "build.log")
    initial = initial_values(SCENARIO)
    ehst = run_ehst(args.ehst_identify or args.ehst, data, out)
    job = modestpy_job(out / "fmus" / "EhstPlant.fmu", data, out, initial, args)
    modestpy = run_modestpy(args.modestpy_python, job, out, args.budget_s)
    budget = {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()}
    return {"command": command, "budget": budget, "truth": TRUTH, "initial": initial,
            "rows": table(initial, ehst, modestpy), "ehst": ehst, "modestpy": modestpy,
            "pressure_noise_rms": PRESSURE_NOISE_RMS, "duration": args.duration}


def main() -> int:
    args = _arguments()
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    command = shlex.join([sys.executable, *sys.argv])
    if args.replay_only:
        result = json.loads((out / "benchmark.json").read_text())
        result["replay_command"] = command
        result["modestpy"].update({key: value for key, value in evaluation_summary(
            out / "modestpy" / "evaluations.jsonl").items() if key.endswith("_median")})
    else:
        result = measure(args, out, command)
    initial = result.get("initial") or {r["parameter"]: r["initial"] for r in result["rows"]}
    ehst, modestpy = result["ehst"], result["modestpy"]
    ehst_table = {n: initial[n] if v is None else v for n, v in ehst["estimates"].items()}
    result["replay"] = replay_errors(args.modestpy_python, out / "modestpy_job.json", {
        "initial": initial, "truth": TRUTH, "ehst identify": ehst_table,
        "ModestPy": modestpy["estimates"], MISMATCH_LABEL: {**TRUTH, **MISMATCH}}, out)
    print_report(result["rows"], ehst, modestpy, result["command"])
    print_replay(result["replay"])
    (out / "benchmark.json").write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
