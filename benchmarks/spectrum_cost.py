"""Cost of the response spectra in the end-of-run metrics, against the other metrics.

Times ``run_metrics`` on a synthetic 10-s run sampled at 2 kHz (the paper loop's 0.5-ms
step: 20 001 samples, X Y Z excited), with and without ``response_spectrum``, side by side,
best of ``--repeat``:

    python benchmarks/spectrum_cost.py --seconds 10 --repeat 5
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "analysis"))
from test_analysis_spectrum_metrics import ColumnResult  # noqa: E402

from ehst.analysis.metrics import run_metrics  # noqa: E402
from ehst.scenario.model import MetricsSpec  # noqa: E402


def synthetic_run(seconds: float, dt: float = 5e-4) -> ColumnResult:
    rng = np.random.default_rng(0)
    time_ = np.arange(0.0, seconds + 0.5 * dt, dt)
    acc = np.zeros((time_.size, 6))
    acc[:, :3] = rng.standard_normal((time_.size, 3))
    pose = np.cumsum(np.cumsum(acc, axis=0), axis=0) * dt * dt
    return ColumnResult(time_, {"reference.pose_ref": pose, "mapping.pose": pose,
                                "reference.acc_ref": acc, "mapping.acc": 0.98 * acc})


def best_of(repeat: int, call) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        call()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    run = synthetic_run(args.seconds)
    plain = MetricsSpec(enabled=True)
    spectra = dataclasses.replace(plain, response_spectrum=True)
    run_metrics(run, spectra)  # warm up imports
    t_plain = best_of(args.repeat, lambda: run_metrics(run, plain))
    t_spectra = best_of(args.repeat, lambda: run_metrics(run, spectra))
    print(f"python benchmarks/spectrum_cost.py --seconds {args.seconds:g} --repeat "
          f"{args.repeat}")
    print(f"{run.time.size} samples: metrics {t_plain:.3f} s, with response spectra "
          f"{t_spectra:.3f} s (spectra {t_spectra - t_plain:.3f} s, "
          f"x{t_spectra / t_plain:.2f} of the metrics)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
