"""MamdaniEngine: scalar and batched paths agree, clipping, limits, signs, bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from coordland.controllers.fuzzy.engine import MamdaniEngine, load_default_spec, output_grid
from coordland.controllers.fuzzy.spec import FuzzySpec, Operators, Scaling
from coordland.errors import InputError

pytestmark = pytest.mark.unit

SCALE = np.array([6.0, 6.0, 30.0])  # universe half-widths of e_alpha, e_gamma, e_hdot


@pytest.fixture(scope="module")
def spec() -> FuzzySpec:
    # the rule base and sets themselves, at unit input and output gains (the shipped map gains
    # are checked in test_fuzzy_scaling.py)
    return dataclasses.replace(load_default_spec(), scaling=Scaling())


@pytest.fixture(scope="module")
def engine(spec: FuzzySpec) -> MamdaniEngine:
    return MamdaniEngine(spec)


def _with_operators(spec: FuzzySpec, **kw: object) -> FuzzySpec:
    return dataclasses.replace(spec, operators=dataclasses.replace(spec.operators, **kw))


@pytest.mark.parametrize(
    "ops", [{}, {"and_op": "product"}, {"implication": "product"}, {"resolution": 333}]
)
def test_batched_and_scalar_paths_agree(spec: FuzzySpec, ops: dict) -> None:
    eng = MamdaniEngine(_with_operators(spec, **ops))
    x = np.random.default_rng(1).uniform(-1.3, 1.3, (300, 3)) * SCALE
    batch = eng.evaluate(x)
    one = np.array([eng.evaluate_one(*row) for row in x])
    np.testing.assert_array_equal(batch, one)  # same operations, same rounding
    assert batch.shape == (300, 2)


def test_batches_of_any_size_give_the_same_rows(engine: MamdaniEngine) -> None:
    x = np.random.default_rng(2).uniform(-1.0, 1.0, (1000, 3)) * SCALE
    whole = engine.evaluate(x)
    np.testing.assert_array_equal(
        np.vstack([engine.evaluate(x[i : i + 77]) for i in range(0, 1000, 77)]), whole
    )
    assert engine.evaluate(np.empty((0, 3))).shape == (0, 2)


def test_zero_error_gives_zero_and_outputs_stay_inside_the_universe(engine: MamdaniEngine) -> None:
    assert engine.evaluate_one(0.0, 0.0, 0.0) == pytest.approx((0.0, 0.0), abs=1e-12)
    x = np.random.default_rng(3).uniform(-2.0, 2.0, (5000, 3)) * SCALE
    y = engine.evaluate(x)
    assert np.all(np.abs(y) < 20.0)
    # the saturated corner: every input far positive -> PXL dominates; the centroid of a
    # Gaussian cut at the universe edge (20 deg) is below 20 deg
    t, e = engine.evaluate_one(50.0, 50.0, 500.0)
    assert 17.0 < t < 20.0 and 17.0 < e < 20.0


def test_inputs_are_clipped_to_the_universe(engine: MamdaniEngine) -> None:
    assert engine.evaluate_one(9.0, -40.0, 1e6) == engine.evaluate_one(6.0, -6.0, 30.0)
    x = np.array([[7.5, 6.0001, -31.0], [-1e9, 1e9, 0.0]])
    edge = np.array([[6.0, 6.0, -30.0], [-6.0, 6.0, 0.0]])
    np.testing.assert_array_equal(engine.evaluate(x), engine.evaluate(edge))


def test_memberships_follow_eq_7(engine: MamdaniEngine, spec: FuzzySpec) -> None:
    x = np.array([[1.3, -2.7, 17.0]])
    mu = engine.memberships(x)[0]
    for i, v in enumerate(spec.inputs):
        for k, s in enumerate(v.sets):
            expect = math.exp(-((x[0, i] - s.centre) ** 2) / (2.0 * s.width**2))  # paper Eq. 7
            assert mu[i, k] == pytest.approx(expect, rel=1e-14)


def test_output_grid_is_the_cell_midpoints(spec: FuzzySpec) -> None:
    y = output_grid(spec.outputs[0], 1000)
    assert y.size == 1000
    assert y[0] == pytest.approx(-19.98) and y[-1] == pytest.approx(19.98)
    np.testing.assert_allclose(np.diff(y), 0.04)


def test_centroid_of_a_single_set_by_hand(spec: FuzzySpec) -> None:
    # Only the (ZE, ZE) rule of the elevator fires fully at zero error; move every other
    # elevator output set far away in a narrow width so that only ZE contributes, then the
    # result must equal the midpoint-rule centroid of ZE cut at the ZE-ZE strength (1.0):
    # with ZE moved to 3 deg, computed here by hand.
    x = spec.parameter_vector()
    names = spec.parameter_names()
    x[names.index("delta_e_deg.ZE.centre")] = 3.0
    eng = MamdaniEngine(spec.with_parameters(x))
    act = eng.activations(np.zeros((1, 3)))[0, 1]  # strengths of the elevator's 9 sets
    y = output_grid(spec.outputs[1], spec.operators.resolution)
    agg = np.zeros_like(y)
    for a, s in zip(act, spec.outputs[1].sets, strict=True):
        c = 3.0 if s.label == "ZE" else s.centre
        agg = np.maximum(agg, np.minimum(a, np.exp(-((y - c) ** 2) / (2 * s.width**2))))
    expect = float((agg * y).sum() / agg.sum())
    assert eng.evaluate_one(0.0, 0.0, 0.0)[1] == pytest.approx(expect, rel=1e-12)
    assert act[4] == 1.0 and expect > 2.0


def test_sign_flag_negates_one_output_exactly(spec: FuzzySpec) -> None:
    flipped = dataclasses.replace(
        spec, outputs=(dataclasses.replace(spec.outputs[0], sign=-1), spec.outputs[1])
    )
    x = np.random.default_rng(4).uniform(-1.0, 1.0, (200, 3)) * SCALE
    a, b = MamdaniEngine(spec).evaluate(x), MamdaniEngine(flipped).evaluate(x)
    np.testing.assert_array_equal(b[:, 0], -a[:, 0])
    np.testing.assert_array_equal(b[:, 1], a[:, 1])
    assert MamdaniEngine(flipped).evaluate_one(0.0, 0.0, 10.0)[0] < -4.0


def test_operators_change_the_result(spec: FuzzySpec) -> None:
    x = np.array([[1.0, 1.0, 5.0]])
    base = MamdaniEngine(spec).evaluate(x)
    for ops in ({"and_op": "product"}, {"implication": "product"}):
        other = MamdaniEngine(_with_operators(spec, **ops)).evaluate(x)
        assert np.abs(other - base).max() > 1e-3


def test_spec_rejects_unknown_operator_when_built_in_code(spec: FuzzySpec) -> None:
    with pytest.raises(InputError, match="operators.and"):
        dataclasses.replace(spec, operators=Operators(and_op="max"))  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [np.zeros((4, 2)), np.zeros(3), np.array([[0.0, np.nan, 0.0]])])
def test_bad_batches_raise_input_error(engine: MamdaniEngine, bad: np.ndarray) -> None:
    with pytest.raises(InputError, match="fuzzy engine input"):
        engine.evaluate(bad)


@pytest.mark.parametrize(
    "args", [(math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)]
)
def test_non_finite_scalar_raises_input_error(engine: MamdaniEngine, args: tuple) -> None:
    with pytest.raises(InputError, match="not finite"):
        engine.evaluate_one(*args)


def test_engine_is_deterministic_and_does_not_keep_state(engine: MamdaniEngine) -> None:
    first = engine.evaluate_one(1.0, -2.0, 3.0)
    engine.evaluate_one(-5.0, 5.0, -20.0)
    assert engine.evaluate_one(1.0, -2.0, 3.0) == first
