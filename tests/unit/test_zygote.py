"""coordland.zygote: the Dask task body through one reused, preloaded process; a crash still
costs only its own job, and the zygote goes on serving (or is replaced when it dies)."""

from __future__ import annotations

import os
import signal
import time

import pytest
from test_batch import square_or_crash

from coordland.batch import Outcome
from coordland.zygote import isolated_call, zygote_for_this_thread

pytestmark = pytest.mark.unit


def pid_of_parent(job: int) -> int:
    return os.getppid()


def test_abort_segfault_timeout_fail_alone_and_the_zygote_survives() -> None:
    crashed = isolated_call(square_or_crash, 3, 0, 30.0)
    assert not crashed.ok and crashed.signal_name == "SIGABRT" and "about to abort" in crashed.error
    segv = isolated_call(square_or_crash, 5, 1, 30.0)
    assert not segv.ok and segv.signal_name == "SIGSEGV"
    raised = isolated_call(square_or_crash, 7, 2, 30.0)
    assert not raised.ok and "ValueError: seven is not allowed" in raised.error
    hung = isolated_call(square_or_crash, -1, 3, 1.0)
    assert hung.timed_out and hung.signal_name == "SIGKILL" and hung.elapsed_s < 20.0
    fine = isolated_call(square_or_crash, 4, 4, 30.0)
    assert fine == Outcome(4, True, 16, "", 0, None, False, fine.elapsed_s)


def test_jobs_are_children_of_one_reused_zygote() -> None:
    first = isolated_call(pid_of_parent, 0, 0, 30.0)
    second = isolated_call(pid_of_parent, 1, 1, 30.0)
    zygote = zygote_for_this_thread()
    assert first.ok and second.ok
    assert first.result == second.result == zygote.proc.pid  # forked by the same process


def test_a_dead_zygote_is_replaced() -> None:
    zygote = zygote_for_this_thread()
    os.kill(zygote.proc.pid, signal.SIGKILL)
    zygote.proc.wait(timeout=10.0)
    t0 = time.monotonic()
    again = isolated_call(square_or_crash, 2, 0, 30.0)
    assert again.ok and again.result == 4 and time.monotonic() - t0 < 30.0
    assert zygote_for_this_thread().proc.pid != zygote.proc.pid
