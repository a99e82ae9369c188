"""coordland.progress: the live bar on a terminal, plain lines elsewhere, silence when disabled.

The story: `coordland run` once stopped its bar at about 68 % showing "landed 0/3" while the
summary below said 3/3, and `run --controller rmnc-mimetic` printed nothing for 77 s when
stderr was a pipe. The bar must end at 100 % with the final status, and a pipe must get a line
every ~10 s.
"""

from __future__ import annotations

import io
import os
import pty
import re
import select
import subprocess
import sys
import textwrap

import pytest

from coordland.progress import Progress

pytestmark = pytest.mark.unit


class FakeClock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_plain_mode_writes_a_line_every_interval_and_one_at_the_end() -> None:
    out = io.StringIO()
    clock = FakeClock()
    with Progress(10, "mc smc", "run", terminal=False, stream=out, clock=clock) as bar:
        for i in range(4):
            clock.t += 4.0  # 4 s per unit: a line after 12 s, none at 4 and 8 s
            bar.update(advance=1, status=f"done {i + 1} · failed 0")
    lines = out.getvalue().splitlines()
    assert len(lines) == 2, lines
    assert lines[0].startswith("mc smc   30 % (3/10 run)")
    assert "ETA 0:28" in lines[0]  # 12 s for 3 units, 7 units to go
    # the end line: 100 % (the block ended normally) with the last status
    assert lines[1].startswith("mc smc  100 % (10/10 run)")
    assert lines[1].endswith("done 4 · failed 0")


def test_plain_mode_ends_at_the_reached_count_when_an_exception_leaves() -> None:
    out = io.StringIO()
    with pytest.raises(RuntimeError):
        with Progress(8, "tune", "evaluation", terminal=False, stream=out) as bar:
            bar.update(advance=3, status="gen 1")
            raise RuntimeError("boom")
    last = out.getvalue().splitlines()[-1]
    assert "(3/8 evaluation)" in last and " 38 %" in last and last.endswith("gen 1")


def test_set_total_and_completed() -> None:
    out = io.StringIO()
    clock = FakeClock()
    with Progress(5, "x", terminal=False, stream=out, clock=clock, interval_s=1.0) as bar:
        bar.set_total(20)
        clock.t = 2.0
        bar.update(completed=5)
    first = out.getvalue().splitlines()[0]
    assert first.startswith("x   25 % (5/20)")


def test_disabled_is_silent() -> None:
    out = io.StringIO()
    with Progress(3, "run", terminal=True, stream=out, enabled=False) as bar:
        bar.update(advance=1, status="landed 1/3")
    with Progress(3, "run", terminal=False, stream=out, enabled=False) as bar:
        bar.update(advance=1, status="landed 1/3")
    assert out.getvalue() == ""


def test_terminal_mode_forced_shows_bar_and_ends_at_100() -> None:
    out = io.StringIO()
    with Progress(200, "run smc", "s", terminal=True, stream=out) as bar:
        bar.update(advance=50, status="landed 0/3")
        bar.update(advance=10, status="landed 3/3 · landed")
    text = out.getvalue()
    assert "\x1b[" in text  # a live, ANSI-drawn bar
    final = _last_frame(text)
    assert "run smc" in final and "100%" in final and "landed 3/3 · landed" in final
    assert "200/200" in final


def _last_frame(text: str) -> str:
    plain = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", text)
    frames = [f for f in re.split(r"[\r\n]", plain) if f.strip()]
    return frames[-1]


def test_terminal_mode_under_a_real_pty() -> None:
    """A child whose stderr is a pseudo-terminal: isatty() is true, so the live bar is drawn
    (no forcing), and its last frame reads 100 % with the final status."""
    code = textwrap.dedent(
        """
        import time
        from coordland.progress import Progress
        with Progress(total=4, description="mc smc", unit="run") as bar:
            for i in range(4):
                time.sleep(0.05)
                bar.update(advance=1, status=f"done {i + 1} · failed 0")
        """
    )
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="120", TERM="xterm-256color")
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
        stderr=slave, env=env, close_fds=True,
    )  # fmt: skip
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 30)
        if not ready:
            break
        try:
            data = os.read(master, 4096)
        except OSError:  # EIO: the child closed the pty
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=30) == 0
    text = b"".join(chunks).decode("utf-8", "replace")
    assert "\x1b[" in text
    final = _last_frame(text)
    assert "mc smc" in final and "100%" in final and "4/4" in final, final
    assert "done 4 · failed 0" in final, final


def test_plain_mode_is_silent_when_bad_input_stops_the_command_at_once() -> None:
    """`tune --bounds OTHER.json` printed "tune fuzzy 0 % (0/1000 gen)" above its one-line
    error: a command stopped before any work says only what stopped it."""
    out = io.StringIO()
    with pytest.raises(ValueError):
        with Progress(1000, "tune fuzzy", "gen", terminal=False, stream=out):
            raise ValueError("bounds file is for controller 'smc'")
    assert out.getvalue() == ""
