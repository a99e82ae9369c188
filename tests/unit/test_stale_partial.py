"""A ``.partial`` left by a process that died does not block the rerun; a live one does.

The story (issue 12, class 4): a ``NAME.mcap.partial`` left by a killed run made every rerun
answer "exists; refusing to overwrite it", and nothing told a dead writer from a live one. The
writer now holds an exclusive lock on its ``.partial`` while it writes (the kernel drops it when
the process dies, SIGKILL included); a new writer that finds the file unlocked moves it aside to
``NAME.mcap.partial.N`` (never deleting it) and says so, and refuses while a live process holds it.
"""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from coordland.errors import InputError
from coordland.log.lock import is_owned, move_aside_stale
from coordland.log.reader import read_run
from coordland.log.writer import RunLogWriter

pytestmark = pytest.mark.unit


def killed_writer(path: Path, sig: int = signal.SIGKILL) -> Path:
    """Start a writer in a child process, let it write a little, and kill it with ``sig``."""
    code = textwrap.dedent(f"""
        import os, signal
        from pathlib import Path
        from coordland.log.writer import RunLogWriter
        log = RunLogWriter(Path({str(path)!r}), vehicles=["a1"], metadata={{}}, flush_interval_s=0.1)
        for k in range(20):
            log.event(k * 0.05, "INFO", f"step {{k}}")
        os.kill(os.getpid(), {int(sig)})
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60)
    assert done.returncode == -sig, done.stderr
    partial = path.with_name(path.name + ".partial")
    assert partial.is_file()
    return partial


def test_partial_of_a_killed_writer_is_moved_aside(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "run.mcap"
    partial = killed_writer(path)
    before = partial.read_bytes()
    assert not is_owned(partial)
    with RunLogWriter(path, vehicles=["a1"], metadata={}) as log:
        log.event(0.0, "INFO", "rerun")
    assert read_run(path).complete
    aside = tmp_path / "run.mcap.partial.1"
    assert aside.read_bytes() == before  # kept, byte for byte
    err = capsys.readouterr().err
    assert "run.mcap.partial" in err and "moved it to run.mcap.partial.1" in err
    assert len(err.splitlines()) == 1


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGSEGV, signal.SIGABRT])
def test_each_further_leftover_gets_the_next_number(tmp_path: Path, sig: int) -> None:
    path = tmp_path / "run.mcap"
    for n in (1, 2, 3):
        killed_writer(path, sig)
        moved = move_aside_stale(path.with_name("run.mcap.partial"), quiet=True)
        assert moved == tmp_path / f"run.mcap.partial.{n}"
    assert not (tmp_path / "run.mcap.partial").exists()
    assert move_aside_stale(tmp_path / "run.mcap.partial") is None  # nothing there: nothing done


def test_a_live_writer_is_not_disturbed(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    live = RunLogWriter(path, vehicles=["a1"], metadata={})
    partial = path.with_name("run.mcap.partial")
    assert is_owned(partial)
    with pytest.raises(InputError, match="being written by a running process"):
        RunLogWriter(path, vehicles=["a1"], metadata={})
    with pytest.raises(InputError, match="being written by a running process"):
        move_aside_stale(partial)
    live.event(0.0, "INFO", "still here")
    assert live.close() == path
    assert read_run(path).events["text"].tolist() == ["still here"]


def test_a_lock_held_by_another_process_counts_as_live(tmp_path: Path) -> None:
    partial = tmp_path / "run.mcap.partial"
    partial.write_bytes(b"\x89MCAP0\r\n")
    holder = subprocess.Popen(
        [sys.executable, "-c", "import fcntl, sys, time; f = open(sys.argv[1], 'rb'); "
         "fcntl.flock(f, fcntl.LOCK_EX); print('locked', flush=True); time.sleep(60)", str(partial)],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "locked"
        assert is_owned(partial)
        with pytest.raises(InputError, match="running process"):
            move_aside_stale(partial)
    finally:
        holder.kill()
        holder.wait()
    assert not is_owned(partial)  # the holder died: its lock went with it
    assert move_aside_stale(partial, quiet=True) == tmp_path / "run.mcap.partial.1"


def test_an_aborted_run_left_behind_is_moved_aside_too(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    RunLogWriter(path, vehicles=["a1"], metadata={}).abort("operator stop")
    with RunLogWriter(path, vehicles=["a1"], metadata={}):
        pass
    kept = read_run(tmp_path / "run.mcap.partial.1", allow_partial=True)
    assert not kept.complete


def test_what_is_not_a_plain_file_is_left_alone(tmp_path: Path) -> None:
    (tmp_path / "run.mcap.partial").mkdir()
    with pytest.raises(InputError, match="not a file"):
        RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={})
    (tmp_path / "x.mcap.partial").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(InputError, match="not a file"):
        move_aside_stale(tmp_path / "x.mcap.partial")


def test_lock_is_per_open_file_not_per_process(tmp_path: Path) -> None:
    """flock locks belong to the open file: our own second open sees the writer's lock (the
    check does not depend on which process asks)."""
    log = RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={})
    fd = os.open(tmp_path / "run.mcap.partial", os.O_RDONLY)
    try:
        with pytest.raises(BlockingIOError):
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        os.close(fd)
        log.close()
