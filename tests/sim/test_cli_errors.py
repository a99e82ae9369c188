"""Bad input gets one clear line on stderr and exit status 2, never a traceback, and nothing
already written is lost. Each case goes through the real ``coordland`` entry point."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

from coordland.cli import main
from coordland.paths import REPO_ROOT

pytestmark = pytest.mark.sim


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str]:
    code = main(list(argv))
    err = capsys.readouterr().err
    return code, err


def one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.fixture()
def root(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A private copy of the JSBSim root, so a test can break a file in it."""
    copy = tmp_path / "root"
    for sub in ("aircraft", "systems", "scripts"):
        shutil.copytree(REPO_ROOT / sub, copy / sub)
    monkeypatch.setenv("COORDLAND_ROOT", str(copy))
    return copy


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--controller", "nope"], "invalid choice: 'nope'"),
        (["run", "no_such_scenario"], "unknown scenario 'no_such_scenario'"),
        (["run", "--seed", "abc"], "seed must be an integer"),
        (["run", "--duration", "-5"], "positive finite number"),
        (["bogus"], "invalid choice: 'bogus'"),
        (["metrics", "/nonexistent/run.mcap"], "/nonexistent/run.mcap"),
        (["compare", "--controllers", "baseline,zzz"], "unknown zzz"),
    ],
)
def test_bad_arguments(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], message: str
) -> None:
    code, err = run_cli(
        capsys, *argv, *(["--out", str(tmp_path)] if argv[0] in ("run", "compare") else [])
    )
    assert code == 2
    assert message in one_line(err)


def test_non_numeric_initial_condition(
    root: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ic = root / "aircraft" / "ce500tvc" / "approach_a2_init.xml"
    text = ic.read_text()
    bad = re.sub(r'(<altitude unit="FT">)[^<]*(</altitude>)', r"\1 high \2", text)
    assert bad != text
    ic.write_text(bad)
    code, err = run_cli(capsys, "run", "--out", str(tmp_path / "o"))
    assert code == 2
    assert "<altitude> is 'high', not a finite number" in one_line(err)


def test_malformed_aircraft_file(
    root: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = root / "aircraft" / "ce500tvc" / "ce500tvc.xml"
    path.write_text(path.read_text()[:5000])  # cut in the middle
    code, err = run_cli(capsys, "run", "--out", str(tmp_path / "o"))
    assert code == 2
    assert "malformed XML" in one_line(err)


def test_malformed_scenario_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text(
        (REPO_ROOT / "scripts" / "three_ship.toml")
        .read_text()
        .replace("duration_s = 320.0", 'duration_s = "long"')
    )
    code, err = run_cli(capsys, "run", str(bad), "--out", str(tmp_path / "o"))
    assert code == 2
    assert "'duration_s' must be a finite number" in one_line(err)


def test_existing_output_is_not_overwritten(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = tmp_path / "three_ship_baseline_s2.mcap"
    target.write_bytes(b"earlier run")
    code, err = run_cli(capsys, "run", "--out", str(tmp_path), "--no-progress")
    assert code == 2
    assert "refusing to overwrite" in one_line(err)
    assert target.read_bytes() == b"earlier run"


def test_output_directory_unusable(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    afile = tmp_path / "file"
    afile.write_text("x")
    code, err = run_cli(capsys, "run", "--out", str(afile))
    assert code == 2 and "not a directory" in one_line(err)
    code, err = run_cli(
        capsys, "run", "--out", "/proc/coordland-cannot-create"
    )  # root can't either
    assert code == 2 and "cannot create directory" in one_line(err)


def test_malformed_rule_base_and_parameter_files(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rules = json.loads((REPO_ROOT / "controllers" / "data" / "fuzzy_default.json").read_text())
    rules["rule_bases"][0]["rules"] = rules["rule_bases"][0]["rules"][:-1]  # 48 rules
    bad = tmp_path / "rules.json"
    bad.write_text(json.dumps(rules))
    code, err = run_cli(
        capsys, "run", "--controller", "fuzzy", "--params", str(bad), "--out", str(tmp_path / "o")
    )
    assert code == 2 and "rules.json" in one_line(err)
    smc = tmp_path / "smc.json"
    smc.write_text(json.dumps({"lambda_gamma_per_s": -1}))
    code, err = run_cli(
        capsys, "run", "--controller", "smc", "--params", str(smc), "--out", str(tmp_path / "o")
    )
    assert code == 2 and "smc.json" in one_line(err)


def test_weights_of_another_layout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    weights = json.loads((REPO_ROOT / "controllers" / "data" / "rmnc_default.json").read_text())
    weights["arrays"]["W_L"] = weights["arrays"]["W_L"][:-1]  # one hidden neuron short
    bad = tmp_path / "w.json"
    bad.write_text(json.dumps(weights))
    code, err = run_cli(
        capsys, "run", "--controller", "rmnc", "--weights", str(bad), "--out", str(tmp_path / "o")
    )
    assert code == 2 and "w.json" in one_line(err)


def test_truncated_and_foreign_logs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    foreign = tmp_path / "foreign.mcap"
    foreign.write_bytes(b"\x89MCAP0\r\n" + bytes(100))
    code, err = run_cli(capsys, "metrics", str(foreign))
    assert code == 2 and "foreign.mcap" in one_line(err)
    code, err = run_cli(capsys, "train", "--from", str(foreign), "--out", str(tmp_path / "w"))
    assert code == 2 and "foreign.mcap" in one_line(err)


def test_scenario_names_its_controller(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """[scenario] controller = "..." is the default of --controller (it used to be read and
    ignored); an unknown name there is the same one-line error as on the command line."""
    text = (REPO_ROOT / "scripts" / "three_ship.toml").read_text()
    scen = tmp_path / "smc_ship.toml"
    scen.write_text(text.replace('name = "three_ship"', 'name = "smc_ship"\ncontroller = "smc"'))
    for v in ("a1", "a2", "a3"):
        (tmp_path / f"approach_{v}.xml").symlink_to(REPO_ROOT / "scripts" / f"approach_{v}.xml")
    code, _ = run_cli(
        capsys, "run", str(scen), "--out", str(tmp_path / "o"), "--duration", "2", "--no-progress"
    )
    assert code == 0
    assert (tmp_path / "o" / "smc_ship_smc_s2.mcap").is_file()
    scen.write_text(text.replace('name = "three_ship"', 'name = "x"\ncontroller = "pid"'))
    code, err = run_cli(capsys, "run", str(scen), "--out", str(tmp_path / "o"))
    assert code == 2 and "unknown controller 'pid'" in one_line(err)
