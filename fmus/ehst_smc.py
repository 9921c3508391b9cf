"""Smc FMU.

Sliding-mode control with a fixed switching gain and no integral (the SMC baseline).
Shares every common parameter with the other three sliding-mode FMUs.
"""

from ehst.fmi.controller_slave import SlidingModeSlave


class Smc(SlidingModeSlave):
    """Sliding-mode control with a fixed switching gain and no integral (the SMC baseline)."""

    description = (
        "Sliding-mode control with a fixed switching gain and no integral (the SMC baseline)"
    )
    adaptive = False
    integral = False

    def __init__(self, **kwargs):
        # Keep this method: pythonfmu 0.7 crashes (segmentation fault) when a slave class
        # without a zero-argument super() call is instantiated a second time in a process.
        super().__init__(**kwargs)
