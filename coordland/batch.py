"""Isolated batch execution: every job in a process of its own, so a crash costs one job.

JSBSim can abort its whole process on bad input (SIGABRT, pitfalls.md) and one dead worker of a
``concurrent.futures.ProcessPoolExecutor`` turns every pending future into ``BrokenProcessPool``,
innocent runs included. Here each job runs in a fresh child process instead:

* **local** (``scheduler=None``): a supervisor keeps ``workers`` children running at once, each
  forked by a ``forkserver`` (a clean single-threaded server process, so no threads or locks of
  the parent are inherited; it preloads this module and the job function's module, so starting
  a child costs milliseconds, not an interpreter start-up). A child that aborts, segfaults, is
  killed or exceeds ``timeout_s`` (then SIGKILL) fails alone; the others go on.
* **Dask** (``scheduler="tcp://host:port"``): each job is one task (``pure=False``, key
  ``coordland-batch-<token>-<index>``, ``retries=0``). Inside the Dask worker the task runs the
  job in a child of a *zygote* (``coordland.zygote``: an interpreter started once per worker
  thread with the job's modules preloaded, since a Dask worker is a daemonic process and may not
  fork multiprocessing children), so a JSBSim abort kills that child, not the worker, and is
  reported as a failed ``Outcome`` of that job only; :func:`isolated_call` (a fresh interpreter
  per job) is the fallback. If a Dask worker itself dies (out of
  memory, killed), the scheduler re-runs its tasks on other workers up to
  ``distributed.scheduler.allowed-failures`` times (default 3) and then reports ``KilledWorker``
  for that task, which becomes a failed ``Outcome`` of that job only.

Results come back in job order whatever the completion order, so a batch is deterministic given
a deterministic ``fn``. ``workers`` only sets how many run at once, never what they compute.

Examples
--------
>>> from coordland.batch import run_batch  # doctest: +SKIP
>>> outcomes = run_batch(math.sqrt, [1.0, 4.0], workers=2, timeout_s=10.0)  # doctest: +SKIP
>>> [o.result for o in outcomes]  # doctest: +SKIP
[1.0, 2.0]
"""

from __future__ import annotations

import asyncio
import contextlib
import multiprocessing
import os
import pickle
import signal
import subprocess
import sys
import tempfile
import time
import traceback
import uuid
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any, Generic, TypeVar

from coordland import zygote
from coordland.errors import InputError

J = TypeVar("J")
R = TypeVar("R")

#: Seconds to wait for a Dask scheduler before calling it unreachable.
CONNECT_TIMEOUT_S = 5.0
#: Seconds a child may take to exit after it has sent its result before it is killed.
EXIT_GRACE_S = 10.0
#: Characters of a failed child's captured stdout/stderr kept in the error text.
TAIL_CHARS = 1500


@dataclass(frozen=True, slots=True)
class Outcome(Generic[R]):
    """What became of one job.

    Attributes
    ----------
    index
        Position of the job in the batch.
    ok
        True when ``fn(job)`` returned; ``result`` then holds its value.
    result
        The return value of ``fn(job)``; None when not ok.
    error
        Empty when ok; otherwise one paragraph: the exception (type, message, last frame), or how
        the process died, followed by the tail of what the child printed.
    exit_code
        The child's exit status when known (negative: killed by that signal number; Dask mode
        reports the child interpreter's status the same way).
    signal_name
        ``"SIGABRT"``, ``"SIGSEGV"``, ``"SIGKILL"`` ... when the child died by a signal.
    timed_out
        The job exceeded ``timeout_s`` and was killed.
    elapsed_s
        Wall time from the child's start to its end.
    """

    index: int
    ok: bool
    result: R | None = None
    error: str = ""
    exit_code: int | None = None
    signal_name: str | None = None
    timed_out: bool = False
    elapsed_s: float = 0.0


def _signal_name(exit_code: int | None) -> str | None:
    if exit_code is None or exit_code >= 0:
        return None
    try:
        return signal.Signals(-exit_code).name
    except ValueError:
        return f"signal {-exit_code}"


def _describe_exception(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {Path(frames[-1].filename).name}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _death_text(exit_code: int | None, timed_out: bool, timeout_s: float | None) -> str:
    if timed_out:
        return f"timed out after {timeout_s:g} s; killed (SIGKILL)"
    name = _signal_name(exit_code)
    if name is not None:
        return f"process died: killed by {name} (exit code {exit_code}) before returning a result"
    return f"process exited with status {exit_code} before returning a result"


def _with_tail(text: str, tail: str) -> str:
    tail = tail.strip()
    return f"{text}; output tail: {tail[-TAIL_CHARS:]}" if tail else text


def _read_tail(path: Path) -> str:
    try:
        with path.open("rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - TAIL_CHARS))
            return f.read().decode("utf-8", "replace")
    except OSError:
        return ""


def _call(fn: Callable[[Any], Any], job: Any) -> tuple[bool, Any, str]:
    """``fn(job)`` as ``(ok, result, error text)``; never raises."""
    try:
        return True, fn(job), ""
    except BaseException as exc:  # noqa: BLE001 - the child reports everything, even SystemExit
        return False, None, _describe_exception(exc)


# -- children die with their parent ------------------------------------------------------------
#: Linux prctl option: the signal a process gets when the thread that forked it exits.
PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int | None = None) -> None:
    """Have the kernel SIGKILL this process when its parent exits (Linux ``PR_SET_PDEATHSIG``).

    A batch child is forked by the forkserver, which exits as soon as the supervising process
    dies (its ``alive`` pipe reaches EOF), so a SIGKILL of the supervisor takes its children
    with it: no orphan goes on writing a log that a resumed batch is about to write. The race
    where the parent died before the ``prctl`` call is closed by checking ``parent_pid`` (the
    process expected to be alive) afterwards. A no-op where ``prctl`` is not available.
    """
    if sys.platform.startswith("linux"):
        import ctypes

        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if parent_pid is not None and not _alive(parent_pid):
        os._exit(1)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


# -- local mode: one forkserver child per job ------------------------------------------------
def _local_child(
    fn: Callable[[Any], Any], job: Any, conn: Connection, output: str, supervisor_pid: int = 0
) -> None:
    """Child process body: run the job with fds 1 and 2 sent to ``output``, send the result."""
    die_with_parent(supervisor_pid or None)
    fd = os.open(output, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)
    message = _call(fn, job)
    try:
        conn.send(message)
    except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
        conn.send((False, None, f"result could not be sent back: {_describe_exception(exc)}"))
    conn.close()
    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.flush()
    # Skip interpreter teardown: library destructors (JSBSim's FGFDMExec) may crash there,
    # after the result is already safe with the parent.
    os._exit(0)


@dataclass(slots=True)
class _Running:
    index: int
    process: Any  # multiprocessing.context.ForkServerProcess
    conn: Connection
    output: Path
    started: float
    deadline: float | None
    message: tuple[bool, Any, str] | None = None
    sent_at: float | None = None
    eof: bool = False


def _forkserver_context(fn: Callable[[Any], Any], preload: Sequence[str]) -> Any:
    """The forkserver context, preloading this module, ``fn``'s module and ``preload``.

    Each child re-runs the main script as ``__mp_main__`` (CPython 3.11's forkserver drops
    the ``'__main__'`` preload: it looks for a ``main_path`` key that ``get_preparation_data``
    no longer provides), so what the main script imports should be in ``preload``: then the
    re-run finds it in ``sys.modules``. The forkserver is one per process: the preload list
    only takes effect before it first starts."""
    ctx = multiprocessing.get_context("forkserver")
    modules = ["__main__", "coordland.batch", "coordland.batch_guard"]
    module = getattr(fn, "__module__", None) or type(fn).__module__
    if module and module != "__main__":
        modules.append(module)
    modules.extend(m for m in preload if m not in modules)
    ctx.set_forkserver_preload(modules)
    return ctx


def _finish_local(run: _Running, timeout_s: float | None, timed_out: bool) -> Outcome[Any]:
    exit_code = run.process.exitcode
    elapsed = time.monotonic() - run.started
    if run.message is not None and not timed_out:
        ok, result, error = run.message
        if not ok:
            error = _with_tail(error, _read_tail(run.output))
        return Outcome(
            run.index, ok, result if ok else None, error, exit_code, _signal_name(exit_code),
            False, elapsed,
        )  # fmt: skip
    text = _with_tail(_death_text(exit_code, timed_out, timeout_s), _read_tail(run.output))
    return Outcome(
        run.index, False, None, text, exit_code, _signal_name(exit_code), timed_out, elapsed
    )


def _receive(run: _Running) -> None:
    try:
        run.message = run.conn.recv()
        run.sent_at = time.monotonic()
    except (EOFError, OSError):
        run.eof = True


def _run_local(
    fn: Callable[[Any], Any],
    jobs: Sequence[Any],
    workers: int,
    timeout_s: float | None,
    preload: Sequence[str],
    on_outcome: Callable[[Outcome[Any]], None] | None = None,
) -> list[Outcome[Any]]:
    ctx = _forkserver_context(fn, preload)

    def done(outcome: Outcome[Any]) -> None:
        outcomes[outcome.index] = outcome
        if on_outcome is not None:
            on_outcome(outcome)

    outcomes: list[Outcome[Any] | None] = [None] * len(jobs)
    pending = deque(range(len(jobs)))
    running: list[_Running] = []
    with tempfile.TemporaryDirectory(prefix="coordland-batch-") as tmp:
        try:
            while pending or running:
                while pending and len(running) < workers:
                    i = pending.popleft()
                    started = _start_local(ctx, fn, jobs[i], i, Path(tmp), timeout_s)
                    if isinstance(started, Outcome):
                        done(started)
                    else:
                        running.append(started)
                if not running:
                    continue
                now = time.monotonic()
                limits = [r.deadline for r in running if r.deadline is not None]
                limits += [r.sent_at + EXIT_GRACE_S for r in running if r.sent_at is not None]
                wait_s = max(0.0, min(limits) - now) if limits else None
                handles: list[Any] = [r.process.sentinel for r in running]
                handles += [r.conn for r in running if r.message is None and not r.eof]
                ready = set(wait(handles, timeout=wait_s))
                still: list[_Running] = []
                for r in running:
                    if r.conn in ready:
                        _receive(r)
                    if r.process.sentinel in ready or not r.process.is_alive():
                        r.process.join()
                        if r.message is None and not r.eof and r.conn.poll():
                            _receive(r)
                        r.conn.close()
                        done(_finish_local(r, timeout_s, False))
                        continue
                    now = time.monotonic()
                    late = r.deadline is not None and now >= r.deadline and r.message is None
                    lingering = r.sent_at is not None and now >= r.sent_at + EXIT_GRACE_S
                    if late or lingering:
                        r.process.kill()
                        r.process.join()
                        r.conn.close()
                        done(_finish_local(r, timeout_s, late))
                        continue
                    still.append(r)
                running = still
        finally:
            for r in running:  # only on an exception (KeyboardInterrupt ...): leave no orphans
                r.process.kill()
                r.process.join()
    return [o for o in outcomes if o is not None]


def _start_local(
    ctx: Any,
    fn: Callable[[Any], Any],
    job: Any,
    index: int,
    tmp: Path,
    timeout_s: float | None,
) -> _Running | Outcome[Any]:
    output = tmp / f"job{index}.out"
    recv, send = ctx.Pipe(duplex=False)
    process = ctx.Process(
        target=_local_child, args=(fn, job, send, str(output), os.getpid()),
        name=f"coordland-batch-{index}",
    )  # fmt: skip
    process.daemon = True  # killed if this supervisor exits
    started = time.monotonic()
    try:
        process.start()
    except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable job: that job fails alone
        send.close()
        recv.close()
        return Outcome(index, False, None, f"could not start: {_describe_exception(exc)}")
    send.close()  # the child holds the only write end now: EOF when it dies
    deadline = started + timeout_s if timeout_s is not None else None
    return _Running(index, process, recv, output, started, deadline)


# -- Dask mode: one task per job, each in a child interpreter inside the worker ----------------
def _subprocess_main() -> None:
    """Child interpreter of a Dask task: read (fn, job) from stdin, write the result file."""
    result_path = sys.argv[1]
    die_with_parent(int(sys.argv[2]) if len(sys.argv) > 2 else None)
    sys.path[:] = pickle.load(sys.stdin.buffer)  # the worker's, so fn's module imports here too
    fn, job = pickle.load(sys.stdin.buffer)
    _write_result(_call(fn, job), result_path)
    os._exit(0)


def _write_result(message: tuple[bool, Any, str], result_path: str) -> None:
    """A child's (ok, result, error) into ``result_path`` (temp then rename), streams flushed."""
    try:
        data = pickle.dumps(message)
    except Exception as exc:  # noqa: BLE001
        data = pickle.dumps(
            (False, None, f"result could not be sent back: {_describe_exception(exc)}")
        )
    tmp = result_path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, result_path)
    with contextlib.suppress(Exception):
        sys.stdout.flush()
        sys.stderr.flush()


def isolated_call(
    fn: Callable[[Any], Any], job: Any, index: int, timeout_s: float | None
) -> Outcome[Any]:
    """Run ``fn(job)`` in a fresh child interpreter and report it as an Outcome (never raises).

    This is the body of a Dask task; it works from daemonic processes too.
    """
    started = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="coordland-task-") as tmp:
        result_path = Path(tmp) / "result.pkl"
        code = "from coordland.batch import _subprocess_main; _subprocess_main()"
        try:
            payload = pickle.dumps(list(sys.path)) + pickle.dumps((fn, job))
        except Exception as exc:  # noqa: BLE001
            return Outcome(index, False, None, f"could not start: {_describe_exception(exc)}")
        timed_out = False
        try:
            proc = subprocess.run(
                [sys.executable, "-c", code, str(result_path), str(os.getpid())], input=payload,
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout_s, check=False,
            )  # fmt: skip
            exit_code: int | None = proc.returncode
            output = proc.stdout.decode("utf-8", "replace")
        except subprocess.TimeoutExpired as exc:  # subprocess.run has killed it (SIGKILL)
            timed_out, exit_code = True, -int(signal.SIGKILL)
            output = (exc.output or b"").decode("utf-8", "replace")
        elapsed = time.monotonic() - started
        if not timed_out and result_path.exists():
            ok, result, error = pickle.loads(result_path.read_bytes())
            return Outcome(
                index, ok, result if ok else None, "" if ok else _with_tail(error, output),
                exit_code, _signal_name(exit_code), False, elapsed,
            )  # fmt: skip
        text = _with_tail(_death_text(exit_code, timed_out, timeout_s), output)
        return Outcome(
            index, False, None, text, exit_code, _signal_name(exit_code), timed_out, elapsed
        )


def connect(scheduler: str, timeout_s: float = CONNECT_TIMEOUT_S) -> Any:
    """A ``dask.distributed.Client`` for ``scheduler``; InputError if it cannot connect."""
    from dask.distributed import Client

    from coordland.scheduler import check_scheduler

    check_scheduler(scheduler)  # malformed or silent: one line at once, not a hang
    try:
        return Client(scheduler, timeout=timeout_s, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError (bad address)
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(
            f"scheduler {scheduler}: cannot connect within {timeout_s:g} s ({reason})"
        ) from None


def _run_dask(
    client: Any,
    fn: Callable[[Any], Any],
    jobs: Sequence[Any],
    timeout_s: float | None,
    on_outcome: Callable[[Outcome[Any]], None] | None = None,
) -> list[Outcome[Any]]:
    token = uuid.uuid4().hex[:12]
    futures = [
        client.submit(
            zygote.isolated_call,  # isolated_call through a reused, preloaded process
            fn,
            job,
            i,
            timeout_s,
            key=f"coordland-batch-{token}-{i}",
            pure=False,
            retries=0,
        )
        for i, job in enumerate(jobs)
    ]
    outcomes: list[Outcome[Any]] = []
    for i, fut in enumerate(futures):  # in job order; each blocks until its task ends
        try:
            outcomes.append(fut.result())
        except (Exception, asyncio.CancelledError) as exc:  # KilledWorker, cancelled ...
            outcomes.append(
                Outcome(i, False, None, f"Dask task failed: {_describe_exception(exc)}")
            )
        finally:
            fut.release()
        if on_outcome is not None:
            on_outcome(outcomes[-1])
    return outcomes


# -- the public entry points ----------------------------------------------------------------
@dataclass(slots=True)
class BatchRunner:
    """Runs batches with one configuration; keeps one Dask client open for its lifetime.

    Use as a context manager (``with BatchRunner(...) as runner: runner.run(fn, jobs)``);
    entering connects to the scheduler (InputError within ``CONNECT_TIMEOUT_S`` if it cannot).
    """

    workers: int = 1
    scheduler: str | None = None
    timeout_s: float | None = None
    preload: tuple[str, ...] = ()
    _client: Any = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if isinstance(self.workers, bool) or not isinstance(self.workers, int) or self.workers < 1:
            raise InputError(f"workers: must be an integer >= 1, got {self.workers!r}")
        if self.timeout_s is not None and not (0.0 < self.timeout_s < float("inf")):
            raise InputError(
                f"timeout: must be a positive finite number of seconds, got {self.timeout_s!r}"
            )
        if self.scheduler is not None and (
            not isinstance(self.scheduler, str) or not self.scheduler
        ):
            raise InputError(
                f"scheduler: must be an address like tcp://host:8786, got {self.scheduler!r}"
            )

    def __enter__(self) -> BatchRunner:
        if self.scheduler is not None and self._client is None:
            self._client = connect(self.scheduler)
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the Dask client, if any."""
        if self._client is not None:
            with contextlib.suppress(Exception):
                self._client.close()
            self._client = None

    def run(
        self,
        fn: Callable[[J], R],
        jobs: Sequence[J],
        on_outcome: Callable[[Outcome[R]], None] | None = None,
    ) -> list[Outcome[R]]:
        """One Outcome per job, in job order (see the module docstring for the isolation).

        ``on_outcome`` is called in the supervising process with each Outcome as soon as it is
        known (completion order locally, job order with Dask), so a caller can make each
        result durable before the batch ends; an exception it raises stops the batch (the
        running children are killed) and propagates."""
        if not jobs:
            return []
        if self.scheduler is None:
            return _run_local(fn, jobs, self.workers, self.timeout_s, self.preload, on_outcome)
        if self._client is None:
            self.__enter__()
        return _run_dask(self._client, fn, jobs, self.timeout_s, on_outcome)


def run_batch(
    fn: Callable[[J], R],
    jobs: Sequence[J],
    *,
    workers: int,
    scheduler: str | None = None,
    timeout_s: float | None,
    preload: Sequence[str] = (),
) -> list[Outcome[R]]:
    """Run ``fn(job)`` for every job, each in its own process, and return the outcomes in job order.

    Parameters
    ----------
    fn
        A picklable top-level function (or an instance of a top-level class with ``__call__``).
    jobs
        Picklable job descriptions.
    workers
        Children running at once in local mode (ignored with a scheduler: the cluster's worker
        threads decide).
    scheduler
        ``None`` for local processes, else a Dask scheduler address (``tcp://host:8786``).
    timeout_s
        Wall-time limit per job; a job past it is killed (SIGKILL) and reported timed out.
    preload
        Modules the local forkserver imports once so that children start with them loaded
        (e.g. ``("jsbsim", "coordland.runner")``); only the first local batch of a process sets it.

    Raises
    ------
    InputError
        Bad ``workers`` or ``timeout_s``, or an unreachable scheduler. A failing job never raises:
        it is an ``Outcome`` with ``ok=False``.
    """
    with BatchRunner(workers, scheduler, timeout_s, tuple(preload)) as runner:
        return runner.run(fn, jobs)
