"""The lockstep loop: every run ends on a labelled reason, and equal inputs give equal logs."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import ClassVar

import pytest

from coordland.controllers.base import Observation, PitchCommand
from coordland.controllers.baseline import BaselineController
from coordland.log.reader import read_run
from coordland.model import VehicleModel
from coordland.paths import REPO_ROOT
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import Scenario, load_scenario, resolve_scenario_path

pytestmark = pytest.mark.sim

SCRIPTS = REPO_ROOT / "scripts"


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return load_scenario(resolve_scenario_path(None, SCRIPTS), SCRIPTS)


class Fixed:
    """A controller that holds one pitch request whatever happens (to provoke end reasons)."""

    name: ClassVar[str] = "fixed"

    def __init__(self, elevator_deg: float, tvc_deg: float = 0.0, after_s: float = 0.0):
        self.cmd = PitchCommand(elevator_deg, tvc_deg)
        self.after_s = after_s

    def reset(self, model: VehicleModel, seed: int) -> None:
        pass

    def step(self, obs: Observation) -> PitchCommand:
        return self.cmd if obs.t_s >= self.after_s else PitchCommand(None, None)

    def telemetry(self) -> dict[str, float | bool] | None:
        return None


def fly(
    scenario: Scenario,
    tmp_path: Path,
    make,
    name: str,
    duration_s: float | None = None,
    seed: int = 2,
) -> tuple:
    """Fly ``scenario`` into tmp_path/NAME.mcap; the controller is logged as "baseline" (the
    name is part of the log, and the determinism test compares whole files)."""
    path = tmp_path / f"{name}.mcap"
    result = run_scenario(
        scenario, make, "baseline", RunOptions(path, seed=seed, duration_s=duration_s)
    )
    return result, read_run(path)


def test_same_seed_gives_identical_logs(scenario: Scenario, tmp_path: Path) -> None:
    a, _ = fly(scenario, tmp_path, BaselineController, "a", duration_s=20.0)
    b, _ = fly(scenario, tmp_path, BaselineController, "b", duration_s=20.0)
    assert a.path.read_bytes() == b.path.read_bytes()


def test_time_limit_is_labelled(scenario: Scenario, tmp_path: Path) -> None:
    result, log = fly(scenario, tmp_path, BaselineController, "short", duration_s=5.0)
    assert result.end_reason.startswith("time limit")
    assert set(result.statuses.values()) == {"time limit"}
    ends = log.events[log.events.text.str.startswith("end: time limit")]
    assert set(ends.vehicle.dropna()) == {"a1", "a2", "a3"}
    for frame in log.state.values():
        assert frame.t_s.iloc[-1] == pytest.approx(5.0, abs=0.05)


def test_nan_command_ends_in_labelled_divergence(scenario: Scenario, tmp_path: Path) -> None:
    result, log = fly(
        scenario, tmp_path, lambda: Fixed(math.nan, after_s=2.0), "nan", duration_s=30.0
    )
    assert set(result.statuses.values()) == {"divergence"}, result.reasons
    for frame in log.state.values():  # the log holds no unlabelled non-finite state
        numeric = frame.select_dtypes("number")
        finite = numeric.apply(lambda col: col.map(math.isfinite)).all(axis=1)
        assert finite.iloc[:-1].all()


def test_nose_down_dive_is_a_crash(scenario: Scenario, tmp_path: Path) -> None:
    one = dataclasses.replace(scenario, vehicles=scenario.vehicles[:1])
    result, _ = fly(one, tmp_path, lambda: Fixed(12.0, after_s=1.0), "dive", duration_s=120.0)
    assert result.statuses["a1"] in {"crash", "envelope exit"}, result.reasons
    assert (
        result.statuses["a1"] == "crash"
        or "alpha" in result.reasons["a1"]
        or "bank" in result.reasons["a1"]
    )


def test_full_nose_up_is_an_envelope_exit(scenario: Scenario, tmp_path: Path) -> None:
    one = dataclasses.replace(scenario, vehicles=scenario.vehicles[2:])
    result, _ = fly(one, tmp_path, lambda: Fixed(-20.0, after_s=1.0), "up", duration_s=60.0)
    assert result.statuses["a3"] == "envelope exit", result.reasons


def test_refuses_to_overwrite(scenario: Scenario, tmp_path: Path) -> None:
    from coordland.errors import InputError

    path = tmp_path / "x.mcap"
    path.write_bytes(b"precious")
    with pytest.raises(InputError, match="refusing to overwrite"):
        run_scenario(scenario, BaselineController, "baseline", RunOptions(path, duration_s=1.0))
    assert path.read_bytes() == b"precious"


def test_in_trail_slots_over_a_lossy_network(tmp_path: Path) -> None:
    """scripts/three_ship_in_trail.toml: 10 s slots kept to 0.5 s although 10 % of the messages
    are lost and the rest arrive 0.5 s late; the log shows the losses and the message ages."""
    from coordland.log.reader import read_topic

    sc = load_scenario(resolve_scenario_path("three_ship_in_trail", SCRIPTS), SCRIPTS)
    result, log = fly(sc, tmp_path, BaselineController, "trail")
    assert set(result.statuses.values()) == {"landed"}
    t = {name: td["t_s"] for name, td in log.touchdown.items()}
    assert t["a2"] - t["a1"] == pytest.approx(10.0, abs=0.5)
    assert t["a3"] - t["a2"] == pytest.approx(10.0, abs=0.5)
    received = read_topic(log.path, "/a1/coordination")
    # one row per coordination update (10 Hz); a1 tries to receive from a2 at every update
    # once the first message is due (0.5 s = 5 updates)
    assert received["a2_dropped"].astype(bool).sum() == received["a2_lost"].iloc[-1]
    lost = received["a2_lost"].iloc[-1] / (len(received) - 5)
    assert 0.05 < lost < 0.15
    assert received["a2_lost"].is_monotonic_increasing
    age = received["t_s"] - received["a2_sent_t_s"]
    assert age.dropna().min() >= 0.5 - 1e-9
    # the touchdown time each vehicle's coordinated flare flies to: null until it latched, then
    # its slot's time, which it then meets (the in-trail offsets in it)
    for name in ("a1", "a2", "a3"):
        rows = read_topic(log.path, f"/{name}/coordination")
        td = rows["flare_t_td_s"]
        assert td.isna().iloc[0] and td.notna().iloc[-1]
        latched = td.dropna()
        assert latched.nunique() == 1  # latched once, held
        assert latched.iloc[0] == pytest.approx(t[name], abs=0.5)


class Thrusting(Fixed):
    """Holds the trim pitch and asks the engines for one thrust from 2 s on."""

    def __init__(self, thrust_lbs: float):
        super().__init__(0.0)
        self.thrust_lbs = thrust_lbs

    def step(self, obs: Observation) -> PitchCommand:
        thrust = self.thrust_lbs if obs.t_s >= 2.0 else None
        return PitchCommand(obs.elevator_deg, obs.tvc_deg, None, thrust)


def test_a_thrust_command_drives_the_engines(scenario: Scenario, tmp_path: Path) -> None:
    """u = [F, M] (paper Eq. 16): a controller's thrust command replaces the autothrottle.
    Before it the autothrottle holds the trim; after it the throttle goes to the command's
    throttle and the thrust follows (the turbine's spool lag), here well below the trim."""
    one = dataclasses.replace(scenario, vehicles=scenario.vehicles[:1])
    _, log = fly(one, tmp_path, lambda: Thrusting(300.0), "thrust", duration_s=12.0)
    s = log.state[one.vehicles[0].name]
    before = s[s.t_s < 2.0]
    after = s[s.t_s > 10.0]
    throttle_trim, thrust_trim = before.throttle_norm.iloc[0], before.thrust_lbs.iloc[0]
    expected = throttle_trim * math.sqrt(300.0 / thrust_trim)  # Vehicle.command_thrust's map
    assert after.throttle_norm.to_numpy() == pytest.approx(expected, rel=1e-6)
    # the map neglects idle thrust: 300 lbf asked gave about 430 lbf; the SMC closes its own
    # loop on the measured thrust (its drag observer), so the map needs only to be monotonic
    assert after.thrust_lbs.iloc[-1] < 0.5 * thrust_trim
