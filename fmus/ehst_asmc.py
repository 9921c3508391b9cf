"""Asmc FMU.

Adaptive sliding-mode control: switching gain adapted online (Eq. 20, leakage).
Shares every common parameter with the other three sliding-mode FMUs.
"""

from ehst.fmi.controller_slave import SlidingModeSlave


class Asmc(SlidingModeSlave):
    """Adaptive sliding-mode control: switching gain adapted online (Eq. 20, leakage)."""

    description = (
        "Adaptive sliding-mode control: switching gain adapted online (Eq. 20, leakage)"
    )
    adaptive = True
    integral = False

    def __init__(self, **kwargs):
        # Keep this method: pythonfmu 0.7 crashes (segmentation fault) when a slave class
        # without a zero-argument super() call is instantiated a second time in a process.
        super().__init__(**kwargs)
