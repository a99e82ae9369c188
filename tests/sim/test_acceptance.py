"""Issue acceptance, read from the MCAP log a user would open: every controller lands all three
vehicles of the default (coordinated) scenario in calm air inside the touchdown criteria, with
both actuators inside ±20 deg (paper Table 2) at all times, and the team touches down together."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import orjson
import pytest
from mcap.reader import make_reader

from coordland.cli import main
from coordland.log.fields import STATE_FIELDS
from coordland.log.reader import RunLog, read_run
from coordland.metrics import compute_metrics

pytestmark = pytest.mark.sim

CONTROLLERS = ("baseline", "fuzzy", "rmnc", "smc")


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    out = tmp_path_factory.mktemp("acceptance")
    paths = {}
    for name in CONTROLLERS:
        code = main(
            [
                "run",
                "--controller",
                name,
                "--out",
                str(out),
                "--no-progress",
                "--check",
                "touchdown",
            ]
        )
        assert code == 0, f"{name}: coordland run --check exited {code}"
        paths[name] = out / f"three_ship_{name}_s2.mcap"
    return paths


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_lands_all_three_inside_the_criteria(runs: dict[str, Path], controller: str) -> None:
    run: RunLog = read_run(runs[controller])
    assert run.metadata["controller"] == controller
    m = compute_metrics(run)
    for name, v in m.vehicles.items():
        td = v.touchdown
        assert td.touched_down, f"{controller}/{name} never touched down"
        assert td.sink_rate_fps <= 6.0, f"{controller}/{name} sink {td.sink_rate_fps:.2f} ft/s"
        assert 60.0 <= td.x_m <= 820.0, (
            f"{controller}/{name} touchdown {td.x_m:.0f} m past threshold"
        )
        assert abs(td.y_m) <= 10.0, f"{controller}/{name} {td.y_m:.1f} m off the centreline"
        assert v.end_reason is not None and v.end_reason.startswith("landed")


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_actuators_stay_inside_table2_limits(runs: dict[str, Path], controller: str) -> None:
    run = read_run(runs[controller])
    for name, frame in run.state.items():
        assert np.abs(frame["elevator_deg"]).max() <= 20.0 + 1e-9, name
        assert np.abs(frame["tvc_deg"]).max() <= 20.0 + 1e-9, name
        cmd = run.command[name]
        assert np.abs(cmd["elevator_cmd_deg"]).max() <= 20.0 + 1e-9, name
        assert np.abs(cmd["tvc_cmd_deg"]).max() <= 20.0 + 1e-9, name
    if controller != "baseline":  # the allocator was in the loop and TVC was used
        assert not run.command["a1"]["baseline"].iloc[10]
        assert np.abs(run.state["a1"]["tvc_deg"]).max() > 0.05


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_coordinated_touchdown(runs: dict[str, Path], controller: str) -> None:
    run = read_run(runs[controller])
    h0 = sorted(frame["h_agl_ft"].iloc[0] for frame in run.state.values())
    assert h0[1] - h0[0] >= 600.0 - 1.0 and h0[2] - h0[1] >= 600.0 - 1.0  # start ≥ 600 ft apart
    times = [td["t_s"] for td in run.touchdown.values()]
    assert len(times) == 3
    assert max(times) - min(times) <= 1.0


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_compiled_reader_reads_the_full_mission_as_the_python_reader(
    runs: dict[str, Path], controller: str, readers_agree: Callable[..., Any]
) -> None:
    """Issue 11: the compiled walk and table parser (coordland/log/_logread.c) give the tables
    of the Python reader bit for bit on a whole mission (approach, flare, touchdown, roll-out);
    the mcap library's own reader is the cross-check of the state values."""
    for commands in (True, False):
        run = readers_agree(runs[controller], commands=commands)
        assert isinstance(run, RunLog) and run.complete
    with runs[controller].open("rb") as f:
        rows = [orjson.loads(m.data) for _, c, m in make_reader(f).iter_messages(["/a2/state"])]
    frame = run.state["a2"]
    assert len(rows) == len(frame) > 8000
    for name, kind in STATE_FIELDS.items():
        want = np.array([row[name] for row in rows], dtype=np.float64 if kind is float else bool)
        got = frame[name].to_numpy()
        assert np.array_equal(got.view(np.uint64) if kind is float else got,
                              want.view(np.uint64) if kind is float else want), name  # fmt: skip
