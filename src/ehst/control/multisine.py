"""Multisines on a frequency grid: direct evaluation at any time, and tabulation on a time grid.

A multisine here is ``Re sum_k A_jk exp(i w_k t)`` per DOF j on the grid ``w_k = w0 + k dw``
with its exact 1st-3rd time derivatives (derivative n multiplies line k by ``(i w_k)^n``).

* :meth:`GridMultisine.derivatives` evaluates the sum at any ``t`` (the compiled kernel
  :func:`multisine_sum`: three complex exponentials and one product with the coefficient
  rows, relative error about ``2 sqrt(N)`` machine epsilon).
* :meth:`GridMultisine.tabulate` samples it at ``t = m dt`` by inverse real FFT over one
  repetition period, when the lines are harmonics of that period on the ``dt`` grid
  (``2 pi / (dw dt)`` and ``w0 / dw`` integers, every line below Nyquist). The phase of line
  ``n`` at sample ``m`` is then ``2 pi (n m mod L) / L`` exactly: the table agrees with the
  exact sum within a few machine epsilon of the signal's peak, whatever the run's length
  (``tests/control/test_control_multisine.py`` checks 1e-12 against an exact-phase sum).
  One period of four derivatives of three DOFs at 0.5 ms is 200 000 x 12 values (19 MB);
  a shorter signal keeps only the samples it needs (10 s: 1.9 MB).
* :meth:`GridMultisine.pose_sum_of_squares` accumulates ``sum (pose(m dt) w(m dt))^2`` over
  ``m < n`` in chunks (the memory does not grow with ``n``), for the RMS normalisation.
"""

from __future__ import annotations

import math

import numpy as np

from ..physics.jit import kernel

CHUNK = 65536  # samples per chunk of the sum of squares
GRID_TOLERANCE = 1e-9  # |t / dt - m| up to which t counts as the grid point m (in steps)


class GridMultisine:
    """Re sum_k A_jk exp(i w_k t) per DOF j on the grid w_k = w0 + k dw, exact derivatives.

    Parameters
    ----------
    coeffs : ndarray
        (n_dof, N) complex line amplitudes (m or rad).
    w0, dw : float
        First line and line spacing (rad/s).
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

    @property
    def dofs(self) -> int:
        """Number of DOF signals."""
        return self._n

    def scale(self, factors: np.ndarray) -> None:
        """Multiply DOF j's signal (and its derivatives) by ``factors[j]``."""
        self._rows *= np.tile(np.asarray(factors, dtype=float), 4)[:, None]
        self._split()

    def _split(self) -> None:
        self._rows_re = np.ascontiguousarray(self._rows.real)
        self._rows_im = np.ascontiguousarray(self._rows.imag)

    def pose_samples(self, times: np.ndarray) -> np.ndarray:
        """Pose (n_dof, len(times)) at many times, each evaluated directly."""
        out = np.empty((self._n, times.size))
        sample = np.empty(self._n)
        rows_re, rows_im = self._rows_re[: self._n], self._rows_im[: self._n]
        for j, t in enumerate(times.tolist()):
            multisine_sum(rows_re, rows_im, self._w0, self._dw, self._block, t, sample)
            out[:, j] = sample
        return out

    def derivatives(self, t: float) -> np.ndarray:
        """Pose, vel, acc, jerk (4, n_dof) at ``t`` (s), evaluated directly."""
        out = np.empty(self._rows.shape[0])
        multisine_sum(self._rows_re, self._rows_im, self._w0, self._dw, self._block, t, out)
        return out.reshape(4, self._n)

    # ------------------------------------------------------------------ time grid
    def grid(self, dt: float) -> tuple[int, int] | None:
        """``(L, n0)``: samples per repetition period and first line's harmonic number on
        the grid ``t = m dt`` (s), or None if the lines are no harmonics of a period of a
        whole number of samples, or reach Nyquist."""
        if not (dt > 0.0 and self._dw > 0.0):
            return None
        period = 2.0 * math.pi / self._dw
        length, first = round(period / dt), round(self._w0 / self._dw)
        if (length < 2 or abs(length * dt - period) > 1e-9 * period
                or abs(first * self._dw - self._w0) > 1e-9 * self._dw
                or first < 1 or 2 * (first + self._size - 1) >= length):
            return None
        return length, first

    def _period_rows(self, rows: range, length: int, first: int):
        """Yield (row, samples over one period (L,)) for each coefficient row in ``rows``:
        irfft(X, L)[m] = (2/L) Re sum_n X_n exp(2 pi i n m / L) for 0 < n < L/2."""
        spectrum = np.zeros(length // 2 + 1, dtype=complex)
        for r in rows:
            spectrum[first:first + self._size] = self._rows[r] * (0.5 * length)
            yield r, np.fft.irfft(spectrum, length)

    def tabulate(self, dt: float, samples: int) -> np.ndarray | None:
        """Pose, vel, acc, jerk at ``t = m dt`` for ``m < min(samples, L)``, as a
        (rows, 4, n_dof) array; sample m of a longer run is row ``m mod L``. None if the
        lines do not fit the grid (see :meth:`grid`)."""
        fit = self.grid(dt)
        if fit is None:
            return None
        length, first = fit
        table = np.empty((min(samples, length), 4, self._n))
        for r, values in self._period_rows(range(4 * self._n), length, first):
            table[:, r // self._n, r % self._n] = values[: table.shape[0]]
        return table

    def pose_sum_of_squares(self, dt: float, samples: int, window) -> np.ndarray:
        """``sum_{m < samples} (pose_j(m dt) window(m dt))^2`` per DOF (n_dof,), in chunks of
        :data:`CHUNK` samples; ``window(times)`` gives the weight at an array of times."""
        fit = self.grid(dt)
        period = None
        if fit is not None:
            period = np.empty((self._n, fit[0]))
            for r, values in self._period_rows(range(self._n), *fit):
                period[r] = values
        total = np.zeros(self._n)
        for start in range(0, samples, CHUNK):
            index = np.arange(start, min(start + CHUNK, samples))
            times = index * dt
            pose = (period[:, index % fit[0]] if period is not None
                    else self.pose_samples(times))
            total += np.sum((pose * window(times)) ** 2, axis=1)
        return total


def grid_index(t: float, dt: float) -> int | None:
    """The sample ``m`` of the grid ``m dt`` that ``t`` (s) falls on (within
    :data:`GRID_TOLERANCE` steps: a master's ``t0 + k h`` or ``t + h``), else None."""
    x = t / dt
    m = round(x)
    return m if abs(x - m) <= GRID_TOLERANCE else None


@kernel
def multisine_sum(rows_re, rows_im, w0, dw, block, t, out):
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
