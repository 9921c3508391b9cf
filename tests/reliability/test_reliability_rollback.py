"""In-loop rollback: saving and restoring every FMU's state replays a run bit for bit.

The paper loop (Reference, a controller, DofMapping, EhstPlant, PressureStabilizer; no
master), once with each controller (Smc, Asmc, Ismc, Aismc, ThreeState), is wired by hand
below in the master's gauss-seidel order, each FMU through fmpy. After ``K`` steps every
FMU's state is taken (fmi2GetFMUstate, or serialised to bytes), ``M`` more steps are
recorded, all states are restored and the same ``M`` steps run again: the outputs must be
identical bit for bit (``assert_array_equal``: no tolerance, the same arithmetic on the same
state must give the same doubles). With serialisation the bytes are also restored into
freshly made instances, the checkpoint/restart use case.
"""

from __future__ import annotations

import numpy as np
import pytest
from reliability_kit import import_fmu_harness

from ehst.fmi.build import builtin_fmu

FmuHarness = import_fmu_harness()

H = 0.0005  # s, the paper's communication step
K = 200  # steps before the checkpoint (0.1 s: the loop is tracking, every state has moved)
M = 60  # steps replayed after it
REFERENCE = {"signal": "random", "dofs": "X,Y,Z", "rms": 0.000881, "f_min": 0.1,
             "f_max": 10.0, "duration": 10.0}
# ThreeState's law is static (no state), so its loop checks the other four FMUs' states; for
# a sliding-mode controller leaving it unrestored makes most recorded values differ (measured:
# 2956 of 3360 for Smc), so the replay assertion can fail
CONTROLLERS = ("Smc", "Asmc", "Ismc", "Aismc", "ThreeState")
RECORDED = (("plant", "x_act"), ("plant", "p_load"), ("plant", "f_act"),
            ("controller", "u_dof"), ("stabilizer", "i_offset"), ("mapping", "acc"))
#: the sliding-mode controllers' diagnostic outputs (their internal state made visible)
SLIDING_DIAGNOSTICS = (("controller", "s"), ("controller", "k_hat"))


class PaperLoop:
    """The five FMUs of the paper loop, instantiated and initialised, stepped by hand."""

    def __init__(self, controller: str = "Aismc"):
        names = ("reference", "controller", "mapping", "plant", "stabilizer")
        models = ("Reference", controller, "DofMapping", "EhstPlant", "PressureStabilizer")
        self.controller = controller
        self.recorded = RECORDED + (SLIDING_DIAGNOSTICS if controller != "ThreeState" else ())
        self.fmus = {name: FmuHarness(builtin_fmu(model), name)
                     for name, model in zip(names, models, strict=True)}
        try:
            for name, fmu in self.fmus.items():
                fmu.initialize(**(REFERENCE if name == "reference" else {}))
        except BaseException:
            self.close()
            raise
        self.k = 0

    def step(self) -> np.ndarray:
        """Make the values consistent at t_k (feedthrough order), step every FMU to t_k+1;
        return the recorded outputs at t_k."""
        f = self.fmus
        for port in ("x_act", "v_act", "a_act"):
            f["mapping"].set(port, f["plant"].get(port))
        f["stabilizer"].set("f_act", f["plant"].get("f_act"))
        for port in ("pose_ref", "vel_ref", "acc_ref", "jerk_ref"):
            f["controller"].set(port, f["reference"].get(port))
        for port in ("pose", "vel", "acc"):
            f["controller"].set(port, f["mapping"].get(port))
        f["mapping"].set("u_dof", f["controller"].get("u_dof"))
        f["plant"].set("i_valve", f["mapping"].get("u_act"))
        f["plant"].set("i_offset", f["stabilizer"].get("i_offset"))
        row = np.concatenate([f[c].get(port) for c, port in self.recorded])
        for fmu in f.values():
            fmu.step(self.k * H, H)
        self.k += 1
        return row

    def run(self, steps: int) -> np.ndarray:
        return np.array([self.step() for _ in range(steps)])

    def close(self) -> None:
        for fmu in self.fmus.values():
            fmu.close()


@pytest.fixture(params=CONTROLLERS)
def loop(request):
    made = PaperLoop(request.param)
    yield made
    made.close()


def _assert_moving(rows: np.ndarray) -> None:
    """The replayed window is not trivially constant: a replay of a frozen state would pass."""
    x_act = rows[:, :8]
    assert np.ptp(x_act, axis=0).max() > 1e-7  # m: strokes move by far more than rounding


def test_get_and_set_fmu_state_replays_bit_for_bit(loop):
    loop.run(K)
    states = {name: fmu.fmu.getFMUstate() for name, fmu in loop.fmus.items()}
    first = loop.run(M)
    _assert_moving(first)
    for name, fmu in loop.fmus.items():
        fmu.fmu.setFMUstate(states[name])
    loop.k = K
    second = loop.run(M)
    for name, fmu in loop.fmus.items():
        fmu.fmu.freeFMUstate(states[name])
    np.testing.assert_array_equal(second, first)
    assert not any(fmu.errors() for fmu in loop.fmus.values())


def test_serialized_state_replays_bit_for_bit_in_fresh_instances(loop):
    loop.run(K)
    blobs = {}
    for name, fmu in loop.fmus.items():
        state = fmu.fmu.getFMUstate()
        blobs[name] = bytes(fmu.fmu.serializeFMUstate(state))
        fmu.fmu.freeFMUstate(state)
    first = loop.run(M)
    _assert_moving(first)

    # 1) back into the same instances, after they ran on
    for name, fmu in loop.fmus.items():
        state = fmu.fmu.deSerializeFMUstate(blobs[name])
        fmu.fmu.setFMUstate(state)
        fmu.fmu.freeFMUstate(state)
    loop.k = K
    np.testing.assert_array_equal(loop.run(M), first)

    # 2) into new instances that never ran the first K steps (checkpoint and restart)
    fresh = PaperLoop(loop.controller)
    try:
        for name, fmu in fresh.fmus.items():
            state = fmu.fmu.deSerializeFMUstate(blobs[name])
            fmu.fmu.setFMUstate(state)
            fmu.fmu.freeFMUstate(state)
        fresh.k = K
        np.testing.assert_array_equal(fresh.run(M), first)
        assert not any(fmu.errors() for fmu in fresh.fmus.values())
    finally:
        fresh.close()
