"""Degradation table: every fault scenario against every controller (docs/results.md, "Faults").

Runs, for the nominal paper scenario and each ``scenarios/faults/*.toml``::

    ehst compare SCENARIO --controllers smc,asmc,ismc,aismc,threestate --jobs 2 \
        --set simulation.stop_time=3 --set interlocks.enabled=false --out OUT/<name>

(interlocks off: the table shows how far each fault degrades the tracking when nothing stops
the run; the fault scenarios' redundancy interlock would end a sensor-fault run at its trip)

then reads each ``OUT/<name>/comparison.json`` and prints Markdown tables of the pose-error
and acceleration-error RMS of the true table motion per axis (pose X, Y, Z in mm and Rx, Ry
in mrad; acceleration X, Y, Z in m/s^2). A
controller whose run failed is shown as "failed". Usage::

    python benchmarks/fault_table.py [--out out/faults] [--stop-time 3] [--jobs 2] [--reuse]

``--reuse`` only tabulates comparison.json files already in OUT (no runs).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CONTROLLERS = ("smc", "asmc", "ismc", "aismc", "threestate")
LABELS = {"smc": "SMC", "asmc": "ASMC", "ismc": "ISMC", "aismc": "AISMC",
          "threestate": "ThreeState"}
#: axes shown per metric: the pose error also on Rx, Ry (a z-actuator fault tilts the table)
AXES = {"pose_error": ("X", "Y", "Z", "Rx", "Ry"), "acc_error": ("X", "Y", "Z")}


def scenarios() -> dict[str, Path]:
    """name -> scenario file: the nominal paper scenario first, then the fault scenarios."""
    found = {"nominal": REPO / "scenarios" / "paper_random.toml"}
    found.update({p.stem: p for p in sorted((REPO / "scenarios" / "faults").glob("*.toml"))})
    return found


def command(path: Path, out: Path, stop_time: float, jobs: int) -> list[str]:
    return [sys.executable, "-m", "ehst.cli", "compare", str(path.relative_to(REPO)),
            "--controllers", ",".join(CONTROLLERS), "--jobs", str(jobs),
            "--set", f"simulation.stop_time={stop_time:g}", "--set", "interlocks.enabled=false",
            "--out", str(out)]


def cell(metrics: dict | None, key: str, scale: float, digits: int) -> list[str]:
    if metrics is None:
        return ["failed"] * len(AXES[key])
    return [f"{metrics[key][axis]['rms'] * scale:.{digits}g}" for axis in AXES[key]]


def tables(out: Path, names) -> str:
    lines = []
    for key, title, scale in (("pose_error", "Pose-error RMS, mm (Rx, Ry: mrad)", 1e3),
                              ("acc_error", "Acceleration-error RMS, m/s²", 1.0)):
        axes = AXES[key]
        lines += [f"### {title}", "", "| scenario | controller | " + " | ".join(axes) + " |",
                  "|---|---|" + "---:|" * len(axes)]
        for name in names:
            path = out / name / "comparison.json"
            data = json.loads(path.read_text()) if path.is_file() else {}
            for controller in CONTROLLERS:
                values = cell(data.get(controller), key, scale, 3)
                lines.append(f"| {name} | {LABELS[controller]} | " + " | ".join(values) + " |")
        lines.append("")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "out" / "faults")
    parser.add_argument("--stop-time", type=float, default=3.0)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--reuse", action="store_true")
    args = parser.parse_args()
    found = scenarios()
    if not args.reuse:
        for name, path in found.items():
            cmd = command(path, args.out / name, args.stop_time, args.jobs)
            print("$ " + " ".join(cmd[2:]).replace("ehst.cli", "ehst"), file=sys.stderr)
            start = time.perf_counter()
            done = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
            print(f"  exit {done.returncode}, {time.perf_counter() - start:.0f} s wall",
                  file=sys.stderr)
            for line in done.stderr.splitlines():
                if line.startswith("ehst: "):
                    print("  " + line, file=sys.stderr)
    print(tables(args.out, found))
    return 0


if __name__ == "__main__":
    sys.exit(main())
