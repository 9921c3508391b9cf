"""Plant parameters: the paper's Table 1 plus documented choices (see docs/model.md).

Every field is in SI units. ``PARAMETER_SPECS`` gives, per field, its unit, a one-line
description and its allowed range; :func:`validate` checks a parameter set against it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import NamedTuple

from ..errors import EhstError

LITRE_PER_MIN = 1e-3 / 60.0  # m^3/s per L/min


class ParameterError(ValueError, EhstError):
    """A physical parameter outside its allowed range (the message names it)."""


class Spec(NamedTuple):
    """Unit, description and open/closed range of one parameter."""

    unit: str
    description: str
    low: float  # lower bound
    high: float  # upper bound
    low_inclusive: bool = False  # True: low itself is allowed


@dataclass(frozen=True)
class PlantParameters:
    """Physical parameters of the table, SI units; defaults are the paper scenario's."""

    # --- hydraulics, paper Table 1 ---
    area: float = 0.0019  # m^2, effective piston area
    supply_pressure: float = 25e6  # Pa
    bulk_modulus: float = 700e6  # Pa
    oil_density: float = 845.0  # kg/m^3
    rated_flow: float = 400.0 * LITRE_PER_MIN  # m^3/s at rated current and rated drop
    rated_current: float = 0.01  # A
    valve_frequency: float = 120.0  # Hz
    valve_damping: float = 0.6  # -
    # --- hydraulics, our choices (docs/model.md gives the reasons) ---
    rated_pressure_drop: float = 7e6  # Pa, valve drop at which rated_flow is specified
    total_volume: float = 3.8e-4  # m^3, both chambers plus hoses, per actuator
    leakage_coefficient: float = 2e-12  # m^3/(s Pa), internal cross-port leakage
    dead_zone: float = 0.005  # -, valve null dead band as a fraction of rated current
    current_limit: float = 0.01  # A, servo-amplifier saturation of the total valve current
    # Pa, width of the orifice's laminar (C1 cubic) band: a regularisation that bounds
    # dQ/dP_L near stall, so the explicit integrator stays stable there (docs/model.md)
    laminar_pressure: float = 1e6
    # --- actuator mechanics ---
    viscous_damping: float = 2000.0  # N s/m, per actuator
    coulomb_friction: float = 150.0  # N, per actuator
    stribeck_friction: float = 100.0  # N, static friction excess over Coulomb
    stribeck_velocity: float = 0.01  # m/s
    friction_velocity: float = 1e-3  # m/s, smoothing of sign(v) in the friction law
    stroke: float = 0.05  # m, half stroke: end stops at +-stroke from mid position
    end_stop_stiffness: float = 1e8  # N/m
    end_stop_damping: float = 1e5  # N s/m
    # --- rigid table and payload ---
    mass: float = 2000.0  # kg, moving table mass (CoG at the reference point)
    inertia_xx: float = 333.0  # kg m^2, table about its CoG
    inertia_yy: float = 333.0  # kg m^2
    inertia_zz: float = 653.0  # kg m^2
    payload_mass: float = 1000.0  # kg
    payload_cg_x: float = 0.0  # m, payload CoG relative to the table reference point
    payload_cg_y: float = 0.0  # m
    payload_cg_z: float = 0.3  # m
    payload_inertia: float = 60.0  # kg m^2, payload about its own CoG (each axis)
    gravity: float = 9.81  # m/s^2, acts along -Z
    hinge_spacing: float = 0.64  # m, distance between the hinges of an actuator pair
    # --- actuator geometry, our choices (docs/model.md, "Geometry") ---
    actuator_length: float = 1.0  # m, hinge-to-hinge length of every actuator at mid stroke
    horizontal_hinge_distance: float = 0.7  # m, platform hinge of x/y actuators from the centre

    @property
    def rotation_scale(self) -> float:
        """Lever arm r (m): the paper's rotation DOFs (Eq. 5) equal r times the angle in rad."""
        return 0.5 * self.hinge_spacing

    @property
    def valve_omega(self) -> float:
        """Valve natural frequency (rad/s)."""
        return 2.0 * math.pi * self.valve_frequency

    @property
    def no_load_flow_gain(self) -> float:
        """K_q (m^3/s/A): flow per ampere at zero load pressure, Q_r/i_r*sqrt(Ps/dp_r)."""
        return (
            self.rated_flow / self.rated_current
            * math.sqrt(self.supply_pressure / self.rated_pressure_drop)
        )

    @property
    def hydraulic_stiffness(self) -> float:
        """Oil-column stiffness of one actuator, 4*beta*A^2/V_t (N/m)."""
        return 4.0 * self.bulk_modulus * self.area**2 / self.total_volume

    @property
    def total_mass(self) -> float:
        """Table plus payload mass (kg)."""
        return self.mass + self.payload_mass

    def with_values(self, **changes: float) -> PlantParameters:
        """A copy with some fields changed (validated)."""
        new = replace(self, **changes)
        validate(new)
        return new


_POS = math.inf
PARAMETER_SPECS: dict[str, Spec] = {
    "area": Spec("m2", "Effective piston area of each actuator", 0.0, _POS),
    "supply_pressure": Spec("Pa", "Supply pressure", 0.0, _POS),
    "bulk_modulus": Spec("Pa", "Effective bulk modulus of the oil", 0.0, _POS),
    "oil_density": Spec("kg/m3", "Oil density", 0.0, _POS),
    "rated_flow": Spec("m3/s", "Servo-valve rated flow at rated current and drop", 0.0, _POS),
    "rated_current": Spec("A", "Servo-valve rated current", 0.0, _POS),
    "valve_frequency": Spec("Hz", "Servo-valve natural frequency", 0.0, _POS),
    "valve_damping": Spec("1", "Servo-valve damping ratio", 0.0, _POS),
    "rated_pressure_drop": Spec("Pa", "Valve pressure drop at which rated flow is given",
                                0.0, _POS),
    "total_volume": Spec("m3", "Volume of both chambers plus hoses, per actuator", 0.0, _POS),
    "leakage_coefficient": Spec("m3/(s.Pa)", "Internal (cross-port) leakage coefficient",
                                0.0, _POS, True),
    "dead_zone": Spec("1", "Valve dead band, fraction of rated current", 0.0, 0.5, True),
    "current_limit": Spec("A", "Servo-amplifier limit of the total valve current", 0.0, _POS),
    "laminar_pressure": Spec("Pa", "Orifice laminar-turbulent transition pressure drop",
                             0.0, _POS),
    "viscous_damping": Spec("N.s/m", "Viscous damping per actuator", 0.0, _POS, True),
    "coulomb_friction": Spec("N", "Coulomb friction per actuator", 0.0, _POS, True),
    "stribeck_friction": Spec("N", "Static friction in excess of Coulomb", 0.0, _POS, True),
    "stribeck_velocity": Spec("m/s", "Stribeck velocity", 0.0, _POS),
    "friction_velocity": Spec("m/s", "Velocity scale smoothing sign(v) in friction", 0.0, _POS),
    "stroke": Spec("m", "Half stroke (end stops at +-stroke)", 0.0, _POS),
    "end_stop_stiffness": Spec("N/m", "End-stop contact stiffness", 0.0, _POS, True),
    "end_stop_damping": Spec("N.s/m", "End-stop contact damping", 0.0, _POS, True),
    "mass": Spec("kg", "Moving table mass", 0.0, _POS),
    "inertia_xx": Spec("kg.m2", "Table inertia about X through its CoG", 0.0, _POS),
    "inertia_yy": Spec("kg.m2", "Table inertia about Y through its CoG", 0.0, _POS),
    "inertia_zz": Spec("kg.m2", "Table inertia about Z through its CoG", 0.0, _POS),
    "payload_mass": Spec("kg", "Payload mass", 0.0, _POS, True),
    "payload_cg_x": Spec("m", "Payload CoG offset along X", -10.0, 10.0, True),
    "payload_cg_y": Spec("m", "Payload CoG offset along Y", -10.0, 10.0, True),
    "payload_cg_z": Spec("m", "Payload CoG offset along Z", -10.0, 10.0, True),
    "payload_inertia": Spec("kg.m2", "Payload inertia about its CoG, each axis", 0.0, _POS, True),
    "gravity": Spec("m/s2", "Gravitational acceleration (along -Z)", 0.0, _POS, True),
    "hinge_spacing": Spec("m", "Spacing of the hinges of an actuator pair", 0.0, _POS),
    "actuator_length": Spec("m", "Hinge-to-hinge actuator length at mid stroke", 0.0, _POS),
    "horizontal_hinge_distance": Spec("m", "Distance of the x/y actuators' platform hinges "
                                      "from the table centre, along their axis", 0.0, _POS, True),
}

assert set(PARAMETER_SPECS) == {f.name for f in fields(PlantParameters)}


def check_range(name: str, value: float, spec: Spec) -> None:
    """Raise ParameterError unless ``value`` is a finite number inside ``spec``'s range."""
    low_ok = value >= spec.low if spec.low_inclusive else value > spec.low
    if not (math.isfinite(value) and low_ok and value <= spec.high):
        bracket = "[" if spec.low_inclusive else "("
        high = "inf)" if math.isinf(spec.high) else f"{spec.high:g}]"
        raise ParameterError(
            f"parameter '{name}' = {value!r} is out of range: expected a finite value in "
            f"{bracket}{spec.low:g}, {high} {spec.unit}"
        )


def validate(params: PlantParameters) -> PlantParameters:
    """Check every field against PARAMETER_SPECS; return ``params`` or raise ParameterError."""
    for name, spec in PARAMETER_SPECS.items():
        check_range(name, float(getattr(params, name)), spec)
    return params
