"""The plant stepped over many communication steps in one compiled loop (private to
trajectory.py): the same step as PlantModel.step (RK4, the stability-sized substeps) and the
same outputs as PlantModel.outputs, without a Python call per step."""

from __future__ import annotations

import math

import numpy as np

from ._plant_kernel import fill_forcing, integrate, outputs, spool_bound
from .jit import kernel

#: RK4 stability bound of plant.RK4_STABLE_STEP (h_sub * stiffest rate <= this)
_STABLE_STEP = 2.5


@kernel
def run_steps(x0, currents, h, requested, c, mats, scalars, exact, poles, recorded):
    """Step from state x0 (36,) under currents (n, 8) A (row k held over step k) with step h
    (s); fill recorded (n + 1, 4, 8) with x_act, a_act, p_load, f_act at every point (row 0:
    x0). ``poles``: (pressure pole per unit opening, other poles, leak pole, omega^2,
    1/omega). Returns the points filled (fewer than n + 1 if the state became non-finite)."""
    n = currents.shape[0]
    forcing, free = np.empty(36), np.zeros(36)
    stroke, velocity, acceleration, force = np.empty(8), np.empty(8), np.empty(8), np.empty(8)
    command = np.empty(8)
    y = x0.copy()
    for k in range(n + 1):
        outputs(y, free, c, mats, scalars, exact, stroke, velocity, acceleration, force)
        for i in range(8):
            recorded[k, 0, i] = stroke[i]
            recorded[k, 1, i] = acceleration[i]
            recorded[k, 2, i] = y[16 + i]
            recorded[k, 3, i] = force[i]
        if k == n:
            return n + 1
        fill_forcing(currents[k], c, forcing)
        for i in range(8):
            command[i] = forcing[8 + i] / poles[3]
        bound = spool_bound(y, command, poles[4])
        rate = max(poles[0] * min(bound, 1.0), poles[1]) + poles[2]
        substeps = max(requested, int(math.ceil(h * rate / _STABLE_STEP - 1e-9)), 1)
        y = integrate(y, forcing, h, substeps, c, mats, scalars, exact)
        for j in range(36):
            if not math.isfinite(y[j]):
                return k + 1
    return n + 1
