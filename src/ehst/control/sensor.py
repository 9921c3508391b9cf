"""Actuator sensors: bias, white noise, ADC quantisation and a faulty channel.

The reading of quantity q (stroke x in m, velocity v in m/s, acceleration a in m/s^2) on
channel i (actuators x1 x2 y1 y2 z1 z2 z3 z4) at communication step k is

    y = Q_lsb(clip_fs(q_true + bias + rms * n_k)),   Q_lsb(y) = lsb * round(y / lsb)  (lsb > 0)

where clip_fs limits to the full-scale range [-fs, fs] of the transducer and its ADC
(fs > 0; fs = 0: unlimited).

with n_k standard normal draws that are a function of (seed, k) only: Philox with key
``seed`` and counter (0, k, 0, 0), so each step has its own non-overlapping stream and a
restored step replays the same noise. A faulty channel then reads 0 ("drop") or holds its
last reading before ``fault_time`` ("freeze"), for all three quantities. docs/model.md,
"Sensor", gives the reasons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .validation import ControlParameterError, check_range

#: measured quantities, in the row order of every (3, 8) array here
QUANTITIES = ("x", "v", "a")
UNITS = ("m", "m/s", "m/s2")
CHANNELS = 8
FAULT_KINDS = ("none", "drop", "freeze")
#: a fault time within this of a communication point counts from that point, s
TIME_TOLERANCE = 1e-9
SEED_MAX = 2**31 - 1  # an FMI Integer
#: bias bound, |bias| <= this (m, m/s, m/s^2): far beyond any real offset, but finite
BIAS_MAX = 1e3


@dataclass(frozen=True)
class SensorParameters:
    """Sensor chain of the 8 actuator channels, SI units; defaults: an ideal sensor."""

    x_noise_rms: float = 0.0  # m, white noise on the stroke reading
    v_noise_rms: float = 0.0  # m/s
    a_noise_rms: float = 0.0  # m/s^2
    x_lsb: float = 0.0  # m, ADC quantisation step; 0 = not quantised
    v_lsb: float = 0.0  # m/s
    a_lsb: float = 0.0  # m/s^2
    x_full_scale: float = 0.0  # m, reading limited to [-fs, fs]; 0 = unlimited
    v_full_scale: float = 0.0  # m/s
    a_full_scale: float = 0.0  # m/s^2
    x_bias: float = 0.0  # m, constant offset added to every channel
    v_bias: float = 0.0  # m/s
    a_bias: float = 0.0  # m/s^2
    fault_channel: int = 0  # -, faulty channel 1..8, 0 = none
    fault_kind: str = "none"  # none | drop (reads 0) | freeze (holds its last reading)
    fault_time: float = 0.0  # s, when the channel fails
    seed: int = 0  # -, seed of the noise, 0 .. 2^31 - 1

    def __post_init__(self):
        for q, unit in zip(QUANTITIES, UNITS, strict=True):
            check_range(f"{q}_noise_rms", getattr(self, f"{q}_noise_rms"), 0.0,
                        unit=unit, low_inclusive=True)
            check_range(f"{q}_lsb", getattr(self, f"{q}_lsb"), 0.0, unit=unit,
                        low_inclusive=True)
            check_range(f"{q}_full_scale", getattr(self, f"{q}_full_scale"), 0.0,
                        unit=unit, low_inclusive=True)
            check_range(f"{q}_bias", getattr(self, f"{q}_bias"), -BIAS_MAX, BIAS_MAX,
                        unit=unit, low_inclusive=True)
        _check_integer("fault_channel", self.fault_channel, 0, CHANNELS)
        _check_integer("seed", self.seed, 0, SEED_MAX)
        if self.fault_kind not in FAULT_KINDS:
            raise ControlParameterError(f"parameter 'fault_kind' = {self.fault_kind!r}: "
                                        f"expected one of {', '.join(FAULT_KINDS)}")
        check_range("fault_time", self.fault_time, 0.0, unit="s", low_inclusive=True)

    def per_quantity(self, name: str) -> np.ndarray:
        """(3,) array of ``x_<name>, v_<name>, a_<name>`` (noise_rms, lsb, full_scale, bias)."""
        return np.array([float(getattr(self, f"{q}_{name}")) for q in QUANTITIES])

    @property
    def faulty(self) -> bool:
        """True if a channel fault is configured."""
        return self.fault_channel != 0 and self.fault_kind != "none"

    def fault_active(self, t: float) -> bool:
        """True if the channel fault is in effect at time t (s)."""
        return self.faulty and t >= self.fault_time - TIME_TOLERANCE


def _check_integer(name, value, low, high):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) \
            or not low <= value <= high:
        raise ControlParameterError(f"parameter '{name}' = {value!r} is out of range: "
                                    f"expected an integer in [{low}, {high}]")


def white_noise(seed: int, step: int, rms) -> np.ndarray:
    """(3, 8) noise of step ``step``: rms (3,) times standard normal draws.

    The draws come from Philox with key ``seed`` and counter (0, step, 0, 0): a function of
    (seed, step) alone, and the streams of different steps never overlap (each is 2^64
    blocks long).
    """
    generator = np.random.Generator(np.random.Philox(key=int(seed), counter=[0, int(step), 0, 0]))
    return np.asarray(rms, dtype=float)[:, None] * generator.standard_normal((3, CHANNELS))


def quantise(values, lsb) -> np.ndarray:
    """Round each row of ``values`` (3, n) to a multiple of its lsb (3,); lsb 0 leaves it.

    The error |Q(y) - y| is at most lsb/2 (round half to even at the midpoints).
    """
    values = np.asarray(values, dtype=float)
    lsb = np.asarray(lsb, dtype=float)[:, None]
    safe = np.where(lsb > 0.0, lsb, 1.0)
    return np.where(lsb > 0.0, safe * np.round(values / safe), values)


def clip_full_scale(values, full_scale) -> np.ndarray:
    """Limit each row of ``values`` (3, n) to [-fs, fs] of its full scale (3,); fs 0 leaves it."""
    values = np.asarray(values, dtype=float)
    fs = np.asarray(full_scale, dtype=float)[:, None]
    return np.where(fs > 0.0, np.clip(values, -fs, fs), values)


def healthy_reading(true, noise, bias, lsb, full_scale=None) -> np.ndarray:
    """(3, 8) readings Q_lsb(clip_fs(true + bias + noise)) of the true values (3, 8).

    ``full_scale`` (3,): None or zeros leave the readings unlimited.
    """
    analog = np.asarray(true, dtype=float) + np.asarray(bias, dtype=float)[:, None] + noise
    if full_scale is not None and np.any(full_scale):
        analog = clip_full_scale(analog, full_scale)
    return quantise(analog, lsb)


def faulty_reading(reading, channel: int, kind: str, held=None) -> np.ndarray:
    """A copy of ``reading`` (3, 8) with channel (1..8) dropped to 0 or frozen at ``held`` (3,)."""
    out = np.array(reading, dtype=float)
    if channel and kind == "drop":
        out[:, channel - 1] = 0.0
    elif channel and kind == "freeze":
        out[:, channel - 1] = held
    return out


def noise_rms_tolerance(samples: int, sigmas: float = 5.0) -> float:
    """Relative tolerance of a sample RMS of ``samples`` Gaussian draws at ``sigmas`` sigma.

    N s^2 / sigma^2 is chi-square with N degrees of freedom (variance 2N), so the sample RMS
    s has a relative standard deviation of about 1/sqrt(2N).
    """
    return sigmas / math.sqrt(2.0 * samples)
