"""Tuning variables, bounds files, parameter files and the Table 3 operator mapping."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from coordland.controllers.fuzzy.spec import FuzzySpec
from coordland.controllers.smc.controller import SmcParams, load_smc_params
from coordland.errors import InputError
from coordland.tuning.bounds import SMC_BOUNDS_PATH, load_bounds, save_bounds
from coordland.tuning.config import TuneConfig
from coordland.tuning.problem import build_algorithm
from coordland.tuning.space import parameter_space, write_parameter_file


def _bounds_file(tmp_path: Path, table: object, **top: object) -> Path:
    data = {"format": "coordland-bounds/1", "controller": "smc", "bounds": table, **top}
    path = tmp_path / f"b{len(list(tmp_path.iterdir()))}.json"
    path.write_text(json.dumps(data))
    return path


def _smc_table() -> dict[str, list[float]]:
    return {name: [0.1, 10.0] for name in SmcParams.NINE}


@pytest.mark.unit
def test_shipped_smc_bounds_are_a_quarter_to_four_times_the_defaults() -> None:
    space = parameter_space("smc")
    assert space.names == SmcParams.NINE
    assert space.bounds_source == str(SMC_BOUNDS_PATH)
    np.testing.assert_allclose(space.lower, space.default / 4.0)
    np.testing.assert_allclose(space.upper, space.default * 4.0)
    assert space.default_inside()


@pytest.mark.unit
def test_bounds_file_order_does_not_matter_and_round_trips(tmp_path: Path) -> None:
    table = dict(reversed(list(_smc_table().items())))
    table["lambda_alpha_per_s"] = [2.0, 3.0]
    lo, hi = load_bounds(_bounds_file(tmp_path, table), "smc", SmcParams.NINE, [True] * 9)
    assert (lo[1], hi[1]) == (2.0, 3.0)  # lambda_alpha is second in SmcParams.NINE
    out = tmp_path / "again.json"
    save_bounds(out, "smc", SmcParams.NINE, lo, hi, "test")
    lo2, hi2 = load_bounds(out, "smc", SmcParams.NINE, [True] * 9)
    assert lo2.tobytes() == lo.tobytes() and hi2.tobytes() == hi.tobytes()


BAD_TABLES = [
    ({"lambda_gamma_per_s": [2.0, 1.0]}, "lower bound 2.0 must be < upper bound 1.0"),
    ({"lambda_gamma_per_s": [1.0, 1.0]}, "lower bound 1.0 must be < upper bound 1.0"),
    ({"lambda_gamma_per_s": [float("nan"), 1.0]}, "must be finite"),
    ({"lambda_gamma_per_s": [0.0, 1.0]}, "must stay > 0"),
    ({"lambda_gamma_per_s": ["a", 1.0]}, r"expected \[lower, upper\]"),
    ({"lambda_gamma_per_s": [1.0, 2.0, 3.0]}, r"expected \[lower, upper\]"),
    ({"lambda_gamma_per_s": [True, 2.0]}, r"expected \[lower, upper\]"),
    ({"no_such_gain": [1.0, 2.0]}, "unknown parameter 'no_such_gain'"),
]


@pytest.mark.unit
@pytest.mark.parametrize(("change", "message"), BAD_TABLES)
def test_bad_bounds_name_the_file_and_the_problem(
    tmp_path: Path, change: dict[str, object], message: str
) -> None:
    path = _bounds_file(tmp_path, {**_smc_table(), **change})
    with pytest.raises(InputError, match=message) as err:
        parameter_space("smc", path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


@pytest.mark.unit
def test_bounds_file_structure_errors(tmp_path: Path) -> None:
    table = _smc_table()
    del table["epsilon_hdot_fps3"]
    cases = [
        (_bounds_file(tmp_path, table), "missing bounds for epsilon_hdot_fps3"),
        (_bounds_file(tmp_path, _smc_table(), controller="fuzzy"), "is for controller 'fuzzy'"),
        (_bounds_file(tmp_path, _smc_table(), format="v0"), "format must be"),
        (_bounds_file(tmp_path, [1, 2]), "'bounds' must be an object"),
        (_bounds_file(tmp_path, _smc_table(), extra=1), "unknown key"),
    ]
    for path, message in cases:
        with pytest.raises(InputError, match=message):
            parameter_space("smc", path)
    broken = tmp_path / "broken.json"
    broken.write_text('{"format": ')
    with pytest.raises(InputError, match="malformed JSON"):
        parameter_space("smc", broken)
    with pytest.raises(InputError, match="cannot read"):
        parameter_space("smc", tmp_path / "absent.json")


@pytest.mark.unit
def test_fuzzy_space_is_every_centre_width_and_gain_and_the_box_keeps_specs_valid(
    tmp_path: Path,
) -> None:
    space = parameter_space("fuzzy")
    spec = FuzzySpec.load(space.base_params)
    assert space.names == spec.parameter_names()
    # every centre and width, then the five scaling gains (input normalisation, output gains)
    assert len(space.names) == 2 * sum(len(v.sets) for v in (*spec.inputs, *spec.outputs)) + 5
    assert space.default_inside() and "default_bounds" in space.bounds_source
    rng = np.random.default_rng(3)
    corners = [space.lower, space.upper]
    samples = [
        space.lower + rng.random(space.n_var) * (space.upper - space.lower) for _ in range(20)
    ]
    for i, x in enumerate(corners + samples):  # the rule promises: any vector in the box is valid
        path = tmp_path / f"f{i}.json"
        write_parameter_file("fuzzy", space.base_params, x, path, "test")
        assert FuzzySpec.load(path).parameter_vector().tobytes() == np.asarray(x).tobytes()


@pytest.mark.unit
def test_smc_parameter_file_keeps_the_untuned_entries(tmp_path: Path) -> None:
    space = parameter_space("smc")
    x = (space.lower + space.upper) / 2.0
    path = tmp_path / "p.json"
    write_parameter_file("smc", space.base_params, x, path, "midpoint")
    loaded = load_smc_params(path)
    base = load_smc_params(space.base_params)
    assert loaded.vector() == list(x)
    assert (loaded.alpha_min_deg, loaded.alpha_max_deg, loaded.hddot_max_fps2) == (
        base.alpha_min_deg, base.alpha_max_deg, base.hddot_max_fps2,
    )  # fmt: skip
    assert json.loads(path.read_text())["_comment"] == "midpoint"


@pytest.mark.unit
def test_table3_maps_onto_pymoo_operators() -> None:
    config = TuneConfig("smc", SMC_BOUNDS_PATH)  # any existing file stands in for a scenario
    algorithm = build_algorithm(config, parameter_space("smc"))
    mating = algorithm.mating
    assert algorithm.pop_size == 70 and config.n_gen == 1000
    assert mating.crossover.eta.value == 15 and mating.crossover.prob.value == 0.9
    assert mating.mutation.eta.value == 15
    assert mating.mutation.prob.value == 0.10  # Table 3 P_m: an offspring is mutated
    assert mating.mutation.prob_var.value == 0.06  # Table 3 M_p: each of its variables


@pytest.mark.unit
def test_config_validation() -> None:
    with pytest.raises(
        InputError, match="controller 'baseline': cannot be tuned; valid: fuzzy, smc"
    ):
        TuneConfig("baseline", SMC_BOUNDS_PATH)
    with pytest.raises(InputError, match="mutation_prob"):
        TuneConfig("smc", SMC_BOUNDS_PATH, mutation_prob=1.5)
    with pytest.raises(InputError, match="sim_seed"):
        TuneConfig("smc", SMC_BOUNDS_PATH, sim_seed=1)
    with pytest.raises(InputError, match="pop_size"):
        TuneConfig("smc", SMC_BOUNDS_PATH, pop_size=1)
