"""The compiled pieces of the loop (issue 11) fly the same log as the Python reference paths.

Each compiled piece is a transcription of a Python path that stays as its fallback (where the
extension is not built). A run with the piece and a run with its fallback forced must give the
same file, byte for byte, for controllers that exercise it. The full default missions of
baseline, smc, fuzzy and rmnc were also compared before and after each piece landed
(docs/design.md, "Cost of the loop").
"""

from __future__ import annotations

from pathlib import Path

import pytest

from coordland import runner
from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.controllers.smc.controller import SlidingModeController
from coordland.paths import REPO_ROOT
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import Scenario, load_scenario, resolve_scenario_path

pytestmark = pytest.mark.sim

SCRIPTS = REPO_ROOT / "scripts"
DURATION_S = 15.0


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario(resolve_scenario_path(None, SCRIPTS), SCRIPTS)


def _fly(scenario: Scenario, controller: str, path: Path) -> bytes:
    make = controller_factory(controller, ControllerOptions())
    run_scenario(scenario, make, controller, RunOptions(path, duration_s=DURATION_S))
    return path.read_bytes()


@pytest.mark.parametrize("controller", ["smc", "fuzzy"])
def test_the_compiled_allocation_step_flies_the_python_log(
    scenario: Scenario, controller: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    compiled = _fly(scenario, controller, tmp_path / "compiled.mcap")
    monkeypatch.setattr(runner, "compiled_step", lambda *args, **kwargs: None)
    assert _fly(scenario, controller, tmp_path / "python.mcap") == compiled


def test_the_compiled_sliding_mode_step_flies_the_python_log(
    scenario: Scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    compiled = _fly(scenario, "smc", tmp_path / "compiled.mcap")
    monkeypatch.setattr(SlidingModeController, "_make_kernel", lambda self: None)
    assert _fly(scenario, "smc", tmp_path / "python.mcap") == compiled


@pytest.mark.parametrize("controller", ["baseline", "fuzzy", "smc"])
def test_the_compiled_loop_step_flies_the_python_log(
    scenario: Scenario, controller: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    compiled = _fly(scenario, controller, tmp_path / "compiled.mcap")
    monkeypatch.setattr(runner, "loop_step", lambda *args, **kwargs: None)
    assert _fly(scenario, controller, tmp_path / "python.mcap") == compiled


@pytest.mark.parametrize("in_process", [False, True])
def test_the_compiled_appender_writes_the_python_log(
    scenario: Scenario, in_process: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The log's message appends (coordland/_loop.c Appender against MessageAppender's Python
    path), in the writer's own process and in the run's."""
    from coordland.log import mcap_append

    make = controller_factory("fuzzy", ControllerOptions())

    def fly(path: Path) -> bytes:
        options = RunOptions(path, duration_s=DURATION_S, log_in_process=in_process)
        run_scenario(scenario, make, "fuzzy", options)
        return path.read_bytes()

    compiled = fly(tmp_path / "compiled.mcap")
    monkeypatch.setattr(mcap_append, "_loop_module", None)
    assert fly(tmp_path / "python.mcap") == compiled


@pytest.mark.parametrize("controller", ["fuzzy", "rmnc"])
def test_the_compiled_error_map_step_flies_the_python_log(
    scenario: Scenario, controller: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from coordland.controllers.error_map import ErrorMapController

    compiled = _fly(scenario, controller, tmp_path / "compiled.mcap")
    monkeypatch.setattr(ErrorMapController, "_make_kernel", lambda self: None)
    assert _fly(scenario, controller, tmp_path / "python.mcap") == compiled


@pytest.mark.parametrize("nonblocking", [True, False])
def test_the_compiled_call_queue_writes_the_pickled_log(
    scenario: Scenario, nonblocking: bool, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The background writer's calls serialised by coordland/log/_calls.c's CallQueue and
    replayed by its Replayer, against the pickled tuples, over a pipe written without and with
    waiting for the writer's process."""
    from coordland.log import background

    monkeypatch.setattr(background, "NONBLOCKING", nonblocking)
    compiled = _fly(scenario, "fuzzy", tmp_path / "compiled.mcap")
    monkeypatch.setattr(background, "COMPILED_CALLS", False)
    assert _fly(scenario, "fuzzy", tmp_path / "pickled.mcap") == compiled


@pytest.mark.parametrize(("controller", "in_process"), [("fuzzy", False), ("smc", True)])
def test_the_compiled_tail_flies_the_python_log(
    scenario: Scenario,
    controller: str,
    in_process: bool,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """coordland/_loop.c's Tail (the finite check, the allocation with the thrust command, the
    telemetry, state and command messages) against the Python lines of _control_step; the
    fuzzy controller without a thrust command, the sliding-mode one with it, through both
    writers."""
    make = controller_factory(controller, ControllerOptions())

    def fly(path: Path) -> bytes:
        options = RunOptions(path, duration_s=DURATION_S, log_in_process=in_process)
        run_scenario(scenario, make, controller, options)
        return path.read_bytes()

    taken: list[bool] = []
    real = runner._compiled_tail

    class Counted:
        def __init__(self, tail: object) -> None:
            self.tail = tail

        def run(self, *args: object) -> bool:
            done = bool(self.tail.run(*args))  # type: ignore[attr-defined]
            taken.append(done)
            return done

    monkeypatch.setattr(runner, "_compiled_tail", lambda *args: Counted(real(*args)))
    compiled = fly(tmp_path / "compiled.mcap")
    assert sum(taken) > 0.9 * len(taken) > 1000  # the usual case is the compiled one
    monkeypatch.setattr(runner, "_compiled_tail", lambda *args: None)
    assert fly(tmp_path / "python.mcap") == compiled


def test_the_compiled_coordination_flies_the_python_log(
    scenario: Scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """coordland/_coordination.c (the coordination layer's update after its touchdown
    predictions, the /V/coordination rows' values) against its Python lines."""
    from coordland import coordination

    compiled = _fly(scenario, "baseline", tmp_path / "compiled.mcap")
    monkeypatch.setattr(coordination, "_core", lambda coordinator: None)
    assert _fly(scenario, "baseline", tmp_path / "python.mcap") == compiled


def test_a_finished_run_leaves_no_flight_alive(
    scenario: Scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The story: the compiled Tail holds its flight and the flight holds its Tail
    (Flight.tail); without tp_traverse the collector could not see that cycle, so every run's
    three flights, with their vehicles, FDMs and controllers, stayed alive in a process that
    flies many runs (a tuning worker: 6 of 6 flights alive after two runs)."""
    import gc

    if runner._loop_module is None:
        pytest.skip("coordland/_loop.c is not built: no Tail, no cycle")
    made: list[str] = []
    real = runner._compiled_tail

    def counted(*args: object) -> object:
        tail = real(*args)
        made.append(type(tail).__name__)
        return tail

    monkeypatch.setattr(runner, "_compiled_tail", counted)
    for k in range(2):
        _fly(scenario, "fuzzy", tmp_path / f"run{k}.mcap")
    assert made == ["Tail"] * 6  # every flight had its compiled Tail
    gc.collect()
    assert not [o for o in gc.get_objects() if type(o) is runner.Flight]
