"""Actuator mechanics: Coulomb/Stribeck/viscous friction and the end stops.

Elementwise on the 8 actuators; stroke x (m) from mid position, velocity v (m/s).
The net actuator force on the table is f = A P_L - friction(v) - end_stop(x, v).
"""

from __future__ import annotations

import numpy as np

#: penetration (m) over which the end-stop damping ramps up to its full value, so that the
#: contact force starts from zero instead of jumping by c*v at first contact
END_STOP_DAMPING_DEPTH = 1e-4


def friction_force(velocity, viscous: float, coulomb: float, stribeck: float,
                   stribeck_velocity: float, friction_velocity: float):
    """B v + (F_c + F_s exp(-(v/v_s)^2)) tanh(v/v_f) (N): opposes the motion."""
    v = np.asarray(velocity, dtype=float)
    level = coulomb + stribeck * np.exp(v * v * (-1.0 / (stribeck_velocity * stribeck_velocity)))
    return viscous * v + level * np.tanh(v * (1.0 / friction_velocity))


def end_stop_force(stroke, velocity, half_stroke: float, stiffness: float, damping: float):
    """Force of the end stops on the actuator rod (N), subtracted from the actuator force.

    One-sided spring-damper beyond +-half_stroke S: with the penetration d = x - clip(x, -S, S),
    f = k d + c min(|d|/d0, 1) v, limited to the sign of d (a stop only pushes the rod back,
    it never pulls it in); zero inside the stroke. Positive beyond +S.
    """
    x = np.asarray(stroke, dtype=float)
    pen = x - np.minimum(np.maximum(x, -half_stroke), half_stroke)
    ramp = np.minimum(np.abs(pen) * (1.0 / END_STOP_DAMPING_DEPTH), 1.0)
    raw = stiffness * pen + damping * ramp * np.asarray(velocity, dtype=float)
    return np.where(pen > 0.0, np.maximum(raw, 0.0), np.where(pen < 0.0, np.minimum(raw, 0.0),
                                                               0.0))


def beyond_stroke(stroke, half_stroke: float):
    """Bool per actuator: |x| > half_stroke."""
    return np.abs(np.asarray(stroke, dtype=float)) > half_stroke
