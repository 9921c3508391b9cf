"""Error budget of the lab-realistic loop (scenarios/lab_random.toml), one cost at a time.

Runs ``ehst run`` on variants of the lab scenario and prints the true pose- and
acceleration-error RMS on X, Y, Z of each:

* cumulative: from the ideal loop (the true stroke, velocity and acceleration into the DOF
  synthesis, the nominal plant, no latency) the lab's imperfections are switched on one
  after the other, in the order latency, velocity estimator (ideal readings), stroke
  quantisation, stroke noise, accelerometer (16-bit ADC and noise), model mismatch; the last
  row is lab_random.toml itself;
* alone: each imperfection alone on the base "velocity estimator, ideal readings" (so the
  sensor rows see the estimator that a lab without velocity transducers uses);
* the lab loop with the raw stroke reading into the synthesis instead of the estimator's
  filtered stroke, and the lab loop with its latency left uncompensated.

    python benchmarks/lab_budget.py --jobs 2 --out out/lab_budget
    python benchmarks/lab_budget.py --stop-time 2 --only cumulative     # quick look

Variants are written to OUT/variants/*.toml; each run's folder is OUT/<key>/.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "lab_random.toml"

NO_LATENCY = ["controller.latency_steps=0", "controller.loop_delay_steps=0"]
NOMINAL_PLANT = ["plant.bulk_modulus=7e8", "plant.payload_mass=1000.0",
                 "plant.viscous_damping=2000.0", "plant.coulomb_friction=150.0",
                 "plant.stribeck_friction=100.0"]
NO_STROKE_LSB = ["sensor.x_lsb=0.0"]
NO_STROKE_NOISE = ["sensor.x_noise_rms=0.0"]
NO_ACCELEROMETER = ["sensor.a_lsb=0.0", "sensor.a_noise_rms=0.0"]
IDEAL = NO_LATENCY + NOMINAL_PLANT + NO_STROKE_LSB + NO_STROKE_NOISE + NO_ACCELEROMETER

#: wiring -> (text of lab_random.toml, replacement)
WIRING = {
    "true": [('from = "estimator.x_est"\nto = "mapping.x_act"',
              'from = "plant.x_act"\nto = "mapping.x_act"'),
             ('from = "estimator.v_est"\nto = "mapping.v_act"',
              'from = "plant.v_act"\nto = "mapping.v_act"'),
             ('from = "sensor.a_meas"\nto = "mapping.a_act"',
              'from = "plant.a_act"\nto = "mapping.a_act"')],
    "raw_stroke": [('from = "estimator.x_est"\nto = "mapping.x_act"',
                    'from = "sensor.x_meas"\nto = "mapping.x_act"')],
}


def _without(sets, removed):
    return [s for s in sets if s not in removed]


#: (group, key, label, wiring or None, --set list)
VARIANTS = [
    ("cumulative", "ideal", "ideal: true x, v, a; nominal plant; no latency", "true", IDEAL),
    ("cumulative", "latency", "+ latency 1 step (compensated)", "true",
     _without(IDEAL, NO_LATENCY)),
    ("cumulative", "estimator", "+ velocity estimator (ideal readings)", None,
     _without(IDEAL, NO_LATENCY)),
    ("cumulative", "stroke_lsb", "+ stroke quantisation 2 um", None,
     _without(IDEAL, NO_LATENCY + NO_STROKE_LSB)),
    ("cumulative", "stroke_noise", "+ stroke noise 1 um RMS", None,
     NOMINAL_PLANT + NO_ACCELEROMETER),
    ("cumulative", "accelerometer", "+ accelerometer 16 bit +-4 g, 1 mg RMS", None,
     NOMINAL_PLANT),
    ("cumulative", "lab", "+ model mismatch (= lab_random.toml)", None, []),
    ("alone", "base", "base: velocity estimator, ideal readings, nominal, no latency", None,
     IDEAL),
    ("alone", "alone_latency", "base + latency 1 step", None, _without(IDEAL, NO_LATENCY)),
    ("alone", "alone_stroke_lsb", "base + stroke quantisation", None,
     _without(IDEAL, NO_STROKE_LSB)),
    ("alone", "alone_stroke_noise", "base + stroke noise", None,
     _without(IDEAL, NO_STROKE_NOISE)),
    ("alone", "alone_accelerometer", "base + accelerometer", None,
     _without(IDEAL, NO_ACCELEROMETER)),
    ("alone", "alone_mismatch", "base + model mismatch", None, _without(IDEAL, NOMINAL_PLANT)),
    ("variant", "raw_stroke", "lab loop, raw stroke reading into the synthesis", "raw_stroke",
     []),
    ("variant", "uncompensated", "lab loop, latency not compensated", None,
     ["controller.loop_delay_steps=0", "controller.delay_identification=false"]),
]


def _scenario(out: Path, key: str, wiring: str | None) -> Path:
    if wiring is None:
        return SCENARIO
    text = SCENARIO.read_text(encoding="utf-8")
    for old, new in WIRING[wiring]:
        if old not in text:
            sys.exit(f"lab_budget: {SCENARIO}: expected the connection {old!r}")
        text = text.replace(old, new)
    path = out / "variants" / f"{key}.toml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def _run(out, key, wiring, sets, stop_time, controller):
    scenario = _scenario(out, key, wiring)
    command = ["ehst", "run", str(scenario), "--out", str(out / key),
               "--set", f"simulation.stop_time={stop_time}"]
    for s in sets:
        command += ["--set", s]
    if controller:
        command += ["--swap", f"controller={controller}"]
    done = subprocess.run(command, capture_output=True, text=True)
    metrics = out / key / "metrics.json"
    if not metrics.exists():
        return key, None, done.stderr.strip().splitlines()[-1:] or ["no metrics"]
    data = json.loads(metrics.read_text())
    return key, data, (done.stderr.strip().splitlines()[-1:] if done.returncode else [])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/lab_budget")
    parser.add_argument("--stop-time", type=float, default=10.0, help="s")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--controller", help="swap this controller FMU in (default Aismc)")
    parser.add_argument("--only", choices=["cumulative", "alone", "variant"], action="append",
                        help="run this group only (repeatable)")
    parser.add_argument("--key", action="append", help="run this variant only (repeatable)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    chosen = [v for v in VARIANTS if (not args.only or v[0] in args.only)
              and (not args.key or v[1] in args.key)]
    if not chosen:
        sys.exit("lab_budget: no variant chosen: expected --key among "
                 + ", ".join(v[1] for v in VARIANTS))
    print("command: python benchmarks/lab_budget.py " + " ".join(sys.argv[1:]))
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = dict((key, (data, err)) for key, data, err in pool.map(
            lambda v: _run(out, v[1], v[3], v[4], args.stop_time, args.controller), chosen))
    print(f"\n{args.controller or 'Aismc'}, {args.stop_time:g} s, true motion "
          "(truth.pose, truth.acc), statistics over the whole run\n")
    print("| variant | pose-error RMS X / Y / Z, um | acc-error RMS X / Y / Z, m/s2 |")
    print("| --- | --- | --- |")
    last_group = None
    for group, key, label, _, _ in chosen:
        if group != last_group:
            print(f"| *{group}* | | |")
            last_group = group
        data, err = results[key]
        if data is None:
            print(f"| {label} | failed: {' '.join(err)} | |")
            continue
        pose = " / ".join(f"{data['pose_error'][a]['rms'] * 1e6:.2f}" for a in "XYZ")
        acc = " / ".join(f"{data['acc_error'][a]['rms']:.4f}" for a in "XYZ")
        note = "" if data.get("complete", True) else " (incomplete: " + " ".join(err) + ")"
        print(f"| {label}{note} | {pose} | {acc} |")
    with open(out / "budget.json", "w", encoding="utf-8") as handle:
        json.dump({k: v[0] for k, v in results.items()}, handle, indent=1)


if __name__ == "__main__":
    main()
