"""Shared fixtures: the repository's JSBSim root, the default scenario, and the check that the
compiled and the Python run-log readers agree."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from coordland.paths import REPO_ROOT


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


@pytest.fixture(scope="session")
def scripts_dir(repo_root: Path) -> Path:
    return repo_root / "scripts"


def _same_frame(a: Any, b: Any, what: str) -> None:
    import numpy as np
    import pandas as pd

    assert list(a.columns) == list(b.columns), what
    assert list(a.dtypes) == list(b.dtypes), what
    for name in a.columns:
        x, y = a[name].to_numpy(), b[name].to_numpy()
        if x.dtype == np.float64:  # bit for bit: NaN payloads and the sign of zero included
            assert np.array_equal(x.view(np.uint64), y.view(np.uint64)), f"{what}.{name}"
        else:
            assert x.tolist() == y.tolist(), f"{what}.{name}"
    pd.testing.assert_frame_equal(a, b, check_exact=True)


@pytest.fixture()
def readers_agree(monkeypatch: pytest.MonkeyPatch) -> Callable[..., Any]:
    """``readers_agree(path, **read_run_kwargs)``: read a log with the compiled reader
    (coordland/log/_logread.c) and with the Python reference beside it; assert both give the
    same RunLog, tables bit for bit (or the same one-line InputError), and return it (or the
    error text)."""
    from coordland.errors import InputError
    from coordland.log import reader

    assert reader._kernel_module is not None, reader._kernel_problem

    def read(path: Path, **kwargs: Any) -> Any:
        try:
            return reader.read_run(path, **kwargs)
        except InputError as exc:
            return str(exc)

    def agree(path: Path, **kwargs: Any) -> Any:
        fast = read(path, **kwargs)
        with monkeypatch.context() as m:
            m.setattr(reader, "_kernel_module", None)
            m.setattr(reader.compiled, "_warned", {"run-log reader"})  # no fallback warning
            slow = read(path, **kwargs)
        if isinstance(slow, str) or isinstance(fast, str):
            assert fast == slow
            return fast
        for name in ("path", "metadata", "vehicles", "touchdown", "complete"):
            assert getattr(fast, name) == getattr(slow, name), name
        _same_frame(fast.events, slow.events, "events")
        for table in ("state", "command"):
            assert list(getattr(fast, table)) == list(getattr(slow, table)), table
            for v, frame in getattr(fast, table).items():
                _same_frame(frame, getattr(slow, table)[v], f"{table}[{v}]")
        return fast

    return agree
