"""A specimen's wrench for a whole table motion, in the frequency domain.

The specimen of :mod:`ehst.physics.specimen` is linear and time-invariant, so its wrench for
a sampled table acceleration history follows from the transfer function of each floor: per
horizontal axis, with r'' the rigid motion's acceleration of the floors (X'' + h_i Ry'' on X,
Y'' - h_i Rx'' on Y) and G(w) = sum_j phi_j phi_j^T M / (w_j^2 - w^2 + 2 i zeta w_j w) over
the mass-normalised modes,

    U(w) = -G(w) R''(w),     a_i = r_i'' + u_i'' = r_i'' - w^2 u_i,

the vertical mode likewise, and the wrench from the floors' accelerations and offsets as
:meth:`~ehst.physics.specimen.SpecimenModel.response` forms it. The history is zero-padded
before the FFT so that the free response after the motion dies out instead of wrapping
around: this is the response of a specimen at rest before the first sample. The accelerations
must be sampled finely enough to carry the motion's content (below the Nyquist frequency);
the specimen's modes may lie anywhere below it. SI units.
"""

from __future__ import annotations

import math

import numpy as np

from .specimen import SpecimenModel, SpecimenParameters, modes

__all__ = ["floor_transfer", "wrench_history"]

_DECAYS = 10.0  # padding: this many time constants 1 / (zeta w_1) of the slowest mode
_MAX_SAMPLES = 1 << 22  # the padded length's cap (an undamped mode then wraps around)


def floor_transfer(masses, stiffness, ratio: float, omega) -> np.ndarray:
    """G(w) (len(omega), n, n), s^2: the floors' relative displacement per unit rigid-motion
    acceleration is -G(w) (masses kg, stiffness N/m per storey, omega rad/s)."""
    w_j, shapes = modes(masses, stiffness)
    m = np.asarray(masses, dtype=float)
    omega = np.asarray(omega, dtype=float)[:, None]
    modal = 1.0 / (w_j**2 - omega**2 + 2j * ratio * w_j * omega)  # (k, n)
    return np.einsum("ij,kj,lj->kil", shapes, modal, shapes * m[:, None])


def _relative(transfer, rigid_acc, omega, n_fft: int) -> tuple[np.ndarray, np.ndarray]:
    """(u, u'') (samples, floors), m and m/s^2, for the rigid accelerations (samples,
    floors): U = -G R'' and -w^2 U, back over the padded length and cut to the samples."""
    spectrum = -np.einsum("kil,kl->ki", transfer, np.fft.rfft(rigid_acc, n=n_fft, axis=0))
    both = np.fft.irfft(np.stack([spectrum, -(omega**2)[:, None] * spectrum]), n=n_fft,
                        axis=1)[:, :len(rigid_acc)]
    return both[0], both[1]


def _padded_length(samples: int, dt: float, p: SpecimenParameters) -> int:
    w_1 = float(modes(p.masses, p.stiffness_x)[0][0])
    w_1 = min(w_1, float(modes(p.masses, p.stiffness_y)[0][0]), 2 * math.pi * p.vertical_frequency)
    zeta = min(p.damping_ratio, p.vertical_damping_ratio)
    pad = _DECAYS / max(zeta * w_1, 1e-300) / dt
    return 1 << max(1, math.ceil(math.log2(min(samples + max(samples, pad), _MAX_SAMPLES))))


def wrench_history(params: SpecimenParameters, pose, acc, dt: float) -> np.ndarray:
    """The specimen's wrench on the table (samples, 6), N and N m, for the table's pose
    (samples, 6), m and rad, and acceleration (samples, 6), m/s^2 and rad/s^2, sampled every
    ``dt`` s; the specimen at rest relative to the table before the first sample."""
    model = SpecimenModel(params)
    p, h, g = model.params, model.levels, model.params.gravity
    pose, acc = np.asarray(pose, dtype=float), np.asarray(acc, dtype=float)
    n_fft = _padded_length(len(acc), dt, p)
    omega = 2.0 * math.pi * np.fft.rfftfreq(n_fft, dt)
    m = np.asarray(p.masses, dtype=float)
    rigid_x = acc[:, [0]] + h * acc[:, [4]]
    rigid_y = acc[:, [1]] - h * acc[:, [3]]
    u_x, ddu_x = _relative(floor_transfer(m, p.stiffness_x, p.damping_ratio, omega), rigid_x,
                           omega, n_fft)
    u_y, ddu_y = _relative(floor_transfer(m, p.stiffness_y, p.damping_ratio, omega), rigid_y,
                           omega, n_fft)
    vertical = m.sum() * (2.0 * math.pi * p.vertical_frequency) ** 2
    _, ddu_z = _relative(floor_transfer([m.sum()], [vertical], p.vertical_damping_ratio,
                                        omega), acc[:, [2]], omega, n_fft)
    acc_x, acc_y, acc_z = rigid_x + ddu_x, rigid_y + ddu_y, acc[:, 2] + ddu_z[:, 0]
    offset_x, offset_y = u_x + h * pose[:, [4]], u_y - h * pose[:, [3]]
    return np.column_stack([-acc_x @ m, -acc_y @ m, -m.sum() * acc_z,
                            (acc_y * m) @ h - g * (offset_y @ m),
                            -(acc_x * m) @ h + g * (offset_x @ m), np.zeros(len(acc))])

