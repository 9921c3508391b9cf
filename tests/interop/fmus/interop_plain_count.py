"""A plain pythonfmu 0.7 slave with an Integer output (what an ehst connection refuses)."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Integer


class InteropPlainCount(Fmi2Slave):
    """n = number of steps taken."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.n = 0
        self.register_variable(Integer("n", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        self.n += 1
        return True
