"""Progress through the real entry point: `run` ends its display at 100 % with the outcome,
and `--no-progress` (alias `--quiet`) silences it on every subcommand.

The story: the old bar stopped at about 68 % with "landed 0/3" on screen (the loop ended when
every vehicle had landed, before the time limit, and the bar was never brought to its end),
while the summary said 3/3.
"""

from __future__ import annotations

import os
import pty
import re
import select
import subprocess
import sys
from pathlib import Path

import pytest

from coordland.cli import build_parser, main

pytestmark = pytest.mark.sim


def test_run_progress_ends_at_100_percent_with_the_outcome(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    code = main(["run", "--out", str(tmp_path), "--duration", "3"])
    captured = capsys.readouterr()
    assert code == 0
    # stderr is not a terminal under capsys: plain lines, the last one at the end
    last = [ln for ln in captured.err.splitlines() if ln.strip()][-1]
    assert last.startswith("run baseline  100 % (3/3 s)"), last
    assert "landed 0/3 · end: time limit" in last
    assert "100 %" not in captured.out


def test_no_progress_and_quiet_are_silent(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    for i, flag in enumerate(("--no-progress", "--quiet")):
        code = main(["run", "--out", str(tmp_path), "--name", f"r{i}", "--duration", "1", flag])
        assert code == 0
        assert capsys.readouterr().err == ""


@pytest.mark.parametrize("command", ["run", "metrics", "train", "compare", "mc", "tune"])
def test_every_subcommand_has_no_progress_and_quiet(command: str) -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices[command]  # type: ignore[attr-defined]
    flags = {s for a in sub._actions for s in a.option_strings}
    assert {"--no-progress", "--quiet"} <= flags


# --- train: the same display, by epochs ------------------------------------------------------
# The story: `coordland train` printed nothing until its last epoch (minutes of LM on a real
# training set), on a terminal or not; it must show the epochs like every other command and
# end at 100 % with why it stopped (an early stop is the end of the work, not 20 % done).


@pytest.fixture(scope="module")
def fuzzy_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("teacher")
    code = main(["run", "--controller", "fuzzy", "--out", str(out), "--name", "t",
                 "--duration", "6", "--quiet"])  # fmt: skip
    assert code == 0
    return out / "t.mcap"


def test_train_plain_lines_end_at_100_percent_with_the_stop(
    fuzzy_log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["train", "--from", str(fuzzy_log), "--out", str(tmp_path), "--epochs", "4",
                 "--hidden", "2"])  # fmt: skip
    captured = capsys.readouterr()
    assert code == 0
    lines = [ln for ln in captured.err.splitlines() if ln.startswith("train rmnc")]
    assert lines, captured.err
    n = int(re.search(r"after (\d+) epochs", lines[-1]).group(1))  # type: ignore[union-attr]
    assert f"100 % ({n}/{n} epoch)" in lines[-1] and "stop: " in lines[-1], lines[-1]
    assert "train rmnc" not in captured.out
    assert main(["train", "--from", str(fuzzy_log), "--out", str(tmp_path), "--name", "q",
                 "--epochs", "2", "--hidden", "2", "--quiet"]) == 0  # fmt: skip
    assert "train rmnc" not in capsys.readouterr().err


def _on_a_pty(args: list[str]) -> str:
    """Run `coordland ARGS` with stderr on a pseudo-terminal; what it drew, escapes and all."""
    master, slave = pty.openpty()
    env = dict(os.environ, COLUMNS="160", TERM="xterm-256color")
    proc = subprocess.Popen(
        [sys.executable, "-m", "coordland.cli", *args], stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL, stderr=slave, env=env, close_fds=True,
    )  # fmt: skip
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 120)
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
    assert proc.wait(timeout=120) == 0
    return b"".join(chunks).decode("utf-8", "replace")


def _frames(text: str, start: str) -> list[str]:
    plain = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", text)
    return [f for f in re.split(r"[\r\n]", plain) if start in f]


def test_train_draws_a_bar_on_a_terminal(fuzzy_log: Path, tmp_path: Path) -> None:
    """`train` with stderr on a pseudo-terminal: the live bar, ending at 100 % with the stop."""
    text = _on_a_pty(["train", "--from", str(fuzzy_log), "--out", str(tmp_path), "--epochs", "4",
                      "--hidden", "2"])  # fmt: skip
    assert "\x1b[" in text  # drawn live, not plain lines
    final = _frames(text, "train rmnc")[-1]
    assert "100%" in final and "stop: " in final, final


def test_run_draws_a_bar_on_a_terminal(tmp_path: Path) -> None:
    """`run` on a terminal: the bar names the controller, counts vehicles landed, shows an ETA,
    and its last frame is 100 % with the outcome (it once froze at 68 % with "landed 0/3")."""
    text = _on_a_pty(["run", "--out", str(tmp_path), "--duration", "30"])
    assert "\x1b[" in text
    frames = _frames(text, "run baseline")
    assert any("ETA" in f for f in frames)
    final = frames[-1]
    assert "100%" in final and "30/30" in final, final
    assert "landed 0/3 · end: time limit" in final, final


def test_mc_progress_names_the_controllers_and_the_vehicles_landed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The campaign bar said only "mc" and how many runs failed: now which controllers fly and
    how many vehicles landed so far, ending at 100 %."""
    campaign = tmp_path / "c.toml"
    campaign.write_text(
        '[campaign]\nscenario = "three_ship"\ncontrollers = ["baseline"]\nruns = 1\nseed = 5\n'
        "duration_s = 8.0\n"
    )
    assert main(["mc", "--campaign", str(campaign), "--out", str(tmp_path / "mc")]) == 0
    last = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("mc ")][-1]
    assert last.startswith("mc baseline  100 % (1/1 run)"), last
    assert "landed 0/3 vehicles · 0 failed" in last, last  # 8 s: still on the approach
