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
from reliability_kit import PAPER_REFERENCE, HandWiredLoop

K = 200  # steps before the checkpoint (0.1 s: the loop is tracking, every state has moved)
M = 60  # steps replayed after it
# ThreeState's law is static (no state), so its loop checks the other four FMUs' states; for
# a sliding-mode controller leaving it unrestored makes most recorded values differ (measured:
# 2956 of 3360 for Smc), so the replay assertion can fail
CONTROLLERS = ("Smc", "Asmc", "Ismc", "Aismc", "ThreeState")
RECORDED = (("plant", "x_act"), ("plant", "p_load"), ("plant", "f_act"),
            ("controller", "u_dof"), ("stabilizer", "i_offset"), ("mapping", "acc"))
#: the sliding-mode controllers' diagnostic outputs (their internal state made visible)
SLIDING_DIAGNOSTICS = (("controller", "s"), ("controller", "k_hat"))


def paper_loop(controller: str) -> HandWiredLoop:
    """The paper loop with ``controller``, initialised, at step 0."""
    models = {"reference": "Reference", "controller": controller, "mapping": "DofMapping",
              "plant": "EhstPlant", "stabilizer": "PressureStabilizer"}
    recorded = RECORDED + (SLIDING_DIAGNOSTICS if controller != "ThreeState" else ())
    loop = HandWiredLoop(models, {"reference": PAPER_REFERENCE}, recorded)
    loop.controller = controller
    return loop


@pytest.fixture(params=CONTROLLERS)
def loop(request):
    made = paper_loop(request.param)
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
    fresh = paper_loop(loop.controller)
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
