"""The target of the passes and the drive a correction is added to, from the scenario's
Reference, computed offline.

The Reference plays a drive record as pose = w(t) d(t): d the shaped (high-passed, doubly
integrated) record, w its fade window. Replaying the target itself (the played, faded
acceleration) through it does not give the target back near the ends: the fade acts twice,
and the zero-phase high-pass of a record cut at ``duration`` spreads the cut back over the
last seconds. Measured on elcentro_specimen.toml (``benchmarks/pseudoinverse_vs_iteration.py
--ends``): the replayed target is off by 35 / 112 / 17 % of the target's RMS over the last
0.5 s on X / Y / Z. The drive base here is the record's own motion without the fade and
continued ``pad`` seconds past the end (the Reference fades it out itself, and the shaping
sees the motion go on, as it did in pass 1): replayed, it is off by 8 / 8 / 0.6 % there.
"""

from __future__ import annotations

import numpy as np

from ..control.reference import ReferenceSignal
from ..physics.kinematics import AXES
from ..runs.record_check import reference_parameters

#: s, how far past the test's end the drive base goes on (the shaping's high-pass at 0.1 Hz
#: settles in a few of its 1.6-s time constants)
BASE_PAD_S = 5.0


def _acceleration(parameters: dict, axes, dt: float, samples: int) -> np.ndarray:
    signal = ReferenceSignal(reference_parameters(parameters))
    columns = [AXES.index(a) for a in axes]
    out = np.zeros((4, 6))
    return np.array([signal.into(k * dt, out)[2, columns] for k in range(samples)])


def pass_samples(passes) -> int:
    """Samples of a pass of ``passes`` (a ScenarioPasses): t = 0, dt, ..., the stop time."""
    sim = passes.scenario.simulation
    return int(round((sim.stop_time - sim.start_time) / passes.dt)) + 1


def target_of(passes, samples: int) -> np.ndarray:
    """(samples, axes) m/s^2: the scenario's reference acceleration on the iterated axes
    at the pass's sample times, as its Reference plays it (what pass 1 records without a
    pre-test, to rounding, and the target of every pass)."""
    return _acceleration(dict(passes.reference.parameters), passes.axes, passes.dt, samples)


def drive_base(passes, samples: int, pad: float = BASE_PAD_S) -> np.ndarray:
    """(samples + pad / dt, axes) m/s^2: the record's shaped motion without the fade, past
    the end by ``pad`` s: the drive whose replay is the target (see the module docstring)."""
    parameters = dict(passes.reference.parameters, fade=0.0, duration=None)
    return _acceleration(parameters, passes.axes, passes.dt, samples + int(round(pad / passes.dt)))
