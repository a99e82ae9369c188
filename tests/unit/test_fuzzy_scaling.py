"""The map's input normalisation and output gains (``FuzzySpec.scaling``): what they do, exactly.

Story: issue 8 found the rule base barely used in flight (the errors stayed where only the ZE
rules and their nearest neighbours fire) and the map's output scaled by hand-set gains outside
the fuzzy parameters. The gains now belong to the spec, are tuned with it, and the engine applies
them as stated: inputs multiplied before the universe clip, outputs after the centroid.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from coordland.controllers.fuzzy.engine import MamdaniEngine, load_default_spec
from coordland.controllers.fuzzy.spec import Scaling, default_bounds

pytestmark = pytest.mark.unit


def test_gains_scale_inputs_before_and_outputs_after_the_rule_base() -> None:
    shipped = load_default_spec()
    unit = dataclasses.replace(shipped, scaling=Scaling())
    gin = np.array(shipped.scaling.input_gain)
    gout = np.array(shipped.scaling.output_gain)
    x = np.random.default_rng(4).normal(0.0, [1.0, 1.0, 4.0], (500, 3))
    got = MamdaniEngine(shipped).evaluate(x)
    want = MamdaniEngine(unit).evaluate(x * gin) * gout
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    one = MamdaniEngine(shipped).evaluate_one(*x[7])
    assert one == tuple(got[7])  # both paths, bit for bit


def test_shipped_gains_put_flight_sized_errors_on_the_small_sets() -> None:
    # 0.5 deg of path error or 2.5 ft/s of altitude-rate error reaches past the NS/PS crossing
    # (the sets' centres are 2 deg and 10 ft/s apart, crossing at half way)
    spec = load_default_spec()
    mu = MamdaniEngine(spec).memberships(np.array([[0.0, 0.5, 2.5]]))[0]
    assert mu[1, 4] > mu[1, 3] and mu[2, 4] > mu[2, 3]  # PS beats ZE for e_gamma and e_hdot


def test_bounds_keep_every_gain_positive() -> None:
    spec = load_default_spec()
    lo, hi = default_bounds(spec)
    assert np.all(lo[-5:] > 0) and np.all(hi[-5:] / lo[-5:] == pytest.approx(9.0))
