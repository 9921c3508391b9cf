"""Lag and noise of the kinematic velocity estimator (VelocityEstimator), by design and measured.

1. Design: the filter's response (ehst.control.velocity_estimator.frequency_response) at 1
   and 10 Hz: gain, phase and phase delay of the velocity estimate against the true velocity
   with consistent readings, and of the stroke path alone (what differentiating a low-passed
   stroke would give without the accelerometer).
2. Measured, standalone: a sine of stroke at 1 and 10 Hz read through the lab sensors
   (2 um stroke LSB, 1 um RMS noise; 16-bit over +-4 g, 1 mg RMS), estimated; gain and
   delay from a least-squares sine fit, and the noise of the estimate against its
   prediction and against differencing the stroke reading.
3. Measured in the loop (``--csv results.csv`` of ``ehst run scenarios/lab_random.toml``):
   the estimated synthesised velocity ``mapping.vel`` against the true ``truth.vel`` on
   X, Y, Z: the cross-spectral phase delay and gain at 1 and 10 Hz (Welch, 1-s Hann windows).

    python benchmarks/velocity_estimator_lag.py
    python benchmarks/velocity_estimator_lag.py --csv out/lab/results.csv
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from ehst.control.sensor import healthy_reading, white_noise
from ehst.control.velocity_estimator import (
    estimate,
    filter_gains,
    frequency_response,
    noise_gains,
)

H = 5e-4  # s
FREQS = (1.0, 10.0)  # Hz
LAB_LSB = np.array([2e-6, 0.0, 8 * 9.80665 / 2**16])  # m, m/s, m/s^2
LAB_RMS = np.array([1e-6, 0.0, 9.807e-3])


def _delay_ms(response, freq):
    """Phase delay (ms) of a complex response at freq (Hz): -phase / (2 pi f)."""
    return -np.angle(response) / (2 * math.pi * freq) * 1e3


def design(crossover, damping):
    gains = filter_gains(crossover, damping, H)
    print(f"design: crossover {crossover:g} Hz, damping {damping:g}, h = {H * 1e3:g} ms, "
          f"L1 = {gains.l1:.5f}, L2 = {gains.l2:.4f} 1/s")
    for f in FREQS:
        jw = 2j * math.pi * f
        h_y, h_a = frequency_response(gains, f)
        total = (h_y / jw + h_a * jw)[0]
        stroke = (h_y / jw)[0]
        phase = math.degrees(np.angle(total))
        print(f"  {f:4g} Hz: v_hat/v gain {abs(total):.6f}, phase {phase:+.4f} deg, delay"
              f" {_delay_ms(total, f):+.4f} ms; stroke path alone: gain "
              f"{abs(stroke):.4f}, delay {_delay_ms(stroke, f):+.3f} ms")
    return gains


def _sine_fit(t, y, f):
    """Complex amplitude of the f-Hz sine in y(t) (least squares with an offset)."""
    basis = np.column_stack([np.cos(2 * math.pi * f * t), np.sin(2 * math.pi * f * t),
                             np.ones_like(t)])
    c, s, _ = np.linalg.lstsq(basis, y, rcond=None)[0]
    return c - 1j * s


def standalone(gains, seconds=20.0, amplitude=1e-3, seed=1):
    n = int(round(seconds / H))
    t = np.arange(n) * H
    print(f"standalone, lab sensors, {seconds:g} s per frequency, stroke amplitude "
          f"{amplitude * 1e3:g} mm (first second dropped):")
    for f in FREQS:
        w = 2 * math.pi * f
        true = np.zeros((n, 3, 8))
        true[:, 0] = (amplitude * np.sin(w * t))[:, None]
        true[:, 1] = (amplitude * w * np.cos(w * t))[:, None]
        true[:, 2] = (-amplitude * w * w * np.sin(w * t))[:, None]
        readings = np.array([healthy_reading(true[k], white_noise(seed, k, LAB_RMS),
                                             np.zeros(3), LAB_LSB) for k in range(n)])
        _, v_hat = estimate(gains, readings[:, 0], readings[:, 2])
        keep = t >= 1.0
        v_true = true[keep, 1, 0]
        response = np.mean([_sine_fit(t[keep], v_hat[keep, c], f) for c in range(8)]) \
            / _sine_fit(t[keep], v_true, f)
        residual = v_hat[keep] - true[keep, 1]
        diff = np.diff(readings[:, 0], axis=0) / H - 0.5 * (true[1:, 1] + true[:-1, 1])
        print(f"  {f:4g} Hz: gain {abs(response):.5f}, delay {_delay_ms(response, f):+.4f} ms; "
              f"error RMS {np.sqrt(np.mean(residual**2)) * 1e3:.4f} mm/s "
              f"(differencing the stroke: {np.sqrt(np.mean(diff[keep[1:]]**2)) * 1e3:.3f} mm/s)")
    g = noise_gains(gains)
    sx = math.sqrt(LAB_RMS[0] ** 2 + LAB_LSB[0] ** 2 / 12)
    sa = math.sqrt(LAB_RMS[2] ** 2 + LAB_LSB[2] ** 2 / 12)
    print(f"  predicted noise (white quantisation + noise, Lyapunov): v_hat "
          f"{math.hypot(g[1, 0] * sx, g[1, 1] * sa) * 1e3:.4f} mm/s, x_hat "
          f"{math.hypot(g[0, 0] * sx, g[0, 1] * sa) * 1e6:.3f} um (stroke reading "
          f"{sx * 1e6:.3f} um); differencing: {math.sqrt(2) * sx / H * 1e3:.3f} mm/s")


def in_loop(csv_path):
    from scipy.signal import csd, welch

    names = [f"{p}.vel[{i}]" for p in ("mapping", "truth") for i in (1, 2, 3)]
    header = open(csv_path, encoding="utf-8").readline().strip().split(",")
    missing = [n for n in names if n not in header]
    if missing:
        sys.exit(f"velocity_estimator_lag: {csv_path}: no column {missing[0]}: record "
                 "mapping.vel and truth.vel")
    cols = [header.index(n) for n in ["time"] + names]
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1, usecols=cols)
    data = data[data[:, 0] >= 0.5]  # after the fade-in
    nper = int(round(1.0 / H))
    print(f"in the loop ({csv_path}, {len(data) * H:.1f} s from 0.5 s, Welch 1-s windows):")
    for axis, name in enumerate("XYZ"):
        est, true = data[:, 1 + axis], data[:, 4 + axis]
        f, p_xy = csd(true, est, fs=1 / H, nperseg=nper)
        _, p_xx = welch(true, fs=1 / H, nperseg=nper)
        err = np.sqrt(np.mean((est - true) ** 2))
        parts = []
        for freq in FREQS:
            k = int(np.argmin(np.abs(f - freq)))
            response = p_xy[k] / p_xx[k]
            parts.append(f"{freq:g} Hz gain {abs(response):.4f} delay "
                         f"{_delay_ms(response, freq):+.3f} ms")
        print(f"  {name}: {'; '.join(parts)}; error RMS {err * 1e3:.4f} mm/s "
              f"(velocity RMS {np.sqrt(np.mean(true**2)) * 1e3:.2f} mm/s)")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--crossover", type=float, default=15.0, help="Hz")
    parser.add_argument("--damping", type=float, default=0.7071)
    parser.add_argument("--csv", help="results.csv of a lab_random run")
    args = parser.parse_args(argv)
    print("command: python benchmarks/velocity_estimator_lag.py " + " ".join(sys.argv[1:]))
    gains = design(args.crossover, args.damping)
    standalone(gains)
    if args.csv:
        in_loop(args.csv)


if __name__ == "__main__":
    main()
