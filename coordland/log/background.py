"""The run log written by a process of its own, so encoding and compression leave the loop.

``BackgroundLogWriter`` has the per-message API of :class:`coordland.log.writer.RunLogWriter`
(``state``, ``command``, ``touchdown``, ``fix``, ``pose``, ``scene``, ``event``, ``message``,
``message_encoded``, ``message_row``, ``close``, ``abort``, context manager). It forks a child that builds the
real ``RunLogWriter`` and replays the calls, in order, from batches the parent sends down a
pipe, and the file is the same byte for byte, because the same writer makes the same calls.

A batch is written one of two ways, and the child reads either. Where ``coordland/log/_calls.c``
is built, each call is serialised at once into one buffer by its ``CallQueue`` (the per-message
methods above are the queue's own, bound on the instance: no Python frame, tuple or pickle per
call) and the child's ``Replayer`` decodes it into the same values, type for type, and calls
the writer's methods. Otherwise (and with ``COMPILED_CALLS`` false) the methods of the class
append one tuple per call to a list that is pickled per batch: the reference path.

Semantics, compared with the in-process writer:

* construction raises the same ``InputError`` (the child reports it before the first message);
* the first call the child refuses (a full disk's ``OSError`` with its errno, an unknown
  vehicle's ``ValueError``) is raised in the parent at its next batch, not at the call itself;
* a call is sent at the latest when its simulated time reaches the next flush point of the log
  (every ``flush_interval_s``), so the child flushes its chunks about as often as before;
* if the parent dies without closing (a JSBSim abort, SIGKILL), the child reads end-of-file and
  exits at once: the ``.partial`` keeps the chunks flushed so far and has no footer, as with the
  in-process writer, and its lock is released (a rerun may move it aside at once).

Used where ``os.fork`` exists (Linux, macOS) and the environment variable
``COORDLAND_LOG_IN_PROCESS`` is not set; :func:`open_run_log` chooses.
"""

from __future__ import annotations

import contextlib
import math
import os
import pickle
import select
import signal
import struct
import sys
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

try:
    import fcntl
except ImportError:  # not on Windows (which has no os.fork either)
    fcntl = None  # type: ignore[assignment]

from coordland.controllers import compiled
from coordland.errors import InputError
from coordland.log import lock
from coordland.log.writer import RowEncoder, RunLogWriter, RunwayDrawing, close_or_abort

__all__ = ["BackgroundLogWriter", "LogWriter", "open_run_log"]

#: Calls kept in the parent before a batch is sent (also sent at every flush point).
BATCH_CALLS = 1024
#: Pipe buffer asked for, so a batch (about 0.2 MB of calls) fits without waiting.
PIPE_BYTES = 1 << 20
#: Frames the pipe cannot take at once are kept in the parent (the pipe is non-blocking) and
#: sent before the next one, so the loop does not wait for the writer's process; past this
#: many bytes kept, the parent waits until the pipe takes them.
BACKLOG_BYTES = 64 << 20
#: False: blocking writes (the parent waits whenever the pipe is full).
NONBLOCKING = True
_LENGTH = struct.Struct("<Q")
#: Set in a frame's length word: the frame is a CallQueue batch, not a pickle.
_ENCODED = 1 << 63
_IN_PROCESS_ENV = "COORDLAND_LOG_IN_PROCESS"
#: coordland/log/_calls.c's KERNEL_VERSION that this module speaks.
CALLS_KERNEL_VERSION = 1
_calls_module, _calls_problem = compiled.load("coordland.log._calls", CALLS_KERNEL_VERSION)
if _calls_module is not None and tuple(_calls_module.METHODS) != (
    "state", "command", "touchdown", "fix", "pose", "scene", "event", "message",
    "message_encoded", "message_row",
):  # fmt: skip
    _calls_module, _calls_problem = None, "a build with other opcodes"
#: Queue the calls through the compiled CallQueue where it is built (False: the pickled
#: tuples, the reference path; the same file either way).
COMPILED_CALLS = _calls_module is not None
#: The per-message methods, in the CallQueue's opcode order.
METHODS = ("state", "command", "touchdown", "fix", "pose", "scene", "event", "message",
           "message_encoded", "message_row")  # fmt: skip


def open_run_log(path: Path, **kwargs: Any) -> LogWriter:
    """A background writer where ``os.fork`` exists, else the in-process ``RunLogWriter``.

    ``COORDLAND_LOG_IN_PROCESS=1`` forces the in-process writer (same bytes either way)."""
    if hasattr(os, "fork") and not os.environ.get(_IN_PROCESS_ENV):
        return BackgroundLogWriter(path, **kwargs)
    return RunLogWriter(path, **kwargs)


def _widen(fd: int) -> None:
    """Ask for a 1 MiB pipe buffer (Linux; the default 64 KiB makes the parent wait for the
    child on every batch). Best effort: elsewhere, or over the system limit, nothing changes."""
    setpipe = getattr(fcntl, "F_SETPIPE_SZ", None) if fcntl is not None else None
    if setpipe is not None:
        try:
            fcntl.fcntl(fd, setpipe, PIPE_BYTES)
        except OSError:
            pass


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _read_exact(fd: int, n: int) -> bytes | None:
    """``n`` bytes from ``fd``, or None at end-of-file."""
    parts = []
    while n:
        chunk = os.read(fd, min(n, 1 << 20))
        if not chunk:
            return None
        parts.append(chunk)
        n -= len(chunk)
    return b"".join(parts)


def _send(fd: int, obj: object) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    _write_all(fd, _LENGTH.pack(len(data)) + data)


def _encoded_frame(data: bytes) -> bytes:
    return _LENGTH.pack(len(data) | _ENCODED) + data


def _frame(obj: object) -> bytes:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return _LENGTH.pack(len(data)) + data


def _receive(fd: int) -> Any:
    """The next frame: a pickled object, or ("encoded", bytes) for a CallQueue batch."""
    head = _read_exact(fd, _LENGTH.size)
    if head is None:
        return None
    n = _LENGTH.unpack(head)[0]
    body = _read_exact(fd, n & ~_ENCODED)
    if body is None:
        return None
    return ("encoded", body) if n & _ENCODED else pickle.loads(body)


def _dumps(obj: object) -> bytes:
    return pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)


def _due_callback(writer: BackgroundLogWriter) -> Any:
    """``writer._due`` through a weak reference (the queue holds it; no cycle)."""
    ref = weakref.ref(writer)

    def due(t_s: float) -> None:
        w = ref()
        if w is not None:
            w._due(t_s)

    return due


class BackgroundLogWriter:
    """:class:`RunLogWriter` in a forked child process; same arguments, same file.

    Raises
    ------
    InputError
        As ``RunLogWriter`` (the output exists, its folder is missing or not writable, a bad
        argument), or when the child cannot be started.
    """

    def __init__(self, path: Path, **kwargs: Any) -> None:
        self.path = Path(path)
        self.partial_path = self.path.with_name(self.path.name + ".partial")
        self.vehicles = tuple(kwargs.get("vehicles", ()))
        interval = float(kwargs.get("flush_interval_s", 5.0))
        self._interval = interval if math.isfinite(interval) and interval > 0 else 5.0
        self._next_send_s = self._interval
        self._calls: list[tuple[Any, ...]] = []
        self._add = self._calls.append
        self._status = "open"
        #: the compiled queue (coordland/log/_calls.c), or None: the pickled tuples
        self._queue_c: Any = None
        if COMPILED_CALLS:
            q = _calls_module.CallQueue(
                BATCH_CALLS, self._next_send_s, _due_callback(self), RowEncoder, _dumps
            )
            self._queue_c = q
            for name in METHODS:  # the queue's own methods: no Python frame per call
                setattr(self, name, getattr(q, name))
        elif _calls_module is None:
            compiled.warn_fallback(
                "log call queue", _calls_problem, "about 2 us a logged call",
                "the calls are pickled instead (the same file",
            )  # fmt: skip
        cmd_r, cmd_w = os.pipe()
        rep_r, rep_w = os.pipe()
        _widen(cmd_w)
        sys.stdout.flush()
        sys.stderr.flush()
        try:
            pid = os.fork()
        except OSError as exc:
            for fd in (cmd_r, cmd_w, rep_r, rep_w):
                os.close(fd)
            raise InputError(f"run log {self.path}: cannot start its writer: {exc}") from None
        if pid == 0:  # the child: never returns
            os.close(cmd_w)
            os.close(rep_r)
            _child_main(cmd_r, rep_w, self.path, kwargs)
        os.close(cmd_r)
        os.close(rep_w)
        self._pid = pid
        self._cmd = cmd_w
        self._rep = rep_r
        #: frames (or their rest) the pipe has not taken yet, oldest first
        self._backlog: list[memoryview] = []
        self._backlog_bytes = 0
        if NONBLOCKING:
            os.set_blocking(cmd_w, False)
        reply = _receive(self._rep)
        if reply != ("ready",):
            self._reap()
            self._status = "failed"
            _raise(reply, f"run log {self.path}: its writer process died while starting")

    # --- the per-message API (queued) ----------------------------------------------------------
    def _queue(self, t_s: float, call: tuple[Any, ...]) -> None:
        self._add(call)
        if t_s >= self._next_send_s or len(self._calls) >= BATCH_CALLS:
            self._due(t_s)

    def _due(self, t_s: float) -> None:
        """A call was queued at ``t_s`` at or past the next flush point, or the batch is full."""
        if t_s >= self._next_send_s and math.isfinite(t_s):
            self._next_send_s = (math.floor(t_s / self._interval) + 1.0) * self._interval
            if self._queue_c is not None:
                self._queue_c.next_send_s = self._next_send_s
        self._send_batch()

    def _send_batch(self) -> None:
        if self._status != "open":
            raise ValueError(f"run log {self.partial_path} is {self._status}")
        q = self._queue_c
        if q is not None and q.calls:
            try:
                self._put(_encoded_frame(q.take()))
            except BrokenPipeError:
                self._status = "failed"
                self._reap()
                raise InputError(f"run log {self.path}: its writer process died") from None
        if self._calls:
            batch = self._calls
            self._calls = []
            self._add = self._calls.append
            try:
                self._put(_frame(("calls", batch)))
            except BrokenPipeError:
                self._status = "failed"
                self._reap()
                raise InputError(f"run log {self.path}: its writer process died") from None
        if select.select([self._rep], [], [], 0.0)[0]:  # the child refused a call: raise it here
            reply = _receive(self._rep)
            if reply is None:
                self._status = "failed"
                self._reap()
            _raise(reply, f"run log {self.path}: its writer process died")

    def _put(self, frame: bytes) -> None:
        """Send ``frame`` after the frames kept before it, as far as the pipe takes them now
        (all of it, waiting, once the backlog is over ``BACKLOG_BYTES``)."""
        self._backlog.append(memoryview(frame))
        self._backlog_bytes += len(frame)
        self._drain(wait=self._backlog_bytes > BACKLOG_BYTES)

    def _drain(self, wait: bool) -> None:
        backlog = self._backlog
        while backlog:
            view = backlog[0]
            try:
                n = os.write(self._cmd, view)
            except BlockingIOError:
                if not wait:
                    return
                select.select([], [self._cmd], [])
                continue
            self._backlog_bytes -= n
            if n == len(view):
                backlog.pop(0)
            else:
                backlog[0] = view[n:]

    def state(self, vehicle: str, t_s: float, values: Sequence[float | bool]) -> None:
        self._add(("state", vehicle, t_s, values))  # _queue, inlined: called every controller step
        if t_s >= self._next_send_s or len(self._calls) >= BATCH_CALLS:
            self._due(t_s)

    def command(self, vehicle: str, t_s: float, values: Sequence[Any]) -> None:
        self._add(
            ("command", vehicle, t_s, values)
        )  # _queue, inlined: called every controller step
        if t_s >= self._next_send_s or len(self._calls) >= BATCH_CALLS:
            self._due(t_s)

    def touchdown(self, vehicle: str, t_s: float, values: Sequence[Any]) -> None:
        self._queue(t_s, ("touchdown", vehicle, t_s, values))

    def fix(self, vehicle: str, t_s: float, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        self._queue(t_s, ("fix", vehicle, t_s, lat_deg, lon_deg, alt_m))

    def pose(
        self, t_s: float, poses: Sequence[tuple[str, float, float, float, float, float, float]]
    ) -> None:
        self._queue(t_s, ("pose", t_s, poses))

    def scene(self, t_s: float, runways: Sequence[RunwayDrawing]) -> None:
        self._queue(t_s, ("scene", t_s, runways))

    def event(self, t_s: float, level: str, text: str, vehicle: str | None = None) -> None:
        self._queue(t_s, ("event", t_s, level, text, vehicle))

    def message(
        self,
        topic: str,
        t_s: float,
        payload: Mapping[str, object],
        schema_name: str,
        schema: Mapping[str, Any],
    ) -> None:
        self._queue(t_s, ("message", topic, t_s, payload, schema_name, schema))

    def message_encoded(
        self, topic: str, t_s: float, data: bytes, schema_name: str, schema: Mapping[str, Any]
    ) -> None:
        self._queue(t_s, ("message_encoded", topic, t_s, data, schema_name, schema))

    def message_row(
        self,
        topic: str,
        t_s: float,
        encoder: RowEncoder,
        values: Sequence[Any],
        schema_name: str,
        schema: Mapping[str, Any],
    ) -> None:
        self._queue(t_s, ("message_row", topic, t_s, encoder, values, schema_name, schema))

    # --- the end ---------------------------------------------------------------------------------
    def _end(self, command: tuple[Any, ...]) -> Path:
        if self._status in ("complete", "aborted"):
            return self.path if self._status == "complete" else self.partial_path
        if self._status != "open":
            raise InputError(f"run log {self.path}: its writer process died")
        pending: Exception | None = None
        try:
            self._send_batch()  # may raise what the child refused in the last batch
        except (OSError, ValueError, InputError) as exc:
            pending = exc
            command = ("abort", f"{type(exc).__name__}: {exc}")  # the run did not end cleanly
        if self._status != "open":  # the child died
            raise (
                pending
                if pending is not None
                else InputError(f"run log {self.path}: its writer process died")
            )
        try:
            self._put(_frame(command))
            self._drain(wait=True)
        except BrokenPipeError:
            pass
        reply = _receive(self._rep)
        self._reap()
        if pending is not None:
            self._status = "aborted" if reply is not None and reply[0] == "done" else "failed"
            raise self._kept(pending)
        if reply is not None and reply[0] == "done":
            self._status = reply[1]
            return Path(reply[2])
        self._status = "failed"
        try:
            _raise(reply, f"run log {self.path}: its writer process died before finishing")
        except (OSError, ValueError, InputError) as exc:
            raise self._kept(exc) from None
        raise AssertionError("unreachable")

    def _kept(self, exc: Exception) -> Exception:
        """``exc`` with the note saying where the run so far is kept, as ``__exit__`` adds it
        when the error is met inside the block: a refused call whose reply arrives only at the
        close (a race on a fast or loaded machine) ended the run without that note."""
        if self.partial_path.exists() and not any(
            n.startswith(lock.KEPT_NOTE) for n in getattr(exc, "__notes__", [])
        ):
            exc.add_note(f"{lock.KEPT_NOTE}{self.partial_path}")
        return exc

    def close(self) -> Path:
        """Finish the file, fsync it and rename ``NAME.mcap.partial`` to ``NAME.mcap``."""
        return self._end(("close",))

    def abort(self, reason: str) -> Path:
        """Log ``reason`` as an ERROR event, finish the file, and leave it as ``.partial``."""
        return self._end(("abort", reason))

    def _reap(self) -> None:
        for fd in (self._cmd, self._rep):
            try:
                os.close(fd)
            except OSError:
                pass
        try:
            os.waitpid(self._pid, 0)
        except ChildProcessError:
            pass

    def __enter__(self) -> BackgroundLogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        close_or_abort(self, exc_type, exc)

    def __del__(self) -> None:  # an unclosed writer: let the child finish as aborted
        if getattr(self, "_status", "") == "open":
            self._status = "failed"
            self._reap()


def _error(exc: BaseException) -> tuple[str, str, Any]:
    """A reply carrying ``exc`` across the pipe (an OSError keeps errno, text and file name)."""
    if isinstance(exc, OSError):
        return ("error", "OSError", (exc.errno, exc.strerror, exc.filename))
    kind = "InputError" if isinstance(exc, InputError) else "ValueError"
    return ("error", kind, str(exc))


def _raise(reply: Any, fallback: str) -> None:
    """Raise what the child reported (InputError, ValueError, OSError), or ``fallback``."""
    if reply is not None and reply[0] == "error":
        kind, data = reply[1], reply[2]
        if kind == "OSError":
            errno_, strerror, filename = data
            raise OSError(errno_, strerror, filename) if filename else OSError(errno_, strerror)
        raise (InputError if kind == "InputError" else ValueError)(data)
    raise InputError(fallback)


def _child_main(cmd: int, rep: int, path: Path, kwargs: dict[str, Any]) -> None:
    """The writer process: build the writer, replay batches of calls, finish; never returns.

    The first call the writer refuses (a full disk's OSError, a programming error's
    ValueError) is reported at once and the calls after it are dropped, as the in-process
    writer's exception would have ended the run there; ``abort`` still tries to finish the file.
    """
    status = 0
    try:
        # the child lives as long as the parent's end of the pipe: a Ctrl-C or SIGTERM of the
        # process group reaches the parent, which aborts or closes the log through the pipe
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        try:
            log = RunLogWriter(path, **kwargs)
        except Exception as exc:  # noqa: BLE001 - InputError, OSError: the parent raises it
            _send(rep, _error(exc))
            os._exit(0)
        _send(rep, ("ready",))
        error: BaseException | None = None
        methods = {name: getattr(log, name) for name in METHODS}
        replayer = (
            None
            if _calls_module is None
            else _calls_module.Replayer(tuple(methods[n] for n in METHODS), pickle.loads)
        )
        while True:
            item = _receive(cmd)
            if item is None:  # the parent died without closing: leave the file as the
                break  # in-process writer would (flushed chunks, no footer), lock released
            if item[0] in ("calls", "encoded"):
                if error is None:
                    try:
                        if item[0] == "encoded":
                            assert replayer is not None  # the parent has the same build
                            replayer.replay(item[1])
                        else:
                            for call in item[1]:
                                methods[call[0]](*call[1:])
                    except Exception as exc:  # noqa: BLE001 - raised in the parent
                        error = exc
                        _send(rep, _error(exc))
                continue
            if item[0] == "close" and error is not None:
                # the parent closes without having seen the error (it came with the last
                # batch): the run did not end cleanly, so the log is aborted, as it would be
                with contextlib.suppress(Exception):
                    log.abort(f"{type(error).__name__}: {error}")
                _send(rep, _error(error))
                break
            try:
                done = log.close() if item[0] == "close" else log.abort(item[1])
            except Exception as exc:  # noqa: BLE001 - InputError, OSError: raised in the parent
                _send(rep, _error(exc))
                break
            _send(rep, ("done", "complete" if item[0] == "close" else "aborted", str(done)))
            break
    except BaseException:  # noqa: BLE001 - never fall back into the parent's code
        status = 1
    finally:
        os._exit(status)


#: Either writer: the same methods, the same file.
LogWriter = RunLogWriter | BackgroundLogWriter
