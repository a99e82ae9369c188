"""The fuzzy data file: loading, strict validation, round trips, the tuner's parameter view."""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH, MamdaniEngine, load_default_spec
from coordland.controllers.fuzzy.rulefile import spec_from_dict
from coordland.controllers.fuzzy.spec import (
    INPUT_LABELS,
    INPUT_NAMES,
    OUTPUT_NAMES,
    SCALING_NAMES,
    FuzzySpec,
    Scaling,
    default_bounds,
)
from coordland.errors import InputError

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def spec() -> FuzzySpec:
    # the rule base and sets themselves, at unit input and output gains (the shipped map gains
    # are checked in test_fuzzy_scaling.py)
    return dataclasses.replace(load_default_spec(), scaling=Scaling())


@pytest.fixture()
def raw() -> dict:
    return json.loads(DEFAULT_SPEC_PATH.read_text(encoding="utf-8"))


def _write(tmp_path: Path, data: object, name: str = "bad.json") -> Path:
    p = tmp_path / name
    p.write_text(json.dumps(data) if not isinstance(data, str) else data, encoding="utf-8")
    return p


def _assert_input_error(path: Path, *fragments: str) -> None:
    with pytest.raises(InputError) as info:
        FuzzySpec.load(path)
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert str(path) in msg, msg
    for f in fragments:
        assert f in msg, msg


# -- the shipped file -------------------------------------------------------------------------
def test_default_file_loads_with_the_documented_shape(spec: FuzzySpec) -> None:
    assert tuple(v.name for v in spec.inputs) == INPUT_NAMES
    assert tuple(v.name for v in spec.outputs) == OUTPUT_NAMES
    for v in spec.inputs:
        assert tuple(s.label for s in v.sets) == INPUT_LABELS
    for w in spec.outputs:
        assert [s.label for s in w.sets] == ["NXL", "NL", "NM", "NS", "ZE", "PS", "PM", "PL", "PXL"]
        assert w.universe == (-20.0, 20.0)  # paper Table 2: delta_E, delta_T in [-20, 20] deg
    assert [len(rb.rules) for rb in spec.rule_bases] == [49, 49]
    assert spec.operators.resolution == 1000


def test_save_reproduces_the_shipped_file_byte_for_byte(tmp_path: Path) -> None:
    out = tmp_path / "again.json"
    shipped = load_default_spec()
    shipped.save(out)
    assert out.read_bytes() == DEFAULT_SPEC_PATH.read_bytes()
    assert FuzzySpec.load(out) == shipped


def test_to_dict_round_trip_is_exact(spec: FuzzySpec) -> None:
    d = spec.to_dict()
    assert spec_from_dict(json.loads(json.dumps(d))) == spec


def test_save_of_a_modified_spec_loads_back_equal(spec: FuzzySpec, tmp_path: Path) -> None:
    x = spec.parameter_vector()
    rng = np.random.default_rng(7)
    lo, hi = default_bounds(spec)
    tuned = spec.with_parameters(lo + rng.random(x.size) * (hi - lo))
    out = tmp_path / "tuned.json"
    tuned.save(out)
    back = FuzzySpec.load(out)
    assert back == tuned
    np.testing.assert_array_equal(back.parameter_vector(), tuned.parameter_vector())


# -- validation errors: one line, naming the file and the problem ----------------------------
def test_malformed_json(tmp_path: Path) -> None:
    text = DEFAULT_SPEC_PATH.read_text(encoding="utf-8")[:-40]
    _assert_input_error(_write(tmp_path, text), "malformed JSON", "line")


def test_missing_file(tmp_path: Path) -> None:
    _assert_input_error(tmp_path / "absent.json", "cannot read")


def test_missing_rule(tmp_path: Path, raw: dict) -> None:
    del raw["rule_bases"][0]["rules"][24]  # (ZE, ZE)
    _assert_input_error(_write(tmp_path, raw), "expected 49 rules", "['ZE', 'ZE']")


def test_duplicate_rule(tmp_path: Path, raw: dict) -> None:
    raw["rule_bases"][1]["rules"][3] = copy.deepcopy(raw["rule_bases"][1]["rules"][4])
    _assert_input_error(_write(tmp_path, raw), "more than one rule", "delta_e_deg")


@pytest.mark.parametrize("width", [0.0, -1.0])
def test_width_not_positive(tmp_path: Path, raw: dict, width: float) -> None:
    raw["inputs"][1]["sets"][2]["width"] = width
    _assert_input_error(_write(tmp_path, raw), "e_gamma_deg", "NS", "width must be > 0")


def test_wrong_set_count(tmp_path: Path, raw: dict) -> None:
    del raw["inputs"][2]["sets"][6]
    _assert_input_error(_write(tmp_path, raw), "e_hdot_fps", "expected 7 sets, got 6")


def test_unknown_label_in_a_rule(tmp_path: Path, raw: dict) -> None:
    raw["rule_bases"][0]["rules"][0]["if"] = ["NX", "NB"]
    _assert_input_error(_write(tmp_path, raw), "unknown label 'NX'", "e_hdot_fps")


def test_unknown_output_label_in_a_rule(tmp_path: Path, raw: dict) -> None:
    raw["rule_bases"][0]["rules"][0]["then"] = "NXXL"
    _assert_input_error(_write(tmp_path, raw), "unknown output label 'NXXL'")


def test_repeated_set_label(tmp_path: Path, raw: dict) -> None:
    raw["outputs"][0]["sets"][1]["label"] = "NXL"
    _assert_input_error(_write(tmp_path, raw), "delta_t_deg", "unique", "NXL")


def test_input_labels_must_be_the_papers(tmp_path: Path, raw: dict) -> None:
    raw["inputs"][0]["sets"][3]["label"] = "Z"
    _assert_input_error(_write(tmp_path, raw), "labels must be", "'ZE'")


def test_centres_must_increase(tmp_path: Path, raw: dict) -> None:
    raw["inputs"][0]["sets"][4]["centre"] = -3.0  # PS left of NS
    _assert_input_error(_write(tmp_path, raw), "centres must increase", "ZE = 0.0 >= PS = -3.0")


def test_centre_outside_the_universe(tmp_path: Path, raw: dict) -> None:
    raw["outputs"][1]["sets"][8]["centre"] = 20.5
    _assert_input_error(_write(tmp_path, raw), "PXL", "outside the universe")


def test_non_finite_number_is_rejected(tmp_path: Path) -> None:
    text = DEFAULT_SPEC_PATH.read_text(encoding="utf-8").replace(
        '"width": 0.8493', '"width": NaN', 1
    )
    _assert_input_error(_write(tmp_path, text), "non-finite number NaN")


def test_boolean_is_not_a_number(tmp_path: Path, raw: dict) -> None:
    raw["inputs"][0]["sets"][0]["centre"] = True
    _assert_input_error(_write(tmp_path, raw), "inputs[0].sets[0].centre", "expected a number")


def test_duplicate_key_is_rejected(tmp_path: Path) -> None:
    text = DEFAULT_SPEC_PATH.read_text(encoding="utf-8").replace(
        '"resolution": 1000,', '"resolution": 1000, "resolution": 200,', 1
    )
    _assert_input_error(_write(tmp_path, text), "duplicate key 'resolution'")


def test_unknown_key_is_rejected(tmp_path: Path, raw: dict) -> None:
    raw["operators"]["defuzzifier"] = "centroid"
    _assert_input_error(_write(tmp_path, raw), "unknown key 'defuzzifier'")


@pytest.mark.parametrize(
    ("key", "value", "fragment"),
    [
        ("and", "max", "operators.and must be one of"),
        ("implication", "lukasiewicz", "operators.implication"),
        ("aggregation", "sum", "aggregation must be 'max'"),
        ("defuzzification", "bisector", "defuzzification must be 'centroid'"),
        ("resolution", 5, "resolution must be in"),
        ("resolution", 1000.5, "expected an integer"),
    ],
)
def test_bad_operators(tmp_path: Path, raw: dict, key: str, value: object, fragment: str) -> None:
    raw["operators"][key] = value
    _assert_input_error(_write(tmp_path, raw), fragment)


def test_sign_must_be_plus_or_minus_one(tmp_path: Path, raw: dict) -> None:
    raw["outputs"][0]["sign"] = 2
    _assert_input_error(_write(tmp_path, raw), "sign must be 1 or -1")


def test_rule_base_over_an_unknown_input(tmp_path: Path, raw: dict) -> None:
    raw["rule_bases"][1]["inputs"] = ["e_gamma_deg", "e_theta_deg"]
    _assert_input_error(_write(tmp_path, raw), "unknown input 'e_theta_deg'")


def test_inputs_in_the_wrong_order(tmp_path: Path, raw: dict) -> None:
    raw["inputs"] = raw["inputs"][::-1]
    _assert_input_error(_write(tmp_path, raw), "inputs must be")


def test_wrong_format_tag(tmp_path: Path, raw: dict) -> None:
    raw["format"] = "fis"
    _assert_input_error(_write(tmp_path, raw), "format", "coordland-fuzzy/1")


# -- the tuner's view -------------------------------------------------------------------------
def test_parameter_vector_layout(spec: FuzzySpec) -> None:
    names = spec.parameter_names()
    x = spec.parameter_vector()
    assert x.shape == (len(names),) == (2 * (3 * 7 + 2 * 9) + 5,)  # centres, widths, 5 gains
    assert len(set(names)) == len(names)
    assert names[:2] == ("e_alpha_deg.NB.centre", "e_alpha_deg.NB.width")
    assert names[-6] == "delta_e_deg.PXL.width"
    assert names[-5:] == SCALING_NAMES
    assert x[-5:].tolist() == [*spec.scaling.input_gain, *spec.scaling.output_gain]
    i = names.index("e_hdot_fps.PS.centre")
    assert x[i] == spec.input("e_hdot_fps").sets[4].centre


def test_parameter_round_trip_is_exact(spec: FuzzySpec) -> None:
    assert spec.with_parameters(spec.parameter_vector()) == spec
    lo, hi = default_bounds(spec)
    x = lo + np.random.default_rng(11).random(lo.size) * (hi - lo)
    tuned = spec.with_parameters(x)
    np.testing.assert_array_equal(tuned.parameter_vector(), x)  # bit for bit
    again = tuned.with_parameters(spec.parameter_vector())
    assert again == spec
    assert again.origin == f"parameter vector for {spec.origin}"  # not nested


def test_with_parameters_changes_the_engine_output(spec: FuzzySpec) -> None:
    x = spec.parameter_vector()
    names = spec.parameter_names()
    x[names.index("delta_t_deg.PS.centre")] = 7.0
    moved = MamdaniEngine(spec.with_parameters(x)).evaluate_one(0.0, 0.0, 10.0)[0]
    base = MamdaniEngine(spec).evaluate_one(0.0, 0.0, 10.0)[0]
    assert moved > base + 1.0


def test_default_bounds_contain_the_default_and_every_sample_is_valid(spec: FuzzySpec) -> None:
    lo, hi = default_bounds(spec)
    x = spec.parameter_vector()
    assert np.all(lo <= x) and np.all(x <= hi)
    assert np.all(lo < hi)
    rng = np.random.default_rng(3)
    for _ in range(200):
        spec.with_parameters(lo + rng.random(lo.size) * (hi - lo))
    spec.with_parameters(lo)  # the corners too: centres stay strictly increasing
    spec.with_parameters(hi)


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        (lambda x: x[:-1], "expected shape"),
        (
            lambda x: np.where(np.arange(x.size) == 5, np.nan, x),
            "e_alpha_deg.NS.width is not finite",
        ),
        (lambda x: np.where(np.arange(x.size) == 1, -0.1, x), "width must be > 0"),
        (lambda x: np.where(np.arange(x.size) == 2, -6.0, x), "centres must increase"),
    ],
)
def test_with_parameters_rejects_bad_vectors(spec: FuzzySpec, edit, fragment: str) -> None:
    with pytest.raises(InputError) as info:
        spec.with_parameters(edit(spec.parameter_vector()))
    assert fragment in str(info.value)
    assert "parameter vector" in str(info.value)
