"""The target of the passes, from the scenario's Reference, computed offline: pass 1's
played reference acceleration without running pass 1 (for a first drive made before it).
"""

from __future__ import annotations

import numpy as np

from ..control.reference import ReferenceSignal
from ..physics.kinematics import AXES
from ..runs.record_check import reference_parameters


def pass_samples(passes) -> int:
    """Samples of a pass of ``passes`` (a ScenarioPasses): t = 0, dt, ..., the stop time."""
    sim = passes.scenario.simulation
    return int(round((sim.stop_time - sim.start_time) / passes.dt)) + 1


def target_of(passes, samples: int) -> np.ndarray:
    """(samples, axes) m/s^2: the scenario's reference acceleration on the iterated axes
    at the pass's sample times, as its Reference plays it (what pass 1 records without a
    pre-test, to rounding, and the target of every pass)."""
    signal = ReferenceSignal(reference_parameters(passes.reference.parameters))
    columns = [AXES.index(a) for a in passes.axes]
    out = np.zeros((4, 6))
    return np.array([signal.into(k * passes.dt, out)[2, columns] for k in range(samples)])

