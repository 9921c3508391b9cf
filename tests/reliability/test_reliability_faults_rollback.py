"""In-loop rollback with faults: the paper loop with a noisy, failing Sensor between plant and
mapping and a plant whose valve sticks and whose supply sags, replayed bit for bit.

Wired by hand in the master's gauss-seidel order (plant -> sensor -> mapping -> controller ->
mapping -> plant), each FMU through fmpy. The checkpoint is taken before every fault time,
so the replayed window crosses the sensor freeze, the stuck valve and the sag onset: the
noise draws (a function of the step index), the frozen reading and the fault switching must
all come back with the state.
"""

from __future__ import annotations

import numpy as np
from reliability_kit import PAPER_REFERENCE, H, HandWiredLoop

K = 200  # steps before the checkpoint (0.1 s)
M = 60  # steps replayed after it: the faults below start at 0.1025 .. 0.11 s
SENSOR = {"x_noise_rms": 2e-6, "v_noise_rms": 1e-4, "a_noise_rms": 0.02, "x_lsb": 1e-6,
          "fault_channel": 5, "fault_kind": "freeze", "fault_time": 0.105, "seed": 9}
PLANT = {"stuck_valve": 1, "stuck_time": 0.11, "supply_sag": 0.3, "sag_time": 0.1025,
         "sag_time_constant": 0.05}
MODELS = {"reference": "Reference", "controller": "Aismc", "mapping": "DofMapping",
          "plant": "EhstPlant", "sensor": "Sensor", "stabilizer": "PressureStabilizer"}
PARAMETERS = {"reference": PAPER_REFERENCE, "sensor": SENSOR, "plant": PLANT}
RECORDED = (("plant", "x_act"), ("plant", "p_supply"), ("sensor", "x_meas"),
            ("sensor", "a_meas"), ("controller", "u_dof"), ("stabilizer", "i_offset"))


def test_serialized_states_replay_a_faulty_loop_bit_for_bit():
    loop = HandWiredLoop(MODELS, PARAMETERS, RECORDED)
    try:
        loop.run(K)
        blobs = {}
        for name, fmu in loop.fmus.items():
            state = fmu.fmu.getFMUstate()
            blobs[name] = bytes(fmu.fmu.serializeFMUstate(state))
            fmu.fmu.freeFMUstate(state)
        first = loop.run(M)
        # the window is alive: strokes move, the supply sags, the frozen channel stops
        assert np.ptp(first[:, :8], axis=0).max() > 1e-7
        supply = first[:, 8]
        assert supply[0] == 25e6 and supply[-1] < 0.95 * 25e6
        frozen = first[:, 9 + 4]  # sensor x_meas[5]
        frozen_from = round(0.105 / H) - K
        assert np.ptp(frozen[frozen_from:]) == 0.0 and np.ptp(frozen[:frozen_from]) > 0.0

        for name, fmu in loop.fmus.items():
            state = fmu.fmu.deSerializeFMUstate(blobs[name])
            fmu.fmu.setFMUstate(state)
            fmu.fmu.freeFMUstate(state)
        loop.k = K
        np.testing.assert_array_equal(loop.run(M), first)
        assert not any(fmu.errors() for fmu in loop.fmus.values())
    finally:
        loop.close()
