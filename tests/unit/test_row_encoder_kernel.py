"""RowEncoder's compiled conversions (coordland/_loop.c row_dict) against its Python path.

Every /V/state, /V/command and coordination row of an in-process log goes through
RowEncoder.encode; where coordland/_loop.c is built its conversions and dict are made in C. The
bytes must be the Python path's for every input, and a refused input must raise the same
exception with the same text (the first bad field by the Python path's order: floats, then
bools, then strs, then ints).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from coordland.log import writer
from coordland.log.writer import RowEncoder

pytestmark = pytest.mark.unit

FIELDS = {"t_s": float, "x": float, "on": bool, "name": str, "n": int, "y": float, "off": bool}


def _both(values: object) -> tuple[object, object]:
    out = []
    for compiled in (True, False):
        enc = RowEncoder(FIELDS)
        if not compiled:
            enc._row_dict = None
        try:
            out.append(enc.encode(values))  # type: ignore[arg-type]
        except (TypeError, ValueError, OverflowError) as exc:
            out.append(f"{type(exc).__name__}: {exc}")
    return out[0], out[1]


def test_this_build_has_the_compiled_kernel() -> None:
    assert writer._loop_module is not None, writer._loop_problem
    assert RowEncoder(FIELDS)._row_dict is not None


@pytest.mark.parametrize(
    "values",
    [
        (0.5, 1.25, True, "a,b", 3, -0.0, False),
        [0.5, math.nan, 1, "", 3.9, math.inf, 0.0],  # a list; NaN, inf: null; 3.9 -> 3
        (
            np.float64(0.1),
            np.float32(0.1),
            np.bool_(True),
            "é",
            np.int64(7),
            2,
            None,
        ),  # None: False
        (1, True, "yes", "x", True, -math.inf, []),  # int and bool in float fields
        (0.5, "3.5", True, "x", "12", 1.0, False),  # float("3.5"), int("12") are numbers
        (0.5, None, True, "x", 3, 1.0, False),  # float(None): refused
        (0.5, 1.0, True, 5, 3, 1.0, False),  # a str field given an int: refused
        (0.5, 1.0, True, 5, None, None, False),  # float refused before the str and int
        (0.5, 1.0, True, "x", None, 1.0, False),  # int(None): refused
        (0.5, 1.0, True, "x", math.inf, 1.0, False),  # int(inf): OverflowError
        (0.5, 1.0, True, "x", 10**30, 1e308 * 10, False),
    ],
)
def test_compiled_conversions_are_the_python_ones(values: object) -> None:
    compiled, python = _both(values)
    assert compiled == python


def test_random_rows_give_the_python_bytes() -> None:
    rng = np.random.default_rng(2)
    for _ in range(2000):
        row = (
            float(rng.normal()), float(rng.choice([rng.normal() * 1e6, math.nan, -0.0, 1e-320])),
            bool(rng.integers(2)), "".join(rng.choice(list("ab,\"\\é"), 3)),
            int(rng.integers(-(2**40), 2**40)), float(rng.uniform(-1, 1)), bool(rng.integers(2)),
        )  # fmt: skip
        compiled, python = _both(row)
        assert compiled == python
