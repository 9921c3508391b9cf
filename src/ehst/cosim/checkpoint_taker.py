"""Checkpoint taking and restoring inside a run: the FMUs' serialised states, the master's value
buffer and the recorder's position (:mod:`ehst.cosim.checkpoint` writes and reads them)."""

from __future__ import annotations

from fmpy.fmi1 import FMICallException

from .checkpoint import Checkpoint, Checkpointing, write_checkpoint
from .instance import FmuInstance
from .interlocks import Interlocks
from .plan import Plan
from .stepping import StepFailed

__all__ = ["CheckpointTaker", "restore"]


def restore(instances: list[FmuInstance], plan: Plan, resume: Checkpoint,
            interlocks: Interlocks | None = None) -> int:
    """Give every (initialised) FMU its checkpointed state, the master its value buffer and
    ``interlocks`` their hold counters; return the step to go on from."""
    if len(resume.states) != len(instances) or resume.values.shape != plan.values.shape:
        raise ValueError("the checkpoint does not fit this system")  # the fingerprint said so
    for inst, blob in zip(instances, resume.states, strict=True):
        try:
            state = inst.fmu.deSerializeFMUstate(blob)
            inst.fmu.setFMUstate(state)
            inst.fmu.freeFMUstate(state)
        except FMICallException as error:
            raise StepFailed(inst.index, "fmi2SetFMUstate", int(error.status),
                              resume.step) from None
    plan.values[:] = resume.values
    if interlocks is not None and resume.interlock_counts is not None:
        interlocks.set_state(resume.interlock_counts, resume.interlock_onset)
    return resume.step


class CheckpointTaker:
    """``take(k)`` writes a checkpoint at communication point t_k, returns the next due k."""

    def __init__(self, checkpointing: Checkpointing, instances, plan, recorder, start: int,
                 interlocks: Interlocks | None = None):
        self.checkpointing, self.instances = checkpointing, instances
        self.plan, self.recorder, self.interlocks = plan, recorder, interlocks
        self.first_due = start + checkpointing.every_steps

    def __call__(self, k: int) -> int:
        states = []
        for inst in self.instances:
            try:
                state = inst.fmu.getFMUstate()
                states.append(bytes(inst.fmu.serializeFMUstate(state)))
                inst.fmu.freeFMUstate(state)
            except FMICallException as error:
                raise StepFailed(inst.index, "fmi2SerializeFMUstate", int(error.status),
                                  k) from None
        self.recorder.sync()
        rows, csv_bytes = self.recorder.position()
        counts, onset = (None, None) if self.interlocks is None else self.interlocks.state()
        write_checkpoint(self.checkpointing.folder,
                         Checkpoint(k, rows, csv_bytes, self.plan.values.copy(), tuple(states),
                                    self.checkpointing.fingerprint, counts, onset))
        return k + self.checkpointing.every_steps
