"""Drive-signal generator: reference pose, velocity, acceleration and jerk, all (6,).

Every signal is analytic in t, so ``vel``, ``acc`` and ``jerk`` are the exact 1st, 2nd and
3rd derivatives of ``pose`` (no finite differences). DOF order X Y Z Rx Ry Rz; translations
in m, rotations in rad (an amplitude or RMS applies in the unit of each DOF).

Signals (``ReferenceParameters.signal``):

* ``random``: random-phase multisine with a flat displacement spectrum from ``f_min`` to
  ``f_max`` on a grid of spacing ``1/period``, equal amplitudes scaled to RMS ``rms`` (exact
  over one period); Gaussian by the central limit theorem; phases seeded per DOF.
* ``sine``: ``amplitude * sin(2 pi frequency t)``.
* ``sweep``: logarithmic chirp from ``f_start`` to ``f_stop`` at ``sweep_rate`` octaves/min,
  constant displacement ``amplitude``; it ends when ``f_stop`` is reached.
* ``record``: ground-motion records (``.AT2`` or CSV) on X, Y, Z, times ``scale``, shaped to
  displacement (see :mod:`records`) and represented by a quintic spline.

A C3 fade window (degree-7 smoothstep) of ``fade`` seconds starts the motion at ``t = 0`` and
ends it at ``duration``; it is applied by the product rule so the jerk stays exact. Outside
``[0, duration]`` the reference is at rest (zero).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..physics.jit import kernel
from ..physics.kinematics import AXES
from .records import quintic_pieces, read_record, shaped_displacement
from .validation import RecordError, ReferenceSignalError, check_range

SIGNALS = ("random", "sine", "sweep", "record")


@dataclass(frozen=True)
class ReferenceParameters:
    """Parameters of the drive signal (SI units; validated on construction)."""

    signal: str = "random"
    dofs: tuple[str, ...] = ("X", "Y", "Z")  # moving DOFs (random, sine, sweep)
    fade: float = 0.5  # s, C3 fade-in at t=0 and fade-out ending at `duration`
    duration: float | None = None  # s; None: endless (random, sine) or natural end
    # random
    rms: float = 0.881e-3  # m (rad for rotations): RMS over [0, duration] fades included,
    # or over one period when duration is None
    f_min: float = 0.1  # Hz
    f_max: float = 10.0  # Hz
    period: float = 100.0  # s, repetition period = 1 / frequency spacing
    seed: int = 0  # phases of DOF j drawn from numpy default_rng([seed, j])
    independent_dofs: bool = True  # False: every moving DOF gets the same signal
    # sine and sweep
    amplitude: float = 1e-3  # m (rad for rotations)
    frequency: float = 1.0  # Hz (sine)
    f_start: float = 0.5  # Hz (sweep)
    f_stop: float = 20.0  # Hz (sweep)
    sweep_rate: float = 2.0  # octaves per minute (sweep)
    # record
    record_x: str | None = None  # path of the record played on X
    record_y: str | None = None
    record_z: str | None = None
    scale: float = 1.0  # -, multiplies the recorded acceleration
    highpass: float = 0.1  # Hz, corner of the shaping (baseline-correcting) high-pass
    lead_in: float = 2.0  # s, kept before the record starts
    tail: float = 5.0  # s, kept after the record ends

    def __post_init__(self) -> None:
        object.__setattr__(self, "dofs", tuple(self.dofs))
        _validate(self)


def _check(name: str, value: float, low: float, high: float = math.inf, **kw) -> float:
    return check_range(name, value, low, high, error=ReferenceSignalError, **kw)


def _validate(p: ReferenceParameters) -> None:
    if p.signal not in SIGNALS:
        raise ReferenceSignalError(f"parameter 'signal' = {p.signal!r}: expected one of "
                                   f"{', '.join(SIGNALS)}")
    unknown = [d for d in p.dofs if d not in AXES]
    if unknown or len(set(p.dofs)) != len(p.dofs) or (not p.dofs and p.signal != "record"):
        raise ReferenceSignalError(f"parameter 'dofs' = {p.dofs!r}: expected distinct names "
                                   f"from {', '.join(AXES)} (at least one)")
    _check("fade", p.fade, 0.0, low_inclusive=True, unit="s")
    if p.duration is not None:
        _check("duration", p.duration, 2.0 * p.fade, low_inclusive=p.fade > 0, unit="s "
               "(at least twice 'fade')")
    if p.signal == "random":
        _check("rms", p.rms, 0.0, unit="m or rad")
        _check("f_min", p.f_min, 0.0, unit="Hz")
        _check("f_max", p.f_max, p.f_min, unit="Hz (above 'f_min')")
        _check("period", p.period, 1.0 / (p.f_max - p.f_min), unit="s (above 1/(f_max-f_min))")
        if not isinstance(p.seed, (int, np.integer)) or p.seed < 0:
            raise ReferenceSignalError(f"parameter 'seed' = {p.seed!r}: expected an integer "
                                       ">= 0")
    elif p.signal in ("sine", "sweep"):
        _check("amplitude", p.amplitude, 0.0, unit="m or rad")
        if p.signal == "sine":
            _check("frequency", p.frequency, 0.0, unit="Hz")
        else:
            _check("f_start", p.f_start, 0.0, unit="Hz")
            _check("f_stop", p.f_stop, 0.0, unit="Hz")
            if p.f_stop == p.f_start:
                raise ReferenceSignalError("parameter 'f_stop' must differ from 'f_start'")
            _check("sweep_rate", p.sweep_rate, 0.0, unit="octaves/min")
    else:
        _check("scale", p.scale, 0.0, low_inclusive=True, unit="-")
        _check("highpass", p.highpass, 0.0, unit="Hz")
        _check("lead_in", p.lead_in, 0.0, low_inclusive=True, unit="s")
        _check("tail", p.tail, 0.0, low_inclusive=True, unit="s")
        if not any((p.record_x, p.record_y, p.record_z)):
            raise ReferenceSignalError("signal 'record' needs at least one of 'record_x', "
                                       "'record_y', 'record_z'")


def smoothstep7(x: float) -> tuple[float, float, float, float]:
    """S(x) = 35x^4 - 84x^5 + 70x^6 - 20x^7 and its 1st-3rd derivatives; C3 on the real line.

    S is 0 for x <= 0 and 1 for x >= 1; S', S'' and S''' vanish at both ends.
    """
    if x <= 0.0:
        return (0.0, 0.0, 0.0, 0.0)
    if x >= 1.0:
        return (1.0, 0.0, 0.0, 0.0)
    y = 1.0 - x
    return (
        x**4 * (35.0 - 84.0 * x + 70.0 * x**2 - 20.0 * x**3),
        140.0 * x**3 * y**3,
        420.0 * x**2 * y**2 * (1.0 - 2.0 * x),
        840.0 * x * y * (1.0 - 5.0 * x + 5.0 * x**2),
    )


def _leibniz(w, p):
    """Derivatives 0..3 of a product from those of its factors (w: 4 numbers, p: 4 rows)."""
    return (
        w[0] * p[0],
        w[1] * p[0] + w[0] * p[1],
        w[2] * p[0] + 2.0 * w[1] * p[1] + w[0] * p[2],
        w[3] * p[0] + 3.0 * w[2] * p[1] + 3.0 * w[1] * p[2] + w[0] * p[3],
    )


_ONE = (1.0, 0.0, 0.0, 0.0)
_ZERO = (0.0, 0.0, 0.0, 0.0)


class _GridMultisine:
    """Re sum_k A_jk exp(i w_k t) per DOF j on the grid w_k = w_0 + k dw, exact derivatives.

    exp(i w_k t) = exp(i w_0 t) z^k with z = exp(i dw t); the powers z^k are formed as
    (z^B)^q z^r (two short running products, relative error ~ 2 sqrt(N) machine epsilon),
    so one evaluation costs three complex exponentials and one product with the (4 n_dof, N)
    coefficient rows, in the compiled kernel _multisine.
    """

    def __init__(self, coeffs: np.ndarray, w0: float, dw: float) -> None:
        n_dof, size = coeffs.shape
        k = np.arange(size)
        iw = 1j * (w0 + k * dw)
        # rows: pose, vel, acc, jerk of each DOF (derivative n multiplies by (i w)^n)
        self._rows = np.concatenate([coeffs * iw**n for n in range(4)])  # (4 n_dof, N)
        self._n = n_dof
        self._size = size
        self._block = int(math.ceil(math.sqrt(size)))
        self._w0, self._dw = float(w0), float(dw)
        self._split()

    def scale(self, factors: np.ndarray) -> None:
        """Multiply DOF j's signal (and its derivatives) by ``factors[j]``."""
        self._rows *= np.tile(np.asarray(factors, dtype=float), 4)[:, None]
        self._split()

    def _split(self) -> None:
        self._rows_re = np.ascontiguousarray(self._rows.real)
        self._rows_im = np.ascontiguousarray(self._rows.imag)

    def pose_samples(self, times: np.ndarray) -> np.ndarray:
        """Pose (n_dof, len(times)) at many times (initialisation only)."""
        out = np.empty((self._n, times.size))
        sample = np.empty(self._n)
        rows_re, rows_im = self._rows_re[: self._n], self._rows_im[: self._n]
        for j, t in enumerate(times.tolist()):
            _multisine(rows_re, rows_im, self._w0, self._dw, self._block, t, sample)
            out[:, j] = sample
        return out

    def derivatives(self, t: float) -> np.ndarray:
        out = np.empty(self._rows.shape[0])
        _multisine(self._rows_re, self._rows_im, self._w0, self._dw, self._block, t, out)
        return out.reshape(4, self._n)


@kernel
def _multisine(rows_re, rows_im, w0, dw, block, t, out):
    """out[j] = Re sum_k rows[j, k] exp(i (w0 + k dw) t), the powers z^k (z = exp(i dw t))
    formed as (z^B)^q z^r from two short running products (rows given as re/im parts)."""
    n_rows, size = rows_re.shape
    small_re, small_im = np.empty(block), np.empty(block)
    small_re[0], small_im[0] = 1.0, 0.0
    step_re, step_im = math.cos(dw * t), math.sin(dw * t)
    for r in range(1, block):
        small_re[r] = small_re[r - 1] * step_re - small_im[r - 1] * step_im
        small_im[r] = small_re[r - 1] * step_im + small_im[r - 1] * step_re
    big_step_re, big_step_im = math.cos(dw * block * t), math.sin(dw * block * t)
    # the carrier exp(i w0 t) is folded into the big powers
    big_re, big_im = math.cos(w0 * t), math.sin(w0 * t)
    powers_re, powers_im = np.empty(size), np.empty(size)
    k = 0
    while k < size:
        for r in range(min(block, size - k)):
            powers_re[k + r] = big_re * small_re[r] - big_im * small_im[r]
            powers_im[k + r] = big_re * small_im[r] + big_im * small_re[r]
        k += block
        big_re, big_im = (big_re * big_step_re - big_im * big_step_im,
                          big_re * big_step_im + big_im * big_step_re)
    for j in range(n_rows):
        acc = 0.0
        for k in range(size):
            acc += rows_re[j, k] * powers_re[k] - rows_im[j, k] * powers_im[k]
        out[j] = acc


class _Sweep:
    """x = a sin(phi(t)), phi = 2 pi f0 (2^(k t) - 1) / (k ln 2), k = +-rate/60 octave/s."""

    def __init__(self, amplitude: float, f_start: float, f_stop: float, rate: float,
                 n: int) -> None:
        self._a = amplitude
        self._f0 = f_start
        self._lam = math.copysign(rate / 60.0, f_stop - f_start) * math.log(2.0)
        self.length = math.log(f_stop / f_start) / self._lam
        self._n = n

    def derivatives(self, t: float) -> np.ndarray:
        lam, a = self._lam, self._a
        growth = math.exp(lam * t)
        phi = 2.0 * math.pi * self._f0 * (growth - 1.0) / lam
        d1 = 2.0 * math.pi * self._f0 * growth
        d2, d3 = d1 * lam, d1 * lam * lam
        sn, cs = math.sin(phi), math.cos(phi)
        col = np.array([
            a * sn,
            a * cs * d1,
            a * (cs * d2 - sn * d1**2),
            a * (cs * d3 - 3.0 * sn * d1 * d2 - cs * d1**3),
        ])
        return np.repeat(col[:, None], self._n, axis=1)


class _Pieces:
    """Piecewise quintics on shared breakpoints (one column per DOF), derivatives 0..3."""

    _FALLING = np.array([[math.perm(5 - k, nu) for k in range(6)] for nu in range(4)], float)
    _POWER = np.array([[max(5 - k - nu, 0) for k in range(6)] for nu in range(4)])

    def __init__(self, breaks: np.ndarray, coeffs: np.ndarray) -> None:
        self._x = breaks  # (m + 1,)
        self._c = coeffs  # (6, m, n_dof), highest power first

    def derivatives(self, t: float) -> np.ndarray:
        x = self._x
        if t <= x[0] or t >= x[-1]:
            return np.zeros((4, self._c.shape[2]))
        i = min(int(np.searchsorted(x, t, side="right")) - 1, x.size - 2)
        tau_powers = (t - x[i]) ** np.arange(6.0)
        return (self._FALLING * tau_powers[self._POWER]) @ self._c[:, i, :]


class ReferenceSignal:
    """A drive signal built once from :class:`ReferenceParameters`; evaluate with ``at(t)``."""

    def __init__(self, params: ReferenceParameters | None = None) -> None:
        p = params if params is not None else ReferenceParameters()
        self.params = p
        self.peak_stroke = None  # (6,) m|rad, only for records
        if p.signal == "random":
            self._active = [AXES.index(d) for d in p.dofs]
            self._source = _random_multisine(p, self._active)
            natural = None
        elif p.signal == "sine":
            self._active = [AXES.index(d) for d in p.dofs]
            coeffs = np.full((len(self._active), 1), -1j * p.amplitude)  # a sin = Re(-i a e^iwt)
            self._source = _GridMultisine(coeffs, 2.0 * math.pi * p.frequency, 0.0)
            natural = None
        elif p.signal == "sweep":
            self._active = [AXES.index(d) for d in p.dofs]
            self._source = _Sweep(p.amplitude, p.f_start, p.f_stop, p.sweep_rate,
                                  len(self._active))
            natural = self._source.length
        else:
            self._active, self._source, natural, sample_dt = _record_pieces(p)
        if p.duration is not None and natural is not None and p.duration > natural:
            raise ReferenceSignalError(
                f"parameter 'duration' = {p.duration!r} is out of range: the {p.signal} "
                f"ends at {natural:.6g} s")
        self.duration = p.duration if p.duration is not None else natural
        if self.duration is not None and self.duration < 2.0 * p.fade:
            raise ReferenceSignalError(f"parameter 'fade' = {p.fade!r}: the signal lasts "
                                       f"{self.duration:.6g} s, fade must be at most half")
        if p.signal == "record":
            self.peak_stroke = self.peak_pose(self.duration, dt=0.25 * sample_dt)
        if p.signal == "random" and self.duration is not None:
            self._normalise_rms(p.rms)

    def _normalise_rms(self, target: float, dt: float = 2e-3) -> None:
        """Scale each moving DOF so that its RMS over [0, duration], fades included, sampled
        every ``dt`` (s; 50 samples per period of the 10-Hz band edge keep the sampled RMS
        within 1e-4 of the continuous one), equals ``target``: what a run measures."""
        times = np.arange(0.0, self.duration + 0.5 * dt, dt)
        window = np.array([self.window(t)[0] for t in times])
        rms = np.sqrt(np.mean((self._source.pose_samples(times) * window) ** 2, axis=1))
        self._source.scale(target / rms)

    def window(self, t: float) -> tuple[float, float, float, float]:
        """Fade window and its 1st-3rd time derivatives at ``t`` (s): w, w', w'', w'''."""
        fade, end = self.params.fade, self.duration
        if fade == 0.0:
            return _ONE if t >= 0.0 and (end is None or t <= end) else _ZERO
        s_in = smoothstep7(t / fade)
        w_in = (s_in[0], s_in[1] / fade, s_in[2] / fade**2, s_in[3] / fade**3)
        if end is None:
            return w_in
        s_out = smoothstep7((end - t) / fade)
        w_out = (s_out[0], -s_out[1] / fade, s_out[2] / fade**2, -s_out[3] / fade**3)
        return _leibniz(w_in, w_out)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Reference at time ``t`` (s): pose (m, rad), vel (/s), acc (/s^2), jerk (/s^3)."""
        out = np.zeros((4, 6))
        w = self.window(t)
        if w == _ONE:
            out[:, self._active] = self._source.derivatives(t)
        elif w != _ZERO:
            out[:, self._active] = _leibniz(w, self._source.derivatives(t))
        return out[0], out[1], out[2], out[3]

    def peak_pose(self, t_end: float, dt: float = 1e-3) -> np.ndarray:
        """Largest |pose| (6,) sampled every ``dt`` (s) on [0, t_end] (s)."""
        times = np.arange(0.0, t_end + 0.5 * dt, dt)
        return np.max(np.abs([self.at(t)[0] for t in times]), axis=0)


def make_reference(**kwargs) -> ReferenceSignal:
    """Build a :class:`ReferenceSignal` from keyword parameters of ReferenceParameters."""
    return ReferenceSignal(ReferenceParameters(**kwargs))


def _random_multisine(p: ReferenceParameters, active: list[int]) -> _GridMultisine:
    df = 1.0 / p.period
    k0 = math.ceil(p.f_min / df - 1e-9)
    k1 = math.floor(p.f_max / df + 1e-9)
    size = k1 - k0 + 1
    amp = p.rms * math.sqrt(2.0 / size)  # N cosines of amplitude a have RMS a sqrt(N/2)
    streams = active if p.independent_dofs else [0] * len(active)
    phases = np.array([np.random.default_rng([p.seed, j]).uniform(0.0, 2.0 * math.pi, size)
                       for j in streams])
    return _GridMultisine(amp * np.exp(1j * phases), 2.0 * math.pi * k0 * df,
                          2.0 * math.pi * df)


def _record_pieces(p: ReferenceParameters):
    """Active DOFs, _Pieces of the shaped records, their common end (s) and sample step (s)."""
    records = []
    for dof, path in zip(("X", "Y", "Z"), (p.record_x, p.record_y, p.record_z), strict=True):
        if path:
            accel, dt = read_record(path)
            records.append((AXES.index(dof), accel, dt, path))
    dt = records[0][2]
    for _, _, other, path in records[1:]:
        if abs(other - dt) > 1e-9 * dt:
            raise RecordError(f"{path}: line 4: DT = {other!r} s differs from the other "
                              f"record's {dt!r} s; the records must share one sample step")
    # every DOF is kept until the longest record plus the tail: one common time grid
    n_out = max(int(round(p.lead_in / dt)) + accel.size + int(round(p.tail / dt))
                for _, accel, _, _ in records)
    breaks, coeffs = None, []
    for _, accel, _, _ in records:
        disp = p.scale * shaped_displacement(accel, dt, p.highpass, lead_in=p.lead_in,
                                             n_out=n_out)
        pp = quintic_pieces(disp, dt)
        breaks = pp.x
        coeffs.append(pp.c)
    active = [dof for dof, _, _, _ in records]
    return active, _Pieces(breaks, np.stack(coeffs, axis=-1)), float(breaks[-1]), dt
