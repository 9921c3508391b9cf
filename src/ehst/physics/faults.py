"""Actuator faults of the plant: stuck valve, weak valve, leaking cylinder, supply sag.

A fault changes only constants of the plant's right-hand side (PlantModel.apply_faults and
PlantModel.set_supply_pressure write the per-actuator arrays and the linear matrix in place);
the equations themselves stay the same. This module holds the fault description and the
closed-form time laws; docs/model.md, "Actuator faults", gives the equations.

Actuators are numbered 1..8 in the order x1 x2 y1 y2 z1 z2 z3 z4; 0 means "no fault".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .parameters import ParameterError, Spec, check_range

ACTUATOR_COUNT = 8


@dataclass(frozen=True)
class ActuatorFaults:
    """The per-actuator fault state at one instant (arrays of 8, order x1 .. z4).

    stuck: spool frozen (no spool motion whatever the current); flow_factor: scale of the
    orifice flow gain, in (0, 1]; extra_leakage: cross-port leakage added to the nominal
    C_tl, m^3/(s Pa), >= 0.
    """

    stuck: tuple[bool, ...] = (False,) * ACTUATOR_COUNT
    flow_factor: tuple[float, ...] = (1.0,) * ACTUATOR_COUNT
    extra_leakage: tuple[float, ...] = (0.0,) * ACTUATOR_COUNT

    def __post_init__(self):
        for name in ("stuck", "flow_factor", "extra_leakage"):
            if len(getattr(self, name)) != ACTUATOR_COUNT:
                raise ParameterError(f"fault '{name}': expected {ACTUATOR_COUNT} values, one "
                                     f"per actuator, got {len(getattr(self, name))}")
        for k, (factor, leak) in enumerate(zip(self.flow_factor, self.extra_leakage,
                                               strict=True)):
            if not (math.isfinite(factor) and 0.0 < factor <= 1.0):
                raise ParameterError(f"fault 'flow_factor[{k + 1}]' = {factor!r} is out of "
                                     "range: expected a finite value in (0, 1]")
            if not (math.isfinite(leak) and leak >= 0.0):
                raise ParameterError(f"fault 'extra_leakage[{k + 1}]' = {leak!r} is out of "
                                     "range: expected a finite value in [0, inf) m3/(s.Pa)")


@dataclass(frozen=True)
class FaultSettings:
    """A fault scenario of the plant, as the EhstPlant FMU's parameters give it (SI units).

    One actuator per fault kind; 0 switches that fault off. The weak valve and the leak are
    present from the start; the valve sticks at ``stuck_time``; the supply pressure sags by
    ``supply_sag`` (a fraction) with the time constant ``sag_time_constant`` from
    ``sag_time``.
    """

    stuck_valve: int = 0  # -, actuator 1..8 whose spool sticks, 0 = none
    stuck_time: float = 0.0  # s, the spool freezes at its position at this time
    weak_valve: int = 0  # -, actuator 1..8 with a weak valve, 0 = none
    weak_flow_factor: float = 1.0  # -, in (0, 1]: its flow gain relative to nominal
    leaking_actuator: int = 0  # -, actuator 1..8 with a leaking piston seal, 0 = none
    leak_coefficient: float = 0.0  # m^3/(s Pa), extra cross-port leakage of that actuator
    supply_sag: float = 0.0  # -, final fractional drop of the supply pressure, [0, 0.9]
    sag_time: float = 0.0  # s, onset of the sag
    sag_time_constant: float = 0.1  # s, first-order time constant of the sag

    def __post_init__(self):
        for field in fields(self):
            spec = FAULT_SPECS[field.name]
            value = getattr(self, field.name)
            check_range(field.name, float(value), spec)
            if spec.unit == "-" and value != int(value):
                raise ParameterError(f"parameter '{field.name}' = {value!r}: expected an "
                                     "actuator number 0..8")

    def faults_at(self, t: float) -> ActuatorFaults:
        """The actuator faults in effect at time t (s)."""
        stuck = [False] * ACTUATOR_COUNT
        factor = [1.0] * ACTUATOR_COUNT
        leak = [0.0] * ACTUATOR_COUNT
        if self.stuck_valve and t >= self.stuck_time:
            stuck[self.stuck_valve - 1] = True
        if self.weak_valve:
            factor[self.weak_valve - 1] = self.weak_flow_factor
        if self.leaking_actuator:
            leak[self.leaking_actuator - 1] = self.leak_coefficient
        return ActuatorFaults(tuple(stuck), tuple(factor), tuple(leak))

    def supply_pressure(self, t: float, nominal: float) -> float:
        """Supply pressure (Pa) at time t (s): see :func:`sagged_supply_pressure`."""
        return sagged_supply_pressure(t, nominal, self.supply_sag, self.sag_time,
                                      self.sag_time_constant)


_POS = math.inf
FAULT_SPECS: dict[str, Spec] = {
    "stuck_valve": Spec("-", "Actuator (1..8) whose valve spool sticks; 0 = none",
                        0, ACTUATOR_COUNT, True),
    "stuck_time": Spec("s", "Time at which the spool freezes at its position", 0.0, _POS, True),
    "weak_valve": Spec("-", "Actuator (1..8) with a weak valve; 0 = none", 0, ACTUATOR_COUNT,
                       True),
    "weak_flow_factor": Spec("1", "Flow gain of the weak valve relative to nominal, (0, 1]",
                             0.0, 1.0),
    "leaking_actuator": Spec("-", "Actuator (1..8) with a leaking piston seal; 0 = none",
                             0, ACTUATOR_COUNT, True),
    "leak_coefficient": Spec("m3/(s.Pa)", "Extra cross-port leakage of the leaking actuator",
                             0.0, _POS, True),
    "supply_sag": Spec("1", "Final fractional drop of the supply pressure", 0.0, 0.9, True),
    "sag_time": Spec("s", "Onset time of the supply-pressure sag", 0.0, _POS, True),
    "sag_time_constant": Spec("s", "First-order time constant of the supply sag", 0.0, _POS),
}

assert set(FAULT_SPECS) == {f.name for f in fields(FaultSettings)}


def sagged_supply_pressure(t, nominal: float, fraction: float, onset: float,
                           time_constant: float):
    """Ps(t) (Pa) = Ps0 (1 - fraction (1 - exp(-(t - onset)/tau))) for t > onset, else Ps0.

    The first-order response of the supply to a drop of ``fraction`` (e.g. a pump losing
    displacement) from ``onset`` (s) with time constant ``time_constant`` (s).
    """
    t = np.asarray(t, dtype=float)
    elapsed = np.maximum(t - onset, 0.0)
    return nominal * (1.0 - fraction * (1.0 - np.exp(-elapsed / time_constant)))
