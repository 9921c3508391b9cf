"""A flexible specimen on the table: a shear building per horizontal axis and a vertical mode.

Floors 1..n (lowest first) of mass m_i sit at heights z_i above the specimen's base, which is
``base_height`` above the table's reference point; floor i is at h_i = base_height + z_i.
Along X (and likewise Y) storey i joins floor i-1 (floor 0: the base) to floor i with the
stiffness k_i. With u_i the displacement of floor i relative to where a rigid specimen would
put it (X_t + h_i Ry on X, Y_t - h_i Rx on Y), the floors obey

    M u'' + C u' + K u = -M r'',     K the shear-building (tridiagonal) stiffness,

C the modal damping of ``damping_ratio`` on every mode, r = X_t + h Ry the rigid motion. The
whole mass rides on one vertical mode (``vertical_frequency``, ``vertical_damping_ratio``)
relative to Z_t. The wrench the specimen exerts on the table, at its reference point, is the
dynamic one about the specimen's static equilibrium (its weight is a constant load):

    F = -sum m_i a_i,    M_x = sum h_i m_i a_y,i - g sum m_i y_i,    M_y = -sum h_i m_i a_x,i
    + g sum m_i x_i,     M_z = 0,

a_i the floors' absolute accelerations, (x_i, y_i) their lateral offsets from the reference
point (the weight's P-delta moment). Units SI; docs/model.md, Section 12.

Over a communication step the table moves at the constant velocity it has at the step's
start (pose extrapolated linearly), so r'' = 0 inside the step and the floors' relative
motion is the free response, propagated exactly by its transition matrix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy.linalg import expm

from .parameters import ParameterError

#: the most floors a specimen has (the FMU's per-floor parameters and outputs)
MAX_STOREYS = 4
GRAVITY = 9.81  # m/s^2


def two_storey_stiffnesses(masses, frequencies) -> tuple[float, float]:
    """Storey stiffnesses (k1, k2), N/m, that give a two-storey shear building of floor
    masses (m1, m2), kg, the modal frequencies (f1, f2), Hz; the root with k1 >= k2.

    From det(K - lambda M) = 0: m1 m2 lambda^2 - (m1 k2 + m2 (k1 + k2)) lambda + k1 k2 = 0,
    so k1 k2 = P = m1 m2 l1 l2 and (m1 + m2) k2^2 - S k2 + m2 P = 0, S = m1 m2 (l1 + l2).
    """
    m1, m2 = (float(m) for m in masses)
    l1, l2 = ((2.0 * math.pi * float(f)) ** 2 for f in frequencies)
    product, total = m1 * m2 * l1 * l2, m1 * m2 * (l1 + l2)
    disc = total * total - 4.0 * (m1 + m2) * m2 * product
    if disc < 0.0:
        raise ParameterError(f"no two-storey shear building of masses {masses} kg has the "
                             f"modal frequencies {frequencies} Hz")
    k2 = (total - math.sqrt(disc)) / (2.0 * (m1 + m2))
    return product / k2, k2


_DEFAULT_MASSES = (150.0, 150.0)  # kg: 30 % of the 1000-kg payload, two equal floors
_DEFAULT_STIFFNESS = two_storey_stiffnesses(_DEFAULT_MASSES, (3.0, 9.0))


@dataclass(frozen=True)
class SpecimenParameters:
    """A specimen; per-floor tuples are lowest floor first (SI units)."""

    masses: tuple = _DEFAULT_MASSES  # kg, floor masses
    heights: tuple = (0.6, 1.2)  # m, floor heights above the specimen's base
    stiffness_x: tuple = _DEFAULT_STIFFNESS  # N/m, storey stiffnesses along X
    stiffness_y: tuple = _DEFAULT_STIFFNESS  # N/m, along Y
    damping_ratio: float = 0.02  # -, of every horizontal mode
    vertical_frequency: float = 25.0  # Hz, the whole mass on its columns' axial stiffness
    vertical_damping_ratio: float = 0.02  # -
    base_height: float = 0.15  # m, specimen base above the table's reference point
    gravity: float = GRAVITY  # m/s^2, for the P-delta moment


#: per-floor settings: (setting name prefix, SpecimenParameters field); name_k for floor k
PER_FLOOR = (("mass", "masses"), ("height", "heights"), ("stiffness_x", "stiffness_x"),
             ("stiffness_y", "stiffness_y"))
#: the scalar SpecimenParameters fields that are settings of the same name
SCALARS = ("damping_ratio", "vertical_frequency", "vertical_damping_ratio", "base_height",
           "gravity")


def default_settings() -> dict:
    """The Specimen FMU's parameters (``storeys``, ``mass_1`` .. ``mass_4``, ...) and their
    defaults: those of SpecimenParameters, 0 for the floors beyond its storeys."""
    d = SpecimenParameters()
    values = {"storeys": len(d.masses)}
    for prefix, name in PER_FLOOR:
        floors = getattr(d, name)
        for k in range(1, MAX_STOREYS + 1):
            values[f"{prefix}_{k}"] = float(floors[k - 1]) if k <= len(floors) else 0.0
    values.update({name: float(getattr(d, name)) for name in SCALARS})
    return values


def parameters_from_settings(settings) -> SpecimenParameters:
    """SpecimenParameters from FMU-style settings (a mapping; missing names: defaults),
    checked: ParameterError names the setting."""
    values = dict(default_settings(), **settings)
    storeys = values["storeys"]
    if not (isinstance(storeys, int) and 1 <= storeys <= MAX_STOREYS):
        raise ParameterError(f"parameter 'storeys' = {storeys!r}: expected an integer "
                             f"1 .. {MAX_STOREYS}")
    per_floor = {name: tuple(float(values[f"{prefix}_{k}"]) for k in range(1, storeys + 1))
                 for prefix, name in PER_FLOOR}
    scalars = {name: float(values[name]) for name in SCALARS}
    return validate_specimen(SpecimenParameters(**per_floor, **scalars))


def validate_specimen(p: SpecimenParameters) -> SpecimenParameters:
    """``p`` if physical; ParameterError naming the first bad parameter otherwise."""
    n = len(p.masses)
    if not 1 <= n <= MAX_STOREYS:
        raise ParameterError(f"parameter 'storeys' = {n}: expected 1 .. {MAX_STOREYS}")
    for name in ("heights", "stiffness_x", "stiffness_y"):
        if len(getattr(p, name)) != n:
            raise ParameterError(f"parameter '{name}': {len(getattr(p, name))} values for "
                                 f"{n} storeys")
    checks = [(f"mass_{i + 1}", m, "kg") for i, m in enumerate(p.masses)]
    checks += [(f"stiffness_x_{i + 1}", k, "N/m") for i, k in enumerate(p.stiffness_x)]
    checks += [(f"stiffness_y_{i + 1}", k, "N/m") for i, k in enumerate(p.stiffness_y)]
    checks += [("vertical_frequency", p.vertical_frequency, "Hz")]
    for name, value, unit in checks:
        if not (math.isfinite(value) and value > 0.0):
            raise ParameterError(f"parameter '{name}' = {value!r} {unit}: expected a finite "
                                 "value > 0")
    for name in ("damping_ratio", "vertical_damping_ratio"):
        value = getattr(p, name)
        if not (math.isfinite(value) and 0.0 <= value < 1.0):
            raise ParameterError(f"parameter '{name}' = {value!r}: expected 0 <= value < 1")
    levels = np.concatenate([[0.0], p.heights])
    if not (np.all(np.isfinite(levels)) and np.all(np.diff(levels) > 0.0)):
        raise ParameterError(f"parameter 'height_k' = {p.heights!r} m: expected increasing "
                             "heights above 0")
    if not (math.isfinite(p.base_height) and math.isfinite(p.gravity) and p.gravity >= 0.0):
        raise ParameterError("parameter 'base_height' or 'gravity': expected finite values, "
                             "gravity >= 0")
    return p


def shear_stiffness(stiffness) -> np.ndarray:
    """Shear-building stiffness matrix (n, n), N/m, of storey stiffnesses k_1..k_n."""
    k = np.asarray(stiffness, dtype=float)
    n = k.size
    mat = np.zeros((n, n))
    for i in range(n):
        mat[i, i] = k[i] + (k[i + 1] if i + 1 < n else 0.0)
        if i + 1 < n:
            mat[i, i + 1] = mat[i + 1, i] = -k[i + 1]
    return mat


def modes(masses, stiffness) -> tuple[np.ndarray, np.ndarray]:
    """(angular frequencies (n,) rad/s ascending, mass-normalised shapes (n, n) as columns)."""
    m = np.asarray(masses, dtype=float)
    scale = 1.0 / np.sqrt(m)
    values, vectors = np.linalg.eigh(scale[:, None] * shear_stiffness(stiffness) * scale)
    return np.sqrt(values), scale[:, None] * vectors


def modal_damping(masses, stiffness, ratio: float) -> np.ndarray:
    """Damping matrix (n, n), N s/m, with the damping ratio ``ratio`` on every mode:
    C = M Phi diag(2 zeta w) Phi^T M for mass-normalised shapes Phi."""
    omega, shapes = modes(masses, stiffness)
    m = np.diag(np.asarray(masses, dtype=float))
    return m @ shapes @ np.diag(2.0 * ratio * omega) @ shapes.T @ m


class Axis:
    """One horizontal axis: M, C, K and the step's transition matrix of (u, u')."""

    def __init__(self, masses, stiffness, ratio: float):
        self.mass = np.asarray(masses, dtype=float)
        self.stiffness = shear_stiffness(stiffness)
        self.damping = modal_damping(masses, stiffness, ratio)
        n = self.mass.size
        self.system = np.zeros((2 * n, 2 * n))  # d/dt [u, u'] = system @ [u, u']
        self.system[:n, n:] = np.eye(n)
        self.system[n:, :n] = -self.stiffness / self.mass[:, None]
        self.system[n:, n:] = -self.damping / self.mass[:, None]
        self._steps: dict[float, np.ndarray] = {}

    def transition(self, h: float) -> np.ndarray:
        """exp(system h) (2n, 2n): the free response over h (s), cached per h."""
        if h not in self._steps:
            self._steps[h] = expm(self.system * h)
        return self._steps[h]

    def accelerations(self, u, rate) -> np.ndarray:
        """Absolute floor accelerations (n,), m/s^2: M a = -(K u + C u') whatever the base
        does (u, u' relative to the rigid motion, m and m/s)."""
        return -(self.stiffness @ u + self.damping @ rate) / self.mass


class SpecimenResponse(NamedTuple):
    """What the specimen does at one instant (SI units; per-floor arrays lowest first)."""

    wrench: np.ndarray  # (6,) N, N, N, N m, N m, N m on the table at its reference point
    acc_x: np.ndarray  # (n,) m/s^2, absolute floor accelerations along X
    acc_y: np.ndarray  # (n,) m/s^2, along Y
    acc_z: float  # m/s^2, absolute vertical acceleration of the specimen's mass
    drift_x: np.ndarray  # (n,) m, storey drifts u_i - u_(i-1) along X
    drift_y: np.ndarray  # (n,) m, along Y


class SpecimenModel:
    """The specimen's state and its response to the table's pose and velocity.

    State (4n + 2,): absolute floor displacements along X (n), their rates (n), the same along
    Y, then the vertical displacement and its rate (m, m/s, from the start position).
    """

    def __init__(self, params: SpecimenParameters | None = None):
        p = validate_specimen(SpecimenParameters() if params is None else params)
        self.params = p
        self.n = n = len(p.masses)
        self.levels = p.base_height + np.asarray(p.heights, dtype=float)  # m, h_i
        self.x_axis = Axis(p.masses, p.stiffness_x, p.damping_ratio)
        self.y_axis = Axis(p.masses, p.stiffness_y, p.damping_ratio)
        total = float(np.sum(p.masses))
        self.total_mass = total
        vertical = total * (2.0 * math.pi * p.vertical_frequency) ** 2
        self.z_axis = Axis([total], [vertical], p.vertical_damping_ratio)
        self.state_size = 4 * n + 2

    def _rigid(self, pose, vel):
        """Rigid-specimen positions and rates of the floors, ((X, X'), (Y, Y'), (Z, Z'))."""
        h = self.levels
        return ((pose[0] + h * pose[4], vel[0] + h * vel[4]),
                (pose[1] - h * pose[3], vel[1] - h * vel[3]),
                (np.array([pose[2]]), np.array([vel[2]])))

    def _split(self, state):
        n = self.n
        return ((state[0:n], state[n:2 * n]), (state[2 * n:3 * n], state[3 * n:4 * n]),
                (state[4 * n:4 * n + 1], state[4 * n + 1:4 * n + 2]))

    def initial_state(self, pose=None, vel=None) -> np.ndarray:
        """At rest relative to the table (no drift, no relative rate) at pose, vel (6,)
        (None: zero)."""
        pose = np.zeros(6) if pose is None else np.asarray(pose, float)
        vel = np.zeros(6) if vel is None else np.asarray(vel, float)
        parts = [a for rigid in self._rigid(pose, vel) for a in rigid]
        return np.concatenate(parts)

    def relative(self, state, pose, vel):
        """((u, u') per axis X, Y, Z): displacements and rates relative to the rigid motion."""
        pose, vel = np.asarray(pose, float), np.asarray(vel, float)
        return tuple((x - rx, v - rv) for (x, v), (rx, rv)
                     in zip(self._split(state), self._rigid(pose, vel), strict=True))

    def step(self, state, pose, vel, h: float) -> np.ndarray:
        """State after h (s) with the table at the pose (6,) and velocity (6,) of the step's
        start, moving at that velocity: exact for a table at constant velocity."""
        pose, vel = np.asarray(pose, float), np.asarray(vel, float)
        out = []
        for axis, (x, v), (rx, rv) in zip((self.x_axis, self.y_axis, self.z_axis),
                                          self._split(state), self._rigid(pose, vel),
                                          strict=True):
            k = x.size
            moved = axis.transition(h) @ np.concatenate([x - rx, v - rv])
            out += [moved[:k] + rx + rv * h, moved[k:] + rv]
        return np.concatenate(out)

    def response(self, state, pose, vel) -> SpecimenResponse:
        """Wrench on the table, floor accelerations and drifts at the table's pose, vel."""
        (ux, rx), (uy, ry), (uz, rz) = self.relative(state, pose, vel)
        acc_x = self.x_axis.accelerations(ux, rx)
        acc_y = self.y_axis.accelerations(uy, ry)
        acc_z = float(self.z_axis.accelerations(uz, rz)[0])
        m, h, g = self.x_axis.mass, self.levels, self.params.gravity
        offset_x = ux + h * pose[4]  # m, floors' lateral offsets from the reference point
        offset_y = uy - h * pose[3]
        wrench = np.array([-m @ acc_x, -m @ acc_y, -self.total_mass * acc_z,
                           h @ (m * acc_y) - g * (m @ offset_y),
                           -h @ (m * acc_x) + g * (m @ offset_x), 0.0])
        return SpecimenResponse(wrench, acc_x, acc_y, acc_z, np.diff(ux, prepend=0.0),
                                np.diff(uy, prepend=0.0))

    def energy(self, state, pose, vel) -> float:
        """Kinetic energy of the relative motion plus the storeys' strain energy (J)."""
        total = 0.0
        for axis, (u, rate) in zip((self.x_axis, self.y_axis, self.z_axis),
                                   self.relative(state, pose, vel), strict=True):
            total += 0.5 * (axis.mass @ rate**2 + u @ axis.stiffness @ u)
        return float(total)
