"""Every controller passes check_controller with the design model read from the real aircraft,
and the SMC design model is the aircraft XML's (no second copy of a coefficient)."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from coordland.controllers.check import check_controller
from coordland.controllers.registry import CONTROLLERS, ControllerOptions, controller_factory
from coordland.model import VehicleModel
from coordland.paths import REPO_ROOT
from coordland.runner import jsbsim_seed
from coordland.scenario import load_scenario, resolve_scenario_path
from coordland.vehicle import Vehicle

pytestmark = pytest.mark.sim

SCRIPTS = REPO_ROOT / "scripts"


@pytest.fixture(scope="module")
def model() -> VehicleModel:
    sc = load_scenario(resolve_scenario_path(None, SCRIPTS), SCRIPTS)
    spec = sc.vehicles[0]
    veh = Vehicle(
        spec.name, spec.script, REPO_ROOT, sc.lanes()[spec.name], 1 / 120, jsbsim_seed(2, 0)
    )
    return veh.model


@pytest.mark.parametrize("name", sorted(CONTROLLERS))
def test_check_controller(name: str, model: VehicleModel) -> None:
    check_controller(controller_factory(name, ControllerOptions()), model)


def test_model_comes_from_the_aircraft_xml(model: VehicleModel) -> None:
    xml = ET.parse(REPO_ROOT / "aircraft" / "ce500tvc" / "ce500tvc.xml").getroot()
    declared = {
        (el.text or "").strip(): float(el.get("value", "nan"))
        for el in xml.iter("property")
        if el.get("value") is not None and (el.text or "").strip().startswith("aero/coefficients/")
    }
    for name, value in model.coefficients.items():
        assert declared[f"aero/coefficients/{name}"] == value
    # geometry and mass from JSBSim itself after loading
    metrics = xml.find("metrics")
    assert metrics is not None
    area_m2 = float((metrics.findtext("wingarea") or "nan").strip())
    assert model.wing_area_ft2 == pytest.approx(area_m2 / 0.3048**2, rel=1e-6)  # JSBSim rounds ft/m
    assert model.iyy_slugft2 > 0 and model.mass_slug > 0
    # nozzle arm: thruster location in the XML minus the CG JSBSim reports (4.5 m aft)
    assert model.nozzle_arm_ft == pytest.approx(4.5 / 0.3048, rel=1e-6)
    assert math.isfinite(model.nozzle_z_above_ft)


def test_allocator_limits_are_the_jsbsim_actuators(model: VehicleModel) -> None:
    """The allocator never asks for a move the simulated actuator cannot make."""
    from coordland.model import _value_or_declared
    from coordland.runner import allocator_config

    systems = ET.parse(REPO_ROOT / "systems" / "actuators.xml").getroot()
    found = {el.get("name"): el for el in systems.iter("actuator")}
    cfg = allocator_config(model)
    for component, limits, rate in (
        ("fcs/elevator/actuator", cfg.elevator_limits_deg, cfg.elevator_rate_dps),
        ("fcs/tvc/actuator", cfg.tvc_limits_deg, cfg.tvc_rate_dps),
    ):
        el = found[component]
        assert limits == (
            float(el.findtext("clipto/min") or ""),
            float(el.findtext("clipto/max") or ""),
        )
        # a property since the Monte Carlo degrades it; its declared default is the nominal rate
        assert rate == _value_or_declared(el.findtext("rate_limit") or "", systems)
        assert limits == (-20.0, 20.0)  # paper Table 2


def test_mimetic_network_takes_over_from_the_teacher(tmp_path, readers_agree) -> None:  # type: ignore[no-untyped-def]
    """Fig. 2: the rough network learns online beside the fuzzy teacher and takes command once
    its error has stayed under 2 % of the output range for 10 s; /V/controller shows when."""
    from coordland.log.reader import read_topic
    from coordland.runner import RunOptions, run_scenario

    sc = load_scenario(resolve_scenario_path(None, SCRIPTS), SCRIPTS)
    make = controller_factory("rmnc-mimetic", ControllerOptions())
    path = tmp_path / "mimetic.mcap"
    run_scenario(sc, make, "rmnc-mimetic", RunOptions(path, duration_s=40.0))
    for v in ("a1", "a2", "a3"):
        tel = read_topic(path, f"/{v}/controller")
        in_command = tel["rmnc_in_command"].astype(bool)
        assert not in_command.iloc[0]  # the teacher flies first
        assert in_command.iloc[-1]  # the network flies at the end
        t_over = float(tel["t_s"][in_command].min())
        assert 10.0 <= t_over <= 30.0
        late = tel[in_command]
        assert (late["nn_error_frac"] < 0.04).all()  # under the 2x hand-back factor
    readers_agree(path)  # the compiled reader's tables are the Python reader's (issue 11)


def test_smc_flare_loop_option_lands_the_team_in_calm_air(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The SMC's flare loop (``flare_gamma_direct``, on in the shipped file; docs/controllers.md): the default
    scenario in calm air, every vehicle inside the touchdown criteria, and the flare's γ command
    in the log is the references' γ_d of the same rows (the option acted)."""
    import json

    from coordland.controllers.smc.controller import DEFAULT_PARAMS
    from coordland.log.reader import read_topic
    from coordland.metrics import metrics_from_file
    from coordland.runner import RunOptions, run_scenario

    data = json.loads(DEFAULT_PARAMS.read_text(encoding="utf-8"))
    params = tmp_path / "smc_flare_gamma.json"
    params.write_text(json.dumps({**data, "flare_gamma_direct": True}), encoding="utf-8")
    sc = load_scenario(resolve_scenario_path(None, SCRIPTS), SCRIPTS)
    make = controller_factory("smc", ControllerOptions(params=params))
    path = tmp_path / "smc_fg.mcap"
    run_scenario(sc, make, "smc", RunOptions(path))
    m = metrics_from_file(path)
    assert all(v.landed for v in m.vehicles.values()), {
        k: v.touchdown for k, v in m.vehicles.items()
    }
    tel = read_topic(path, "/a1/controller").set_index("t_s")
    state = read_topic(path, "/a1/state").set_index("t_s")
    rows = state[(state["flare"] > 0.5) & (state["wow"] < 0.5)].index.intersection(tel.index)
    assert len(rows) > 40  # about 5 s of flare at 40 Hz
    s = state.loc[rows]
    got = tel.loc[rows, "gamma_c_deg"].to_numpy(dtype=float)
    assert np.array_equal(got, s["gamma_d_deg"].to_numpy(dtype=float))


@pytest.mark.parametrize("name", ["fuzzy", "smc"])
def test_thrust_stays_through_the_flare(name: str, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Regression (2026-12-16, sixth session): the flare used to run at idle thrust (the
    autothrottle's 30 ft retard, the SMC's ``flare_retard``), so the nozzle could not pitch the
    aircraft there (its moment is thrust x arm x sin(deflection): the authority goes with the
    thrust). Now, in the default scenario in calm air, each vehicle keeps at least half of its
    approach thrust until its wheels touch, and the team lands inside the criteria."""
    from coordland.log.reader import read_topic
    from coordland.metrics import metrics_from_file
    from coordland.runner import RunOptions, run_scenario

    sc = load_scenario(resolve_scenario_path(None, SCRIPTS), SCRIPTS)
    path = tmp_path / f"{name}.mcap"
    run_scenario(sc, controller_factory(name, ControllerOptions()), name, RunOptions(path))
    m = metrics_from_file(path)
    assert all(v.landed for v in m.vehicles.values())
    for vehicle in m.vehicles:
        s = read_topic(path, f"/{vehicle}/state")
        airborne = s[s["wow"] < 0.5]
        flare = airborne[airborne["flare"] > 0.5]
        assert len(flare) > 100  # the flare lasts several seconds at 40 Hz
        approach = airborne[
            (airborne["flare"] < 0.5) & (airborne["t_s"] > flare["t_s"].iloc[0] - 20.0)
        ]
        assert flare["thrust_lbs"].min() > 0.5 * approach["thrust_lbs"].mean(), vehicle


def _fuzzy_file(tmp_path, name: str, **augmentation: object):  # type: ignore[no-untyped-def]
    """The shipped fuzzy parameter file with its augmentation block changed, written to tmp."""
    import json

    data = json.loads((REPO_ROOT / "controllers" / "data" / "fuzzy_default.json").read_text())
    data["augmentation"].update(augmentation)
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(data))
    return path


def _mc_row(tmp_path, label: str, seed: int, runs: int, run: int, vehicle: str,  # type: ignore[no-untyped-def]
            params=None) -> dict[str, str]:  # fmt: skip
    """One vehicle's row of `coordland mc --runs RUNS --controller fuzzy --wind-max-kts 15
    --turbulence 3 --workers 2 --seed SEED` (issue 8's campaign, its first RUNS runs)."""
    import csv

    from coordland.cli import main

    out = tmp_path / label
    extra = [] if params is None else ["--params", str(params)]
    code = main(
        ["mc", "--runs", str(runs), "--controller", "fuzzy", "--wind-max-kts", "15",
         "--turbulence", "3", "--workers", "2", "--seed", str(seed), "--out", str(out),
         "--no-progress", *extra]
    )  # fmt: skip
    assert code in (0, 1)  # 1: a landing outside the criteria
    with open(out / "mc_runs.csv") as f:
        rows = [r for r in csv.DictReader(f) if r["run"] == str(run) and r["vehicle"] == vehicle]
    return rows[0]


def test_the_fuzzy_damper_has_the_authority_to_stop_a_pitch_oscillation_in_the_flare(
    tmp_path,  # type: ignore[no-untyped-def]
) -> None:
    """The story (seventh session): in `coordland mc --runs 10 --controller fuzzy
    --wind-max-kts 15 --turbulence 3 --seed 75`, run 2's a1 met a pitch oscillation in the flare
    (q +12 -> -20 deg/s, θ 7.5 -> -4.5°) and crashed at 12.1 ft/s: the pitch damper's share,
    k_q q = 0.7 x 20 = 14°, was pinned at its 5° bound. With the bound at 8°
    (controllers/data/fuzzy_default.json) a1 lands; in calm air the bound is never reached.
    Since the tenth session's guidance fixes that draw flies another path and lands with either
    bound, so the oscillation is started here on purpose: calm air and one 15 kt updraft
    (a 1.2 s 1-cosine gust) 3 s before touchdown. With the 5° bound the damper sits on it for
    over a second, q swings ±20 deg/s and a1 lands hard; with 8° it lands. Both arms fly
    without the lift loop (eighth session), as the story did."""
    import csv

    from coordland.cli import main

    no_lift = ["damper", "integral", "alpha_filter"]
    rows = {}
    for label, extra in (("bound5", {"damper_limit_deg": 5.0}), ("bound8", {})):
        params = _fuzzy_file(tmp_path, label, enabled=no_lift, **extra)
        campaign = tmp_path / f"{label}.toml"
        campaign.write_text(
            '[campaign]\nscenario = "three_ship"\ncontrollers = ["fuzzy"]\nruns = 1\n'
            f'seed = 2\nparams = {{ fuzzy = "{params}" }}\n\n[dispersions]\n'
            "gust_vertical_kts = -15.0\ngust_start_s = 203.5\ngust_length_s = 1.2\n",
            encoding="utf-8",
        )
        out = tmp_path / label
        code = main(["mc", "--campaign", str(campaign), "--workers", "1", "--out", str(out),
                     "--no-progress"])  # fmt: skip
        assert code in (0, 1)  # 1: a landing outside the criteria
        with open(out / "mc_runs.csv") as f:
            rows[label] = next(r for r in csv.DictReader(f) if r["vehicle"] == "a1")
        from coordland.log.reader import read_topic

        tel = read_topic(out / rows[label]["log"], "/a1/controller")
        rows[label]["damper_max"] = float(tel["damper_deg"].abs().max())
    assert rows["bound5"]["landed"] == "False" and float(rows["bound5"]["sink_rate_fps"]) > 6.5
    assert rows["bound5"]["damper_max"] == pytest.approx(5.0)
    assert rows["bound8"]["landed"] == "True" and float(rows["bound8"]["sink_rate_fps"]) < 6.0


def test_the_lift_loop_holds_the_lift_through_a_horizontal_gust_in_the_flare(
    tmp_path,  # type: ignore[no-untyped-def]
) -> None:
    """The story (eighth session): in the same campaign with `--seed 84`, run 3's a2 floated
    for 2 s in the flare as a gust raised its airspeed from 115 to 124 kt, fell 2.4 ft behind
    its profile, and when the gust reversed (120 -> 107 kt in 0.6 s) it sank to 7.1 ft/s at
    touchdown. The lift loop (augmentation ``lift``: α_d offset by (α_trim - α_0)(q̄_ref / q̄ - 1))
    keeps the lift, and so the sink rate, from following the airspeed; a2 lands below 6 ft/s."""
    no_lift = _fuzzy_file(tmp_path, "no_lift", enabled=["damper", "integral", "alpha_filter"])
    without = _mc_row(tmp_path, "without", 84, 4, 3, "a2", no_lift)
    shipped = _mc_row(tmp_path, "shipped", 84, 4, 3, "a2")
    assert float(without["sink_rate_fps"]) > 6.5
    assert shipped["landed"] == "True" and float(shipped["sink_rate_fps"]) < 6.0


def test_in_a_headwind_the_references_are_the_path_over_the_ground(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """Regression (2026-12-17, tenth session), two references that mixed the air and the
    ground path, flown in a steady 15 kt headwind (fuzzy, the default scenario):

    * γ_d was asin(ḣ_d / V_true), an air-path angle, while JSBSim's flight-path/gamma-deg, what
      every controller compares it with, is atan(ḣ / V_g), the path over the ground
      (tests/sim/test_aircraft.py::test_jsbsim_gamma_is_the_ground_path_angle_not_the_air_path_angle).
      On the glide path (ḣ = ḣ_d) the fuzzy controller read a steady γ error of -0.34° that was
      not there. Now γ_d = atan(ḣ_d / V_g): its e_γ is what its e_ḣ is, a few thousandths.
    * The glide slope's feed-forward was -V_true sin γ_gs, 1.3 ft/s steeper than the
      -V_x tan γ_gs (V_x the ground speed along the lane) that holds a path fixed over the
      ground; the guidance's k_h = 0.1 /s turned it into a steady 12-14 ft below the glide
      slope. Now every vehicle holds it within a foot."""
    from coordland.log.reader import read_topic
    from coordland.montecarlo.inject import wind_ned_fps
    from coordland.runner import RunOptions, run_scenario

    sc = load_scenario(resolve_scenario_path(None, SCRIPTS), SCRIPTS)
    north, east = wind_ned_fps(15.0, sc.runway.heading_deg)  # from straight ahead
    wind = (("atmosphere/wind-north-fps", north), ("atmosphere/wind-east-fps", east))
    path = tmp_path / "fuzzy_headwind.mcap"
    make = controller_factory("fuzzy", ControllerOptions())
    run_scenario(sc, make, "fuzzy", RunOptions(path, properties=wind))
    for vehicle in ("a1", "a2", "a3"):
        state = read_topic(path, f"/{vehicle}/state").set_index("t_s")
        tel = read_topic(path, f"/{vehicle}/controller").set_index("t_s")
        rows = state.index[(state.index > 100.0) & (state["flare"] < 0.5)].intersection(tel.index)
        assert len(rows) > 2000, "the glide slope, long before the flare"
        s = state.loc[rows]
        descending = s["hdot_cmd_fps"] < -5.0
        assert descending.mean() > 0.9
        air = np.degrees(np.arcsin(s["hdot_cmd_fps"] / s["vt_fps"]))
        # the old reference's mismatch at this wind on the -3° path
        assert (s["gamma_deg"] - air)[descending].median() < -0.25
        e_gamma = tel.loc[rows, "e_gamma_deg"].abs()
        assert e_gamma.median() < 0.02 and e_gamma.quantile(0.95) < 0.05
        # on the glide slope: its height, not 13 ft below it
        assert abs((s["h_agl_ft"] - s["h_ref_ft"]).median()) < 1.5
