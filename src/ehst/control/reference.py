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

from ..physics.kinematics import AXES
from .multisine import GRID_TOLERANCE, GridMultisine, grid_index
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


def _smoothstep7_values(x: np.ndarray) -> np.ndarray:
    """S(x) of :func:`smoothstep7` (no derivatives) at an array of x."""
    inner = x**4 * (35.0 - 84.0 * x + 70.0 * x**2 - 20.0 * x**3)
    return np.where(x <= 0.0, 0.0, np.where(x >= 1.0, 1.0, inner))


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
        self.record_step = None  # s, the records' sample step, only for records
        if p.signal == "random":
            self._active = [AXES.index(d) for d in p.dofs]
            self._source = _random_multisine(p, self._active)
            natural = None
        elif p.signal == "sine":
            self._active = [AXES.index(d) for d in p.dofs]
            coeffs = np.full((len(self._active), 1), -1j * p.amplitude)  # a sin = Re(-i a e^iwt)
            self._source = GridMultisine(coeffs, 2.0 * math.pi * p.frequency, 0.0)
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
        a = self._active  # output columns: a slice when the moving DOFs are consecutive
        self._columns = (slice(a[0], a[-1] + 1) if a and a == list(range(a[0], a[-1] + 1))
                         else a)
        self._table, self._table_step, self._period = None, None, 1
        if p.signal == "record":
            self.record_step = sample_dt
            self.peak_stroke = self.peak_pose(self.duration, dt=0.25 * sample_dt)
        if p.signal == "random" and self.duration is not None:
            self._normalise_rms(p.rms)

    def _normalise_rms(self, target: float, dt: float = 2e-3) -> None:
        """Scale each moving DOF so that its RMS over [0, duration], fades included, sampled
        every ``dt`` (s; 50 samples per period of the 10-Hz band edge keep the sampled RMS
        within 1e-4 of the continuous one), equals ``target``: what a run measures. The
        samples are summed in chunks (:meth:`GridMultisine.pose_sum_of_squares`)."""
        samples = math.ceil((self.duration + 0.5 * dt) / dt)  # those of np.arange(0, T, dt)
        total = self._source.pose_sum_of_squares(dt, samples, self.window_values)
        self._source.scale(target / np.sqrt(total / samples))

    def window_values(self, times: np.ndarray) -> np.ndarray:
        """The fade window w (without its derivatives) at an array of times (s)."""
        fade, end = self.params.fade, self.duration
        inside = (times >= 0.0) & ((times <= end) if end is not None else True)
        if fade == 0.0:
            return inside.astype(float)
        w = _smoothstep7_values(times / fade)
        return w if end is None else w * _smoothstep7_values((end - times) / fade)

    def tabulate(self, step: float) -> bool:
        """Tabulate a random signal on the time grid ``m * step`` (s) over its duration (or
        one repetition period), so that :meth:`at` on that grid is a table look-up (within
        1e-12 of the direct sum; elsewhere it stays a direct evaluation). True if it fits
        (see :meth:`GridMultisine.grid`)."""
        if self._table_step == step:
            return self._table is not None
        self._table, self._table_step = None, step
        if self.params.signal == "random":
            samples = (2**62 if self.duration is None  # endless: one whole period
                       else math.floor(self.duration / step + GRID_TOLERANCE) + 1)
            self._table = self._source.tabulate(step, samples)
        if self._table is not None:
            self._period = self._source.grid(step)[0]
        return self._table is not None

    def _derivatives(self, t: float) -> np.ndarray:
        """(4, n_active) pose..jerk of the source at ``t`` (s): the table on its grid."""
        if self._table is not None:
            m = grid_index(t, self._table_step)
            if m is not None and m >= 0:
                m %= self._period
                if m < self._table.shape[0]:
                    return self._table[m]
        return self._source.derivatives(t)

    def _faded(self, t: float) -> bool:
        """True unless ``window(t)`` is exactly 1 (the same comparisons as smoothstep7's)."""
        fade, end = self.params.fade, self.duration
        if fade == 0.0:
            return not (t >= 0.0 and (end is None or t <= end))
        return not (t / fade >= 1.0 and (end is None or (end - t) / fade >= 1.0))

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
        out = self.into(t, np.zeros((4, 6)))
        return out[0], out[1], out[2], out[3]

    def into(self, t: float, out: np.ndarray) -> np.ndarray:
        """Write pose, vel, acc, jerk at ``t`` (s) into the rows of ``out`` (4, 6), the
        columns of the moving DOFs only (the others are never written: pass zeros)."""
        if not self._faded(t):
            out[:, self._columns] = self._derivatives(t)
            return out
        w = self.window(t)
        if w == _ONE:
            out[:, self._columns] = self._derivatives(t)
        elif w != _ZERO:
            out[:, self._columns] = _leibniz(w, self._derivatives(t))
        else:
            out[:, self._columns] = 0.0
        return out

    def peak_pose(self, t_end: float, dt: float = 1e-3) -> np.ndarray:
        """Largest |pose| (6,) sampled every ``dt`` (s) on [0, t_end] (s)."""
        times = np.arange(0.0, t_end + 0.5 * dt, dt)
        return np.max(np.abs([self.at(t)[0] for t in times]), axis=0)


def make_reference(**kwargs) -> ReferenceSignal:
    """Build a :class:`ReferenceSignal` from keyword parameters of ReferenceParameters."""
    return ReferenceSignal(ReferenceParameters(**kwargs))


def _random_multisine(p: ReferenceParameters, active: list[int]) -> GridMultisine:
    df = 1.0 / p.period
    k0 = math.ceil(p.f_min / df - 1e-9)
    k1 = math.floor(p.f_max / df + 1e-9)
    size = k1 - k0 + 1
    amp = p.rms * math.sqrt(2.0 / size)  # N cosines of amplitude a have RMS a sqrt(N/2)
    streams = active if p.independent_dofs else [0] * len(active)
    phases = np.array([np.random.default_rng([p.seed, j]).uniform(0.0, 2.0 * math.pi, size)
                       for j in streams])
    return GridMultisine(amp * np.exp(1j * phases), 2.0 * math.pi * k0 * df,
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
