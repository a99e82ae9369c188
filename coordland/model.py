"""The design model a controller or the allocator needs, read from the loaded aircraft.

The aircraft XML is the single source of truth: the aerodynamic coefficients are the
``aero/coefficients/*`` properties the XML declares (paper Eq. 5-6 form), geometry and inertia
come from JSBSim's own properties after loading, and the TVC nozzle geometry is the thruster
location in the XML relative to the CG. Nothing here is a second copy of a number.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coordland.errors import InputError

M_TO_FT = 1.0 / 0.3048
IN_TO_FT = 1.0 / 12.0
G_FPS2 = 32.174  # standard gravity, ft/s^2
COEFF_PREFIX = "aero/coefficients/"
#: Coefficients every design model uses (the XML may declare more).
REQUIRED = ("CL0", "CL_alpha", "CL_q", "CL_de", "Cm0", "Cm_alpha", "Cm_q", "Cm_de", "CD0")
_UNIT_TO_FT = {"M": M_TO_FT, "FT": 1.0, "IN": IN_TO_FT}


@dataclass(frozen=True, slots=True)
class VehicleModel:
    """Longitudinal design data of one loaded aircraft (JSBSim units: ft, slug, lbf, rad)."""

    name: str
    wing_area_ft2: float
    chord_ft: float
    mass_slug: float
    iyy_slugft2: float
    coefficients: dict[str, float]  # per rad; q terms per q̂ = q c̄ / (2 V)
    nozzle_arm_ft: float  # CG to nozzle exit, positive aft
    nozzle_z_above_ft: float  # nozzle exit above the CG, positive up
    n_engines: int
    elevator_limits_deg: tuple[float, float] = (-20.0, 20.0)  # from the actuator in systems/
    tvc_limits_deg: tuple[float, float] = (-20.0, 20.0)
    elevator_rate_dps: float = 40.0
    tvc_rate_dps: float = 30.0

    def coeff(self, name: str) -> float:
        return self.coefficients[name]


def _location_ft(el: ET.Element) -> tuple[float, float, float]:
    scale = _UNIT_TO_FT.get((el.get("unit") or "IN").upper())
    if scale is None:
        raise InputError(f"unsupported location unit {el.get('unit')!r}")
    return tuple(float((el.findtext(k) or "0").strip()) * scale for k in ("x", "y", "z"))  # type: ignore[return-value]


def thruster_locations_ft(aircraft_xml: Path) -> list[tuple[float, float, float]]:
    root = ET.parse(aircraft_xml).getroot()
    out = []
    for engine in root.findall("propulsion/engine"):
        loc = engine.find("thruster/location")
        if loc is None:
            raise InputError(f"{aircraft_xml}: an engine's thruster has no <location>")
        out.append(_location_ft(loc))
    return out


def declared_coefficients(aircraft_xml: Path) -> list[str]:
    root = ET.parse(aircraft_xml).getroot()
    names = []
    for el in root.iter("property"):
        text = (el.text or "").strip()
        if el.get("value") is not None and text.startswith(COEFF_PREFIX):  # declarations only
            names.append(text[len(COEFF_PREFIX) :])
    return names


#: The JSBSim actuator components of the two pitch-plane actuators (systems/actuators.xml).
ELEVATOR_ACTUATOR = "fcs/elevator/actuator"
TVC_ACTUATOR = "fcs/tvc/actuator"


def _value_or_declared(text: str, system_root: ET.Element) -> float:
    """A number, or the declared default (``<property value="...">``) of the property named."""
    text = text.strip()
    try:
        return float(text)
    except ValueError:
        for el in system_root.iter("property"):
            if (el.text or "").strip() == text and el.get("value") is not None:
                return float(el.get("value") or "")
        raise


def actuator_limits(
    aircraft_xml: Path, root_dir: Path, component: str
) -> tuple[tuple[float, float], float]:
    """(position limits, rate limit) of an actuator component in one of the aircraft's system
    files: the allocator enforces exactly what the JSBSim actuator does."""
    root = ET.parse(aircraft_xml).getroot()
    for system in root.findall("system"):
        file = system.get("file")
        if not file:
            continue
        path = root_dir / "systems" / (file if file.endswith(".xml") else f"{file}.xml")
        if not path.is_file():
            continue
        system_root = ET.parse(path).getroot()
        for el in system_root.iter("actuator"):
            if el.get("name") != component:
                continue
            try:
                lo = float((el.findtext("clipto/min") or "").strip())
                hi = float((el.findtext("clipto/max") or "").strip())
                rate = _value_or_declared(el.findtext("rate_limit") or "", system_root)
            except ValueError:
                raise InputError(
                    f"{path}: actuator {component} needs numeric clipto min/max and rate_limit"
                ) from None
            return (lo, hi), rate
    raise InputError(f"{aircraft_xml}: no system file defines the actuator {component}")


def vehicle_model(
    fdm: Any, name: str, aircraft_xml: Path, root_dir: Path | None = None
) -> VehicleModel:
    """Read the design model from a loaded FGFDMExec and its aircraft file."""
    names = declared_coefficients(aircraft_xml)
    missing = [c for c in REQUIRED if c not in names]
    if missing:
        raise InputError(f"{aircraft_xml}: no aero/coefficients/ property for {', '.join(missing)}")
    coefficients = {c: float(fdm[COEFF_PREFIX + c]) for c in names}
    thrusters = thruster_locations_ft(aircraft_xml)
    if not thrusters:
        raise InputError(f"{aircraft_xml}: no engines")
    cg_x = float(fdm["inertia/cg-x-in"]) * IN_TO_FT  # structural frame: x aft, z up
    cg_z = float(fdm["inertia/cg-z-in"]) * IN_TO_FT
    arm = sum(t[0] for t in thrusters) / len(thrusters) - cg_x
    z = sum(t[2] for t in thrusters) / len(thrusters) - cg_z
    root_dir = root_dir if root_dir is not None else aircraft_xml.parents[2]
    (e_lim, e_rate), (t_lim, t_rate) = (
        actuator_limits(aircraft_xml, root_dir, c) for c in (ELEVATOR_ACTUATOR, TVC_ACTUATOR)
    )
    return VehicleModel(
        elevator_limits_deg=e_lim,
        tvc_limits_deg=t_lim,
        elevator_rate_dps=e_rate,
        tvc_rate_dps=t_rate,
        name=name,
        wing_area_ft2=float(fdm["metrics/Sw-sqft"]),
        chord_ft=float(fdm["metrics/cbarw-ft"]),
        mass_slug=float(fdm["inertia/mass-slugs"]),
        iyy_slugft2=float(fdm["inertia/iyy-slugs_ft2"]),
        coefficients=coefficients,
        nozzle_arm_ft=arm,
        nozzle_z_above_ft=z,
        n_engines=len(thrusters),
    )
