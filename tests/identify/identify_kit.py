"""Recorded tests made from plants with known parameters, for the identification's tests
and benchmark: the plant's own model in closed loop, read by a lab's transducers.

The loop: a random stroke demand (0.2-30 Hz, amplitude falling as 1/f: pink in
displacement, the low-level broadband test a lab runs before a seismic one) on X, Y and Z,
a proportional stroke controller with velocity feedforward, the holding spool and the
nominal dead band's inverse (a lab controller's, 0.5 % whatever the plant's), one
sample of latency (the current from the readings of t_k acts from t_k to t_k+1), at 0.5 ms.
Readings as in scenarios/lab_random.toml: strokes 1 um RMS noise and a 2 um LSB,
accelerations 1 mg RMS and a 1.197e-3 m/s2 LSB, and load pressures with 20 kPa RMS noise and
a 763 Pa LSB (0.08 % and 16 bits of a 25 MPa transducer); load cells 20 N RMS.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ehst.physics.kinematics import decomposition_matrix
from ehst.physics.parameters import PlantParameters
from ehst.physics.plant import PlantModel
from ehst.physics.valve import holding_current

STEP = 5e-4
NOISE = {"x_act": (1e-6, 2e-6), "a_act": (9.807e-3, 1.1971e-3), "p_load": (2e4, 763.0),
         "f_act": (20.0, 0.0)}


def stroke_demand(n: int, step: float, rms: float, seed: int) -> np.ndarray:
    """Stroke demand (n, 8) m: random phases on X, Y, Z, |spectrum| ~ 1/f over 0.2-30 Hz."""
    rng = np.random.default_rng(seed)
    freqs = np.fft.rfftfreq(n, step)
    band = (freqs >= 0.2) & (freqs <= 30.0)
    pose = np.zeros((n, 6))
    for dof in range(3):
        spectrum = np.zeros(freqs.size, complex)
        spectrum[band] = np.exp(2j * np.pi * rng.random(band.sum())) / freqs[band]
        signal = np.fft.irfft(spectrum, n)
        pose[:, dof] = rms * signal / signal.std()
    ramp = np.minimum(np.arange(n) * step / 0.2, 1.0)  # 0.2 s fade-in from rest
    return (pose * ramp[:, None]) @ decomposition_matrix(0.32).T


def _reading(true, name, rng):
    rms, lsb = NOISE[name]
    value = true + rms * rng.standard_normal(true.shape)
    return lsb * np.round(value / lsb) if lsb else value


def recorded_test(params: PlantParameters, duration: float = 4.0, seed: int = 1,
                  rms: float = 0.8e-3, gain: float = 0.02) -> dict[str, np.ndarray]:
    """{'time': (n,), 'i_valve', 'x_act', 'a_act', 'p_load', 'f_act': (n, 8)} readings of
    the closed loop on the plant ``params``; ``gain`` (A/m) of the stroke loop: 0.02
    closes it at about 13 rad/s for the nominal valve (a stiffer, faster plant rings at it
    and needs less)."""
    model = PlantModel(params)
    n = int(round(duration / STEP)) + 1
    demand = stroke_demand(n, STEP, rms, seed)
    demand_rate = np.gradient(demand, STEP, axis=0)
    kq = params.no_load_flow_gain / params.area  # m/s per A
    state = model.initial_state()
    hold_spool = state[:8].copy()
    nominal_band = PlantParameters().dead_zone * params.rated_current  # the controller's
    rng = np.random.default_rng(seed + 1000)
    names = ("x_act", "a_act", "p_load", "f_act")
    out = {name: np.empty((n, 8)) for name in ("i_valve", *names)}
    for k in range(n):
        signals = model.outputs(state)
        for name in names:
            out[name][k] = _reading(getattr(signals, name), name, rng)
        spool = hold_spool + (gain * (demand[k] - out["x_act"][k])
                              + demand_rate[k] / kq) / params.rated_current
        current = holding_current(spool, params.rated_current, nominal_band)
        out["i_valve"][k] = current
        if k < n - 1:
            state = model.step(state, current, STEP)
    out["time"] = np.arange(n) * STEP
    return out


def write_csv(path: Path, record: dict, signals=("i_valve", "x_act", "a_act", "p_load"),
              prefix: str = "") -> Path:
    """Write ``record``'s ``signals`` as a recorded-test CSV (columns ``prefix + name[k]``)."""
    header = ["time"] + [f"{prefix}{s}[{k}]" for s in signals for k in range(1, 9)]
    table = np.column_stack([record["time"]] + [record[s] for s in signals])
    with Path(path).open("w", newline="") as handle:
        csv.writer(handle).writerow(header)
        np.savetxt(handle, table, delimiter=",", fmt="%.15g")
    return Path(path)
