"""Sensor FMU: the actuator transducers between EhstPlant and DofMapping.

Bias, white noise, full-scale range, ADC quantisation and one faulty channel (drop or
freeze) on the stroke, velocity and acceleration of the 8 actuators (ehst.control.sensor).
Direct feedthrough: a reading is computed from the current inputs when it is read, channel
by channel, so the block adds no communication-step delay. The noise of step k is a function
of (seed, k): the step index and the frozen reading are the internal state, so
save/step/restore/step replays the same readings.
"""

import dataclasses

import numpy as np

from ehst.control.sensor import (
    QUANTITIES,
    UNITS,
    SensorParameters,
    faulty_reading,
    healthy_reading,
    white_noise,
)
from ehst.fmi.slave import EhstSlave

_DESCRIPTIONS = {"noise_rms": "RMS of the white noise on the {what} reading",
                 "lsb": "ADC quantisation step of the {what} reading; 0 = not quantised",
                 "bias": "Constant bias of the {what} reading"}
_WHAT = {"x": "stroke", "v": "velocity", "a": "acceleration"}


class Sensor(EhstSlave):
    """Stroke, velocity and acceleration transducers of the 8 actuators, with faults."""

    description = ("Actuator sensors between plant and DOF mapping: bias, white noise, ADC "
                   "quantisation and a dropped or frozen channel")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, text in _DESCRIPTIONS.items():
            for q, unit in zip(QUANTITIES, UNITS, strict=True):
                self.add_parameter(f"{q}_{name}", 0.0, unit, text.format(what=_WHAT[q]))
        self.add_parameter("fault_channel", 0, "1", "Faulty channel 1..8 (x1 x2 y1 y2 z1 z2 "
                           "z3 z4); 0 = none")
        self.add_parameter("fault_kind", "none", description="none, drop (the channel reads "
                           "0) or freeze (it holds its last reading before fault_time)")
        self.add_parameter("fault_time", 0.0, "s", "Time at which the channel fails")
        self.add_parameter("seed", 0, "1", "Seed of the noise (0 .. 2^31-1); the noise of "
                           "step k depends on (seed, k) only")
        diagonal = np.eye(8, dtype=bool)
        self.add_input("x_act", 8, "m", "True actuator stroke, x1 x2 y1 y2 z1 z2 z3 z4")
        self.add_input("v_act", 8, "m/s", "True actuator velocity")
        self.add_input("a_act", 8, "m/s2", "True actuator acceleration")
        self.add_output("x_meas", 8, "m", "Measured actuator stroke",
                        depends_on={"x_act": diagonal})
        self.add_output("v_meas", 8, "m/s", "Measured actuator velocity",
                        depends_on={"v_act": diagonal})
        self.add_output("a_meas", 8, "m/s2", "Measured actuator acceleration",
                        depends_on={"a_act": diagonal})
        # declared last, so that the value references of the earlier variables stay
        for q, unit in zip(QUANTITIES, UNITS, strict=True):
            self.add_parameter(f"{q}_full_scale", 0.0, unit, f"Full-scale range of the "
                               f"{_WHAT[q]} reading: limited to [-full_scale, full_scale]; "
                               "0 = unlimited")
        self.sensor = SensorParameters()
        self.start_time = 0.0
        self.time = 0.0
        self.step_index = 0
        self.held = None  # (3,) frozen reading of the faulty channel, once frozen
        self._noise_step = None
        self._noise = np.zeros((3, 8))

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.start_time = start_time

    def initialize(self):
        names = [f.name for f in dataclasses.fields(SensorParameters)]
        self.sensor = SensorParameters(**{name: getattr(self, name) for name in names})
        self.time = self.start_time
        self.step_index = 0
        self.held = None
        self._noise_step = None

    def _healthy(self):
        """(3, 8) readings of the current inputs at the current step."""
        s = self.sensor
        if self._noise_step != self.step_index:
            rms = s.per_quantity("noise_rms")
            self._noise = (white_noise(s.seed, self.step_index, rms) if rms.any()
                           else np.zeros((3, 8)))
            self._noise_step = self.step_index
        true = np.stack([self.x_act, self.v_act, self.a_act])
        return healthy_reading(true, self._noise, s.per_quantity("bias"),
                               s.per_quantity("lsb"), s.per_quantity("full_scale"))

    def compute_outputs(self):
        s = self.sensor
        reading = self._healthy()
        if s.fault_active(self.time):
            if self.held is None:  # failed at (or before) the start: holds the first reading
                self.held = reading[:, s.fault_channel - 1].copy()
            reading = faulty_reading(reading, s.fault_channel, s.fault_kind, self.held)
        self.x_meas[:] = reading[0]
        self.v_meas[:] = reading[1]
        self.a_meas[:] = reading[2]

    def advance(self, t, h):
        s = self.sensor
        if s.faulty and not s.fault_active(t):
            # the reading at the last point before fault_time is the one a freeze holds
            self.held = self._healthy()[:, s.fault_channel - 1].copy()
        self.step_index += 1
        self.time = t + h

    def get_internal_state(self):
        return {"time": self.time, "step_index": self.step_index,
                "held": None if self.held is None else self.held.tolist()}

    def set_internal_state(self, state):
        self.time = float(state["time"])
        self.step_index = int(state["step_index"])
        self.held = None if state["held"] is None else np.array(state["held"], dtype=float)
        self._noise_step = None
