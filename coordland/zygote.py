"""A reusable, preloaded process that forks one child per job: start-up paid once, crashes
still cost one job.

A Dask task cannot fork multiprocessing children (a Dask worker is a daemonic process), so
``coordland.batch.isolated_call`` used to start a fresh interpreter per job, which then imported
numpy, pandas, JSBSim and coordland again: about 1.5-4 s per evaluation before the first FDM
step (measured by ``benchmarks/bench_tune.py``). A zygote is that interpreter started once (per
calling thread) and kept: it imports the job function's module and its ``preload`` list once,
then for every job forks a child (``os.fork`` of a single-threaded process) that runs the job
with its stdout and stderr in a file, writes the pickled result, and exits without interpreter
teardown. The zygote reports the child's pid (so the caller can SIGKILL it on timeout) and then
its exit status. A job that aborts or segfaults kills its child only; if the zygote itself dies,
the next job starts a new one.

Protocol on the zygote's stdin / stdout: length-prefixed pickles. Request
``(fn_and_job_bytes, module_names, result_path, output_path)``; replies ``("pid", pid)`` then
``("status", waitpid_status)``. The zygote and each job's child ask Linux to SIGKILL them when
their parent dies (``PR_SET_PDEATHSIG``), so a killed Dask worker leaves no orphans.

:func:`isolated_call` is the Dask task body built on it, a drop-in for
``coordland.batch.isolated_call`` (which it falls back to if a zygote cannot be started).
"""

from __future__ import annotations

import contextlib
import importlib
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

_LENGTH = struct.Struct("<Q")


def _write(stream: Any, obj: object) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_LENGTH.pack(len(data)) + data)
    stream.flush()


def _read_exact(fd: int, n: int, deadline: float | None) -> bytes | None:
    """``n`` bytes from ``fd``; None at end-of-file; TimeoutError past ``deadline``."""
    parts = []
    while n:
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                raise TimeoutError
        chunk = os.read(fd, n)
        if not chunk:
            return None
        parts.append(chunk)
        n -= len(chunk)
    return b"".join(parts)


def _read(fd: int, deadline: float | None = None) -> Any:
    head = _read_exact(fd, _LENGTH.size, deadline)
    if head is None:
        return None
    body = _read_exact(fd, _LENGTH.unpack(head)[0], deadline)
    return None if body is None else pickle.loads(body)


def _die_with_parent() -> None:
    """Linux: SIGKILL this process when its parent exits (prctl PR_SET_PDEATHSIG = 1)."""
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)


# -- the zygote process -------------------------------------------------------------------------
def serve() -> None:
    """The zygote's main loop (``python -c "from coordland.zygote import serve; serve()"``)."""
    _die_with_parent()
    stdin, stdout = sys.stdin.buffer, sys.stdout.buffer
    sys.path[:] = _read(stdin.fileno())  # the caller's, so the job's module imports here too
    import coordland.batch  # noqa: F401 - what every child uses

    imported: set[str] = set()
    while True:
        request = _read(stdin.fileno())
        if request is None:  # the caller has gone: so do we
            os._exit(0)
        payload, modules, result_path, output_path = request
        for name in modules:
            if name not in imported:
                imported.add(name)
                with contextlib.suppress(BaseException):  # the child will report it
                    importlib.import_module(name)
        sys.stdout.flush()
        pid = os.fork()
        if pid == 0:
            _child(payload, result_path, output_path)
        _write(stdout, ("pid", pid))
        _, status = os.waitpid(pid, 0)
        _write(stdout, ("status", status))


def _child(payload: bytes, result_path: str, output_path: str) -> None:
    """A job's process: run it with fds 1 and 2 in ``output_path``; never returns."""
    try:
        _die_with_parent()
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        fd = os.open(output_path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.close(fd)
        from coordland.batch import _call, _write_result

        try:
            fn, job = pickle.loads(payload)
        except BaseException as exc:  # noqa: BLE001
            message: tuple[bool, Any, str] = (False, None, f"could not load the job: {exc!r}")
        else:
            message = _call(fn, job)
        _write_result(message, result_path)
    finally:
        os._exit(0)


# -- the caller's side --------------------------------------------------------------------------
class Zygote:
    """One zygote process and the pipes to it (used by one thread at a time)."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-c", "from coordland.zygote import serve; serve()"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
            start_new_session=False,
        )  # fmt: skip
        assert self.proc.stdin is not None and self.proc.stdout is not None
        self._in = self.proc.stdin
        self._out = self.proc.stdout.fileno()
        _write(self._in, list(sys.path))

    def alive(self) -> bool:
        return self.proc.poll() is None

    def run(
        self, payload: bytes, modules: list[str], folder: Path, timeout_s: float | None
    ) -> tuple[int | None, bool, Path, Path]:
        """Run one job; (waitpid status or None if the zygote died, timed out, result path,
        output path)."""
        result_path, output_path = folder / "result.pkl", folder / "output.txt"
        _write(self._in, (payload, modules, str(result_path), str(output_path)))
        started = time.monotonic()
        reply = _read(self._out)
        if reply is None or reply[0] != "pid":
            return None, False, result_path, output_path
        pid = reply[1]
        deadline = started + timeout_s if timeout_s is not None else None
        timed_out = False
        try:
            reply = _read(self._out, deadline)
        except TimeoutError:
            timed_out = True
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
            reply = _read(self._out)
        if reply is None or reply[0] != "status":
            return None, timed_out, result_path, output_path
        return reply[1], timed_out, result_path, output_path

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self._in.close()
        with contextlib.suppress(Exception):
            self.proc.wait(timeout=5.0)


_local = threading.local()


def zygote_for_this_thread() -> Zygote:
    """This thread's zygote, started on first use and again after it died."""
    z: Zygote | None = getattr(_local, "zygote", None)
    if z is None or not z.alive():
        z = Zygote()
        _local.zygote = z
    return z


def exit_code(status: int) -> int:
    """A waitpid status as a subprocess-style return code (negative: killed by that signal)."""
    if os.WIFSIGNALED(status):
        return -os.WTERMSIG(status)
    return os.WEXITSTATUS(status) if os.WIFEXITED(status) else status


def isolated_call(fn: Any, job: Any, index: int, timeout_s: float | None) -> Any:
    """``coordland.batch.isolated_call`` through this thread's zygote: ``fn(job)`` in a forked
    child of a preloaded process, reported as an ``Outcome`` (never raises)."""
    from coordland import batch

    started = time.monotonic()
    try:
        payload = pickle.dumps((fn, job), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # noqa: BLE001
        return batch.Outcome(
            index, False, None, f"could not start: {batch._describe_exception(exc)}"
        )
    module = getattr(fn, "__module__", None) or type(fn).__module__
    modules = [m for m in (module, *getattr(fn, "preload", ())) if m and m != "__main__"]
    try:
        zygote = zygote_for_this_thread()
    except OSError:
        return batch.isolated_call(fn, job, index, timeout_s)
    with tempfile.TemporaryDirectory(prefix="coordland-task-") as tmp:
        try:
            status, timed_out, result_path, output_path = zygote.run(
                payload, modules, Path(tmp), timeout_s
            )
        except (BrokenPipeError, OSError):
            status, timed_out, result_path, output_path = (
                None,
                False,
                Path(tmp) / "r",
                Path(tmp) / "o",
            )
        output = batch._read_tail(output_path)
        elapsed = time.monotonic() - started
        if status is None and not timed_out:
            zygote.close()
            text = batch._with_tail("its zygote process died before the job ended", output)
            return batch.Outcome(index, False, None, text, None, None, False, elapsed)
        code = -int(signal.SIGKILL) if timed_out or status is None else exit_code(status)
        if not timed_out and result_path.exists():
            ok, result, error = pickle.loads(result_path.read_bytes())
            return batch.Outcome(
                index, ok, result if ok else None, "" if ok else batch._with_tail(error, output),
                code, batch._signal_name(code), False, elapsed,
            )  # fmt: skip
        text = batch._with_tail(batch._death_text(code, timed_out, timeout_s), output)
        return batch.Outcome(
            index, False, None, text, code, batch._signal_name(code), timed_out, elapsed
        )
