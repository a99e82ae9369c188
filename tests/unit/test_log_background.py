"""The run log written by a forked child (coordland/log/background.py): the same bytes as the
in-process writer, the same refusals, and a log that survives the death of the run's process."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from test_log_writer import command_values, state_values

from coordland.errors import InputError
from coordland.log import background, lock
from coordland.log.background import BackgroundLogWriter, open_run_log
from coordland.log.reader import read_run
from coordland.log.writer import RowEncoder, RunLogWriter, RunwayDrawing

pytestmark = pytest.mark.unit

VEHICLES = ("a1", "a2")


@pytest.fixture(autouse=True, params=["compiled", "pickled"])
def call_path(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Every test here for both ways of sending the calls (coordland/log/_calls.c's CallQueue
    and the pickled tuples, its reference)."""
    if request.param == "compiled" and not background.COMPILED_CALLS:
        pytest.skip("coordland/log/_calls.c is not built")
    monkeypatch.setattr(background, "COMPILED_CALLS", request.param == "compiled")
    return str(request.param)


def fill(log: RunLogWriter | BackgroundLogWriter, steps: int = 400) -> None:
    """Every kind of call, over 10 s of simulated time (two flush points, several batches)."""
    row = RowEncoder({"t_s": float, "dropped": bool, "name": str})
    log.scene(0.0, [RunwayDrawing("27", 0.0, 0.0, 270.0, 2000.0, 45.0)])
    log.event(0.0, "INFO", "start", "a1")
    for k in range(steps):
        t_s = k * 0.025
        for v in VEHICLES:
            log.state(v, t_s, state_values(t_s, k))
            log.command(v, t_s, command_values(t_s, k, "tvc_rate" if k == 7 else ""))
            log.message(f"/{v}/controller", t_s, {"t_s": t_s, "u_deg": 0.1 * k, "on": k % 2 == 0},
                        "coordland.ControllerTelemetry",
                        {"type": "object", "properties": {"t_s": {"type": "number"}}})  # fmt: skip
        if k % 4 == 0:
            log.message_encoded("/a1/coordination", t_s, b'{"t_s":%r}' % t_s, "coordland.Coordination",
                                {"type": "object", "properties": {}})  # fmt: skip
            log.message_row("/a2/coordination", t_s, row, (t_s, k % 3 == 0, "x"), "coordland.Coordination",
                            {"type": "object", "properties": {}})  # fmt: skip
        if k % 8 == 0:
            log.fix("a1", t_s, 48.0 + k * 1e-7, 11.0, 520.25)
            log.pose(t_s, [(v, 1.0 * k, 2.0, 3.0, 0.1, 0.2, 0.3) for v in VEHICLES])
    log.touchdown("a2", 9.5, (9.5, 4.25, 310.0, -1.5, 131.0, 5.5, 1.4))
    log.event(9.975, "WARNING", "end", None)


def kwargs() -> dict:
    return {"vehicles": VEHICLES, "metadata": {"scenario": "s"}, "attachments": {"s.toml": b"x"}}


def test_same_bytes_as_the_in_process_writer(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(background, "BATCH_CALLS", 97)  # many batches, cut at odd places
    with RunLogWriter(tmp_path / "here.mcap", **kwargs()) as log:
        fill(log)
    with BackgroundLogWriter(tmp_path / "there.mcap", **kwargs()) as log:
        fill(log)
    assert (tmp_path / "here.mcap").read_bytes() == (tmp_path / "there.mcap").read_bytes()
    assert not list(tmp_path.glob("*.partial"))


def test_open_run_log_chooses_and_can_be_forced_in_process(tmp_path: Path, monkeypatch) -> None:
    log = open_run_log(tmp_path / "a.mcap", **kwargs())
    assert isinstance(log, BackgroundLogWriter) == hasattr(os, "fork")
    log.close()
    monkeypatch.setenv("COORDLAND_LOG_IN_PROCESS", "1")
    log = open_run_log(tmp_path / "b.mcap", **kwargs())
    assert isinstance(log, RunLogWriter)
    log.close()


def test_refuses_an_existing_output_at_construction(tmp_path: Path) -> None:
    (tmp_path / "run.mcap").write_bytes(b"precious")
    with pytest.raises(InputError, match="exists; refusing to overwrite"):
        BackgroundLogWriter(tmp_path / "run.mcap", **kwargs())
    assert (tmp_path / "run.mcap").read_bytes() == b"precious"


def test_a_stale_partial_is_moved_aside_as_in_process(tmp_path: Path) -> None:
    (tmp_path / "run.mcap.partial").write_bytes(b"left by a dead run")
    BackgroundLogWriter(tmp_path / "run.mcap", **kwargs()).close()
    assert (tmp_path / "run.mcap.partial.1").read_bytes() == b"left by a dead run"
    assert read_run(tmp_path / "run.mcap").complete


def test_exception_in_block_aborts_and_keeps_partial(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="boom"):
        with BackgroundLogWriter(tmp_path / "run.mcap", **kwargs()) as log:
            log.state("a1", 0.5, state_values(0.5, 0))
            raise RuntimeError("boom")
    run = read_run(tmp_path / "run.mcap.partial", allow_partial=True)
    assert not run.complete and not (tmp_path / "run.mcap").exists()
    assert run.events["text"].tolist() == ["run aborted: RuntimeError: boom"]


def test_a_bad_call_surfaces_at_close_and_keeps_partial(tmp_path: Path) -> None:
    log = BackgroundLogWriter(tmp_path / "run.mcap", **kwargs())
    log.state("a1", 0.0, state_values(0.0, 0))
    log.state("zz", 0.025, state_values(0.025, 1))  # unknown vehicle: refused in the child
    with pytest.raises(ValueError, match="vehicle 'zz' is not one of a1, a2"):
        log.close()
    assert (tmp_path / "run.mcap.partial").exists() and not (tmp_path / "run.mcap").exists()


def test_a_killed_run_leaves_what_in_process_writing_leaves(tmp_path: Path) -> None:
    """A JSBSim abort kills the run's process without any clean-up: the writer child reads
    end-of-file and exits at once, leaving the flushed chunks in a .partial without footer and
    its lock free, as the in-process writer did (issue 12's rerun moves it aside at once)."""
    pid = os.fork()
    if pid == 0:  # the "run": log 6 s, then die by SIGKILL with the writer still open
        try:
            log = BackgroundLogWriter(tmp_path / "run.mcap", **kwargs())
            for k in range(240):
                log.state("a1", k * 0.025, state_values(k * 0.025, k))
        finally:
            os.kill(os.getpid(), signal.SIGKILL)
    _, status = os.waitpid(pid, 0)
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
    partial = tmp_path / "run.mcap.partial"
    for _ in range(200):  # the orphaned writer exits on its own, at once
        if not lock.is_owned(partial):
            break
        time.sleep(0.05)
    assert not lock.is_owned(partial)
    with pytest.raises(InputError, match="incomplete"):
        read_run(partial)
    run = read_run(partial, allow_partial=True)
    assert not run.complete
    assert len(run.state["a1"]) == 200  # everything before the last flush point (5 s)


def test_a_write_error_in_the_child_is_raised_in_the_run(tmp_path: Path, monkeypatch) -> None:
    """A full disk (issue 12's story): the in-process writer raised the OSError at the call
    that hit it, and the CLI turned it into one line naming the kept .partial. The child must
    report the same OSError (errno kept) to the run, and still finish the log as aborted."""
    from mcap.writer import Writer

    real_flush = Writer.flush
    calls = {"n": 0}

    def flaky_flush(self: Writer) -> None:  # the second flush point finds the disk full
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(28, "No space left on device")
        real_flush(self)

    monkeypatch.setattr(Writer, "flush", flaky_flush)  # the forked child inherits the patch
    with pytest.raises(OSError) as info:
        with BackgroundLogWriter(tmp_path / "run.mcap", **kwargs()) as log:
            for k in range(2000):  # 50 s; the error surfaces at a later batch
                log.state("a1", k * 0.025, state_values(k * 0.025, k))
    assert info.value.errno == 28 and "No space left" in str(info.value)
    assert any(n.startswith("the run so far is kept in ") for n in info.value.__notes__)
    run = read_run(tmp_path / "run.mcap.partial", allow_partial=True)
    assert not run.complete and not (tmp_path / "run.mcap").exists()
    assert 0 < len(run.state["a1"]) < 2000


def test_a_write_error_met_only_at_the_close_still_says_where_the_run_is_kept(
    tmp_path: Path, monkeypatch
) -> None:
    """The race behind a flaky test: when the refused call is in the last batch, the child's
    reply arrives only at the close, after the block ended normally, so ``__exit__`` never saw
    the error and the OSError left without "the run so far is kept in ..." (seen on a clean
    clone under load). The run ends right after the failing flush point here, whichever way the
    race goes."""
    from mcap.writer import Writer

    real_flush = Writer.flush
    calls = {"n": 0}

    def flaky_flush(self: Writer) -> None:
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(28, "No space left on device")
        real_flush(self)

    monkeypatch.setattr(Writer, "flush", flaky_flush)
    with pytest.raises(OSError) as info:
        with BackgroundLogWriter(tmp_path / "run.mcap", **kwargs()) as log:
            for k in range(402):  # up to just past the second flush point (10 s)
                log.state("a1", k * 0.025, state_values(k * 0.025, k))
    assert info.value.errno == 28
    assert any(n.startswith("the run so far is kept in ") for n in info.value.__notes__)
    assert not read_run(tmp_path / "run.mcap.partial", allow_partial=True).complete
