"""The ce500tvc vehicle: it loads, its coefficients and interface properties exist, it trims at
the approach ICs, and its pitch effectors (TVC and elevator) act with the right sign and size.

JSBSim's own checks are the model: every aircraft loads, properties are read back from the
loaded model, physics is checked against a closed-form prediction with a stated tolerance.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import jsbsim
import pytest

from coordland import props

ROOT = Path(__file__).resolve().parents[2]
AIRCRAFT_DIRS = sorted(p for p in (ROOT / "aircraft").iterdir() if (p / f"{p.name}.xml").is_file())
LANES = ("a1", "a2", "a3")

#: The coefficient names of the paper's Eq. 5-6 (docs/vehicle.md, "Property interface").
EQ56_COEFFICIENTS = (
    "CD0", "CD_alpha2", "CD_alpha", "CD_q",
    "CL0", "CL_alpha", "CL_q", "CL_de",
    "CY0", "CY_beta", "CY_p", "CY_r", "CY_da_alpha", "CY_da", "CY_dr_alpha", "CY_dr",
    "Cm0", "Cm_alpha", "Cm_q", "Cm_de",
    "Cl_alpha", "Cl_beta", "Cl_p", "Cl_r", "Cl_da_alpha", "Cl_da", "Cl_dr_alpha", "Cl_dr",
    "Cn_alpha", "Cn_beta", "Cn_p", "Cn_r", "Cn_da_alpha", "Cn_da", "Cn_dr_alpha", "Cn_dr",
)  # fmt: skip


def new_fdm() -> jsbsim.FGFDMExec:
    fdm = jsbsim.FGFDMExec(root_dir=str(ROOT))
    fdm.set_debug_level(0)
    return fdm


def trimmed_on_approach(lane: str = "a1") -> jsbsim.FGFDMExec:
    """The vehicle at aircraft/ce500tvc/approach_<lane>_init.xml after a full trim (autoland off)."""
    fdm = new_fdm()
    assert fdm.load_model("ce500tvc")
    assert fdm.load_ic(f"approach_{lane}_init", True)
    fdm.run_ic()
    fdm.do_trim(1)
    return fdm


def props_names() -> list[str]:
    names = [v for k, v in vars(props).items() if k.isupper() and isinstance(v, str)]
    return names + [props.thrust_lbs(0), props.thrust_lbs(1)]


@pytest.mark.sim
@pytest.mark.parametrize("folder", AIRCRAFT_DIRS, ids=lambda p: p.name)
def test_every_aircraft_loads(folder: Path) -> None:
    fdm = new_fdm()
    assert fdm.load_model(folder.name) is True


@pytest.mark.sim
def test_eq56_coefficients_read_back_as_declared() -> None:
    """Every Eq. 5-6 coefficient is a property of the loaded model with its XML value."""
    aero = ET.parse(ROOT / "aircraft" / "ce500tvc" / "ce500tvc.xml").getroot().find("aerodynamics")
    assert aero is not None
    declared = {
        el.text.strip(): float(el.attrib["value"]) for el in aero.findall("property") if el.text
    }
    fdm = new_fdm()
    assert fdm.load_model("ce500tvc")
    pm = fdm.get_property_manager()
    for name in EQ56_COEFFICIENTS:
        path = f"aero/coefficients/{name}"
        assert path in declared, path
        assert pm.hasNode(path), path
        assert fdm[path] == pytest.approx(declared[path], abs=1e-12)
    # the design-model geometry is readable too
    assert fdm["metrics/Sw-sqft"] == pytest.approx(24.2 / 0.3048**2, rel=1e-6)
    assert fdm["metrics/cbarw-ft"] == pytest.approx(2.022 / 0.3048, rel=1e-6)
    assert fdm["propulsion/tvc/x-arm-ft"] == pytest.approx(4.50 / 0.3048, rel=1e-4)


@pytest.mark.sim
def test_total_coefficients_follow_eq56() -> None:
    """aero/coefficients/CL and Cm equal Eq. 5-6 evaluated from the state on approach."""
    fdm = trimmed_on_approach()
    for _ in range(60):
        fdm.run()
    c = {n: fdm[f"aero/coefficients/{n}"] for n in EQ56_COEFFICIENTS}
    a, qh, de = fdm["aero/alpha-rad"], fdm["aero/coefficients/q-hat"], fdm["fcs/elevator-pos-rad"]
    assert qh == pytest.approx(
        fdm["velocities/q-aero-rad_sec"] * fdm["metrics/cbarw-ft"] / (2 * fdm["velocities/vt-fps"]),
        rel=1e-3,  # JSBSim's ci2vel uses the airspeed of its own evaluation
    )
    cl = c["CL0"] + c["CL_alpha"] * a + c["CL_q"] * qh + c["CL_de"] * de
    cd = c["CD0"] + c["CD_alpha2"] * a * a + c["CD_alpha"] * a + c["CD_q"] * qh
    cm = c["Cm0"] + c["Cm_alpha"] * a + c["Cm_q"] * qh + c["Cm_de"] * de
    assert fdm["aero/coefficients/CL"] == pytest.approx(cl, rel=1e-9)
    assert fdm["aero/coefficients/CD"] == pytest.approx(cd, rel=1e-9)
    assert fdm["aero/coefficients/Cm"] == pytest.approx(cm, rel=1e-9, abs=1e-12)
    qs = fdm["aero/qbar-psf"] * fdm["metrics/Sw-sqft"]
    assert fdm["aero/force/lift-lbs"] == pytest.approx(qs * cl, rel=1e-9)


@pytest.mark.sim
def test_every_props_name_exists_after_loading() -> None:
    fdm = new_fdm()
    assert fdm.load_model("ce500tvc")
    pm = fdm.get_property_manager()
    missing = [n for n in props_names() if not pm.hasNode(n)]
    assert missing == []


@pytest.mark.sim
@pytest.mark.parametrize("lane", LANES)
def test_full_trim_at_the_approach_ic(lane: str) -> None:
    """fdm.do_trim(1) succeeds at 1200/1800/2400 ft, 120 KCAS, level."""
    fdm = trimmed_on_approach(lane)
    assert fdm["simulation/trim-completed"] == 1.0
    assert fdm["velocities/vc-kts"] == pytest.approx(120.0, abs=0.05)
    assert abs(fdm["velocities/h-dot-fps"]) < 0.05
    assert abs(fdm["accelerations/udot-ft_sec2"]) < 1e-3
    assert abs(fdm["accelerations/wdot-ft_sec2"]) < 1e-3
    assert abs(fdm["accelerations/qdot-rad_sec2"]) < 1e-4
    assert 0.2 < fdm["fcs/throttle-pos-norm[0]"] < 0.95
    assert -10.0 < fdm["fcs/elevator-pos-deg"] < 0.0
    # the trim holds: 5 s later the state has not drifted (autoland off)
    h0 = fdm["position/h-sl-ft"]
    for _ in range(600):
        fdm.run()
    assert abs(fdm["position/h-sl-ft"] - h0) < 2.0
    assert fdm["velocities/vc-kts"] == pytest.approx(120.0, abs=0.5)


@pytest.mark.sim
@pytest.mark.parametrize("tvc_deg", [-15.0, 10.0, 20.0])
def test_tvc_pitching_moment_matches_thrust_arm_geometry(tvc_deg: float) -> None:
    """M_prop = -T (l sin dT + z_e cos dT) within 2 %; dT > 0 is nose-down."""
    fdm = trimmed_on_approach()
    fdm["ap/pitch-mode"] = 1
    fdm["fcs/ext/elevator-cmd-deg"] = fdm["fcs/elevator-pos-deg"]
    fdm["fcs/ext/tvc-cmd-deg"] = tvc_deg
    for _ in range(180):  # 1.5 s: the actuator reaches the command
        fdm.run()
    assert fdm["fcs/tvc-pos-deg"] == pytest.approx(tvc_deg, abs=0.05)
    d = math.radians(fdm["fcs/tvc-pos-deg"])
    assert fdm["propulsion/engine[0]/pitch-angle-rad"] == pytest.approx(d, rel=1e-9)
    thrust = fdm[props.thrust_lbs(0)] + fdm[props.thrust_lbs(1)]
    arm, z_e = fdm["propulsion/tvc/x-arm-ft"], fdm["propulsion/tvc/z-above-cg-ft"]
    predicted = -thrust * (arm * math.sin(d) + z_e * math.cos(d))
    assert fdm["moments/m-prop-lbsft"] == pytest.approx(predicted, rel=0.02)
    # the vectoring part alone, against the undeflected thrust line
    vectoring = fdm["moments/m-prop-lbsft"] + thrust * z_e
    assert math.copysign(1.0, vectoring) == -math.copysign(1.0, tvc_deg)
    assert vectoring == pytest.approx(
        -thrust * (arm * math.sin(d) + z_e * (math.cos(d) - 1)), rel=0.02
    )


@pytest.mark.sim
def test_positive_elevator_pitches_nose_down() -> None:
    """Trailing edge down (de > 0) gives a nose-down aerodynamic moment: Cm_de < 0."""
    fdm = trimmed_on_approach()
    assert fdm["aero/coefficients/Cm_de"] < 0
    m_trim = fdm["moments/m-aero-lbsft"]
    fdm["ap/pitch-mode"] = 1
    fdm["fcs/ext/tvc-cmd-deg"] = 0.0
    fdm["fcs/ext/elevator-cmd-deg"] = fdm["fcs/elevator-pos-deg"] + 3.0
    for _ in range(12):  # 0.1 s: the surface moves, the attitude has not yet
        fdm.run()
    assert fdm["moments/m-aero-lbsft"] < m_trim - 500.0
    for _ in range(48):
        fdm.run()
    assert fdm["velocities/q-rad_sec"] < -0.01


@pytest.mark.sim
def test_full_trim_on_the_glide_slope_at_approach_speed() -> None:
    """115 KCAS on a 3 deg descent: the state the autoland flies most of the approach in."""
    fdm = new_fdm()
    assert fdm.load_model("ce500tvc")
    assert fdm.load_ic("approach_a2_init", True)
    fdm["ic/vc-kts"] = 115.0
    fdm["ic/gamma-deg"] = -3.0
    fdm.run_ic()
    fdm.do_trim(1)
    assert fdm["flight-path/gamma-deg"] == pytest.approx(-3.0, abs=0.01)
    assert 2.0 < fdm["aero/alpha-deg"] < 6.0
    assert 0.1 < fdm["fcs/throttle-pos-norm"] < 0.8
    assert -5.0 < fdm["fcs/elevator-pos-deg"] < 0.0


@pytest.mark.sim
def test_jsbsim_gamma_is_the_ground_path_angle_not_the_air_path_angle() -> None:
    # The story (docs/controllers.md, "Ninth session"): the references make γ_d from ḣ_d and
    # the true airspeed, asin(ḣ_d / V_t), and the controllers compare it with JSBSim's
    # flight-path/gamma-deg. In wind those are different angles: JSBSim's is atan(ḣ / V_g),
    # the path over the ground. This pins JSBSim's side, so that the reference can be made
    # to match it (and a JSBSim that changed its definition would be noticed here).
    fdm = new_fdm()
    assert fdm.load_model("ce500tvc")
    fdm["ic/h-sl-ft"], fdm["ic/vc-kts"], fdm["ic/gamma-deg"] = 1000.0, 115.0, -3.0
    fdm.run_ic()
    psi = math.radians(fdm["attitude/psi-deg"])
    headwind_fps = 25.0  # about 15 kt, the campaigns' largest mean wind
    fdm["atmosphere/wind-north-fps"] = -headwind_fps * math.cos(psi)
    fdm["atmosphere/wind-east-fps"] = -headwind_fps * math.sin(psi)
    for _ in range(12):  # a tenth of a second: the wind is in the state, the attitude not yet moved
        fdm.run()
    hdot, vt, vg = fdm["velocities/h-dot-fps"], fdm["velocities/vt-fps"], fdm["velocities/vg-fps"]
    gamma = fdm["flight-path/gamma-deg"]
    assert hdot < -5.0 and vg < vt - 20.0
    assert gamma == pytest.approx(math.degrees(math.atan2(hdot, vg)), abs=1e-6)
    air = math.degrees(math.asin(hdot / vt))
    assert abs(gamma - air) > 0.2  # 0.36°: 11 % of the path angle at this wind
