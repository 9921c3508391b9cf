"""Test FMU that rejects its step at t >= fail_time (doStep returns fmi2Discard)."""

from pythonfmu.enums import Fmi2Status

from ehst.fmi.slave import EhstSlave


class CosimFailer(EhstSlave):
    """Counts steps in y; its step from t >= fail_time logs a warning and raises, which the
    base turns into fmi2Discard with a log message."""

    description = "Test FMU failing at a given time"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.add_parameter("fail_time", 0.5, "s", "Time of the first rejected step")
        self.add_parameter("margin", 1.0, "1", "Unused; must be in [0, 10]", low=0.0, high=10.0)
        self.add_input("u", None, "m", "Ignored input")
        self.add_output("y", None, "m", "Steps done")

    def advance(self, t, h):
        if t >= self.fail_time - 1e-12:
            self.log(f"{self.instance_name}: relief pressure reached", Fmi2Status.warning)
            raise ValueError(f"pressure relief valve opened (test failure at {t:.6g} s)")
        self.y[0] += 1.0
