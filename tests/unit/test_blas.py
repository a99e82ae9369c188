"""One BLAS thread while a run flies, the caller's setting restored afterwards (coordland/blas.py)."""

from __future__ import annotations

import numpy as np
import pytest

from coordland.blas import _loaded_openblas, single_blas_thread

pytestmark = pytest.mark.unit


def test_one_thread_inside_and_the_previous_count_after() -> None:
    np.ones((4, 4)) @ np.ones((4, 4))  # numpy (and its BLAS) is loaded
    libs = _loaded_openblas()
    if not libs:
        pytest.skip("no OpenBLAS in this process (another BLAS): nothing to set")
    before = [get() for get, _ in libs]
    with single_blas_thread() as n:
        assert n == len(libs)
        assert [get() for get, _ in libs] == [1] * len(libs)
    assert [get() for get, _ in libs] == before


def test_restored_when_the_block_raises() -> None:
    libs = _loaded_openblas()
    before = [get() for get, _ in libs]
    with pytest.raises(RuntimeError), single_blas_thread():
        raise RuntimeError("the run failed")
    assert [get() for get, _ in libs] == before
