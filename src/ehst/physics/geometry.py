"""Exact actuator geometry of the 8-actuator table: hinge points, strokes, Jacobian, FK.

Frames and conventions (docs/model.md, "Geometry"):

* World frame fixed to the foundation; the reference point of the table is the centre of the
  actuator plane, at the origin when the table is at mid stroke. Z points up.
* Pose ``q = [X, Y, Z, Rx, Ry, Rz]`` (m, m, m, rad, rad, rad): the table's reference point is at
  ``p = q[:3]`` and its orientation is ``R = Rz(Rz) @ Ry(Ry) @ Rx(Rx)`` (roll about X first,
  then pitch about Y, then yaw about Z, all about fixed world axes).
* Every hinge lies in the actuator plane z = 0 of the table. Platform hinges in table
  coordinates (r = lever arm = hinge_spacing/2, H = horizontal_hinge_distance)::

      x1 (-H, -r, 0)  x2 (-H, +r, 0)     actuator axis +X
      y1 (+r, -H, 0)  y2 (-r, -H, 0)     actuator axis +Y
      z1 (+r, +r, 0)  z2 (+r, -r, 0)  z3 (-r, -r, 0)  z4 (-r, +r, 0)   axis +Z

  Each base hinge sits one ``actuator_length`` L0 behind its platform hinge along the axis,
  so every actuator is exactly aligned with its axis and L0 long at mid stroke.
* Stroke ``s_i = |p + R b_i - a_i| - L0`` (extension positive: it pushes the table along the
  positive axis). For small poses ``s = decomposition_matrix(r) @ q`` (paper Eq. 5/7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import EhstError
from . import _plant_kernel
from .parameters import PlantParameters


class KinematicsError(ValueError, EhstError):
    """Forward kinematics did not converge or a pose is outside the reachable set."""


@dataclass(frozen=True)
class ActuatorGeometry:
    """Hinge layout, arrays shaped (3, 8): column i is actuator i (order x1 x2 y1 y2 z1..z4)."""

    base: np.ndarray  # m, base hinges a_i in the world frame
    platform: np.ndarray  # m, platform hinges b_i in table coordinates
    length: float  # m, hinge-to-hinge length L0 at mid stroke
    lever_arm: float  # m, r


def actuator_geometry(params: PlantParameters) -> ActuatorGeometry:
    """The hinge layout for ``params`` (lever arm r = hinge_spacing/2, see module docstring)."""
    r = params.rotation_scale
    h = params.horizontal_hinge_distance
    length = params.actuator_length
    platform = np.array(
        [
            [-h, -h, r, -r, r, r, -r, -r],
            [-r, r, -h, -h, r, -r, -r, r],
            [0.0] * 8,
        ]
    )
    axes = np.zeros((3, 8))
    axes[0, 0:2] = 1.0
    axes[1, 2:4] = 1.0
    axes[2, 4:8] = 1.0
    base = platform - length * axes
    base.setflags(write=False)
    platform.setflags(write=False)
    return ActuatorGeometry(base=base, platform=platform, length=length, lever_arm=r)


def _elementary(angle: float, axis: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation about one axis by ``angle`` (rad) and its first two derivatives (1/rad^k)."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    rot = np.zeros((3, 3))
    d1 = np.zeros((3, 3))
    d2 = np.zeros((3, 3))
    rot[axis, axis] = 1.0
    rot[i, i], rot[i, j], rot[j, i], rot[j, j] = c, -s, s, c
    d1[i, i], d1[i, j], d1[j, i], d1[j, j] = -s, -c, c, -s
    d2[i, i], d2[i, j], d2[j, i], d2[j, j] = -c, s, -s, -c
    return rot, d1, d2


def rotation_matrix(angles) -> np.ndarray:
    """R = Rz @ Ry @ Rx for ``angles = [Rx, Ry, Rz]`` (rad)."""
    rx, ry, rz = (_elementary(float(a), k)[0] for k, a in enumerate(angles))
    return rz @ ry @ rx


def rotation_matrix_derivatives(angles) -> np.ndarray:
    """dR/dRx, dR/dRy, dR/dRz stacked (3, 3, 3) for ``angles = [Rx, Ry, Rz]`` (rad)."""
    (rx, dx, _), (ry, dy, _), (rz, dz, _) = (
        _elementary(float(a), k) for k, a in enumerate(angles)
    )
    return np.stack([rz @ ry @ dx, rz @ dy @ rx, dz @ ry @ rx])


def rotation_matrix_second_rate(angles, rates) -> np.ndarray:
    """d^2R/dt^2 at zero angular acceleration: sum_jk d2R/dj dk * rate_j * rate_k (1/s^2).

    ``angles`` (rad) and ``rates`` (rad/s) are [Rx, Ry, Rz] and their time derivatives.
    """
    (rx, dx, ddx), (ry, dy, ddy), (rz, dz, ddz) = (
        _elementary(float(a), k) for k, a in enumerate(angles)
    )
    wx, wy, wz = (float(w) for w in rates)
    first = [dx * wx, dy * wy, dz * wz]
    return (
        ddz * wz**2 @ ry @ rx
        + rz @ (ddy * wy**2) @ rx
        + rz @ ry @ (ddx * wx**2)
        + 2.0 * (first[2] @ first[1] @ rx + first[2] @ ry @ first[0] + rz @ first[1] @ first[0])
    )


def rotation_rate_matrices(angles, rates) -> tuple[np.ndarray, np.ndarray]:
    """[w]x and [a]x + [w]x^2 (3x3 each, 1/s and 1/s^2): R' = [w]x R, R'' = (second) R.

    w is the spatial angular velocity of R = Rz Ry Rx for angle rates ``rates`` (rad/s) and
    a its derivative at zero angle acceleration: with the axes a_x = Rz Ry e_x,
    a_y = Rz e_y, a_z = e_z, w = sum_k rate_k a_k and
    a = rate_y (rate_z a_z x a_y) + rate_x ((rate_z a_z + rate_y a_y) x a_x).
    """
    _, ry, rz = (float(a) for a in angles)
    w_cross, second = np.empty((3, 3)), np.empty((3, 3))
    _plant_kernel.rotation_rates(ry, rz, *(float(w) for w in rates), w_cross, second)
    return w_cross, second


def skew_matrix(vector) -> np.ndarray:
    """[c]x (3, 3) with [c]x v = c x v."""
    cx, cy, cz = (float(c) for c in vector)
    return np.array([[0.0, -cz, cy], [cz, 0.0, -cx], [-cy, cx, 0.0]])


def hinge_vectors(pose, geometry: ActuatorGeometry) -> np.ndarray:
    """d_i = p + R b_i - a_i (3, 8), m: from base hinge to platform hinge."""
    pose = np.asarray(pose, dtype=float)
    return pose[:3, None] + rotation_matrix(pose[3:]) @ geometry.platform - geometry.base


def actuator_lengths(pose, geometry: ActuatorGeometry) -> np.ndarray:
    """Hinge-to-hinge lengths |d_i| (8,), m, for a pose (m, rad)."""
    return np.linalg.norm(hinge_vectors(pose, geometry), axis=0)


def actuator_strokes(pose, geometry: ActuatorGeometry) -> np.ndarray:
    """Exact strokes L_i(q) - L0 (8,), m, for a pose [X Y Z Rx Ry Rz] (m, rad)."""
    return actuator_lengths(pose, geometry) - geometry.length


def stroke_jacobian(pose, geometry: ActuatorGeometry) -> np.ndarray:
    """Exact d(stroke)/d(pose) (8, 6): m/m for translations, m/rad for rotations."""
    pose = np.asarray(pose, dtype=float)
    d = hinge_vectors(pose, geometry)
    n = d / np.linalg.norm(d, axis=0)
    d_rot_b = rotation_matrix_derivatives(pose[3:]) @ geometry.platform  # (3 angle, 3, 8)
    jac = np.empty((8, 6))
    jac[:, :3] = n.T
    jac[:, 3:] = np.einsum("ci,kci->ik", n, d_rot_b)
    return jac


def stroke_acceleration_bias(pose, pose_rate, geometry: ActuatorGeometry) -> np.ndarray:
    """The velocity-product part of the stroke acceleration (8,), m/s^2.

    d^2 s/dt^2 = J(q) q'' + bias(q, q'); with d_i' the hinge velocity,
    bias_i = n_i . (R''|_{q''=0} b_i) + (|d_i'|^2 - (n_i . d_i')^2) / L_i.
    """
    pose = np.asarray(pose, dtype=float)
    rate = np.asarray(pose_rate, dtype=float)
    d = hinge_vectors(pose, geometry)
    length = np.linalg.norm(d, axis=0)
    n = d / length
    d_rot_b = rotation_matrix_derivatives(pose[3:]) @ geometry.platform
    d_dot = rate[:3, None] + np.einsum("k,kci->ci", rate[3:], d_rot_b)
    centripetal = rotation_matrix_second_rate(pose[3:], rate[3:]) @ geometry.platform
    along = np.sum(n * d_dot, axis=0)
    return np.sum(n * centripetal, axis=0) + (np.sum(d_dot**2, axis=0) - along**2) / length


def forward_kinematics(
    strokes,
    geometry: ActuatorGeometry,
    initial_pose=None,
    tolerance: float = 1e-13,
    max_iterations: int = 30,
) -> np.ndarray:
    """Pose (6,) from the 8 strokes (m) by Gauss-Newton on the exact stroke equations.

    The 8 strokes over-determine the 6 DOF: for consistent strokes the result is the exact
    pose, otherwise the least-squares pose. Starts from ``initial_pose`` or the small-angle
    pseudo-inverse solution. ``tolerance`` (m) bounds the last pose update (rotations times
    the lever arm). Raises KinematicsError if it does not converge.
    """
    strokes = np.asarray(strokes, dtype=float)
    if strokes.shape != (8,) or not np.all(np.isfinite(strokes)):
        raise KinematicsError(f"strokes must be 8 finite values (m), got {strokes!r}")
    scale = np.array([1.0, 1.0, 1.0, geometry.lever_arm, geometry.lever_arm, geometry.lever_arm])
    if initial_pose is None:
        pose = np.linalg.pinv(stroke_jacobian(np.zeros(6), geometry)) @ strokes
    else:
        pose = np.array(initial_pose, dtype=float)
    for _ in range(max_iterations):
        residual = strokes - actuator_strokes(pose, geometry)
        update = np.linalg.lstsq(stroke_jacobian(pose, geometry), residual, rcond=None)[0]
        pose = pose + update
        if np.max(np.abs(update * scale)) <= tolerance:
            return pose
    raise KinematicsError(
        f"forward kinematics did not converge in {max_iterations} iterations "
        f"(last update {np.max(np.abs(update * scale)):.3g} m)"
    )
