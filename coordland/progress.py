"""The one progress display every ``coordland`` command uses.

On a terminal (stderr is a TTY) it is a live ``rich`` bar: description, bar, percentage,
count, ETA and a status text. When stderr is not a terminal (a pipe, a CI log, ``nohup``) it
writes one plain line every ``interval_s`` seconds (10 by default) and one at the end, so a
long command is never silent. ``enabled=False`` writes nothing at all.

On leaving the ``with`` block normally the display ends at 100 % with the final status; when
an exception leaves it, it ends at the count reached, so the last line tells the truth.

Example::

    with Progress(total=3, description="mc smc", unit="run") as bar:
        for ...:
            bar.update(advance=1, status="done 1 · failed 0")
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import TextIO

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    TaskProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.progress import Progress as _RichProgress

#: Seconds between two plain lines when stderr is not a terminal.
PLAIN_INTERVAL_S = 10.0


def _number(value: float) -> str:
    return f"{value:g}" if value != int(value) else f"{int(value)}"


def _duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress of ``total`` units of work, shown on stderr (see the module docstring).

    ``terminal`` forces the mode (``True``: the live bar, ``False``: plain lines); ``None``
    (the default) asks ``stream.isatty()``. ``stream`` defaults to ``sys.stderr`` and ``clock``
    to ``time.monotonic`` (tests pass their own).
    """

    def __init__(
        self,
        total: float,
        description: str = "",
        unit: str = "",
        enabled: bool = True,
        *,
        terminal: bool | None = None,
        stream: TextIO | None = None,
        interval_s: float = PLAIN_INTERVAL_S,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.total = float(total)
        self.description = description
        self.unit = unit
        self.enabled = enabled
        self.completed = 0.0
        self.status = ""
        self._stream = stream
        self._terminal = terminal
        self._interval_s = interval_s
        self._clock = clock
        self._start = 0.0
        self._last_line = 0.0
        self._rich: _RichProgress | None = None
        self._task: object = None
        self._open = False
        self._lines = 0  # plain lines written

    # -- context manager -------------------------------------------------------------------
    def __enter__(self) -> Progress:
        self._open = True
        self._start = self._last_line = self._clock()
        if not self.enabled:
            return self
        stream = self._stream if self._stream is not None else sys.stderr
        terminal = self._terminal
        if terminal is None:
            terminal = bool(getattr(stream, "isatty", lambda: False)())
        if terminal:
            console = Console(file=stream, force_terminal=True, stderr=stream is sys.stderr)
            self._rich = _RichProgress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TaskProgressColumn(),
                MofNCompleteColumn() if self.unit else TextColumn(""),
                TextColumn(self.unit),
                TimeElapsedColumn(),
                TextColumn("ETA"),
                TimeRemainingColumn(),
                TextColumn("{task.fields[status]}"),
                console=console,
                transient=False,
                # what others print stays where they print it: rich's default proxy would move
                # stdout onto the bar's console (stderr), e.g. JSBSim's event notices, which
                # the runner sends to /dev/null, and --json output that must stay on stdout
                redirect_stdout=False,
                redirect_stderr=False,
                refresh_per_second=4,
            )
            self._rich.start()
            self._task = self._rich.add_task(self.description, total=self.total, status="")
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.completed = self.total
        self.close()

    # -- updates -------------------------------------------------------------------------
    def update(
        self, advance: float = 0.0, status: str | None = None, completed: float | None = None
    ) -> None:
        """Advance by ``advance`` units (or set the count to ``completed``); show ``status``."""
        if completed is not None:
            self.completed = float(completed)
        else:
            self.completed += advance
        if status is not None:
            self.status = status
        if not self.enabled or not self._open:
            return
        if self._rich is not None:
            self._rich.update(
                self._task,  # type: ignore[arg-type]
                completed=self.completed,
                status=self.status,
            )
            return
        now = self._clock()
        if now - self._last_line >= self._interval_s:
            self._last_line = now
            self._plain_line(now)

    def set_total(self, total: float) -> None:
        """Change the amount of work (e.g. when a resumed batch knows how much is left)."""
        self.total = float(total)
        if self._rich is not None:
            self._rich.update(self._task, total=self.total)  # type: ignore[arg-type]

    def close(self) -> None:
        """End the display: the bar shows the final count and status; a plain last line."""
        if not self._open:
            return
        self._open = False
        if not self.enabled:
            return
        if self._rich is not None:
            self._rich.update(
                self._task,  # type: ignore[arg-type]
                completed=self.completed,
                status=self.status,
            )
            self._rich.refresh()
            self._rich.stop()
            self._rich = None
            return
        if self.completed == 0 and not self.status and not self._lines:
            return  # nothing happened (bad input stopped the command): no line, only its error
        self._plain_line(self._clock())

    # -- plain mode ----------------------------------------------------------------------
    def _plain_line(self, now: float) -> None:
        stream = self._stream if self._stream is not None else sys.stderr
        pct = 100.0 * self.completed / self.total if self.total > 0 else 100.0
        elapsed = now - self._start
        parts = [self.description] if self.description else []
        count = f"{_number(self.completed)}/{_number(self.total)}"
        parts.append(f"{pct:3.0f} % ({count}{' ' + self.unit if self.unit else ''})")
        parts.append(f"elapsed {_duration(elapsed)}")
        if 0 < self.completed < self.total and elapsed > 0:
            eta = elapsed * (self.total - self.completed) / self.completed
            parts.append(f"ETA {_duration(eta)}")
        if self.status:
            parts.append(self.status)
        stream.write("  ".join(parts) + "\n")
        stream.flush()
        self._lines += 1
