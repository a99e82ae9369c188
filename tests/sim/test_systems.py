"""Component tests of the system files in systems/, one fixture aircraft each.

JSBSim's style: a minimal fixture airframe (tests/fixtures/aircraft/fixture_<system>/, made by
tests/fixtures/make_fixtures.py) loads ONE system file plus stubs for the properties it reads
from the other systems; the test sets the inputs, runs, and checks the outputs against the
law written in the system file's header. Expected values are computed from the gains the
loaded model reports, so a retuned gain does not break a test, a wrong law does.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path
from types import ModuleType

import jsbsim
import pytest

ROOT = Path(__file__).resolve().parents[2]
DT_S = 1.0 / 120.0
TAN3 = math.tan(math.radians(3.0))


def _lane_geometry() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "lane_geometry", ROOT / "tests" / "fixtures" / "lane_geometry.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["lane_geometry"] = module  # dataclasses resolve their module by name
    spec.loader.exec_module(module)
    return module


geo = _lane_geometry()


def fixture(system: str, ic: dict[str, float], inputs: dict[str, float] | None = None):
    """Load fixture_<system>, set the IC and inputs, run the IC (the FCS runs once)."""
    fdm = jsbsim.FGFDMExec(root_dir=str(ROOT))
    fdm.set_debug_level(0)
    ok = fdm.load_model_with_paths(
        f"fixture_{system}", "tests/fixtures/aircraft", "tests/fixtures/engine", "systems"
    )
    assert ok is True
    fdm.set_dt(DT_S)
    for name, value in ic.items():
        fdm[name] = value
    for name, value in (inputs or {}).items():
        fdm[name] = value
    fdm.run_ic()
    return fdm


AIRBORNE = {
    "ic/h-sl-ft": 1000.0,
    "ic/vt-kts": 115.0,
    "ic/lat-geod-deg": 52.05,
    "ic/long-gc-deg": 4.15,
    "ic/psi-true-deg": 240.0,
}
ON_GROUND = {
    "ic/h-agl-ft": 3.25,  # wheels (1 m below the CG) just touching
    "ic/vt-kts": 0.0,
    "ic/lat-geod-deg": 52.0,
    "ic/long-gc-deg": 4.0,
    "ic/psi-true-deg": 240.0,
}


def run_for(fdm: jsbsim.FGFDMExec, seconds: float) -> None:
    for _ in range(round(seconds / DT_S)):
        assert fdm.run()


# --- constant_mass --------------------------------------------------------------------------


def burn(system: str) -> tuple[float, float]:
    """Thrust and fuel used after 2 s at full throttle on fixture_<system>."""
    fdm = fixture(system, AIRBORNE)
    fdm["fcs/throttle-cmd-norm[0]"] = 1.0
    fdm["propulsion/engine[0]/set-running"] = 1
    m0 = fdm["propulsion/tank[0]/contents-lbs"]
    run_for(fdm, 2.0)
    return fdm["propulsion/engine[0]/thrust-lbs"], m0 - fdm["propulsion/tank[0]/contents-lbs"]


@pytest.mark.sim
def test_constant_mass_freezes_the_fuel() -> None:
    # propulsion/fuel_freeze is write-only in JSBSim (it reads 0): check its effect
    thrust, used = burn("constant_mass")
    assert thrust > 100.0
    assert used == 0.0
    # control: the same airframe without the system burns fuel
    thrust, used = burn("runway_geometry")
    assert thrust > 100.0
    assert used > 0.01


# --- runway_geometry ------------------------------------------------------------------------


def geometry_at(lat_deg: float, lon_deg: float, psi_deg: float = 240.0) -> jsbsim.FGFDMExec:
    ic = dict(AIRBORNE, **{"ic/lat-geod-deg": lat_deg, "ic/long-gc-deg": lon_deg})
    ic["ic/psi-true-deg"] = psi_deg
    return fixture(
        "runway_geometry",
        ic,
        {
            "ap/runway/threshold-lat-deg": 52.0,
            "ap/runway/threshold-lon-deg": 4.0,
            "ap/runway/heading-deg": 240.0,
            "ap/runway/elevation-ft": 12.0,
        },
    )


@pytest.mark.sim
@pytest.mark.parametrize(
    ("x_m", "y_m"),
    [(-12000.0, 0.0), (-15000.0, 250.0), (-3000.0, -250.0), (400.0, 3.0), (9000.0, -9000.0)],
)
def test_runway_geometry_matches_the_tangent_plane(x_m: float, y_m: float) -> None:
    lat, lon = geo.latlon_at(x_m, y_m, 52.0, 4.0, 240.0)
    fdm = geometry_at(lat, lon)
    lat_j, lon_j = fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"]
    x, y = fdm["ap/runway/along-track-m"], fdm["ap/runway/cross-track-m"]
    # 1) the XML implements the documented formula
    xf, yf = geo.lane_xy_m(lat_j, lon_j, 52.0, 4.0, 240.0)
    assert x == pytest.approx(xf, abs=1e-3)
    assert y == pytest.approx(yf, abs=1e-3)
    # 2) the formula is within the documented error of the exact WGS-84 tangent plane
    e, n = geo.enu_exact_m(lat_j, lon_j, 52.0, 4.0)
    psi = math.radians(240.0)
    xe, ye = n * math.cos(psi) + e * math.sin(psi), -n * math.sin(psi) + e * math.cos(psi)
    distance = math.hypot(xe, ye)
    assert math.hypot(x - xe, y - ye) <= 0.2 * (distance / 15000.0) ** 2 + 1e-4
    # heights relative to the threshold elevation, and of the wheels
    assert fdm["ap/runway/height-ft"] == pytest.approx(fdm["position/h-sl-ft"] - 12.0, abs=1e-9)
    assert fdm["ap/runway/gear-height-ft"] == pytest.approx(
        fdm["ap/runway/height-ft"] - fdm["ap/runway/cg-over-gear-ft"], abs=1e-9
    )


@pytest.mark.sim
def test_runway_geometry_track_and_heading_errors_include_convergence() -> None:
    lane = geo.default_lanes()[1]  # a2: 12 km out, 0.119 deg of meridian convergence
    fdm = geometry_at(lane.start_lat_deg, lane.start_lon_deg, lane.start_psi_true_deg + 5.0)
    assert fdm["ap/runway/convergence-deg"] == pytest.approx(
        geo.convergence_deg(fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"], 4.0),
        abs=1e-9,
    )
    assert fdm["ap/runway/heading-error-deg"] == pytest.approx(5.0, abs=1e-6)
    assert fdm["ap/runway/track-error-deg"] == pytest.approx(5.0, abs=1e-3)  # no wind
    assert fdm["ap/runway/along-speed-fps"] == pytest.approx(
        fdm["velocities/vg-fps"] * math.cos(math.radians(5.0)), rel=1e-6
    )
    # wrap to (-180, 180]
    fdm = geometry_at(lane.start_lat_deg, lane.start_lon_deg, 240.0 + 179.0 + 0.1196 + 3.0)
    assert fdm["ap/runway/heading-error-deg"] == pytest.approx(-178.0, abs=0.01)


# --- actuators ------------------------------------------------------------------------------


def actuators(mode: int) -> jsbsim.FGFDMExec:
    fdm = fixture("actuators", AIRBORNE, {"ap/pitch-mode": mode})
    return fdm


@pytest.mark.sim
@pytest.mark.parametrize(
    ("channel", "cmd", "limit_deg", "rate_deg_s"),
    [
        ("elevator", "fcs/ext/elevator-cmd-deg", 20.0, 40.0),
        ("tvc", "fcs/ext/tvc-cmd-deg", 20.0, 30.0),
        ("aileron", "ap/aileron-cmd-deg", 20.0, 40.0),
        ("rudder", "ap/rudder-cmd-deg", 25.0, 40.0),
    ],
)
def test_actuator_position_and_rate_limits(
    channel: str, cmd: str, limit_deg: float, rate_deg_s: float
) -> None:
    fdm = actuators(mode=1)
    pos = f"fcs/{channel}-pos-deg"
    history = [fdm[pos]]
    for target in (60.0, -60.0, 0.0):
        fdm[cmd] = target
        for _ in range(round(4.0 / DT_S)):
            fdm.run()
            history.append(fdm[pos])
    assert max(history) == pytest.approx(limit_deg, abs=1e-6)
    assert min(history) == pytest.approx(-limit_deg, abs=1e-6)
    rates = [abs(b - a) / DT_S for a, b in zip(history, history[1:], strict=False)]
    assert max(rates) <= rate_deg_s * (1 + 1e-9)
    assert max(rates) >= 0.9 * rate_deg_s  # the rate limit is what binds on a big step
    assert abs(history[-1]) < 1e-3  # no wind-up beyond the position limit


@pytest.mark.sim
@pytest.mark.parametrize(("channel", "cmd", "c1"), [("elevator", "fcs/ext/elevator-cmd-deg", 20.0),
                                                      ("tvc", "fcs/ext/tvc-cmd-deg", 10.0)])  # fmt: skip
def test_actuator_small_step_is_a_first_order_lag(channel: str, cmd: str, c1: float) -> None:
    """c1/(s + c1), discretised by JSBSim with the bilinear (Tustin) rule."""
    fdm = actuators(mode=1)
    fdm[cmd] = 0.1  # small enough that the rate limit does not bind
    ca = c1 * DT_S / (2.0 + c1 * DT_S)
    cb = (2.0 - c1 * DT_S) / (2.0 + c1 * DT_S)
    y, u_prev = 0.0, 0.0
    for _ in range(round(3.0 / c1 / DT_S)):
        fdm.run()
        y = ca * (0.1 + u_prev) + cb * y
        u_prev = 0.1
        assert fdm[f"fcs/{channel}-pos-deg"] == pytest.approx(y, rel=1e-6)
    # and the continuous lag within a few per cent after one time constant
    assert y == pytest.approx(0.1 * (1 - math.exp(-3.0)), rel=0.03)


@pytest.mark.sim
def test_actuator_pitch_mode_switch_and_tvc_outputs() -> None:
    fdm = actuators(mode=0)
    fdm["fcs/ext/elevator-cmd-deg"] = 7.0
    fdm["fcs/ext/tvc-cmd-deg"] = 7.0
    fdm["fcs/pitch-trim-cmd-norm"] = -0.1
    fdm["ap/elevator-cmd-deg"] = 1.5
    run_for(fdm, 2.0)
    # baseline: elevator = 20 (cmd-norm + pitch-trim) + ap, TVC held at 0
    assert fdm["fcs/elevator-pos-deg"] == pytest.approx(-0.5, abs=1e-6)
    assert fdm["fcs/elevator-pos-rad"] == pytest.approx(math.radians(-0.5), abs=1e-8)
    assert fdm["fcs/tvc-pos-deg"] == pytest.approx(0.0, abs=1e-9)
    fdm["ap/pitch-mode"] = 1
    run_for(fdm, 2.0)
    assert fdm["fcs/elevator-pos-deg"] == pytest.approx(7.0, abs=1e-6)
    assert fdm["fcs/tvc-pos-deg"] == pytest.approx(7.0, abs=1e-6)
    for i in (0, 1):
        assert fdm[f"propulsion/engine[{i}]/pitch-angle-rad"] == pytest.approx(
            math.radians(7.0), abs=1e-9
        )
    # pilot sense: positive stick/pedal gives negative (Delft) aileron and rudder angles
    fdm["fcs/aileron-cmd-norm"] = 0.5
    fdm["fcs/rudder-cmd-norm"] = 0.5
    fdm["ap/aileron-cmd-deg"] = 0.0
    fdm["ap/rudder-cmd-deg"] = 0.0
    run_for(fdm, 2.0)
    assert fdm["fcs/aileron-pos-deg"] == pytest.approx(-10.0, abs=1e-6)
    assert fdm["fcs/rudder-pos-deg"] == pytest.approx(-12.5, abs=1e-6)
    assert fdm["fcs/rudder-pos-rad"] == pytest.approx(math.radians(-12.5), abs=1e-8)


# --- autothrottle ---------------------------------------------------------------------------


def autothrottle(engage: float) -> jsbsim.FGFDMExec:
    values = {"ap/autoland-engage": engage, "ap/runway/gear-height-ft": 500.0}
    fdm = fixture("autothrottle", dict(AIRBORNE, **{"ic/vc-kts": 110.0}), values)
    for i in (0, 1):
        fdm[f"propulsion/engine[{i}]/set-running"] = 1
    fdm["simulation/models/FGPropagate/enabled"] = 0  # hold the state: vc stays as set
    return fdm


@pytest.mark.sim
def test_autothrottle_disengaged_passes_each_throttle_through() -> None:
    fdm = autothrottle(0.0)
    fdm["fcs/throttle-cmd-norm[0]"] = 0.3
    fdm["fcs/throttle-cmd-norm[1]"] = 0.6
    run_for(fdm, 0.3)  # rate limit 0.5/s: not there yet
    assert fdm["fcs/throttle-pos-norm[1]"] == pytest.approx(0.15, abs=0.01)
    run_for(fdm, 1.5)
    assert fdm["fcs/throttle-pos-norm[0]"] == pytest.approx(0.3, abs=1e-9)
    assert fdm["fcs/throttle-pos-norm[1]"] == pytest.approx(0.6, abs=1e-9)
    assert fdm["ap/autothrottle/integral-norm"] == 0.0


@pytest.mark.sim
def test_autothrottle_law_windup_hold_and_retard() -> None:
    fdm = autothrottle(1.0)
    fdm["fcs/throttle-cmd-norm[0]"] = 0.2
    fdm["ap/speed-cmd-kts"] = fdm["velocities/vc-kts"] + 2.0  # small error: linear range
    fdm.run()
    kp, ki = fdm["ap/autothrottle/kp-per-kt"], fdm["ap/autothrottle/ki-per-kt-s"]
    e = fdm["ap/autothrottle/speed-error-kts"]
    total = 0.2 + kp * e + fdm["ap/autothrottle/integral-norm"]
    assert fdm["ap/autothrottle/sum-norm"] == pytest.approx(total, abs=1e-9)
    i0 = fdm["ap/autothrottle/integral-norm"]
    expected = i0
    for _ in range(120):
        fdm.run()  # the fixture has no aerodynamics: vc drifts, so integrate e as it is
        expected += ki * fdm["ap/autothrottle/speed-error-kts"] * DT_S
    assert fdm["ap/autothrottle/integral-norm"] == pytest.approx(expected, rel=1e-6)
    # far too slow: the sum saturates above 1, the integrator holds, the throttle is 1
    fdm["ap/speed-cmd-kts"] = fdm["velocities/vc-kts"] + 40.0
    run_for(fdm, 0.1)
    held = fdm["ap/autothrottle/integral-norm"]
    run_for(fdm, 2.0)
    assert fdm["ap/autothrottle/sum-norm"] > 1.0
    assert fdm["ap/autothrottle/integral-norm"] == pytest.approx(held, abs=1e-12)
    assert fdm["fcs/throttle-pos-norm[0]"] == pytest.approx(1.0, abs=1e-9)
    assert fdm["fcs/throttle-pos-norm[1]"] == pytest.approx(1.0, abs=1e-9)
    # flare above the retard height: no retard; below it: idle at 0.5 /s
    fdm["ap/flare-active"] = 1.0
    fdm["ap/runway/gear-height-ft"] = fdm["ap/autothrottle/retard-height-ft"] + 5.0
    run_for(fdm, 0.5)
    assert fdm["fcs/throttle-pos-norm[0]"] == pytest.approx(1.0, abs=1e-9)
    fdm["ap/runway/gear-height-ft"] = fdm["ap/autothrottle/retard-height-ft"] - 1.0
    run_for(fdm, 1.0)
    assert fdm["fcs/throttle-pos-norm[0]"] == pytest.approx(0.5, abs=0.01)
    run_for(fdm, 1.5)
    assert fdm["fcs/throttle-pos-norm[0]"] == 0.0
    assert fdm["fcs/throttle-pos-norm[1]"] == 0.0
    # disengaging resets the integrator
    fdm["ap/autoland-engage"] = 0.0
    fdm.run()
    assert fdm["ap/autothrottle/integral-norm"] == 0.0


@pytest.mark.sim
def test_autothrottle_holds_the_speed_through_the_flare_and_idles_at_touchdown() -> None:
    """Regression (2026-12-16, sixth session): the shipped law retarded to idle at 30 ft of gear
    height in the flare, which cut the thrust (about 1000 to 130 lbf) and with it the
    thrust-vectoring nozzle's share of the pitch authority just as the flare needs it (the fuzzy
    map alone sank 5.2 ft/s at touchdown in calm air). Now the speed hold flies the flare down to
    the runway and the thrust goes to idle at touchdown."""
    fdm = autothrottle(1.0)
    assert fdm["ap/autothrottle/retard-height-ft"] == 0.0
    fdm["ap/speed-cmd-kts"] = fdm["velocities/vc-kts"] + 40.0  # the speed hold asks for full
    fdm["ap/flare-active"] = 1.0
    fdm["ap/runway/gear-height-ft"] = 0.5  # a few inches above the runway, still in the air
    run_for(fdm, 2.5)
    assert fdm["ap/autothrottle/retard"] == 0.0
    assert fdm["fcs/throttle-pos-norm[0]"] == pytest.approx(1.0, abs=1e-9)
    fdm["ap/touchdown"] = 1.0
    run_for(fdm, 2.5)  # 0.5 /s rate limit: from 1 to 0 in 2 s
    assert fdm["ap/autothrottle/retard"] == 1.0
    assert fdm["fcs/throttle-pos-norm[0]"] == 0.0
    assert fdm["fcs/throttle-pos-norm[1]"] == 0.0


@pytest.mark.sim
def test_autothrottle_external_mode_follows_the_controller_even_in_the_retard() -> None:
    """ap/throttle-mode = 1 (the sliding-mode controller's thrust F, paper Eq. 16): both
    throttles follow fcs/ext/throttle-cmd-norm through the 0.5 /s limiter, the speed hold's
    integrator is reset, and the flare retard does not override the controller."""
    fdm = autothrottle(1.0)
    fdm["ap/speed-cmd-kts"] = fdm["velocities/vc-kts"] + 40.0  # the speed hold would go to 1
    run_for(fdm, 1.0)
    assert fdm["ap/autothrottle/integral-norm"] > 0.0
    fdm["ap/throttle-mode"] = 1.0
    fdm["fcs/ext/throttle-cmd-norm"] = 0.3
    fdm["ap/flare-active"] = 1.0
    fdm["ap/runway/gear-height-ft"] = fdm["ap/autothrottle/retard-height-ft"] - 1.0
    run_for(fdm, 3.0)
    assert fdm["fcs/throttle-pos-norm[0]"] == pytest.approx(0.3, abs=1e-9)
    assert fdm["fcs/throttle-pos-norm[1]"] == pytest.approx(0.3, abs=1e-9)
    assert fdm["ap/autothrottle/integral-norm"] == 0.0
    fdm["ap/throttle-mode"] = 0.0  # handed back: the retard applies again
    run_for(fdm, 1.0)
    assert fdm["fcs/throttle-pos-norm[0]"] == 0.0


# --- lateral_hold ---------------------------------------------------------------------------


@pytest.mark.sim
def test_lateral_hold_airborne_law_and_signs() -> None:
    fdm = fixture(
        "lateral_hold", dict(AIRBORNE, **{"ic/phi-deg": 2.0}), {"ap/autoland-engage": 1.0}
    )
    fdm["ap/runway/cross-track-m"] = 10.0  # right of the centreline
    fdm["ap/runway/track-error-deg"] = 1.0  # tracking right of the lane heading
    fdm.run()
    ky, kchi = fdm["ap/lateral/k-y-deg-per-m"], fdm["ap/lateral/k-chi"]
    kphi, kp = fdm["ap/lateral/k-phi"], fdm["ap/lateral/k-p-s"]
    phi_c = max(-15.0, min(15.0, kchi * (-ky * 10.0 - 1.0)))
    assert phi_c < 0  # bank left, towards the centreline
    assert fdm["ap/lateral/phi-cmd-deg"] == pytest.approx(phi_c, abs=1e-9)
    da = -kphi * (phi_c - fdm["attitude/phi-deg"]) + kp * math.degrees(fdm["velocities/p-rad_sec"])
    assert fdm["ap/aileron-cmd-deg"] == pytest.approx(da, abs=1e-9)
    assert fdm["ap/aileron-cmd-deg"] > 0  # Delft sign: + rolls left
    assert fdm["fcs/steer-pos-deg[0]"] == 0.0
    # far off: bank limited to 15 deg
    fdm["ap/runway/cross-track-m"] = -500.0
    fdm.run()
    assert fdm["ap/lateral/phi-cmd-deg"] == pytest.approx(15.0, abs=1e-9)


@pytest.mark.sim
def test_lateral_hold_yaw_damper_ground_steering_and_disengage() -> None:
    fdm = fixture(
        "lateral_hold",
        dict(AIRBORNE, **{"ic/r-rad_sec": 0.05}),
        {"ap/autoland-engage": 1.0, "ap/touchdown": 0.0},
    )
    kr = fdm["ap/lateral/k-r-s"]
    fdm.run()
    r_deg = math.degrees(fdm["velocities/r-rad_sec"])
    assert r_deg > 0
    assert fdm["ap/rudder-cmd-deg"] == pytest.approx(kr * r_deg, rel=1e-9)  # + yaws left
    # on the ground: wings level, rudder and nose wheel towards the centreline
    fdm["ap/touchdown"] = 1.0
    fdm["ap/runway/cross-track-m"] = 2.0
    fdm["ap/runway/heading-error-deg"] = 0.5
    fdm.run()
    e_g = fdm["ap/lateral/k-y-ground-deg-per-m"] * 2.0 + 0.5
    assert fdm["ap/lateral/phi-cmd-deg"] == 0.0
    ks, krg = fdm["ap/lateral/k-steer-ground"], fdm["ap/lateral/k-rudder-ground"]
    assert fdm["fcs/steer-pos-deg[0]"] == pytest.approx(max(-5.0, -ks * e_g), abs=1e-9)
    assert fdm["fcs/steer-pos-deg[0]"] < 0  # steer left
    r_deg = math.degrees(fdm["velocities/r-rad_sec"])
    assert fdm["ap/rudder-cmd-deg"] == pytest.approx(kr * r_deg + krg * e_g, rel=1e-9)
    # disengaged: no autopilot outputs, the nose wheel follows the pilot
    fdm["ap/autoland-engage"] = 0.0
    fdm["fcs/steer-cmd-norm"] = 0.25
    fdm.run()
    assert fdm["ap/aileron-cmd-deg"] == 0.0 and fdm["ap/rudder-cmd-deg"] == 0.0
    assert fdm["fcs/steer-pos-deg[0]"] == pytest.approx(5.0, abs=1e-9)


# --- autoland -------------------------------------------------------------------------------


def autoland(ic: dict[str, float], inputs: dict[str, float]) -> jsbsim.FGFDMExec:
    return fixture("autoland", ic, dict({"ap/runway/along-speed-fps": 190.0}, **inputs))


@pytest.mark.sim
def test_autoland_glide_slope_command_and_its_clamps() -> None:
    fdm = autoland(AIRBORNE, {"ap/autoland-engage": 1.0, "ap/runway/gear-height-ft": 900.0})
    k = fdm["ap/glideslope/k-h-per-s"]
    for x_m, dh_ft in ((-5000.0, 0.0), (-5000.0, 20.0), (-5000.0, -20.0), (-5000.0, -400.0),
                       (-5000.0, 400.0)):  # fmt: skip
        h_gs = 50.0 - x_m / 0.3048 * TAN3
        fdm["ap/runway/along-track-m"] = x_m
        fdm["ap/runway/gear-height-ft"] = h_gs - dh_ft
        fdm.run()
        assert fdm["ap/glideslope-h-ft"] == pytest.approx(h_gs, abs=1e-6)
        expected = min(0.0, max(fdm["ap/glideslope/hdot-min-fps"], -190.0 * TAN3 + k * dh_ft))
        assert fdm["ap/hdot-cmd-fps"] == pytest.approx(expected, abs=1e-6)
    # 400 ft below the slope: hold altitude; 400 ft above: descend at hdot_min
    fdm["ap/runway/gear-height-ft"] = 50.0 + 5000.0 / 0.3048 * TAN3 - 400.0
    fdm.run()
    assert fdm["ap/hdot-cmd-fps"] == 0.0
    fdm["ap/runway/gear-height-ft"] = 50.0 + 5000.0 / 0.3048 * TAN3 + 400.0
    fdm.run()
    assert fdm["ap/hdot-cmd-fps"] == fdm["ap/glideslope/hdot-min-fps"]
    # external vertical command replaces the glide slope outside the flare
    fdm["ap/hdot-source"] = 1.0
    fdm["ap/ext/hdot-cmd-fps"] = -4.25
    fdm.run()
    assert fdm["ap/hdot-cmd-fps"] == -4.25


@pytest.mark.sim
@pytest.mark.parametrize("hdot_source", [0.0, 1.0])
def test_autoland_flare_latches_is_continuous_and_stays_internal(hdot_source: float) -> None:
    fdm = autoland(
        AIRBORNE,
        {
            "ap/autoland-engage": 1.0,
            "ap/hdot-source": hdot_source,
            "ap/ext/hdot-cmd-fps": -1.0,
            "ap/runway/gear-height-ft": 900.0,
        },
    )
    h_f, b = fdm["ap/flare/height-ft"], fdm["ap/flare/hdot-td-fps"]
    fdm["ap/runway/along-track-m"] = 100.0
    fdm["ap/runway/gear-height-ft"] = h_f + 0.5
    fdm.run()
    assert fdm["ap/flare-active"] == 0.0
    fdm["ap/runway/gear-height-ft"] = h_f - 1e-6
    fdm.run()
    assert fdm["ap/flare-active"] == 1.0
    tau = fdm["ap/flare/tau-s"]
    assert tau == pytest.approx(h_f / (190.0 * TAN3 + b), rel=1e-9)
    # continuity at entry: the flare command equals the glide-slope rate
    assert fdm["ap/hdot-cmd-fps"] == pytest.approx(-190.0 * TAN3, abs=1e-4)
    # the exponential law, with tau latched although the speed changes
    fdm["ap/runway/along-speed-fps"] = 150.0
    fdm["ap/runway/gear-height-ft"] = 10.0
    fdm.run()
    assert fdm["ap/flare/tau-s"] == tau
    assert fdm["ap/hdot-cmd-fps"] == pytest.approx(-10.0 / tau + b, abs=1e-9)
    # latched: climbing back above h_f does not end the flare; disengaging does
    fdm["ap/runway/gear-height-ft"] = 100.0
    fdm.run()
    assert fdm["ap/flare-active"] == 1.0
    fdm["ap/autoland-engage"] = 0.0
    fdm.run()
    assert fdm["ap/flare-active"] == 0.0


@pytest.mark.sim
def test_autoland_pitch_inner_loop_signs_and_integrator() -> None:
    fdm = autoland(
        AIRBORNE,
        {
            "ap/autoland-engage": 1.0,
            "ap/hdot-source": 1.0,
            "ap/ext/hdot-cmd-fps": 2.0,
            "ap/runway/gear-height-ft": 900.0,
        },
    )
    fdm["simulation/models/FGPropagate/enabled"] = 0  # hold the state
    fdm.run()
    e = fdm["ap/pitch/hdot-error-fps"]
    assert e == pytest.approx(2.0 - fdm["velocities/h-dot-fps"], abs=1e-9)
    assert e > 0
    # climb wanted: theta command above theta, elevator trailing edge up (negative)
    assert fdm["ap/pitch/theta-cmd-deg"] > fdm["attitude/theta-deg"]
    k_t, k_q = fdm["ap/pitch/k-theta"], fdm["ap/pitch/k-q-s"]
    law = -k_t * fdm["ap/pitch/theta-error-deg"] + k_q * math.degrees(fdm["velocities/q-rad_sec"])
    assert fdm["ap/elevator-cmd-deg"] == pytest.approx(law, abs=1e-9)
    assert fdm["ap/elevator-cmd-deg"] < 0
    i0 = fdm["ap/pitch/hdot-integral-deg"]
    fdm.run()
    ki = fdm["ap/pitch/ki-deg-per-ft"]
    assert fdm["ap/pitch/hdot-integral-deg"] - i0 == pytest.approx(
        ki * fdm["ap/pitch/hdot-error-fps"] * DT_S, rel=0.05
    )
    # anti-windup: a huge climb command clips theta_cmd at its maximum and holds the integral
    fdm["ap/ext/hdot-cmd-fps"] = 500.0
    run_for(fdm, 0.2)
    assert fdm["ap/pitch/theta-cmd-deg"] == fdm["ap/pitch/theta-max-deg"]
    held = fdm["ap/pitch/hdot-integral-deg"]
    run_for(fdm, 0.5)
    assert fdm["ap/pitch/hdot-integral-deg"] == held
    # disengaged: no elevator command, integrator reset
    fdm["ap/autoland-engage"] = 0.0
    fdm.run()
    assert fdm["ap/elevator-cmd-deg"] == 0.0
    assert fdm["ap/pitch/hdot-integral-deg"] == 0.0


@pytest.mark.sim
def test_autoland_touchdown_derotation_and_brakes() -> None:
    fdm = autoland(dict(ON_GROUND, **{"ic/theta-deg": 4.0}), {"ap/autoland-engage": 0.0})
    fdm["ap/runway/gear-height-ft"] = 0.0
    run_for(fdm, 0.5)
    assert fdm["gear/unit[1]/WOW"] == 1.0
    assert fdm["ap/touchdown"] == 0.0  # not engaged: nothing latches
    fdm["ap/autoland-engage"] = 1.0
    fdm.run()
    assert fdm["ap/touchdown"] == 1.0
    theta0 = fdm["ap/derotation/theta-cmd-deg"]
    run_for(fdm, 1.0)
    # the pitch command ramps down at 1.5 deg/s towards -1 deg
    assert theta0 - fdm["ap/derotation/theta-cmd-deg"] == pytest.approx(1.5, abs=0.05)
    assert fdm["ap/pitch/theta-cmd-deg"] == fdm["ap/derotation/theta-cmd-deg"]
    run_for(fdm, 6.0)
    assert fdm["ap/pitch/theta-cmd-deg"] == pytest.approx(fdm["ap/derotation/theta-target-deg"])
    assert fdm["gear/unit[0]/WOW"] == 1.0 and fdm["ap/nose-down"] == 1.0
    # brakes ramp to their command at 0.25 /s after the nose gear is down
    cmd = fdm["ap/brake/cmd-norm"]
    assert fdm["fcs/left-brake-cmd-norm"] == pytest.approx(cmd, abs=1e-9)
    assert fdm["fcs/right-brake-cmd-norm"] == pytest.approx(cmd, abs=1e-9)
    fdm["ap/autoland-engage"] = 0.0
    run_for(fdm, 0.4)
    assert fdm["ap/touchdown"] == 0.0
    assert fdm["fcs/left-brake-cmd-norm"] == pytest.approx(cmd - 0.1, abs=1e-6)
