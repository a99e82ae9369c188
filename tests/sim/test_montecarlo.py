"""Monte Carlo campaigns end to end: faults held in JSBSim, exact resume after SIGKILL of the
parent alone, exit statuses, storage errors, the shortcut flags."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from coordland.cli import main
from coordland.errors import InputError
from coordland.log.reader import read_run, read_topic
from coordland.montecarlo import CampaignSpec, Distribution, FaultSpec, run_campaign

pytestmark = pytest.mark.sim

SHORT = """[campaign]
scenario = "three_ship"
controllers = ["smc", "baseline"]
runs = {runs}
seed = 5
duration_s = {duration}
timeout_s = {timeout}

[dispersions]
wind_kts = {{ uniform = [0.0, 15.0] }}
wind_from_deg = {{ uniform = [0.0, 360.0] }}
turbulence_severity = 3
altitude_offset_ft = {{ uniform = [-20.0, 20.0] }}
gross_weight_delta_lbs = {{ uniform = [-200.0, 400.0] }}
cg_x_delta_in = {{ uniform = [-2.0, 2.0] }}
alpha_noise_deg = 0.1
comm_drop_probability = {{ uniform = [0.0, 0.2] }}
"""


def _campaign(
    tmp_path: Path, runs: int = 3, duration: float = 12.0, timeout: float = 300.0
) -> Path:
    path = tmp_path / "short.toml"
    path.write_text(SHORT.format(runs=runs, duration=duration, timeout=timeout))
    return path


def _files(out: Path) -> dict[str, bytes]:
    names = [p for p in (out / "runs").rglob("*") if p.is_file()]
    names += [out / "mc_runs.csv", out / "mc_runs.parquet"]
    return {str(p.relative_to(out)): p.read_bytes() for p in names}


def test_stuck_elevator_holds_in_the_log(tmp_path: Path) -> None:
    spec = CampaignSpec("three_ship", ("smc",), runs=1, seed=4, duration_s=75.0,
                        dispersions={"turbulence_severity": 3, "wind_kts": 8.0},
                        faults=(FaultSpec("elevator_stuck", "a2", Distribution.fixed(60.0)),))  # fmt: skip
    result = run_campaign(spec, tmp_path / "mc", progress=False)
    assert result.exit_status == 0
    log = tmp_path / "mc" / "runs" / "smc" / "mc_0000.mcap"
    run = read_run(log)
    fault = read_topic(log, "/a2/fault")
    assert (
        len(fault) == 1
        and fault["kind"].iloc[0] == "elevator_stuck"
        and fault["t_s"].iloc[0] == 60.0
    )
    held = fault["position_deg"].iloc[0]
    a2 = run.state["a2"]
    after = a2[a2["t_s"] > 60.0]["elevator_deg"]
    assert len(after) > 500 and (after == held).all()  # JSBSim's actuator holds, bit for bit
    a1 = run.state["a1"]
    assert a1[a1["t_s"] > 60.0]["elevator_deg"].nunique() > 50  # the others still move theirs
    assert run.events["text"].str.contains("fault: elevator_stuck @ 60 s").any()
    cmd = run.command["a2"]
    assert cmd[cmd["t_s"] > 60.0]["elevator_cmd_deg"].nunique() > 50  # commanded, not obeyed
    table = pd.read_csv(tmp_path / "mc" / "mc_runs.csv")
    assert table.set_index("vehicle").loc["a2", "fault"] == "elevator_stuck @ 60 s"


def test_a_late_leftover_of_a_killed_campaign_is_removed(tmp_path: Path, monkeypatch) -> None:
    """The story: the SIGKILL test below failed now and then on a loaded machine with
    ``runs/baseline/.mc_0001.<token>.mcap`` left beside the resumed campaign's result: a child
    of the killed call was still dying when the resume's start-up cleanup ran, and its log under
    the dead call's temporary name appeared after it. Here the leftover is planted after that
    cleanup (when the first job is handed out), so the test does not depend on timing."""
    from coordland.montecarlo import campaign as campaign_module

    spec_path = _campaign(tmp_path, runs=1)
    out = tmp_path / "mc"
    stale = out / "runs" / "smc" / ".mc_0000.0123456789.mcap"
    original = campaign_module._Campaign.pending

    def pending(self):  # type: ignore[no-untyped-def]
        stale.write_bytes(b"half a log of a dead child")
        yield from original(self)

    monkeypatch.setattr(campaign_module._Campaign, "pending", pending)
    assert main(["mc", "--campaign", str(spec_path), "--out", str(out), "--no-progress"]) == 0
    assert not stale.exists()
    assert (out / "runs" / "smc" / "mc_0000.mcap").exists()


KILLED = """
import sys
from coordland.cli import main
if __name__ == "__main__":
    sys.exit(main(["mc", "--campaign", sys.argv[1], "--out", sys.argv[2], "--workers", "2", "--no-progress"]))
"""


def test_sigkill_of_the_parent_and_immediate_resume_are_exact(tmp_path: Path) -> None:
    """The campaign killed with SIGKILL (the parent alone, children mid-run) and resumed at once
    ends with byte-identical logs and tables to an uninterrupted campaign."""
    campaign = _campaign(tmp_path)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", KILLED, str(campaign), str(out)])
    try:
        deadline = time.monotonic() + 240.0
        while len(list((out / "runs").rglob("*.rows.json"))) < 2:
            assert proc.poll() is None and time.monotonic() < deadline, "no run finished"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert not (out / "mc_runs.csv").exists()
    assert main(["mc", "--campaign", str(campaign), "--out", str(out), "--resume", "--workers", "2",
                 "--no-progress"]) == 0  # fmt: skip
    whole = tmp_path / "whole"
    assert main(["mc", "--campaign", str(campaign), "--out", str(whole), "--no-progress"]) == 0
    a, b = _files(out), _files(whole)
    assert sorted(a) == sorted(b) and len([n for n in a if n.endswith(".mcap")]) == 6
    assert [n for n in a if a[n] != b[n]] == []
    # resuming a finished campaign flies nothing and rewrites the same table
    assert (
        main(["mc", "--campaign", str(campaign), "--out", str(out), "--resume", "--no-progress"])
        == 0
    )
    assert _files(out) == b


def test_runs_that_cannot_be_flown_give_exit_1_and_are_listed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A 12 s flight with a 0.5 s timeout was meant to be unflyable, but on a quiet machine the
    # preloaded workers flew it inside 0.5 s and the batch exited 0 (seen in CI on a clean
    # clone). A whole 300 s mission cannot be flown in half a second on any machine here.
    campaign = _campaign(tmp_path, runs=1, duration=300.0, timeout=0.5)
    assert (
        main(["mc", "--campaign", str(campaign), "--out", str(tmp_path / "mc"), "--no-progress"])
        == 1
    )
    err = capsys.readouterr().err
    assert "2 run(s) could not be flown" in err and "smc run 0: timed out" in err
    # the same prefix as every other error line (it once began "mc: ")
    assert err.startswith("coordland: error: mc: 2 run(s)"), err
    table = pd.read_csv(tmp_path / "mc" / "mc_runs.csv")
    assert len(table) == 6 and not table["process_ok"].any()


def test_unreachable_scheduler_is_refused_before_anything_is_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "mc"
    code = main(
        [
            "mc",
            "--campaign",
            str(_campaign(tmp_path)),
            "--out",
            str(out),
            "--scheduler",
            "tcp://127.0.0.1:9",
        ]
    )
    assert code == 2 and "scheduler" in capsys.readouterr().err and not out.exists()


def test_full_disk_is_one_line_exit_2_and_complete_runs_stay_valid(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from coordland.montecarlo import campaign as camp

    real, calls = camp.write_rows, []

    def full_after_one(path: Path, rows: list[dict[str, object]]) -> None:
        calls.append(path)
        if len(calls) > 1:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, rows)

    monkeypatch.setattr(camp, "write_rows", full_after_one)
    campaign = _campaign(tmp_path, runs=1)
    out = tmp_path / "mc"
    assert main(["mc", "--campaign", str(campaign), "--out", str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "No space left on device" in err
    complete, refused = calls[0], calls[1]
    assert complete.is_file() and not refused.exists() and not (out / "mc_runs.csv").exists()
    assert len(pd.read_json(complete)) == 3  # the complete run's rows and log stay valid
    assert read_run(complete.with_name("mc_0000.mcap")).complete
    monkeypatch.setattr(camp, "write_rows", real)
    assert (
        main(["mc", "--campaign", str(campaign), "--out", str(out), "--resume", "--no-progress"])
        == 0
    )


def test_unwritable_output_and_existing_campaign_are_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x")
    campaign = _campaign(tmp_path)
    assert main(["mc", "--campaign", str(campaign), "--out", str(blocker / "mc")]) == 2
    assert "not a writable folder" in capsys.readouterr().err
    (tmp_path / "old" / "runs").mkdir(parents=True)
    assert main(["mc", "--campaign", str(campaign), "--out", str(tmp_path / "old")]) == 2
    assert "refusing to overwrite" in capsys.readouterr().err
    with pytest.raises(InputError, match="holds no campaign"):
        run_campaign(
            CampaignSpec("three_ship", ("smc",), runs=1), tmp_path / "nothing", resume=True
        )


def test_shortcut_flags_are_a_one_controller_campaign(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "mc"
    code = main(
        [
            "mc",
            "--runs",
            "2",
            "--workers",
            "2",
            "--out",
            str(out),
            "--turbulence",
            "2",
            "--no-progress",
        ]
    )
    assert code == 0
    frame = pd.read_csv(out / "mc_runs.csv")
    assert (
        len(frame) == 6 and frame["process_ok"].all() and set(frame["controller"]) == {"baseline"}
    )
    assert sorted(p.name for p in (out / "runs" / "baseline").glob("*.mcap")) == [
        "mc_0000.mcap",
        "mc_0001.mcap",
    ]
    assert frame["landed"].all(), frame[["run", "vehicle", "end_reason", "sink_rate_fps"]]
    assert "landed 6/6" in capsys.readouterr().out
    assert (out / "mc_touchdowns.png").stat().st_size > 0 and (
        out / "mc_sink_histograms.png"
    ).exists()
    code = main(["mc", "--runs", "1", "--out", str(out)])
    assert code == 2 and "refusing to overwrite" in capsys.readouterr().err
