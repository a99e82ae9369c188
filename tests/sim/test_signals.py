"""SIGTERM behaves like Ctrl-C; a run killed outright does not block its rerun; --name is checked.

The story (issue 12, class 4): SIGTERM killed ``coordland run`` without a footer and without a
word; the ``.partial`` it left made every rerun refuse; ``--name ""`` quietly fell back to the
default name. Now SIGTERM (like SIGINT) closes the log with a footer (still ``.partial``, status
aborted), prints one line naming the kept file and exits 143 (130 for SIGINT); a rerun moves a
``.partial`` whose writer is dead aside to ``NAME.mcap.partial.N`` and says so; bad stems are
refused with one line and exit status 2.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from coordland.cli import main
from coordland.errors import InputError
from coordland.log.reader import read_run

pytestmark = pytest.mark.sim


def _default_sigint() -> None:
    # A test suite started in the background (`make test &`, nohup) inherits SIGINT ignored, and
    # Python keeps an ignored SIGINT ignored: the child then flew its 300 s to the end and exited
    # 0 (seen on a clean clone). A user's Ctrl-C reaches a foreground process: give the child that.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_run(out: Path, name: str) -> tuple[subprocess.Popen[str], Path]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "coordland.cli", "run", "--out", str(out), "--name", name,
         "--duration", "300", "--no-progress"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint,
    )  # fmt: skip
    partial = out / f"{name}.mcap.partial"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # flying: the first chunk (5 s simulated) is on disk
        if partial.exists() and partial.stat().st_size > 100_000:
            return proc, partial
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    proc.kill()
    raise AssertionError("the run did not start writing")


@pytest.mark.parametrize(("sig", "code", "words"), [
    (signal.SIGTERM, 143, "terminated (SIGTERM)"), (signal.SIGINT, 130, "interrupted"),
])  # fmt: skip
def test_signal_closes_the_log_with_a_footer(
    tmp_path: Path, sig: int, code: int, words: str
) -> None:
    proc, partial = start_run(tmp_path, "flight")
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0] and "Traceback" not in err, err
    assert str(partial) in lines[0]
    assert not (tmp_path / "flight.mcap").exists()
    with pytest.raises(InputError, match="aborted"):  # a footer, and the abort recorded
        read_run(partial)
    run = read_run(partial, allow_partial=True)
    assert len(run.state["a1"]) > 100
    assert "run aborted" in run.events["text"].iloc[-1]


def test_rerun_after_sigkill_moves_the_leftover_aside(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    proc, partial = start_run(tmp_path, "flight")
    proc.kill()
    proc.communicate(timeout=60)
    left = partial.read_bytes()
    code = main(["run", "--out", str(tmp_path), "--name", "flight", "--duration", "2",
                 "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 0, err
    assert "moved it to flight.mcap.partial.1" in err
    assert (tmp_path / "flight.mcap.partial.1").read_bytes() == left
    assert read_run(tmp_path / "flight.mcap").complete
    with pytest.raises(InputError, match="incomplete"):  # the leftover is what it was
        read_run(tmp_path / "flight.mcap.partial.1")


@pytest.mark.parametrize(
    ("name", "words"),
    [
        ("", "must not be empty"),
        ("   ", "must not be empty"),
        (" lead", "white space"),
        ("a/b", "not a path"),
        ("..", "not a path"),
        ("a\\b", "not a path"),
        (".hidden", "hidden"),
        ("tab\there", "control characters"),
        ("nul\x00byte", "control characters"),
        ("x" * 201, "longer than 200"),
        ("run.mcap", "without .mcap"),
    ],
)
def test_bad_names_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, words: str
) -> None:
    code = main(["run", "--out", str(tmp_path), "--name", name, "--duration", "1"])
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2 and len(lines) == 1 and "--name" in lines[0] and words in lines[0], err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # children take a while to start on a loaded machine
@pytest.mark.parametrize("command", ["mc", "tune"])
def test_sigterm_stops_a_batch_with_one_line(tmp_path: Path, command: str) -> None:
    """A batch's parent gets SIGTERM while children fly: it stops them, says so once, 143."""
    out = tmp_path / "out"
    argv = {
        "mc": ["mc", "--runs", "4", "--out", str(out), "--no-progress"],
        "tune": ["tune", "--controller", "smc", "--pop", "4", "--generations", "2", "--out",
                 str(out), "--quiet", "--duration", "200"],
    }[command]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "coordland.cli", *argv],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not any(out.rglob("*.mcap.partial")):
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.2)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert proc.returncode == 143, err
    assert len(lines) == 1 and "terminated (SIGTERM)" in lines[0] and "Traceback" not in err, err
