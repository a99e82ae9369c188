"""MamdaniEngine against two fuzzy libraries nobody here wrote: pyfuzzylite 8 and scikit-fuzzy.

pyfuzzylite evaluates analytic Gaussians and takes the centroid by the midpoint rule on the same
``resolution`` cells as our engine, so the two must agree to rounding. The brief asks for 1e-4 of
the output range (4e-3 deg); the measured difference is about 1e-13 deg, so the tests hold the
engine to 1e-9 of the range.

scikit-fuzzy fuzzifies by linear interpolation on a sampled input universe and integrates the
piecewise-linear aggregated set exactly between grid nodes (trapezoid-like), where we use the
midpoint rule. With a 6001-point input grid the interpolation error is below 1e-6 in membership;
what remains is the quadrature difference, O(dx^2): measured 9.5e-5 deg (2.4e-6 of the range)
on 400 random points at resolution 1000, 8e-6 deg at resolution 4000, 2.1e-3 deg at 250.
Tolerance: 2.5e-4 deg at resolution 1000, 2.5e-5 deg at 4000.
"""

from __future__ import annotations

import dataclasses
import itertools

import fuzzylite as fl
import numpy as np
import pytest
import skfuzzy as fuzz

from coordland.controllers.fuzzy.engine import MamdaniEngine, load_default_spec, output_grid
from coordland.controllers.fuzzy.export import evaluate_fuzzylite, to_fll, to_fuzzylite
from coordland.controllers.fuzzy.spec import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    FuzzySpec,
    Scaling,
    default_bounds,
)

SCALE = np.array([6.0, 6.0, 30.0])  # universe half-widths of e_alpha, e_gamma, e_hdot
RANGE_DEG = 40.0  # output universe width, paper Table 2: [-20, 20] deg
FL_TOL_DEG = 1e-9 * RANGE_DEG
SKF_TOL_DEG = {1000: 2.5e-4, 4000: 2.5e-5}
SKF_INPUT_GRID = 6001


@pytest.fixture(scope="module")
def spec() -> FuzzySpec:
    # the rule base at unit input and output gains: pyfuzzylite and scikit-fuzzy engines know
    # nothing of our scaling (evaluate_fuzzylite applies it; test_oracle_with_the_shipped_gains)
    return dataclasses.replace(load_default_spec(), scaling=Scaling())


def test_oracle_with_the_shipped_gains() -> None:
    shipped = load_default_spec()
    x = _inputs(5, 300)
    ours = MamdaniEngine(shipped).evaluate(x)
    theirs = evaluate_fuzzylite(to_fuzzylite(shipped), shipped, x)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=FL_TOL_DEG)


def _inputs(seed: int, n_random: int) -> np.ndarray:
    """Random inputs up to 1.3x the universe, plus every combination of edge values."""
    rng = np.random.default_rng(seed)
    random = rng.uniform(-1.3, 1.3, (n_random, 3)) * SCALE
    edges = np.array([-1.5, -1.0, -1.0 + 1e-9, 0.0, 1.0 - 1e-9, 1.0, 1.5])
    grid = np.array(list(itertools.product(edges, repeat=3))) * SCALE
    return np.vstack([random, grid])


def _variant(spec: FuzzySpec, **ops: object) -> FuzzySpec:
    return dataclasses.replace(spec, operators=dataclasses.replace(spec.operators, **ops))


# -- pyfuzzylite ------------------------------------------------------------------------------
@pytest.mark.unit
@pytest.mark.parametrize(
    "ops",
    [
        {},
        {"and_op": "product"},
        {"implication": "product"},
        {"and_op": "product", "implication": "product"},
        {"resolution": 250},
    ],
)
def test_pyfuzzylite_agrees_on_2343_inputs(spec: FuzzySpec, ops: dict) -> None:
    s = _variant(spec, **ops)
    x = _inputs(seed=1, n_random=2000)
    assert x.shape[0] >= 2000 and np.any(np.abs(x) > SCALE)  # over the edges too
    ours = MamdaniEngine(s).evaluate(x)
    theirs = evaluate_fuzzylite(to_fuzzylite(s), s, x)  # pyfuzzylite's vectorised process()
    diff = np.abs(ours - theirs)
    assert diff.max() <= FL_TOL_DEG, f"max |ours - pyfuzzylite| = {diff.max():.3g} deg"


@pytest.mark.unit
def test_pyfuzzylite_one_sample_at_a_time(spec: FuzzySpec) -> None:
    eng, fe = MamdaniEngine(spec), to_fuzzylite(spec)
    x = np.random.default_rng(2).uniform(-1.2, 1.2, (30, 3)) * SCALE
    for row in x:
        fe.input_variable("e_alpha_deg").value = row[0]
        fe.input_variable("e_gamma_deg").value = row[1]
        fe.input_variable("e_hdot_fps").value = row[2]
        fe.process()
        theirs = tuple(np.asarray(fe.output_variable(n).value).item() for n in OUTPUT_NAMES)
        assert eng.evaluate_one(*row) == pytest.approx(theirs, abs=FL_TOL_DEG)


@pytest.mark.unit
def test_pyfuzzylite_agrees_on_tuned_parameters(spec: FuzzySpec) -> None:
    lo, hi = default_bounds(spec)
    rng = np.random.default_rng(5)
    x = _inputs(seed=6, n_random=300)
    for _ in range(3):
        s = spec.with_parameters(lo + rng.random(lo.size) * (hi - lo))
        diff = np.abs(MamdaniEngine(s).evaluate(x) - evaluate_fuzzylite(to_fuzzylite(s), s, x))
        assert diff.max() <= FL_TOL_DEG


@pytest.mark.unit
def test_pyfuzzylite_does_not_clip_by_default_we_match_its_lock_range(spec: FuzzySpec) -> None:
    fe = to_fuzzylite(spec)
    inside = np.array([[1.0, -2.0, 12.0]])
    outside = np.array([[8.0, -2.0, 12.0]])  # e_alpha beyond +6 deg
    ours = MamdaniEngine(spec).evaluate(np.vstack([inside, outside]))
    locked = evaluate_fuzzylite(fe, spec, np.vstack([inside, outside]))
    np.testing.assert_allclose(ours, locked, atol=FL_TOL_DEG)
    for v in fe.input_variables:
        v.lock_range = False  # pyfuzzylite's default
    unlocked = evaluate_fuzzylite(fe, spec, np.vstack([inside, outside]))
    np.testing.assert_allclose(unlocked[0], ours[0], atol=FL_TOL_DEG)
    assert abs(unlocked[1, 1] - ours[1, 1]) > 0.1  # the elevator uses e_alpha


@pytest.mark.unit
def test_fll_export_reimports_to_the_same_controller(spec: FuzzySpec) -> None:
    text = to_fll(spec, decimals=12)
    engine = fl.FllImporter().from_string(text)
    assert [len(b.rules) for b in engine.rule_blocks] == [49, 49]
    x = _inputs(seed=9, n_random=200)
    for name, col in zip(INPUT_NAMES, x.T, strict=True):
        engine.input_variable(name).value = col.copy()
    engine.process()
    theirs = np.column_stack([v.value for v in engine.output_variables])
    np.testing.assert_allclose(MamdaniEngine(spec).evaluate(x), theirs, atol=1e-8)


# -- scikit-fuzzy -----------------------------------------------------------------------------
def _skfuzzy_one(spec: FuzzySpec, x: np.ndarray) -> list[float]:
    """Mamdani with scikit-fuzzy's gaussmf, interp_membership, fmin/fmax and defuzz(centroid).

    Inputs are clipped first (skfuzzy's interp_membership is 0 outside the grid; its control
    API clips with clip_to_bounds=True). The output grid is the cell edges of the universe.
    """
    mus = []
    for v, xi in zip(spec.inputs, x, strict=True):
        u = np.linspace(v.universe[0], v.universe[1], SKF_INPUT_GRID)
        xc = min(max(float(xi), v.universe[0]), v.universe[1])
        mus.append(
            {
                s.label: float(fuzz.interp_membership(u, fuzz.gaussmf(u, s.centre, s.width), xc))
                for s in v.sets
            }
        )
    out = []
    for o, rb in zip(spec.outputs, spec.rule_bases, strict=True):
        y = np.linspace(o.universe[0], o.universe[1], spec.operators.resolution + 1)
        mf = {s.label: fuzz.gaussmf(y, s.centre, s.width) for s in o.sets}
        p, q = (INPUT_NAMES.index(n) for n in rb.inputs)
        agg = np.zeros_like(y)
        for r in rb.rules:
            w = np.fmin(mus[p][r.when[0]], mus[q][r.when[1]])
            agg = np.fmax(agg, np.fmin(w, mf[r.then]))
        out.append(float(fuzz.defuzz(y, agg, "centroid")) * o.sign)
    return out


@pytest.mark.unit
@pytest.mark.parametrize("resolution", [1000, 4000])
def test_scikit_fuzzy_agrees_within_the_quadrature_difference(
    spec: FuzzySpec, resolution: int
) -> None:
    s = _variant(spec, resolution=resolution)
    rng = np.random.default_rng(8)
    x = np.vstack([rng.uniform(-1.2, 1.2, (40, 3)) * SCALE, [[6.0, -6.0, 30.0], [-9.0, 0.0, 0.0]]])
    ours = MamdaniEngine(s).evaluate(x)
    theirs = np.array([_skfuzzy_one(s, row) for row in x])
    diff = np.abs(ours - theirs)
    assert diff.max() <= SKF_TOL_DEG[resolution], f"max |ours - skfuzzy| = {diff.max():.3g} deg"


@pytest.mark.slow
def test_scikit_fuzzy_control_api_agrees(spec: FuzzySpec) -> None:
    """The whole chain in skfuzzy.control (builds a rule graph: about 7 s, then 0.15 s a sample).

    Its defuzzifier also inserts the cut points of each clipped set into the grid.
    Measured 5.6e-5 deg on 40 random points; same tolerance as the lower-level oracle.
    """
    from skfuzzy import control as ctrl

    ants, cons = {}, {}
    for v in spec.inputs:
        u = np.linspace(v.universe[0], v.universe[1], SKF_INPUT_GRID)
        ants[v.name] = ctrl.Antecedent(u, v.name)
        for st in v.sets:
            ants[v.name][st.label] = fuzz.gaussmf(u, st.centre, st.width)
    for o in spec.outputs:
        y = np.linspace(o.universe[0], o.universe[1], spec.operators.resolution + 1)
        cons[o.name] = ctrl.Consequent(y, o.name, defuzzify_method="centroid")
        for st in o.sets:
            cons[o.name][st.label] = fuzz.gaussmf(y, st.centre, st.width)
    rules = [
        ctrl.Rule(
            ants[rb.inputs[0]][r.when[0]] & ants[rb.inputs[1]][r.when[1]], cons[rb.output][r.then]
        )
        for rb in spec.rule_bases
        for r in rb.rules
    ]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), clip_to_bounds=True)
    x = np.random.default_rng(5).uniform(-1.2, 1.2, (24, 3)) * SCALE
    ours = MamdaniEngine(spec).evaluate(x)
    for row, mine in zip(x, ours, strict=True):
        for name, xi in zip(INPUT_NAMES, row, strict=True):
            sim.input[name] = xi
        sim.compute()
        theirs = [sim.output[o.name] * o.sign for o in spec.outputs]
        assert mine == pytest.approx(theirs, abs=SKF_TOL_DEG[1000])


@pytest.mark.unit
def test_output_grid_matches_pyfuzzylite_midpoints(spec: FuzzySpec) -> None:
    for o in spec.outputs:
        np.testing.assert_array_equal(
            output_grid(o, 1000), fl.Op.midpoints(o.universe[0], o.universe[1], 1000)
        )
