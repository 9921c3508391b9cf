"""The textbook law against ehst's drive iteration, on the same pre-test FRF and scenario.

    ehst iterate scenarios/elcentro_specimen.toml --swap controller=ThreeState --pretest \\
        --iterations 3 --out out/pre
    python benchmarks/pseudoinverse_vs_iteration.py scenarios/elcentro_specimen.toml \\
        --swap controller=ThreeState --iteration out/pre --out out/pinv [--cutoff 0.1]
    python benchmarks/pseudoinverse_vs_iteration.py scenarios/elcentro_specimen.toml --ends

The single-shot FRF pseudoinverse drive (drive = H^+ target, singular values below
``--cutoff`` times the largest dropped: the transient law of Sandia's Rattlesnake,
drive_iteration.pseudoinverse) is made from the pre-test of ``--iteration`` (its
pretest/results.csv), played once through the scenario into ``--out``, and judged as the
iteration's passes are; both tables are printed: the iteration's passes (its
iteration.json) and the pseudoinverse's one shot. Both drives sit on the same drive base
(the record's unfaded motion padded past its end, drive_iteration.targets) with their
correction weighted by the same fade window, so the laws, not the ends' handling, are
compared.

``--levels DIR [DIR ...]`` prints, for each folder of ``ehst iterate``, the FRF (mean |H|
and coherence per band and axis) of its pre-test (``pretest/``, if any) and of its pass 1
alone (the record at the test's level): the level dependence.

``--spans DIR [DIR ...]`` prints, for each pass of each ``ehst iterate`` folder, its error
over the first 0.5 s, in between and over the last 0.5 s, % of the target's RMS.

``--ends`` prints instead how far the Reference's replay of a drive is from the target (no
co-simulation: the Reference's own signal, offline): the played target itself, and the
drive base, over the first and last 0.5 s and in between, % of the target's RMS.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import tempfile
from pathlib import Path

import numpy as np

from ehst.control.reference import ReferenceSignal
from ehst.cosim.recorder import read_results_csv
from ehst.drive_iteration.drive_files import write_drive
from ehst.drive_iteration.passes import IterationSettings, measure_pass
from ehst.drive_iteration.pretest_frf import pretest_estimate
from ehst.drive_iteration.pseudoinverse import pseudoinverse_drive
from ehst.drive_iteration.scenario_passes import ScenarioPasses
from ehst.drive_iteration.targets import drive_base, pass_samples, target_of
from ehst.physics.kinematics import AXES
from ehst.runs.preparing import prepare
from ehst.runs.record_check import reference_parameters


def settings_of(passes) -> IterationSettings:
    spec = passes.scenario.metrics
    return IterationSettings(axes=passes.axes, dt=passes.dt,
                             damping=spec.response_spectrum_damping,
                             spectrum_hz=tuple(spec.response_spectrum_frequencies),
                             tolerance_pct=tuple(spec.response_spectrum_band))


def columns(path: Path, names) -> np.ndarray:
    header, rows = read_results_csv(path)
    return rows[:, [1 + header.index(n) for n in names]]  # column 0 is the time


def row(label, k, axis, m) -> str:
    return (f"| {label} | {k} | {axis} | {m['rms_acc_error_pct']:.1f} | "
            f"{m['trs_worst_pct']:+.1f} | {'yes' if m['passed'] else 'no'} |")


def compare(args, passes) -> None:
    pretest = args.iteration / "pretest" / "results.csv"
    frf = pretest_estimate(columns(pretest, passes.played_columns),
                           columns(pretest, passes.achieved_columns), passes.dt)
    samples = pass_samples(passes)
    target = target_of(passes, samples)
    shot = pseudoinverse_drive(target, passes.dt, frf.frequencies, frf.response(),
                               args.cutoff)
    drive = drive_base(passes, samples)
    drive[:samples] += passes.correction_window(samples)[:, None] * (shot - target)
    run = passes(1, drive)
    measures = measure_pass(target, run.achieved, settings_of(passes))
    print("| law | pass | axis | RMS acc error, % | TRS worst, % | passed |")
    print("| --- | ---: | :---: | ---: | ---: | :---: |")
    for entry in json.loads((args.iteration / "iteration.json").read_text())["iterations"]:
        for axis, m in entry["axes"].items():
            print(row("ehst iteration (pre-test)", entry["iteration"], axis, m))
    for axis, m in measures.items():
        print(row(f"pseudoinverse, cutoff {args.cutoff:g}", 1, axis, m))


def levels(passes, folders) -> None:
    from ehst.drive_iteration.pretest_run import pretest_summary
    from ehst.drive_iteration.pretest_signal import PretestSettings

    print("| run | band | " + " | ".join(f"{a} gain | {a} coherence" for a in passes.axes) + " |")
    print("| --- | --- |" + " ---: | ---: |" * len(passes.axes))
    for folder in folders:
        for part in ("pretest", "pass_1"):
            path = folder / part / "results.csv"
            if not path.exists():
                continue
            frf = pretest_estimate(columns(path, passes.played_columns),
                                   columns(path, passes.achieved_columns), passes.dt)
            for band, axes in pretest_summary(frf, PretestSettings(), passes.axes)[
                    "bands"].items():
                cells = " | ".join(f"{axes[a]['gain']:.3f} | {axes[a]['coherence']:.2f}"
                                   for a in passes.axes)
                print(f"| {folder.name}/{part} | {band} | {cells} |")


def replayed(passes, drive, samples) -> np.ndarray:
    with tempfile.TemporaryDirectory() as tmp:
        parameters = write_drive(Path(tmp), drive, passes.dt, passes.axes,
                                 dict(passes.reference.parameters))
        signal = ReferenceSignal(reference_parameters(parameters))
    cols = [AXES.index(a) for a in passes.axes]
    return np.array([signal.at(k * passes.dt)[2][cols] for k in range(samples)])


def span_errors(error, target, edge) -> list[str]:
    scale = np.sqrt(np.mean(target**2, axis=0))
    return [" / ".join(f"{p:.1f}" for p in 100 * np.sqrt(np.mean(part**2, axis=0)) / scale)
            for part in (error[:edge], error[edge:-edge], error[-edge:])]


def spans(passes, folders) -> None:
    samples = pass_samples(passes)
    target, edge = target_of(passes, samples), int(round(0.5 / passes.dt))
    print(f"error, % of the target's RMS ({', '.join(passes.axes)}):")
    print("| run | first 0.5 s | between | last 0.5 s |")
    print("| --- | --- | --- | --- |")
    for folder in folders:
        for path in sorted(folder.glob("pass_*/results.csv")):
            error = columns(path, passes.achieved_columns) - target
            print(f"| {folder.name}/{path.parent.name} | "
                  + " | ".join(span_errors(error, target, edge)) + " |")


def ends(passes) -> None:
    samples = pass_samples(passes)
    target = target_of(passes, samples)
    scale = np.sqrt(np.mean(target**2, axis=0))
    edge = int(round(0.5 / passes.dt))
    print(f"replayed drive against the target, RMS over each span, % of the target's RMS "
          f"({', '.join(passes.axes)}):")
    for name, drive in (("the played target", target),
                        ("the drive base", drive_base(passes, samples))):
        error = replayed(passes, drive, samples) - target
        for span, part in (("first 0.5 s", error[:edge]), ("between", error[edge:-edge]),
                           ("last 0.5 s", error[-edge:])):
            pct = 100 * np.sqrt(np.mean(part**2, axis=0)) / scale
            print(f"  {name:18s} {span:12s} " + " / ".join(f"{p:.1f}" for p in pct))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--swap", action="append", default=[], metavar="NAME=FMU")
    parser.add_argument("--iteration", type=Path, help="an `ehst iterate --pretest` folder")
    parser.add_argument("--out", type=Path, help="where the pseudoinverse's pass goes")
    parser.add_argument("--cutoff", type=float, default=0.1)
    parser.add_argument("--ends", action="store_true")
    parser.add_argument("--levels", type=Path, nargs="+", metavar="DIR")
    parser.add_argument("--spans", type=Path, nargs="+", metavar="DIR")
    args = parser.parse_args(argv)
    print("command: " + shlex.join([Path(sys.executable).name, *sys.argv]))
    scenario = prepare(args.scenario, (), args.swap).system.scenario
    passes = ScenarioPasses(scenario, args.out or Path(tempfile.mkdtemp()))
    if args.ends:
        ends(passes)
    elif args.levels:
        levels(passes, args.levels)
    elif args.spans:
        spans(passes, args.spans)
    else:
        compare(args, passes)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
