"""The rule bases: Table 1 verbatim, the stated design rule, signs, symmetry and monotonicity."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coordland.controllers.fuzzy.engine import MamdaniEngine, load_default_spec
from coordland.controllers.fuzzy.spec import INPUT_LABELS, FuzzySpec, Scaling

pytestmark = pytest.mark.unit

OUT = ["NXL", "NL", "NM", "NS", "ZE", "PS", "PM", "PL", "PXL"]  # index - 4 = -4 .. 4

# Paper, Table 1 "Rule base related to the thrust vector control", transcribed:
# rule number: (h_dot, gamma, U_TVC).
TABLE_1 = {
    1: ("PB", "ZE", "PL"),
    2: ("ZE", "NB", "NL"),
    3: ("NB", "ZE", "NL"),
    4: ("ZE", "PB", "PL"),
    5: ("PM", "ZE", "PM"),
    6: ("ZE", "NM", "NM"),
    7: ("NM", "ZE", "NM"),
    8: ("ZE", "PM", "PL"),
    9: ("PS", "ZE", "PS"),
    10: ("NS", "NB", "NXL"),
}


@pytest.fixture(scope="module")
def spec() -> FuzzySpec:
    # the rule base and sets themselves, at unit input and output gains (the shipped map gains
    # are checked in test_fuzzy_scaling.py)
    return dataclasses.replace(load_default_spec(), scaling=Scaling())


@pytest.fixture(scope="module")
def engine(spec: FuzzySpec) -> MamdaniEngine:
    return MamdaniEngine(spec)


def _design(a: str, b: str) -> str:
    """docs/fuzzy.md design rule: output index = clip(i + j, -4, 4)."""
    s = INPUT_LABELS.index(a) - 3 + INPUT_LABELS.index(b) - 3
    return OUT[max(-4, min(4, s)) + 4]


def test_tvc_base_is_over_hdot_and_gamma_and_contains_table_1_verbatim(spec: FuzzySpec) -> None:
    rb = spec.rule_base("delta_t_deg")
    assert rb.inputs == ("e_hdot_fps", "e_gamma_deg")
    table = rb.table()
    sources = {r.when: r.source for r in rb.rules}
    for no, (hdot, gamma, u) in TABLE_1.items():
        assert table[(hdot, gamma)] == u, f"Table 1 rule {no}"
        assert sources[(hdot, gamma)] == f"paper Table 1 rule {no}"
    assert sum(1 for r in rb.rules if r.source) == 10


def test_tvc_base_other_39_rules_follow_the_design_rule(spec: FuzzySpec) -> None:
    table1_pairs = {(h, g) for h, g, _ in TABLE_1.values()}
    table = spec.rule_base("delta_t_deg").table()
    others = {k: v for k, v in table.items() if k not in table1_pairs}
    assert len(others) == 39
    assert all(v == _design(*k) for k, v in others.items())
    # Table 1 itself obeys the design rule except rule 8 (ZE, PM -> PL, where PM is expected)
    deviations = {k for k in table1_pairs if table[k] != _design(*k)}
    assert deviations == {("ZE", "PM")}


def test_elevator_base_is_the_design_rule_over_gamma_and_alpha(spec: FuzzySpec) -> None:
    rb = spec.rule_base("delta_e_deg")
    assert rb.inputs == ("e_gamma_deg", "e_alpha_deg")
    assert all(r.then == _design(*r.when) for r in rb.rules)
    assert len(rb.table()) == 49


def test_signs_positive_errors_command_nose_down(engine: MamdaniEngine) -> None:
    # e = measured - desired > 0: climbing / above the path / alpha too high -> nose down:
    # positive elevator (Cm_de < 0) and positive nozzle angle (sign flag +1, docs/fuzzy.md).
    dt, _ = engine.evaluate_one(0.0, 0.0, 10.0)
    assert dt > 4.0
    dt, de = engine.evaluate_one(0.0, 2.0, 0.0)
    assert dt > 2.0 and de > 2.0
    _, de = engine.evaluate_one(2.0, 0.0, 0.0)
    assert de > 2.0
    dt, de = engine.evaluate_one(-2.0, -2.0, -10.0)
    assert dt < -4.0 and de < -4.0
    # the elevator ignores hdot and the nozzle ignores alpha
    assert engine.evaluate_one(1.0, 1.0, 25.0)[1] == engine.evaluate_one(1.0, 1.0, -25.0)[1]
    assert engine.evaluate_one(5.0, 1.0, 3.0)[0] == engine.evaluate_one(-5.0, 1.0, 3.0)[0]


def _grid(n: int = 201) -> tuple[np.ndarray, np.ndarray]:
    g = np.linspace(-1.0, 1.0, n)
    return np.meshgrid(g, g, indexing="ij")


def _tvc_surface(engine: MamdaniEngine) -> np.ndarray:
    a, b = _grid()  # a: hdot (rows), b: gamma (columns), as fractions of the universe
    x = np.column_stack([np.zeros(a.size), 6.0 * b.ravel(), 30.0 * a.ravel()])
    return engine.evaluate(x)[:, 0].reshape(a.shape)


def _elevator_surface(engine: MamdaniEngine) -> np.ndarray:
    a, b = _grid()  # a: gamma (rows), b: alpha (columns)
    x = np.column_stack([6.0 * b.ravel(), 6.0 * a.ravel(), np.zeros(a.size)])
    return engine.evaluate(x)[:, 1].reshape(a.shape)


def _dips(z: np.ndarray, below_deg: float) -> int:
    """Number of decreasing grid steps (either axis) with both ends within +-below_deg."""
    n = 0
    for ax in (0, 1):
        d = np.diff(z, axis=ax)
        ends = np.minimum(np.abs(np.delete(z, -1, ax)), np.abs(np.delete(z, 0, ax)))
        n += int(((d < -1e-12) & (ends <= below_deg)).sum())
    return n


def _drop(z: np.ndarray) -> float:
    """Largest fall below the running maximum along either axis (0 for a monotone surface)."""
    return max(float((np.maximum.accumulate(z, axis=ax) - z).max()) for ax in (0, 1))


def test_elevator_is_odd_and_monotone_below_saturation(engine: MamdaniEngine) -> None:
    z = _elevator_surface(engine)
    np.testing.assert_allclose(z + z[::-1, ::-1], 0.0, atol=1e-11)
    # non-decreasing in each input wherever |delta_e| <= 15 deg (the PL centre); in the
    # saturated corners min-max centroid inference is not monotone: measured fall 0.365 deg
    assert _dips(z, below_deg=15.0) == 0
    assert 0.3 < _drop(z) < 0.4


def test_tvc_with_a_symmetric_rule_8_is_odd_and_monotone_below_saturation(spec: FuzzySpec) -> None:
    rb = spec.rule_base("delta_t_deg")
    rules = tuple(
        dataclasses.replace(r, then="PM") if r.when == ("ZE", "PM") else r for r in rb.rules
    )
    sym = dataclasses.replace(
        spec, rule_bases=(dataclasses.replace(rb, rules=rules), spec.rule_bases[1])
    )
    z = _tvc_surface(MamdaniEngine(sym))
    np.testing.assert_allclose(z + z[::-1, ::-1], 0.0, atol=1e-11)
    assert _dips(z, below_deg=15.0) == 0


def test_tvc_verbatim_rule_8_breaks_symmetry_on_the_positive_gamma_side(
    engine: MamdaniEngine,
) -> None:
    up = engine.evaluate_one(0.0, 4.0, 0.0)[0]  # (ZE, PM) -> PL
    down = engine.evaluate_one(0.0, -4.0, 0.0)[0]  # (ZE, NM) -> NM
    assert up > -down + 3.0
    # along hdot (gamma = 0) Table 1 rules 1, 3, 5, 7, 9 are symmetric and increasing
    h = np.linspace(-30.0, 30.0, 121)
    t = engine.evaluate(np.column_stack([np.zeros_like(h), np.zeros_like(h), h]))[:, 0]
    np.testing.assert_allclose(t + t[::-1], 0.0, atol=1e-11)
    assert np.all(np.diff(t) > 0.0)
    # along gamma (hdot = 0): increasing up to 4.6 deg, then the PL plateau of rules 8 and 4
    # sags by 0.22 deg (measured) between 4.6 and 5.0 deg
    g = np.linspace(-6.0, 6.0, 1201)
    t = engine.evaluate(np.column_stack([np.zeros_like(g), g, np.zeros_like(g)]))[:, 0]
    assert np.all(np.diff(t[g <= 4.6]) > 0.0)
    fall = float((np.maximum.accumulate(t) - t).max())
    assert 0.2 < fall < 0.25
    # over the plane: no decreasing step where |delta_T| <= 9.9 deg; largest fall (measured)
    # 0.58 deg, next to the rule-8 plateau and in the saturated corners
    z = _tvc_surface(engine)
    assert _dips(z, below_deg=9.9) == 0
    assert 0.5 < _drop(z) < 0.65
