"""Ismc FMU.

Integral sliding-mode control: integral of the pose error in the surface (Eq. 16).
Shares every common parameter with the other three sliding-mode FMUs.
"""

from ehst.fmi.controller_slave import SlidingModeSlave


class Ismc(SlidingModeSlave):
    """Integral sliding-mode control: integral of the pose error in the surface (Eq. 16)."""

    description = (
        "Integral sliding-mode control: integral of the pose error in the surface (Eq. 16)"
    )
    adaptive = False
    integral = True

    def __init__(self, **kwargs):
        # Keep this method: pythonfmu 0.7 crashes (segmentation fault) when a slave class
        # without a zero-argument super() call is instantiated a second time in a process.
        super().__init__(**kwargs)
