"""The sweep's option grammar, distributions and run table (no co-simulation)."""

import pathlib

import numpy as np
import pytest
from numpy.testing import assert_allclose

from ehst.sweep import SweepError, parse_distribution, run_table
from ehst.sweep.runner import flatten
from ehst.sweep.spec import parse_param, parse_swap_values, parse_vary, split_top_level


def test_param_values_are_read_as_toml_values():
    name, values = parse_param('plant.payload_mass=500, 1.5e3,"text",[1,2],true')
    assert name == "plant.payload_mass"
    assert values == (500, 1500.0, "text", [1, 2], True)


def test_split_keeps_brackets_and_quotes_whole():
    assert split_top_level('1,[2,3],"a,b", c') == ["1", "[2,3]", '"a,b"', "c"]


@pytest.mark.parametrize("text, match", [
    ("plant.mass=", "non-empty comma-separated list"),
    ("plant.mass=1,,2", "non-empty comma-separated list"),
    ("plant.mass=1,1", "appears twice"),
    ("mass=1,2", "expected NAME.PARAM="),
    ("plant.mass", "expected NAME.PARAM="),
], ids=["empty", "empty-item", "duplicate", "no-component", "no-equals"])
def test_bad_param_lists(text, match):
    with pytest.raises(SweepError, match=match):
        parse_param(text)


@pytest.mark.parametrize("text, match", [
    ("uniform(1)", "takes 2 numbers"),
    ("uniform(2,1)", "a < b"),
    ("normal(1,0)", "sigma > 0"),
    ("normal(1,-3)", "sigma > 0"),
    ("loguniform(0,1)", "0 < a < b"),
    ("gauss(1,2)", "expected uniform"),
    ("uniform(1,2", "expected uniform"),
    ("uniform(a,2)", "expected numbers"),
    ("uniform(1,inf)", "finite"),
    ("__import__('os')", "expected uniform"),
    ("choice()", "empty argument"),
], ids=["arity", "order", "sigma-zero", "sigma-negative", "log-zero", "unknown", "unclosed",
        "not-a-number", "infinite", "code", "empty-choice"])
def test_malformed_distributions(text, match):
    with pytest.raises(SweepError, match=match):
        parse_distribution(text)


def test_vary_names_the_option():
    with pytest.raises(SweepError, match=r"--vary plant.mass: 'normal\(1\)'"):
        parse_vary("plant.mass=normal(1)")


def test_swap_alternatives():
    assert parse_swap_values("controller=Aismc, Smc") == ("controller", ("Aismc", "Smc"))
    with pytest.raises(SweepError, match="COMPONENT=FMU"):
        parse_swap_values("controller=")


def test_grid_is_the_full_product_in_order():
    runs = run_table(grid=[("a.x", (1, 2, 3)), ("b.y", ("p", "q"))],
                     swaps=[("controller", ("Smc", "Aismc"))])
    assert len(runs) == 2 * 3 * 2  # the product of the list lengths
    assert [r.index for r in runs] == list(range(12))
    assert runs[0].values == (("controller.fmu", "Smc"), ("a.x", 1), ("b.y", "p"))
    assert runs[1].values == (("controller.fmu", "Smc"), ("a.x", 1), ("b.y", "q"))
    assert runs[-1].values == (("controller.fmu", "Aismc"), ("a.x", 3), ("b.y", "q"))
    assert runs[-1].swaps == (("controller", "Aismc"),)
    assert runs[-1].overrides == (("a.x", 3), ("b.y", "q"))
    assert len({r.key for r in runs}) == 12


def test_keys_depend_on_fingerprint_and_values_only():
    one = run_table(grid=[("a.x", (1, 2))], fingerprint="f")
    two = run_table(grid=[("a.x", (2, 1))], fingerprint="f")
    other = run_table(grid=[("a.x", (1, 2))], fingerprint="g")
    assert one[0].key == two[1].key
    assert one[0].key != other[0].key


def test_monte_carlo_table_follows_numpy_generator_and_seed():
    vary = [("p.m", parse_distribution("uniform(500,1500)")),
            ("p.b", parse_distribution("normal(700e6,50e6)"))]
    runs = run_table(vary=vary, samples=5, seed=7)
    again = run_table(vary=vary, samples=5, seed=7)
    other = run_table(vary=vary, samples=5, seed=8)
    assert [r.values for r in runs] == [r.values for r in again]
    assert [r.values for r in runs] != [r.values for r in other]
    rng = np.random.default_rng(7)  # the documented contract: draws in --vary order
    masses, moduli = rng.uniform(500, 1500, 5), rng.normal(700e6, 50e6, 5)
    assert_allclose([dict(r.values)["p.m"] for r in runs], masses, rtol=0)  # same draws
    assert_allclose([dict(r.values)["p.b"] for r in runs], moduli, rtol=0)


def test_loguniform_and_choice_stay_in_their_support():
    rng = np.random.default_rng(0)
    draws = parse_distribution("loguniform(1e-12,1e-10)").sample(rng, 2000)
    assert min(draws) >= 1e-12 and max(draws) <= 1e-10
    # log-uniform: the median is the geometric mean 1e-11; 2000 draws put it within 10 %
    assert_allclose(np.median(draws), 1e-11, rtol=0.1)
    picks = parse_distribution('choice(1, 2, "x")').sample(rng, 300)
    assert set(picks) == {1, 2, "x"}


def test_grid_times_samples_uses_the_same_draws_at_every_point():
    runs = run_table(grid=[("a.x", (1, 2))], vary=[("p.m", parse_distribution("uniform(0,1)"))],
                     samples=3, seed=1)
    assert len(runs) == 6
    first = [dict(r.values)["p.m"] for r in runs[:3]]
    second = [dict(r.values)["p.m"] for r in runs[3:]]
    assert first == second


@pytest.mark.parametrize("kwargs, match", [
    ({"vary": [("p.m", parse_distribution("uniform(0,1)"))]}, "needs --samples"),
    ({"samples": 3, "grid": [("a.x", (1,))]}, "needs at least one --vary"),
    ({"grid": [("a.x", (1,)), ("a.x", (2,))]}, "swept twice: a.x"),
    ({"vary": [("p.m", parse_distribution("uniform(0,1)"))], "samples": 0}, "needs --samples"),
], ids=["vary-without-samples", "samples-without-vary", "twice", "zero-samples"])
def test_inconsistent_tables(kwargs, match):
    with pytest.raises(SweepError, match=match):
        run_table(**kwargs)


def test_flatten_metrics():
    nested = {"pose_error": {"X": {"rms": 1.0, "max": 2.0}}, "frf": {"X": None},
              "settings": {"band_hz": [0.1, 10.0]}}
    assert flatten(nested) == {"pose_error.X.rms": 1.0, "pose_error.X.max": 2.0,
                               "frf.X": None, "settings.band_hz": "[0.1, 10.0]"}


def test_the_package_is_callable_as_ehst_sweep(tmp_path):
    import ehst.sweep as package

    assert package.sweep is not package  # the function, and the package still a package
    with pytest.raises(SweepError, match="nothing to sweep"):
        package(pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "paper_random.toml",
                tmp_path, workers=0)
