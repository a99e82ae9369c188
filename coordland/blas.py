"""One BLAS thread while a run flies: the loop is serial and its matrices are small.

numpy's OpenBLAS starts as many threads as there are cores. For the sizes the loop uses (a
rough network of a dozen neurons; the mimetic learner's Levenberg-Marquardt normal equations,
about 1600 x 100) the threads cost more than they give, and on a shared machine they spin
against other work: a 30 s ``rmnc-mimetic`` run took 6.6 s of CPU with two BLAS threads and
2.1 s with one (2 cores, loaded; issue 11). :func:`single_blas_thread` sets every OpenBLAS that
the process has loaded to one thread and restores the previous count afterwards, so a library
user's own numpy work is left as it was. Where no OpenBLAS is found (another BLAS, another
platform) it does nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Callable, Iterator

# symbol prefixes and suffixes of OpenBLAS builds (plain, 64-bit-integer "64_", scipy's own)
_PREFIXES = ("openblas_", "scipy_openblas_")
_SUFFIXES = ("64_", "")


def _loaded_openblas() -> list[tuple[Callable[[], int], Callable[[int], None]]]:
    """(get, set) thread-count functions of every OpenBLAS mapped into this process."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            paths = sorted(
                {line.split()[-1] for line in maps if "openblas" in line.lower() and "/" in line}
            )
    except OSError:
        return []
    found = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)  # already loaded: the same handle, nothing new runs
        except OSError:
            continue
        for prefix in _PREFIXES:
            for suffix in _SUFFIXES:
                get = getattr(lib, f"{prefix}get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}set_num_threads{suffix}", None)
                if get is not None and put is not None:
                    get.restype = ctypes.c_int
                    put.argtypes = [ctypes.c_int]
                    found.append((get, put))
                    break
            else:
                continue
            break
    return found


@contextlib.contextmanager
def single_blas_thread() -> Iterator[int]:
    """Inside the block every loaded OpenBLAS uses one thread; yields how many were set."""
    libs = _loaded_openblas()
    saved = []
    for get, put in libs:
        saved.append((put, int(get())))
        put(1)
    try:
        yield len(saved)
    finally:
        for put, n in saved:
            put(n)
