"""Reference FMU: the drive-signal generator (random, sine, sweep or strong-motion record).

Outputs pose, velocity, acceleration and jerk references that are exact derivatives of one
another. They are functions of time only (no inputs).
"""

import dataclasses

from ehst.control.reference import ReferenceParameters, ReferenceSignal
from ehst.fmi.slave import EhstSlave
from ehst.fmi.units import pose_units

_DEFAULTS = ReferenceParameters()


class Reference(EhstSlave):
    """Drive-signal generator of the paper's Section 2 for the six DOFs."""

    description = ("Drive-signal generator: band-limited random, sine, log sweep or a PEER/CSV "
                   "acceleration record shaped to displacement; exact derivatives up to jerk")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = _DEFAULTS
        self.add_parameter("signal", d.signal, description="random, sine, sweep or record")
        self.add_parameter("dofs", ",".join(d.dofs), description="Comma-separated moving DOFs "
                           "among X,Y,Z,Rx,Ry,Rz (random, sine, sweep)")
        self.add_parameter("fade", d.fade, "s", "Smooth (C3) fade-in and fade-out time")
        self.add_parameter("duration", 10.0, "s", "Signal length, fade-out ending there; "
                           "0 = endless (random, sine) or the signal's natural end")
        self.add_parameter("rms", d.rms, "m", "RMS of the random displacement (rad for "
                           "rotations)")
        self.add_parameter("f_min", d.f_min, "Hz", "Lower band edge of the random signal")
        self.add_parameter("f_max", d.f_max, "Hz", "Upper band edge of the random signal")
        self.add_parameter("period", d.period, "s", "Repetition period of the random signal "
                           "(inverse frequency spacing)")
        self.add_parameter("seed", d.seed, description="Seed of the random phases")
        self.add_parameter("amplitude", d.amplitude, "m", "Sine or sweep amplitude (rad for "
                           "rotations)")
        self.add_parameter("frequency", d.frequency, "Hz", "Sine frequency")
        self.add_parameter("f_start", d.f_start, "Hz", "Sweep start frequency")
        self.add_parameter("f_stop", d.f_stop, "Hz", "Sweep stop frequency")
        self.add_parameter("sweep_rate", d.sweep_rate, "1", "Sweep rate in octaves per minute")
        for axis in "xyz":
            self.add_parameter(f"record_{axis}", "", description=f"Path of the PEER .AT2 or "
                               f"two-column CSV acceleration record played on {axis.upper()}")
        self.add_parameter("scale", d.scale, "1", "Scale factor on the recorded acceleration")
        self.add_parameter("highpass", d.highpass, "Hz", "Corner of the shaping high-pass "
                           "filter of a record")
        self.add_parameter("lead_in", d.lead_in, "s", "Quiet time kept before a record")
        self.add_parameter("tail", d.tail, "s", "Quiet time kept after a record")
        self.add_output("pose_ref", 6, pose_units(), "Pose reference X Y Z Rx Ry Rz")
        self.add_output("vel_ref", 6, pose_units("/s"), "Velocity reference")
        self.add_output("acc_ref", 6, pose_units("/s2"), "Acceleration reference")
        self.add_output("jerk_ref", 6, pose_units("/s3"), "Jerk reference")
        self.add_output("peak_stroke", 6, pose_units(), "Peak |pose| the signal needs "
                        "(records; 0 otherwise)")
        # the four references are consecutive in their port pool: one (4, 6) view of them
        self._references = _rows_view(self.pose_ref, self.vel_ref, self.acc_ref, self.jerk_ref)
        self.signal_model = None
        self.time = 0.0
        self.step = 0.0  # s, the step the signal is tabulated for (0: none yet)

    def initialize(self):
        names = {f.name for f in dataclasses.fields(ReferenceParameters)}
        values = {name: getattr(self, name) for name in names if hasattr(self, name)}
        values["dofs"] = tuple(d.strip() for d in self.dofs.split(",") if d.strip())
        values["duration"] = self.duration if self.duration > 0 else None
        for axis in "xyz":
            values[f"record_{axis}"] = getattr(self, f"record_{axis}") or None
        self.signal_model = ReferenceSignal(ReferenceParameters(**values))
        self.step = 0.0  # a new signal: tabulated at the next step
        if self.signal_model.peak_stroke is not None:
            self.peak_stroke[:] = self.signal_model.peak_stroke
        self._publish(self.time)

    def _publish(self, t):
        self.signal_model.into(t, self._references)

    def setup_experiment(self, start_time, stop_time, tolerance):
        self.time = start_time

    def advance(self, t, h):
        if not self.step:  # the first step: a random signal is tabulated on its time grid
            self.step = h  # (a look-up per step after; other times are evaluated directly)
            self.signal_model.tabulate(h)
        self.time = t + h
        self._publish(self.time)

    def get_internal_state(self):
        return {"time": self.time, "step": self.step}

    def set_internal_state(self, state):
        self.time = state["time"]
        self.step = state.get("step", 0.0)
        if self.step:  # publish from the table, as the saved instance did
            self.signal_model.tabulate(self.step)
        self._publish(self.time)


def _rows_view(*ports):
    """One (len(ports), n) array whose rows are the given consecutive port arrays (n,)."""
    first = ports[0]
    start = (first.ctypes.data - first.base.ctypes.data) // first.itemsize
    view = first.base[start:start + first.size * len(ports)].reshape(len(ports), first.size)
    if any(view[i].ctypes.data != port.ctypes.data for i, port in enumerate(ports)):
        raise ValueError("the reference ports are not consecutive in their pool")
    return view
