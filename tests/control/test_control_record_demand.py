"""What a shaped record asks of the table (ehst.control.record_demand), in closed form."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ehst.control.record_demand import record_demand
from ehst.control.reference import make_reference
from ehst.physics.parameters import PlantParameters

ELCENTRO = Path(__file__).resolve().parents[1] / "data" / "elcentro-1940"
DT = 0.01


def burst_csv(tmp_path, amplitude=1.0, frequency=2.0, seconds=4.0):
    """A two-column CSV record: a Hann-windowed sine burst of ``amplitude`` m/s^2."""
    t = np.arange(0.0, seconds, DT)
    a = amplitude * np.sin(2 * math.pi * frequency * t) * np.sin(math.pi * t / seconds) ** 2
    path = tmp_path / "burst.csv"
    path.write_text("\n".join(f"{ti:.4f}, {ai:.9f}" for ti, ai in zip(t, a, strict=True)))
    return path


def test_stroke_and_largest_scale_of_el_centro():
    name = str(ELCENTRO / "RSN6_IMPVALL.I_I-ELC")
    ref = make_reference(signal="record", record_x=name + "180-hor1.AT2",
                         record_y=name + "270-hor2.AT2", record_z=name + "-UP.AT2",
                         scale=0.3, duration=20.0, fade=0.5)
    demand = record_demand(ref)
    stroke = demand.demands[0]
    # X, Y, Z translations: each actuator strokes as its axis; the reference's own peak,
    # sampled four times finer, agrees to 0.5 %
    assert stroke.peak == pytest.approx(max(ref.peak_stroke[:3]), rel=5e-3)
    assert stroke.actuator in ("y1", "y2") and demand.fits
    # stroke is linear in the scale and is the first limit: largest = scale * limit / peak
    assert demand.limiting == "stroke"
    assert demand.largest_scale == pytest.approx(0.3 * 0.05 / stroke.peak, rel=1e-9)


def test_weight_share_and_flow_limit_under_the_weight(tmp_path):
    params = PlantParameters()
    ref = make_reference(signal="record", record_z=str(burst_csv(tmp_path)), scale=1.0,
                         fade=0.5, lead_in=1.0, tail=1.0)
    stroke, velocity, force, flow = record_demand(ref, params).demands
    weight = params.total_mass * params.gravity / 4  # four vertical actuators, CoG centred
    # the peak force is the weight's share plus the inertia of the peak acceleration
    acc_peak = record_demand(ref, params).peak_acceleration[2]
    assert force.peak == pytest.approx(weight + params.total_mass * acc_peak / 4, rel=2e-3)
    assert force.limit == params.area * params.supply_pressure
    # the fully open valve passes Q_r sqrt((P_s -+ P_L)/dp_r) at the load it then carries
    assert flow.actuator.startswith("z")
    p_low, p_high = ((params.supply_pressure - (weight + d) / params.area)
                     for d in (params.total_mass * acc_peak / 4, -params.total_mass
                               * acc_peak / 4))
    bounds = sorted(params.rated_flow * math.sqrt(p / params.rated_pressure_drop)
                    for p in (p_low, p_high, params.supply_pressure + weight / params.area))
    assert bounds[0] * 0.999 <= flow.limit <= bounds[-1] * 1.001
    assert 0.0 < flow.peak <= velocity.peak * params.area * (1 + 1e-12)
    assert stroke.limit == params.stroke


def test_too_strong_a_record_names_the_limit_and_the_scale_that_fits(tmp_path):
    ref = make_reference(signal="record", record_x=str(burst_csv(tmp_path, amplitude=10.0)),
                         scale=1.0, fade=0.5)
    demand = record_demand(ref)
    worst = demand.first_exceeded()
    assert not demand.fits and worst is not None and worst.name == "stroke"
    assert worst.peak > worst.limit == 0.05
    assert demand.limiting == "stroke" and 0.0 < demand.largest_scale < 1.0

    def at(scale):
        return record_demand(make_reference(**{**ref.params.__dict__, "scale": scale}))

    assert at(demand.largest_scale).fits and not at(1.001 * demand.largest_scale).fits
    assert at(demand.largest_scale).demands[0].peak == pytest.approx(0.05, rel=1e-6)
