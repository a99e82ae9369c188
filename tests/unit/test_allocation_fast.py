"""The per-step shortcuts of the allocation path (issue 11) give the numbers of the checked
forms bit for bit, and never let a bad value through that the checked forms refused."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from coordland.controllers.allocation.allocator import _is_number, _pair
from coordland.controllers.allocation.effectiveness import (
    pitch_effectiveness,
    pitch_effectiveness_pair,
)
from coordland.errors import InputError

pytestmark = pytest.mark.unit


def test_unchecked_effectiveness_is_the_checked_one() -> None:
    rng = random.Random(11)
    for _ in range(2000):
        args = (
            rng.uniform(-3.0, 0.0), rng.uniform(1.0, 400.0), rng.uniform(100.0, 600.0),
            rng.uniform(2.0, 12.0), rng.choice([0.0, rng.uniform(0.0, 9000.0)]),
            rng.uniform(1.0, 30.0), rng.uniform(-3.0, 3.0), math.radians(rng.uniform(-20.0, 20.0)),
        )  # fmt: skip
        checked = pitch_effectiveness(*args)
        fast = pitch_effectiveness_pair(*args)
        assert type(fast[0]) is float and type(fast[1]) is float
        assert (fast[0], fast[1]) == (float(checked[0]), float(checked[1]))
        assert math.copysign(1.0, fast[1]) == math.copysign(1.0, float(checked[1]))


def test_pair_shortcut_agrees_and_still_refuses() -> None:
    assert _pair("b", (0.5, -0.25)) == (0.5, -0.25)
    assert _pair("b", np.array([0.5, -0.25])) == (0.5, -0.25)
    assert _pair("b", (1, 2)) == (1.0, 2.0)  # ints take the general path, as floats
    for bad in ((math.nan, 0.0), (0.0, math.inf), (1.0,), (1.0, 2.0, 3.0), ("a", 1.0)):
        with pytest.raises(InputError):
            _pair("b", bad)  # type: ignore[arg-type]


def test_is_number_shortcut() -> None:
    assert _is_number(0.025) and _is_number(1) and _is_number(np.float32(0.5))
    assert not _is_number(True) and not _is_number("0.1") and not _is_number(None)
