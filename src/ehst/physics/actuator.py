"""Actuator mechanics: Coulomb/Stribeck/viscous friction and the end stops.

Elementwise on the 8 actuators; stroke x (m) from mid position, velocity v (m/s).
The net actuator force on the table is f = A P_L - friction(v) - end_stop(x, v).
"""

from __future__ import annotations

import numpy as np

from ._plant_kernel import END_STOP_DAMPING_DEPTH, FRICTION_EXP_FLOOR, end_stop, friction
from .jit import kernel

__all__ = ["END_STOP_DAMPING_DEPTH", "friction_force", "end_stop_force", "beyond_stroke",
           "update_end_stop_flags"]

# elementwise over arrays: the plant kernel's scalar functions (one implementation)
_friction = np.vectorize(friction, otypes=[float])
_end_stop = np.vectorize(end_stop, otypes=[float])


def friction_force(velocity, viscous: float, coulomb: float, stribeck: float,
                   stribeck_velocity: float, friction_velocity: float):
    """B v + (F_c + F_s exp(-(v/v_s)^2)) tanh(v/v_f) (N): opposes the motion.

    (The exponent is floored at FRICTION_EXP_FLOOR = -50: a Stribeck term below 2e-22 F_s.)
    """
    result = _friction(np.asarray(velocity, dtype=float), float(viscous), float(coulomb),
                       float(stribeck), -1.0 / (stribeck_velocity * stribeck_velocity),
                       1.0 / friction_velocity, FRICTION_EXP_FLOOR)
    return result[()] if result.ndim == 0 else result


def end_stop_force(stroke, velocity, half_stroke: float, stiffness: float, damping: float):
    """Force of the end stops on the actuator rod (N), subtracted from the actuator force.

    One-sided spring-damper beyond +-half_stroke S: with the penetration d = x - clip(x, -S, S),
    f = k d + c min(|d|/d0, 1) v, limited to the sign of d (a stop only pushes the rod back,
    it never pulls it in); zero inside the stroke. Positive beyond +S.
    """
    return _end_stop(np.asarray(stroke, dtype=float), np.asarray(velocity, dtype=float),
                     float(half_stroke), float(stiffness), float(damping))


def beyond_stroke(stroke, half_stroke: float):
    """Bool per actuator: |x| > half_stroke."""
    return np.abs(np.asarray(stroke, dtype=float)) > half_stroke


@kernel
def update_end_stop_flags(stroke, half_stroke, flags) -> int:
    """Set ``flags[i]`` to 1.0 where |stroke[i]| > half_stroke, else 0.0 (float arrays of one
    size); return the actuators newly beyond their stroke (flag 0 before) as a bit mask,
    bit i for actuator i. One compiled loop: the plant FMU does this after every step."""
    new = 0
    for i in range(stroke.size):
        hit = abs(stroke[i]) > half_stroke
        if hit and flags[i] == 0.0:
            new |= 1 << i
        flags[i] = 1.0 if hit else 0.0
    return new
