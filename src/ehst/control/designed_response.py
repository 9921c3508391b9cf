"""The table motion ThreeState's design promises: the reference through G'(s) = 1/P(s).

ThreeState's gains make the closed loop y/r = 1/P(s), P(s) = (s/w_b + 1)(s^2/w_h^2 +
2 xi_h s/w_h + 1) (Eq. 2, :mod:`.three_state`): at low frequency the table lags the reference
by 1/w_b + 2 xi_h/w_h (14 ms with the paper's 20-Hz w_b, 30-Hz w_h, 0.6). A compensation
that must act when the table moves, not when the reference does (the friction feedforward:
Coulomb friction reverses with the table's velocity), evaluates it on this response.

Each factor is discretised by the bilinear transform at the sample step h, the first-order
one prewarped at w_b and the second-order one at w_h (as :func:`.compensation.bilinear_biquad`),
and both run on any number of channels at once, starting at rest on their first input.
"""

from __future__ import annotations

import math

import numpy as np

from .compensation import bilinear_biquad, biquad_rest_state, biquad_step
from .validation import ControlParameterError, check_range


class DesignedResponse:
    """y = x / P(s) per channel for ``channels`` signals sampled every ``h`` (s).

    ``omega_b``, ``omega_h`` in rad/s, ``xi_h`` (-): the factors of P(s). The state (size
    ``STATE_SIZE``) is the first-order section's, the second-order section's two, and a flag
    for "started".
    """

    def __init__(self, omega_b: float, omega_h: float, xi_h: float, channels: int) -> None:
        self.omega_b, self.omega_h, self.xi_h = float(omega_b), float(omega_h), float(xi_h)
        self.channels = int(channels)
        self.STATE_SIZE = 3 * self.channels + 1
        self._state = np.zeros(self.STATE_SIZE)
        self._h = None
        self._first = self._second = None

    def _coefficients(self, h: float) -> None:
        if self._h != h:
            check_range("h", h, 0.0, unit="s")
            nyquist = 0.5 * math.pi / h  # prewarp below it
            # 1/(s/w_b + 1) with s = c (z - 1)/(z + 1), c = w_p / tan(w_p h / 2):
            # b0 (1 + z^-1) / (1 + a1 z^-1), b0 = 1/(1 + c/w_b), a1 = (1 - c/w_b) b0
            prewarp = min(self.omega_b, nyquist)
            ratio = prewarp / math.tan(0.5 * prewarp * h) / self.omega_b
            self._first = (1.0 / (1.0 + ratio), (1.0 - ratio) / (1.0 + ratio))
            self._second = bilinear_biquad(
                (0.0, 0.0, 1.0), (1.0 / self.omega_h**2, 2.0 * self.xi_h / self.omega_h, 1.0),
                h, min(self.omega_h, nyquist))
            self._h = h

    def step(self, h: float, x: np.ndarray) -> np.ndarray:
        """The response (channels,) to the input ``x`` (channels,) of this step of ``h`` (s)."""
        self._coefficients(h)
        n, st = self.channels, self._state
        x = np.asarray(x, dtype=float)
        (b0, a1), (b, a) = self._first, self._second
        if st[-1] < 0.5:  # at rest on the first input: y = x, steady states
            st[:n] = x - b0 * x
            st[n:2 * n], st[2 * n:3 * n] = biquad_rest_state(b, a, x)
            st[-1] = 1.0
        y1 = b0 * x + st[:n]  # first order, direct form II transposed: b1 = b0
        st[:n] = b0 * x - a1 * y1
        y, z1, z2 = biquad_step(b, a, y1, st[n:2 * n].copy(), st[2 * n:3 * n].copy())
        st[n:2 * n], st[2 * n:3 * n] = z1, z2
        return y

    def reset(self) -> None:
        """Not started: the next step starts at rest on its input."""
        self._state[:] = 0.0

    def get_state(self) -> np.ndarray:
        """A copy of the state (STATE_SIZE,)."""
        return self._state.copy()

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state from :meth:`get_state` (raises on a wrong size)."""
        arr = np.asarray(state, dtype=float).ravel()
        if arr.size != self.STATE_SIZE or not np.all(np.isfinite(arr)):
            raise ControlParameterError(f"designed-response state: expected "
                                        f"{self.STATE_SIZE} finite values, got {arr.size}")
        self._state[:] = arr
