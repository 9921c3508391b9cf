"""Specimen FMU: a flexible structure on the table (ehst.physics.specimen).

Per horizontal axis a shear building of up to four storeys, and a vertical mode; its floors at
heights, so that their inertia forces put overturning moments on Rx and Ry. Inputs: the
table's pose and velocity; outputs, computed from them when read (direct feedthrough): the
wrench on the table (wire it to ``EhstPlant.f_ext``), the floors' accelerations and drifts and
the base shear. Defaults: two storeys of 150 kg (30 % of the plant's 1000-kg payload) with
modes at 3 and 9 Hz, 2 % damping.
"""

import numpy as np

from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import WRENCH_UNITS, pose_units
from ehst.physics.specimen import (
    MAX_STOREYS,
    SpecimenModel,
    default_settings,
    parameters_from_settings,
)
from ehst.physics.specimen_linear import RESPONSE_LAYOUT, LinearSpecimen

_PER_FLOOR = (("mass", "kg", "Mass of floor {k}"),
              ("height", "m", "Height of floor {k} above the specimen's base"),
              ("stiffness_x", "N/m", "Stiffness of storey {k} along X (between floor {k} and "
               "the one below)"),
              ("stiffness_y", "N/m", "Stiffness of storey {k} along Y"))
_SCALARS = (("damping_ratio", "1", "Damping ratio of every horizontal mode"),
            ("vertical_frequency", "Hz", "Frequency of the vertical mode (the whole mass)"),
            ("vertical_damping_ratio", "1", "Damping ratio of the vertical mode"),
            ("base_height", "m", "Height of the specimen's base above the table's reference "
             "point"),
            ("gravity", "m/s2", "Gravity, for the weight's P-delta moment (0: none)"))


class Specimen(EhstSlave):
    """A linear multi-storey structure whose reaction loads the table."""

    description = ("Flexible specimen: a shear building per horizontal axis (up to 4 storeys) "
                   "and a vertical mode; outputs its wrench on the table")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        defaults = default_settings()
        self.add_parameter("storeys", defaults["storeys"], "1", "Number of storeys (floors "
                           "beyond it are ignored)", low=1, high=MAX_STOREYS)
        for name, unit, text in _PER_FLOOR:
            for k in range(1, MAX_STOREYS + 1):
                self.add_parameter(f"{name}_{k}", defaults[f"{name}_{k}"], unit,
                                   text.format(k=k))
        for name, unit, text in _SCALARS:
            self.add_parameter(name, defaults[name], unit, text)
        self.add_input("pose", 6, pose_units(), "Table pose X Y Z Rx Ry Rz")
        self.add_input("vel", 6, pose_units("/s"), "Table velocity (pose rates)")
        inputs = ("pose", "vel")
        self.add_output("wrench", 6, WRENCH_UNITS, "Wrench of the specimen on the table at its "
                        "reference point, about the specimen's static equilibrium",
                        depends_on=inputs)
        self.add_output("floor_acc_x", MAX_STOREYS, "m/s2", "Absolute acceleration of each "
                        "floor along X (0 beyond the storeys)", depends_on=inputs)
        self.add_output("floor_acc_y", MAX_STOREYS, "m/s2", "Absolute acceleration of each "
                        "floor along Y", depends_on=inputs)
        self.add_output("floor_acc_z", None, "m/s2", "Absolute vertical acceleration of the "
                        "specimen's mass", depends_on=inputs)
        self.add_output("drift_x", MAX_STOREYS, "m", "Storey drift along X (floor minus the "
                        "floor below, relative to the rigid motion)", depends_on=inputs)
        self.add_output("drift_y", MAX_STOREYS, "m", "Storey drift along Y", depends_on=inputs)
        self.add_output("base_shear", 2, "N", "Base shear X, Y (the wrench's forces)",
                        depends_on=inputs)
        self.model = None
        self.state = None  # set at the first step or read: at rest relative to the table
        self._linear = {}  # h (s) -> LinearSpecimen: the step and response as matrices
        self._z = None  # [state, pose, vel]: what the matrices act on
        self._response = np.zeros(sum(n for _, n in RESPONSE_LAYOUT))
        self._response_ports = []  # (port array, start, stop) in the response vector

    def initialize(self):
        settings = {name: getattr(self, name) for name in default_settings()}
        self.model = SpecimenModel(parameters_from_settings(settings))
        self.state = None
        self._linear = {}
        self._z = np.zeros(self.model.state_size + 12)
        self._response_block = self._contiguous_response()
        start, self._response_ports = 0, []
        for name, size in RESPONSE_LAYOUT:
            self._response_ports.append((getattr(self, name), start, start + size))
            start += size

    def _contiguous_response(self):
        """The output ports of RESPONSE_LAYOUT as one array if they are consecutive in
        memory (declared in that order: one slice of the feedthrough pool), else None."""
        first = getattr(self, RESPONSE_LAYOUT[0][0])
        block = np.lib.stride_tricks.as_strided(first, shape=self._response.shape,
                                                strides=first.strides, writeable=True)
        start = first.ctypes.data
        for name, size in RESPONSE_LAYOUT:
            port = getattr(self, name)
            if port.ctypes.data != start or port.size != size:
                return None
            start += size * port.itemsize
        return block

    def _loaded_z(self):
        """z = [state, pose, vel] at the current inputs (the state at rest relative to the
        table at the first call)."""
        if self.state is None:
            self.state = self.model.initial_state(self.pose, self.vel)
        z, m = self._z, self.model.state_size
        z[:m] = self.state
        z[m:m + 6] = self.pose
        z[m + 6:] = self.vel
        return z

    def _linear_for(self, h):
        linear = self._linear.get(h)
        if linear is None:
            linear = self._linear[h] = LinearSpecimen(self.model, h)
        return linear

    def compute_outputs(self):
        # any step's maps give the response: it does not depend on h
        linear = next(iter(self._linear.values()), None) or self._linear_for(
            self.default_step_size)
        if self._response_block is not None:  # one product straight into the ports
            linear.response(self._loaded_z(), out=self._response_block)
            return
        values = linear.response(self._loaded_z(), out=self._response)
        for port, start, stop in self._response_ports:
            port[:] = values[start:stop]

    def advance(self, t, h):
        self.state = self._linear_for(h).step(self._loaded_z())

    def get_internal_state(self):
        return {"state": None if self.state is None else self.state.tolist()}

    def set_internal_state(self, state):
        saved = state["state"]
        self.state = None if saved is None else np.array(saved, dtype=float)
