"""Numbers that make no physical sense are refused when the scenario or parameters are loaded.

The story (issue 12, class 5): the loader checked types, not sense. A glide slope of −3° flew
into the ground kilometres before the threshold while the first line said "landed"; a sliding-mode
``sigma_max_ft = -300`` crashed all three vehicles; an epoch after 2262 overflowed the nanosecond
log time, one with a fraction of a second was silently truncated; vehicle names such as "a-1"
passed the scenario check and were refused later by the log writer. Every numeric key now has a
physical range (coordland/ranges.py, coordland/paramfiles.py SMC_RANGES); each case below is one
line naming the key.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.errors import InputError
from coordland.log.writer import RunLogWriter
from coordland.paramfiles import smc_range
from coordland.paths import REPO_ROOT
from coordland.ranges import (
    COORDINATION_RANGES,
    ENVELOPE_RANGES,
    RUNWAY_RANGES,
    SCENARIO_RANGES,
)
from coordland.scenario import load_scenario

pytestmark = pytest.mark.unit

BASE = (REPO_ROOT / "scripts" / "three_ship.toml").read_text()


def scenario_with(tmp_path: Path, section: str, line: str) -> Path:
    """The default scenario with ``line`` set in ``[section]`` (replacing that key if present)."""
    key = line.split("=")[0].strip()
    lines = BASE.splitlines()
    out, current, placed = [], "", False
    for ln in lines:
        stripped = ln.strip()
        if stripped.startswith("["):
            if current == section and not placed:
                out.append(line)
                placed = True
            current = stripped.strip("[]")
        if current == section and re.match(rf"^{re.escape(key)}\s*=", stripped):
            out.append(line)
            placed = True
            continue
        out.append(ln)
    if not placed:
        if f"[{section}]" not in BASE:
            out.append(f"[{section}]")
        out.append(line)
    path = tmp_path / "scenario.toml"
    path.write_text("\n".join(out) + "\n")
    return path


def refused(path: Path, *words: str) -> str:
    with pytest.raises(InputError) as info:
        load_scenario(path, REPO_ROOT / "scripts")
    text = str(info.value)
    assert "\n" not in text
    for w in words:
        assert w in text, text
    return text


def test_the_shipped_scenarios_are_inside_every_range() -> None:
    for path in sorted((REPO_ROOT / "scripts").glob("*.toml")):
        load_scenario(path, REPO_ROOT / "scripts")


def _cases() -> list[tuple[str, str, float]]:
    cases = []
    for section, table in (("scenario", SCENARIO_RANGES), ("runway", RUNWAY_RANGES),
                           ("envelope", ENVELOPE_RANGES), ("coordination", COORDINATION_RANGES)):  # fmt: skip
        for key, (lo, hi, _) in table.items():
            below = lo - max(1.0, abs(lo)) if lo != 0 else -1.0
            cases += [(section, key, below), (section, key, hi + max(1.0, abs(hi)))]
    return cases


@pytest.mark.parametrize(("section", "key", "value"), _cases())
def test_every_numeric_key_has_a_range(
    tmp_path: Path, section: str, key: str, value: float
) -> None:
    refused(scenario_with(tmp_path, section, f"{key} = {value!r}"), key)


@pytest.mark.parametrize("value", [-3.0, 0.0, 0.5, 6.5, 45.0])
def test_glide_slope_outside_1_to_6_degrees(tmp_path: Path, value: float) -> None:
    refused(scenario_with(tmp_path, "coordination", f"glideslope_deg = {value}"), "glideslope_deg")


@pytest.mark.parametrize("value", [1.0, 2.5, 3.0, 6.0])
def test_glide_slopes_inside_the_range_load(tmp_path: Path, value: float) -> None:
    path = scenario_with(tmp_path, "coordination", f"glideslope_deg = {value}")
    assert load_scenario(path, REPO_ROOT / "scripts").coordination.glideslope_deg == value


@pytest.mark.parametrize(
    ("epoch", "words"),
    [
        ('"2263-01-01T00:00:00Z"', "2262"),
        ('"2262-04-11T23:47:00Z"', "2262"),  # the run's end would not fit
        ('"9999-12-31T23:59:59Z"', "2262"),
        ('"2026-01-01T00:00:00.5Z"', "fraction of a second"),
        ('"2026-01-01T00:00:00.000001Z"', "fraction of a second"),
        ('"2026-01-01T00:00:00.0000001Z"', "fraction of a second"),
        ("2026-01-01T00:00:00.25Z", "fraction of a second"),  # a TOML date-time, not a string
        ('"1969-12-31T23:59:59Z"', "before 1970"),
        ('"2026-01-01T00:00:00"', "with zone"),
        ('"2026-13-01T00:00:00Z"', "ISO 8601"),
    ],
)
def test_epochs_the_log_time_cannot_hold(tmp_path: Path, epoch: str, words: str) -> None:
    refused(scenario_with(tmp_path, "scenario", f"epoch = {epoch}"), "epoch", words)


@pytest.mark.parametrize(
    "epoch", ['"2026-01-01T00:00:00.000Z"', '"2262-04-11T23:00:00Z"', '"2026-06-01T12:00:00+02:00"']
)
def test_epochs_that_fit_load(tmp_path: Path, epoch: str) -> None:
    load_scenario(scenario_with(tmp_path, "scenario", f"epoch = {epoch}"), REPO_ROOT / "scripts")


@pytest.mark.parametrize("name", ["a-1", "1a", "a b", "", "_a", "a.b", "é1", "a" * 33, "a/b"])
def test_vehicle_names_the_log_writer_refuses(tmp_path: Path, name: str) -> None:
    path = tmp_path / "scenario.toml"
    path.write_text(BASE.replace('name = "a2"', f"name = {json.dumps(name)}", 1))
    refused(path, "'name'")


@pytest.mark.parametrize("name", ["A2", "a_2", "lead", "x" * 32])
def test_accepted_vehicle_names_are_accepted_by_the_writer(tmp_path: Path, name: str) -> None:
    path = tmp_path / "scenario.toml"
    path.write_text(BASE.replace('name = "a2"', f'name = "{name}"', 1))
    names = [v.name for v in load_scenario(path, REPO_ROOT / "scripts").vehicles]
    RunLogWriter(tmp_path / "w.mcap", vehicles=names, metadata={}).close()


def test_overlapping_lanes_and_far_lanes(tmp_path: Path) -> None:
    refused(scenario_with(tmp_path, "runway", "lane_spacing_m = 30.0"), "overlap")
    path = tmp_path / "far.toml"
    path.write_text(BASE.replace("lane = 1", "lane = 25", 1))
    refused(path, "lane 25")


@pytest.mark.parametrize("offset", [-4000.0, 1801.0, 1e9])
def test_in_trail_offsets_beyond_half_an_hour(tmp_path: Path, offset: float) -> None:
    path = scenario_with(tmp_path, "coordination", f"time_offsets_s = {{ a2 = {offset!r} }}")
    refused(path, "time_offsets_s")


def _smc_cases() -> list[tuple[str, float]]:
    """Below and above the range of every parameter the shipped file has."""
    data = json.loads((REPO_ROOT / "controllers" / "data" / "smc_default.json").read_text())
    cases = []
    # flare_retard is a switch (true/false), checked by the loader's type test, not a range
    for key in (k for k, v in data.items() if not k.startswith("_") and not isinstance(v, bool)):
        limits = smc_range(key)
        assert limits is not None, f"{key} has no physical range"
        lo, hi, _ = limits
        cases += [(key, hi * 2 + 1), (key, lo - max(1.0, abs(lo)))]
    return cases


@pytest.mark.parametrize(("key", "value"), _smc_cases())
def test_sliding_mode_values_out_of_range(tmp_path: Path, key: str, value: float) -> None:
    data = json.loads((REPO_ROOT / "controllers" / "data" / "smc_default.json").read_text())
    data[key] = value
    if key == "alpha_min_deg" and value > data["alpha_max_deg"]:
        data["alpha_max_deg"] = 25.0
    path = tmp_path / "smc.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match=re.escape(key)) as info:
        controller_factory("smc", ControllerOptions(params=path))
    assert "\n" not in str(info.value)


def test_shipped_sliding_mode_files_are_inside_the_ranges() -> None:
    for path in sorted((REPO_ROOT / "controllers" / "data").glob("smc_*.json")):
        controller_factory("smc", ControllerOptions(params=path))


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["run", "--duration", "1e9"], "at most 7200"),  # flew for ever
        (["run", "--duration", "nan"], "positive finite"),
        (["tune", "--controller", "smc", "--duration", "86400"], "at most 7200"),
        (["mc", "--runs", "1", "--turbulence", "9"], "0 .. 7"),
        (["mc", "--runs", "1", "--turbulence", "-1"], "0 .. 7"),
        (["train", "--from", "x.mcap", "--hidden", "0"], "1 .. 1000"),
        (["train", "--from", "x.mcap", "--hidden", "100000"], "1 .. 1000"),
        (["train", "--from", "x.mcap", "--epochs", "0"], "1 .. 100000"),
    ],
)
def test_command_line_numbers_out_of_range(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], words: str
) -> None:
    from coordland.cli import main

    out = tmp_path / ("w.json" if argv[0] == "train" else "out")
    code = main([*argv, "--out", str(out)])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert code == 2 and len(err) == 1 and words in err[0], err
    assert not out.exists()
