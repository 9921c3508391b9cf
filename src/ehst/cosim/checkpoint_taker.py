"""Checkpoint taking and restoring inside a run: the FMUs' serialised states, the master's value
buffer and every step participant's state (:mod:`ehst.cosim.checkpoint` writes and reads
them)."""

from __future__ import annotations

from .checkpoint import Checkpoint, Checkpointing, write_checkpoint
from .instance import FmuInstance
from .plan import Plan
from .stepping import fmpy_call

__all__ = ["CheckpointTaker", "restore"]


def restore(instances: list[FmuInstance], plan: Plan, resume: Checkpoint, participants) -> int:
    """Give every (initialised) FMU its checkpointed state, the master its value buffer and
    each participant with a ``key`` its state; return the step to go on from."""
    if len(resume.states) != len(instances) or resume.values.shape != plan.values.shape:
        raise ValueError("the checkpoint does not fit this system")  # the fingerprint said so
    for inst, blob in zip(instances, resume.states, strict=True):
        def put(fmu=inst.fmu, blob=blob):
            state = fmu.deSerializeFMUstate(blob)
            fmu.setFMUstate(state)
            fmu.freeFMUstate(state)
        fmpy_call(inst, "fmi2SetFMUstate", put, resume.step)
    plan.values[:] = resume.values
    for participant in participants:
        if participant.key and participant.key in resume.parts:
            participant.restore(resume.parts[participant.key])
    return resume.step


class CheckpointTaker:
    """``taker(k)`` writes a checkpoint at communication point t_k (before the points' work),
    asking each participant with a ``key`` for its ``state()``; it returns the next due k."""

    def __init__(self, checkpointing: Checkpointing, instances, plan, participants,
                 start: int):
        self.checkpointing, self.instances, self.plan = checkpointing, instances, plan
        self.participants = [p for p in participants if p.key]
        self.first_due = start + checkpointing.every_steps

    def __call__(self, k: int) -> int:
        states = []
        for inst in self.instances:
            def take(fmu=inst.fmu):
                state = fmu.getFMUstate()
                states.append(bytes(fmu.serializeFMUstate(state)))
                fmu.freeFMUstate(state)
            fmpy_call(inst, "fmi2SerializeFMUstate", take, k)
        parts = {p.key: p.state() for p in self.participants}
        write_checkpoint(self.checkpointing.folder,
                         Checkpoint(k, self.plan.values.copy(), tuple(states),
                                    self.checkpointing.fingerprint, parts))
        return k + self.checkpointing.every_steps
