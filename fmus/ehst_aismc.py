"""Aismc FMU.

Adaptive integral sliding-mode control (the paper's AISMC).
Shares every common parameter with the other three sliding-mode FMUs.
"""

from ehst.fmi.controller_slave import SlidingModeSlave


class Aismc(SlidingModeSlave):
    """Adaptive integral sliding-mode control (the paper's AISMC)."""

    description = (
        "Adaptive integral sliding-mode control (the paper's AISMC)"
    )
    adaptive = True
    integral = True

    def __init__(self, **kwargs):
        # Keep this method: pythonfmu 0.7 crashes (segmentation fault) when a slave class
        # without a zero-argument super() call is instantiated a second time in a process.
        super().__init__(**kwargs)
