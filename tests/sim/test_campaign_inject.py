"""Each dispersion and fault acts where docs/montecarlo.md says: in JSBSim (IC, mass, CG,
actuators, gust, engine) or in the controller's observation (sensors)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from coordland.controllers.base import Observation, References
from coordland.montecarlo import CampaignSpec, Distribution, FaultSpec, draw_run
from coordland.montecarlo.inject import CampaignHooks
from coordland.paths import jsbsim_root
from coordland.runner import jsbsim_seed
from coordland.scenario import load_scenario, resolve_scenario_path
from coordland.vehicle import Vehicle

pytestmark = pytest.mark.sim
ROOT = jsbsim_root()


class _Log:
    """Collects what the hooks announce."""

    def __init__(self) -> None:
        self.events: list[tuple[float, str, str, str | None]] = []
        self.messages: list[tuple[str, float, dict[str, Any]]] = []

    def event(self, t_s: float, level: str, text: str, vehicle: str | None = None) -> None:
        self.events.append((t_s, level, text, vehicle))

    def message(self, topic: str, t_s: float, payload: dict[str, Any], *_: object) -> None:
        self.messages.append((topic, t_s, dict(payload)))


def _vehicle(hooks: CampaignHooks | None, index: int = 0) -> Vehicle:
    scenario = load_scenario(
        resolve_scenario_path("three_ship", ROOT / "scripts"), ROOT / "scripts"
    )
    spec = scenario.vehicles[index]
    lane = scenario.lanes()[spec.name]
    prepare = (lambda fdm: hooks.prepare(index, fdm)) if hooks is not None else None
    veh = Vehicle(
        spec.name,
        spec.script,
        ROOT,
        lane,
        1.0 / scenario.fdm_rate_hz,
        jsbsim_seed(2, index),
        prepare,
    )
    if hooks is not None:
        hooks.after_trim(index, veh)
    return veh


def _hooks(dispersions: dict[str, object], faults: tuple[FaultSpec, ...] = ()) -> CampaignHooks:
    spec = CampaignSpec(
        "three_ship", ("smc",), runs=1, seed=3, dispersions=dispersions, faults=faults
    )
    names = ("a1", "a2", "a3")
    return CampaignHooks(draw_run(spec, 0, names), names, (240.0, 240.0, 240.0))


def test_initial_state_mass_and_cg_dispersions_are_trimmed_in() -> None:
    nominal = _vehicle(None)
    h = _hooks({"altitude_offset_ft": 40.0, "along_track_offset_m": 500.0, "speed_offset_kts": 4.0,
                "gross_weight_delta_lbs": 500.0, "cg_x_delta_in": 2.0})  # fmt: skip
    veh = _vehicle(h)
    f0, f1 = nominal.fdm, veh.fdm
    assert f1["position/h-agl-ft"] - f0["position/h-agl-ft"] == pytest.approx(40.0, abs=0.5)
    assert f1["ap/runway/along-track-m"] - f0["ap/runway/along-track-m"] == pytest.approx(
        -500.0, abs=2.0
    )
    assert f1["velocities/vc-kts"] - f0["velocities/vc-kts"] == pytest.approx(4.0, abs=0.2)
    assert f1["inertia/weight-lbs"] - f0["inertia/weight-lbs"] == pytest.approx(500.0, abs=1e-6)
    assert f1["inertia/cg-x-in"] - f0["inertia/cg-x-in"] == pytest.approx(2.0, abs=1e-6)
    assert f1["simulation/trim-completed"] == 1.0


def test_actuator_degradation_wind_and_gust_are_set_in_jsbsim() -> None:
    h = _hooks({"elevator_lag_factor": 2.0, "elevator_rate_factor": 0.5, "tvc_rate_factor": 0.25,
                "wind_kts": 10.0, "wind_from_deg": 90.0, "gust_kts": 12.0, "gust_start_s": 1.0})  # fmt: skip
    veh = _vehicle(h)
    f = veh.fdm
    assert f["fcs/elevator/lag-rad_sec"] == 10.0 and f["fcs/elevator/rate-limit-dps"] == 20.0
    assert f["fcs/tvc/rate-limit-dps"] == 7.5 and f["fcs/tvc/lag-rad_sec"] == 10.0
    assert f["atmosphere/wind-east-fps"] == pytest.approx(-16.878, abs=1e-3)  # from the east
    log = _Log()
    h.step(0.5, [veh], log)  # type: ignore[arg-type]
    assert not log.events
    h.step(1.0, [veh], log)  # type: ignore[arg-type]
    assert "gust: 1-cosine, 12.0 kt" in log.events[0][2]
    # (the cosine-gust inputs are write-only properties: the wind JSBSim computes is what shows)
    gust = []
    for _ in range(round(4.0 * 120)):
        f.run()
        gust.append(f["atmosphere/total-wind-east-fps"])
    assert max(gust) - min(gust) > 15.0  # the gust blew and passed


def test_engine_out_cuts_that_engine_only() -> None:
    h = _hooks({}, (FaultSpec("engine_out", "a1", Distribution.fixed(2.0), engine=1),))
    veh = _vehicle(h)
    log = _Log()
    for k in range(round(10.0 * 120)):
        if k % 3 == 0:
            h.step(k / 120, [veh], log)  # type: ignore[arg-type]
        veh.fdm.run()
    f = veh.fdm
    assert f["propulsion/engine[1]/thrust-lbs"] < 1.0 < f["propulsion/engine[0]/thrust-lbs"]
    topic, t, payload = log.messages[0]
    assert topic == "/a1/fault" and t == 2.0 and payload["property"] == "propulsion/cutoff_cmd"


def test_sensor_noise_and_bias_reach_the_observation_only() -> None:
    h = _hooks({"alpha_bias_deg": 1.5, "hdot_noise_fps": 0.5},
               (FaultSpec("sensor_bias", "a1", Distribution.fixed(5.0), sensor="h", bias=-30.0),))  # fmt: skip
    refs = References(-10.0, -3.0, 4.0, 115.0, False)
    obs = Observation(*([1.0] * 16), wow=False, x_m=0.0, y_m=0.0, refs=refs)  # type: ignore[misc]
    seen = [h.sense(0, replace(obs, t_s=0.1 * k)) for k in range(200)]
    assert all(o.alpha_deg == 2.5 for o in seen) and all(o.h_agl_ft == 1.0 for o in seen)
    hdot = [o.hdot_fps for o in seen]
    assert 0.3 < float(__import__("numpy").std(hdot)) < 0.7
    h.step(5.0, [_VehicleName("a1")], _Log())  # type: ignore[list-item, arg-type]
    assert h.sense(0, obs).h_agl_ft == pytest.approx(1.0 - 30.0)
    other = h.sense(1, obs)  # a2: the same per-vehicle dispersions, but the fault is a1's
    assert other.alpha_deg == 2.5 and other.h_agl_ft == 1.0
    assert _hooks({"wind_kts": 5.0}).sense(0, obs) is obs  # no sensor model: untouched


class _VehicleName:
    def __init__(self, name: str) -> None:
        self.name = name


def test_every_dispersion_key_has_a_nominal_value() -> None:
    from coordland.montecarlo.draws import NOMINAL
    from coordland.montecarlo.spec import DISPERSIONS

    assert set(NOMINAL) == set(DISPERSIONS)
    assert (
        Path(ROOT / "systems" / "actuators.xml").read_text().count("rate-limit-dps </property>")
        == 2
    )
