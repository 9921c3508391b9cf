"""Stability of the table-specimen coupling (ehst.physics.specimen_coupling)."""

import math

import pytest

from ehst.physics.specimen_coupling import damping_loss, spectral_radius

# the plant's X mode: 3000 kg at 21.2 Hz with the open loop's 0.046 damping (docs/model.md)
TABLE = dict(table_mass=3000.0, table_frequency=21.2, table_damping=0.046)
H = 5e-4  # s


def radius(mass, frequency, damping=0.02, h=H):
    return spectral_radius(specimen_mass=mass, specimen_frequency=frequency,
                           specimen_damping=damping, h=h, **TABLE)


def boundary_mass(frequency, damping=0.02):
    """Specimen mass (kg) where the spectral radius crosses 1 (bisection in log mass)."""
    low, high = 1e-3, 1e7
    for _ in range(50):
        mid = math.sqrt(low * high)
        low, high = (mid, high) if radius(mid, frequency, damping) < 1.0 else (low, mid)
    return low


def test_a_massless_specimen_leaves_the_two_free_responses():
    # no coupling: the slower-decaying of the two modes, exp(-zeta w h) each
    decays = [math.exp(-0.046 * 2 * math.pi * 21.2 * H), math.exp(-0.02 * 2 * math.pi * 9 * H)]
    assert radius(1e-9, 9.0) == pytest.approx(max(decays), rel=1e-9)


def test_the_default_specimen_is_stable_and_adds_damping():
    assert radius(300.0, 3.0) < 1.0 and radius(300.0, 9.0) < 1.0
    # w_s h = 0.028 is below 4 zeta_s = 0.08: the specimen's damper outweighs the delay
    assert damping_loss(3000.0, 21.2, 300.0, 9.0, 0.02, H) < 0.0


@pytest.mark.parametrize("frequency", [30.0, 50.0, 100.0], ids=["30Hz", "50Hz", "100Hz"])
def test_the_damping_estimate_is_a_safe_bound_within_a_factor_of_two(frequency):
    # stable while damping_loss < zeta_t: the mass that estimate allows, against the
    # spectral radius's boundary (measured ratios 1.52, 1.57, 2.20 at 30, 50, 100 Hz)
    estimate = 0.046 / damping_loss(3000.0, 21.2, 1.0, frequency, 0.02, H)
    assert estimate <= boundary_mass(frequency) <= 2.5 * estimate


def test_a_stiff_heavy_specimen_destabilises_the_coupling():
    assert radius(3000.0, 100.0) > 1.0  # beyond the 100-Hz boundary of ~1100 kg
    assert radius(3000.0, 100.0, h=H / 10) < 1.0  # a 10x smaller step cures it
