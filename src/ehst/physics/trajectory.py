"""The plant's recorded signals over a sequence of steps, in one compiled loop.

:func:`simulate_outputs` steps a :class:`~ehst.physics.plant.PlantModel` exactly as repeated
``PlantModel.step`` calls do (classical RK4, the substeps its stability bound asks for, at
least DEFAULT_SUBSTEPS) and returns what a lab records, without a Python call per step: the
identification (:mod:`ehst.identify`) simulates thousands of windows this way.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _trajectory_kernel
from .plant import DEFAULT_SUBSTEPS, STATE_SIZE, PlantModel

__all__ = ["SimulatedSignals", "simulate_outputs"]


class SimulatedSignals(NamedTuple):
    """The plant's outputs at the n + 1 points of a simulation, (n + 1, 8) each, SI units."""

    x_act: np.ndarray  # m
    a_act: np.ndarray  # m/s^2
    p_load: np.ndarray  # Pa
    f_act: np.ndarray  # N
    points: int  # points filled (n + 1, or fewer if the state became non-finite)


def simulate_outputs(model: PlantModel, x0, currents, h: float,
                     substeps: int = DEFAULT_SUBSTEPS) -> SimulatedSignals:
    """Outputs of ``model`` from state x0 (36,) under total valve currents (n, 8) A, row k
    held over the step from t_k to t_k + h (s); point 0 is x0's. No external wrench."""
    x0 = np.ascontiguousarray(x0, dtype=float)
    currents = np.ascontiguousarray(currents, dtype=float)
    if x0.shape != (STATE_SIZE,) or currents.ndim != 2 or currents.shape[1] != 8:
        raise ValueError(f"expected a state of {STATE_SIZE} values and currents (n, 8), got "
                         f"{x0.shape} and {currents.shape}")
    n = currents.shape[0]
    recorded = np.full((n + 1, 4, 8), np.nan)
    poles = np.array([model._pressure_pole, model._other_poles, model._leak_pole,
                      model._omega2, model._inv_omega])
    filled = _trajectory_kernel.run_steps(x0, currents, float(h), int(substeps),
                                          model._const_table(), model._mats(), model._scalars,
                                          model.exact_geometry, poles, recorded)
    return SimulatedSignals(recorded[:, 0], recorded[:, 1], recorded[:, 2], recorded[:, 3],
                            int(filled))
