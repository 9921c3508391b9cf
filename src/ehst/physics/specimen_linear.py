"""The specimen's step and response as two constant matrices, for a fixed communication step.

:class:`~ehst.physics.specimen.SpecimenModel` is linear: over a step h its next state is a
linear function of z = [state (4n + 2), pose (6), vel (6)], and so is its response (wrench,
floor accelerations, drifts) at z. :class:`LinearSpecimen` holds both maps, taken column by
column from the model's own ``step`` and ``response`` at the unit vectors of z, so that one
step is one matrix-vector product and one read another (the FMU's per-step cost; the model's
per-axis slicing and concatenation cost several times more, benchmarks/specimen_cost.py).

The products equal the model's results to rounding: each is a sum of the same terms in
another order, so they differ by a few ulps of the largest term (tests: rtol 1e-12).
"""

from __future__ import annotations

import numpy as np

from .specimen import MAX_STOREYS, SpecimenModel

#: the response vector's parts in order, each (name, size): the Specimen FMU's outputs
RESPONSE_LAYOUT = (("wrench", 6), ("floor_acc_x", MAX_STOREYS), ("floor_acc_y", MAX_STOREYS),
                   ("floor_acc_z", 1), ("drift_x", MAX_STOREYS), ("drift_y", MAX_STOREYS),
                   ("base_shear", 2))


def response_vector(model: SpecimenModel, state, pose, vel) -> np.ndarray:
    """The model's response at (state, pose, vel) as one vector in RESPONSE_LAYOUT's order
    (floors beyond the model's storeys: 0)."""
    r = model.response(state, pose, vel)
    pad = np.zeros(MAX_STOREYS - model.n)
    return np.concatenate([r.wrench, r.acc_x, pad, r.acc_y, pad, [r.acc_z], r.drift_x, pad,
                           r.drift_y, pad, r.wrench[:2]])


class LinearSpecimen:
    """``model`` over steps of ``h`` (s): ``step_map`` (m, m + 12) and ``response_map``
    (25, m + 12), m = model.state_size, acting on z = [state, pose, vel]."""

    def __init__(self, model: SpecimenModel, h: float):
        self.model, self.h = model, float(h)
        m = self.state_size = model.state_size
        size = m + 12
        self.step_map = np.empty((m, size))
        self.response_map = np.empty((sum(n for _, n in RESPONSE_LAYOUT), size))
        for j, unit in enumerate(np.eye(size)):
            state, pose, vel = unit[:m], unit[m:m + 6], unit[m + 6:]
            self.step_map[:, j] = model.step(state, pose, vel, self.h)
            self.response_map[:, j] = response_vector(model, state, pose, vel)

    def step(self, z: np.ndarray) -> np.ndarray:
        """The state (m,) after one step from z = [state, pose, vel] (m + 12,)."""
        return self.step_map @ z

    def response(self, z: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The response vector (25,) at z, in RESPONSE_LAYOUT's order (into ``out``)."""
        return np.dot(self.response_map, z, out=out)
