"""The compiled Mamdani kernel (controllers/fuzzy/_mamdani.c) against the numpy reference path.

The two evaluate the same inference with the same IEEE operations in the same order except
``exp`` (the C library's against numpy's own SIMD one, which differ in the last bit for about a
quarter of the arguments on this machine), so they are close, not bit-identical. Stated
tolerance: |compiled - numpy| <= 1e-12 times the output's range (universe width times
|output gain|), over random inputs beyond the input clamps, every operator pair, resolutions
that are not multiples of the kernel's 32-node blocks, and random tuned parameters. Measured
on the shipped spec: at most 7.1e-15 deg on a 40 deg universe, i.e. ~2e-16 of the range.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import warnings

import numpy as np
import pytest

from coordland.controllers import compiled
from coordland.controllers.fuzzy import engine as engine_module
from coordland.controllers.fuzzy.engine import (
    MamdaniEngine,
    default_bounds,
    kernel_status,
    load_default_spec,
)
from coordland.controllers.fuzzy.spec import FuzzySpec, GaussianSet, Scaling
from coordland.errors import InputError

pytestmark = pytest.mark.unit

REL_TOL = 1e-12  # of each output's range
SCALE = np.array([6.0, 6.0, 30.0])  # the shipped universes' half-widths


def _ranges(spec: FuzzySpec) -> np.ndarray:
    gains = spec.scaling.output_gain
    return np.array(
        [(o.universe[1] - o.universe[0]) * abs(g) for o, g in zip(spec.outputs, gains, strict=True)]
    )


def _inputs(spec: FuzzySpec, n: int, seed: int) -> np.ndarray:
    """Uniform over twice the clipped box (so a third of the values are clamped), plus the
    box's corners and edges exactly."""
    gin = np.array(spec.scaling.input_gain)
    lo = np.array([v.universe[0] for v in spec.inputs]) / gin
    hi = np.array([v.universe[1] for v in spec.inputs]) / gin
    mid, half = (lo + hi) / 2, (hi - lo) / 2
    x = mid + np.random.default_rng(seed).uniform(-2.0, 2.0, (n, 3)) * half
    corners = np.array(
        [[a, b, c] for a in (lo[0], hi[0]) for b in (lo[1], hi[1]) for c in (lo[2], hi[2])]
    )
    return np.vstack([x, corners, np.zeros((1, 3))])


def _assert_close(spec: FuzzySpec, compiled: np.ndarray, reference: np.ndarray) -> None:
    diff = np.abs(compiled - reference) / _ranges(spec)
    assert np.isfinite(compiled).all()
    assert diff.max() <= REL_TOL, f"largest difference {diff.max():.3g} of the output range"


def _with_operators(spec: FuzzySpec, **kw: object) -> FuzzySpec:
    return dataclasses.replace(spec, operators=dataclasses.replace(spec.operators, **kw))


def test_this_build_has_the_compiled_kernel() -> None:
    # `make setup` builds it (setup.py); if this fails, the loop flies the numpy path
    assert kernel_status() == "compiled"
    assert MamdaniEngine(load_default_spec()).backend == "compiled"


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("implication", ["min", "product"])
@pytest.mark.parametrize("resolution", [10, 333, 1000, 1001])
def test_compiled_matches_numpy(and_op: str, implication: str, resolution: int) -> None:
    spec = _with_operators(
        load_default_spec(), and_op=and_op, implication=implication, resolution=resolution
    )
    compiled, reference = MamdaniEngine(spec), MamdaniEngine(spec, backend="numpy")
    x = _inputs(spec, 2000, seed=resolution)
    batch = compiled.evaluate(x)
    _assert_close(spec, batch, reference.evaluate_numpy(x))
    one = np.array([compiled.evaluate_one(*row) for row in x[:300]])
    np.testing.assert_array_equal(one, batch[:300])  # one kernel behind both entry points
    ref_one = np.array([reference.evaluate_one(*row) for row in x[:300]])
    np.testing.assert_array_equal(ref_one, reference.evaluate(x[:300]))


def test_compiled_matches_numpy_on_random_tuned_parameters() -> None:
    # centres and widths anywhere in the tuner's box (sets overlap, reorder, narrow, widen) and
    # random gains: exercises the kernel's per-block pruning of the output sets
    base = load_default_spec()
    lo, hi = default_bounds(base)
    rng = np.random.default_rng(7)
    for k in range(12):
        spec = base.with_parameters(rng.uniform(lo, hi))
        spec = dataclasses.replace(
            spec,
            scaling=Scaling(
                input_gain=tuple(rng.uniform(0.5, 5.0, 3)),
                output_gain=tuple(rng.uniform(0.2, 2.0, 2)),
            ),
        )
        if k % 2:
            spec = _with_operators(spec, implication="product")
        x = _inputs(spec, 500, seed=k)
        _assert_close(
            spec, MamdaniEngine(spec).evaluate(x), MamdaniEngine(spec, "numpy").evaluate(x)
        )


def test_no_rule_fires_gives_zero_on_both_paths() -> None:
    # input sets 1e-3 wide: between the centres every membership underflows to exactly 0, so
    # every rule strength and the centroid's denominator are 0 -> output 0.0, not NaN
    spec = dataclasses.replace(load_default_spec(), scaling=Scaling())
    narrow = tuple(
        dataclasses.replace(v, sets=tuple(GaussianSet(s.label, s.centre, 1e-3) for s in v.sets))
        for v in spec.inputs
    )
    spec = dataclasses.replace(spec, inputs=narrow)
    x = np.array([[1.0, 3.0, 5.0], [-1.0, -3.0, 15.0]])
    assert MamdaniEngine(spec, "numpy").memberships(x).max() == 0.0
    for eng in (MamdaniEngine(spec), MamdaniEngine(spec, "numpy")):
        np.testing.assert_array_equal(eng.evaluate(x), np.zeros((2, 2)))
        assert eng.evaluate_one(1.0, 3.0, 5.0) == (0.0, 0.0)


def test_compiled_is_deterministic_and_takes_any_real_number() -> None:
    eng = MamdaniEngine(load_default_spec())
    first = eng.evaluate_one(0.3, -0.2, 4.0)
    eng.evaluate_one(-5.0, 5.0, -20.0)
    assert eng.evaluate_one(0.3, -0.2, 4.0) == first
    assert MamdaniEngine(load_default_spec()).evaluate_one(0.3, -0.2, 4.0) == first
    assert eng.evaluate_one(np.float64(0.3), -0.2, 4.0) == first
    assert eng.evaluate_one(1, 0, -3) == eng.evaluate_one(1.0, 0.0, -3.0)
    assert all(isinstance(v, float) for v in first)


@pytest.mark.parametrize("bad", [(math.nan, 0.0, 0.0), (0.0, -math.inf, 0.0), (0.0, 0.0, math.inf)])
def test_compiled_rejects_non_finite_like_numpy(bad: tuple[float, float, float]) -> None:
    spec = load_default_spec()
    messages = []
    for backend in ("compiled", "numpy"):
        with pytest.raises(InputError, match="not finite") as info:
            MamdaniEngine(spec, backend).evaluate_one(*bad)  # type: ignore[arg-type]
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    with pytest.raises(TypeError):
        MamdaniEngine(spec).evaluate_one("1", 0.0, 0.0)  # type: ignore[arg-type]


def test_unknown_backend_is_an_input_error() -> None:
    with pytest.raises(InputError, match="valid: auto, compiled, numpy"):
        MamdaniEngine(load_default_spec(), "c")  # type: ignore[arg-type]


def test_without_the_kernel_numpy_flies_with_one_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(engine_module, "_kernel_module", None)
    monkeypatch.setattr(engine_module, "_kernel_problem", "not built (test)")
    monkeypatch.setattr(compiled, "_warned", set())
    spec = load_default_spec()
    with pytest.warns(RuntimeWarning, match=r"compiled fuzzy kernel is not built \(test\)"):
        first = MamdaniEngine(spec)
    assert first.backend == "numpy"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the second engine does not warn again
        second = MamdaniEngine(spec)
    x = np.random.default_rng(3).uniform(-1.0, 1.0, (50, 3)) * SCALE
    np.testing.assert_array_equal(second.evaluate(x), MamdaniEngine(spec, "numpy").evaluate(x))
    assert second.evaluate_one(*x[0]) == MamdaniEngine(spec, "numpy").evaluate_one(*x[0])
    with pytest.raises(InputError, match="backend 'compiled': the kernel is not built"):
        MamdaniEngine(spec, "compiled")


def test_a_stale_build_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    class Old:
        KERNEL_VERSION = 0

    monkeypatch.setitem(sys.modules, "coordland.controllers.fuzzy._mamdani", Old)
    module, problem = compiled.load("coordland.controllers.fuzzy._mamdani", 1)
    assert module is None and "stale build" in problem
