"""What ``ehst identify`` may estimate, what each estimate needs of the record, and what
it acts in combination with (the plant's parameter names: EhstPlant's FMU parameters)."""

from __future__ import annotations

from ..physics.parameters import PARAMETER_SPECS

#: by default: the parameters a lab cannot read off a data sheet
DEFAULT_PARAMETERS = ("bulk_modulus", "rated_flow", "leakage_coefficient", "dead_zone",
                      "viscous_damping", "coulomb_friction", "stribeck_friction",
                      "payload_mass")
IDENTIFIABLE = DEFAULT_PARAMETERS

#: per parameter, the alternatives of recorded signals it needs (any one tuple, all of it):
#: the flow gain and dead band show in the strokes' response to the current; V/beta,
#: leakage and friction only in a force balance, which needs the load pressure; the
#: payload's mass in one with the pressure or the load cells
NEEDS = {
    "rated_flow": (("x_act",),),
    "dead_zone": (("x_act",),),
    "bulk_modulus": (("x_act", "p_load"),),
    "leakage_coefficient": (("x_act", "p_load"),),
    "viscous_damping": (("x_act", "p_load"),),
    "coulomb_friction": (("x_act", "p_load"),),
    "stribeck_friction": (("x_act", "p_load"),),
    "payload_mass": (("x_act", "p_load"), ("x_act", "f_act")),
}

#: what the data determines in place of the parameter alone (reported beside it)
COMBINATIONS = {
    "bulk_modulus": "acts only as bulk_modulus/total_volume (the oil column's 4 beta/V): "
                    "the estimate holds for the scenario's total_volume",
    "rated_flow": "acts only as rated_flow/(rated_current sqrt(rated_pressure_drop)), the "
                  "valve's flow gain: the estimate holds for the scenario's rated_current "
                  "and rated_pressure_drop",
    "dead_zone": "a fraction of the scenario's rated_current",
}


def unit_of(name: str) -> str:
    """The SI unit of plant parameter ``name``."""
    return PARAMETER_SPECS[name].unit


def missing_signals(name: str, present) -> str | None:
    """None if the record's signals ``present`` let ``name`` be identified, else the
    signals it lacks (the first alternative's)."""
    for need in NEEDS[name]:
        if all(signal in present for signal in need):
            return None
    return ", ".join(s for s in NEEDS[name][0] if s not in present)
