"""Progress through the real entry point: `run` ends its display at 100 % with the outcome,
and `--no-progress` (alias `--quiet`) silences it on every subcommand.

The story: the old bar stopped at about 68 % with "landed 0/3" on screen (the loop ended when
every vehicle had landed, before the time limit, and the bar was never brought to its end),
while the summary said 3/3.
"""

from __future__ import annotations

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
