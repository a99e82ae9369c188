"""Loading the compiled kernels (issue 11), with the Python or numpy path as the fallback.

``setup.py`` builds them (``make setup``): ``controllers/fuzzy/_mamdani.c`` (the Mamdani
inference), ``controllers/rmnc/_rough.c`` (the rough network's forward pass and the mimetic
learner's normal equations), ``controllers/smc/_smc.c`` (the sliding-mode step),
``controllers/allocation/_wls.c`` (the runner's allocation step), ``coordland/_loop.c`` (the
runner's per-vehicle work and the log's row conversions), ``coordland/_coordination.c`` (the
coordination layer's per-update bookkeeping and its log rows' values), ``coordland/log/_calls.c`` (the
background log's call queue and its replay) and ``coordland/log/_logread.c`` (the run-log
reader's record walk and tables). Each has a reference implementation beside it that
tests compare it with. Where a kernel is not built (no compiler; the extensions are optional)
or is a stale build of another version, :func:`load` says why and the reference path runs;
:func:`warn_fallback` warns once per kernel per process.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any

_warned: set[str] = set()

#: The interface of coordland/_loop.c (its KERNEL_VERSION) that the runner, the controllers'
#: command maker (controllers/base.py) and error-map step (controllers/error_map.py), the log's row encoder (coordland/log/writer.py) and its
#: message appender (coordland/log/mcap_append.py) speak.
LOOP_KERNEL_VERSION = 8


def load(module: str, version: int) -> tuple[Any, str]:
    """(the compiled module, "") or (None, why it cannot be used)."""
    try:
        mod = importlib.import_module(module)
    except ImportError as exc:
        return None, f"not built ({exc})"
    found = getattr(mod, "KERNEL_VERSION", None)
    if found != version:
        return None, f"a stale build (kernel version {found}, this code needs {version})"
    return mod, ""


def load_loop() -> tuple[Any, str]:
    """:func:`load` of ``coordland._loop`` at :data:`LOOP_KERNEL_VERSION`: the one place that
    names the loop kernel for its five users (importlib caches the module)."""
    return load("coordland._loop", LOOP_KERNEL_VERSION)


def warn_fallback(
    what: str,
    problem: str,
    slower: str,
    instead: str = "the numpy path flies instead (same result within the tested tolerance",
) -> None:
    """One RuntimeWarning per ``what`` per process: the compiled ``what`` is ``problem``;
    ``instead`` says what runs in its place (up to the bracketed ``slower``)."""
    if what in _warned:
        return
    _warned.add(what)
    warnings.warn(
        f"coordland: the compiled {what} is {problem}; {instead}, {slower}; `make setup` "
        "builds the kernel)",
        RuntimeWarning,
        stacklevel=4,
    )
