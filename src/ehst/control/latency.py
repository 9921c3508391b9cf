"""A controller computer's output latency: each output vector is held ``steps`` samples.

The value computed from the inputs sampled at t_k is presented from t_{k+steps} on and held
until the next one replaces it; before the first ``steps`` computations the initial value
(zeros) is presented. ``steps = 0`` presents each value at once (no latency).
"""

from __future__ import annotations

import numpy as np

from .predictor import check_steps
from .validation import ControlParameterError

MAX_LATENCY = 8  # steps


class OutputLatency:
    """A FIFO of ``steps`` output vectors of ``size`` values; its state is the FIFO."""

    def __init__(self, steps: int, size: int) -> None:
        self.steps = check_steps("latency_steps", steps, MAX_LATENCY)
        self.size = int(size)
        self._queue = np.zeros((self.steps, self.size))

    def push(self, value: np.ndarray) -> np.ndarray:
        """Store the newly computed ``value`` (size,); return what is presented now."""
        value = np.asarray(value, dtype=float)
        if self.steps == 0:
            return value
        self._queue[:-1] = self._queue[1:].copy()
        self._queue[-1] = value
        return self._queue[0].copy()

    def presented(self) -> np.ndarray:
        """The value presented now (zeros before the first ``steps`` pushes)."""
        return self._queue[0].copy() if self.steps else np.zeros(self.size)

    def get_state(self) -> np.ndarray:
        """The FIFO, oldest first, flat (steps * size,)."""
        return self._queue.ravel().copy()

    def set_state(self, state: np.ndarray) -> None:
        """Restore :meth:`get_state` exactly; raises ControlParameterError on a wrong size."""
        arr = np.asarray(state, dtype=float).ravel()
        if arr.size != self._queue.size or not np.all(np.isfinite(arr)):
            raise ControlParameterError(f"latency state: expected {self._queue.size} finite "
                                        f"values, got {arr.size}")
        self._queue[:] = arr.reshape(self._queue.shape)
