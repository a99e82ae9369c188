"""Validation of JSBSim input files before JSBSim sees them.

JSBSim aborts the whole process (SIGABRT) on a non-numeric initial condition, returns False
rather than raising for a missing aircraft, and silently takes a negative IC speed as positive.
These checks turn each of those into an :class:`~coordland.errors.InputError`.
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from coordland.errors import InputError
from coordland.ranges import PROPERTY_RANGES, check_range

#: IC elements that must not be negative (JSBSim takes their absolute value silently).
NON_NEGATIVE_IC = {"vc", "vt", "ve", "mach", "vground", "vcal"}

#: Every unit name JSBSim's XML reader converts (src/input_output/FGXMLElement.cpp, the
#: ``convert`` table of JSBSim 1.x); any other unit attribute ends the process (``exit(-1)``,
#: "Supplied unit ... does not exist").
KNOWN_UNITS = frozenset({
    "M", "FT", "CM", "KM", "IN", "M2", "FT2", "CM2", "IN2", "IN3", "CC", "FT3", "M3", "LTR",
    "LBS", "KG", "SLUG", "SLUG*FT2", "KG*M2", "RAD", "DEG", "RAD/SEC", "DEG/SEC", "LBS/FT", "N/M",
    "LBS/FT/SEC", "N/M/SEC", "LBS/FT2/SEC2", "N/M2/SEC2", "WATTS", "HP", "N", "KTS", "FT/SEC",
    "M/S", "FT/S", "M/SEC", "KM/SEC", "FT*LBS", "N*M", "M4*SEC/KG", "FT4*SEC/SLUG", "INHG",
    "PSF", "ATM", "PSI", "PA", "LBS/FT2", "N/M2", "KG/MIN", "LBS/MIN", "N/SEC", "LBS/SEC",
    "LBS/HP*HR", "LBS/HR/HP", "KG/KW*HR", "KG/L", "LBS/GAL",
})  # fmt: skip
#: The units an initial condition's quantity converts from (same table: to FT, RAD, FT/SEC).
_LENGTH, _ANGLE = frozenset({"M", "FT", "CM", "KM", "IN"}), frozenset({"RAD", "DEG"})
_SPEED, _RATE = frozenset({"KTS", "FT/SEC", "M/SEC", "KM/SEC"}), frozenset({"RAD/SEC", "DEG/SEC"})
IC_UNITS: dict[str, frozenset[str]] = {
    **dict.fromkeys(("altitude", "altitudeAGL", "altitudeMSL", "elevation", "hwind"), _LENGTH),
    **dict.fromkeys(("latitude", "longitude", "phi", "theta", "psi", "alpha", "beta", "gamma",
                     "track"), _ANGLE),
    **dict.fromkeys(("vc", "vt", "ve", "vground", "vcal", "ubody", "vbody", "wbody", "vnorth",
                     "veast", "vdown", "winddir", "vwind", "hdot", "climb_rate"), _SPEED),
    **dict.fromkeys(("p", "q", "r"), _RATE),
}  # fmt: skip
IC_UNITS["winddir"] = _ANGLE
#: Leaf elements whose text JSBSim reads as one number (aircraft, engine, nozzle, IC files).
NUMBER_TAGS = frozenset({
    "value", "x", "y", "z", "roll", "pitch", "yaw", "ixx", "iyy", "izz", "ixy", "ixz", "iyz",
    "emptywt", "weight", "wingarea", "wingspan", "chord", "htailarea", "htailarm", "vtailarea",
    "vtailarm", "wing_incidence", "static_friction", "dynamic_friction", "rolling_friction",
    "spring_coeff", "damping_coeff", "damping_coeff_rebound", "max_steer", "retractable",
    "capacity", "contents", "milthrust", "maxthrust", "bypassratio", "tsfc", "atsfc", "idlen1",
    "idlen2", "maxn1", "maxn2", "augmented", "injected", "bleed", "ignitionn1", "ignitionn2",
    "mach", "vc", "vt", "ve", "ubody", "vbody", "wbody", "altitude", "altitudeAGL",
    "altitudeMSL", "latitude", "longitude", "phi", "theta", "psi", "alpha", "beta", "gamma",
})  # fmt: skip
#: Leaf elements that hold a number or a property path (a gain, a limit of a component).
NUMBER_OR_PROPERTY_TAGS = frozenset({
    "gain", "lag", "rate_limit", "min", "max", "kp", "ki", "kd", "bias", "width", "delay",
})  # fmt: skip
_NOT_FINITE = frozenset({"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity",
                         "+infinity", "-infinity"})  # fmt: skip
_PROPERTY = re.compile(r"^-?/?[A-Za-z_][A-Za-z0-9_\-]*(/[A-Za-z0-9_\-]+(\[\d+\])?)+$")


def check_numbers(root: ET.Element, path: Path, what: str, *, strict: bool = True) -> None:
    """Numbers finite, units known, numeric elements numeric, in one parsed JSBSim XML file.

    ``strict``: the metrics, mass, gear and engine numbers must be literal numbers (aircraft,
    engine, IC files); in systems files (``strict=False``) those tags may name a property.
    """
    for el in root.iter():
        tag = el.tag if isinstance(el.tag, str) else ""
        where = f"{what} {path}: <{tag}>"
        unit = el.get("unit")
        if unit == "":
            unit = None  # JSBSim reads an empty unit as none
        if unit is not None and unit not in KNOWN_UNITS:
            raise InputError(
                f"{where} has unknown unit {unit!r} (JSBSim knows e.g. FT, M, DEG, KTS)"
            )
        for attr in ("value", "breakPoint"):
            value = el.get(attr)
            if value is None or _finite(value):
                continue
            if tag in ("property", "set") or attr == "breakPoint" or not _PROPERTY.match(value):
                raise InputError(f"{where} {attr}={value!r} is not a finite number")
        if tag == "property" and el.get("value") is not None:
            check_range(float(el.get("value", "0")), (el.text or "").strip(), PROPERTY_RANGES,
                        f"{what} {path}: <property>")  # fmt: skip
        if len(el):
            continue
        text = (el.text or "").strip()
        if not text:
            continue
        tokens = text.split()
        bad = [t for t in tokens if t.lower() in _NOT_FINITE]
        if bad:
            raise InputError(f"{where} holds {bad[0]!r}, not a finite number")
        if tag == "tableData":
            junk = next((t for t in tokens if not _finite(t)), None)
            if junk is not None:
                raise InputError(f"{where} holds {junk!r}, not a finite number")
        elif tag == "value" or (strict and tag in NUMBER_TAGS):
            if not _finite(text):
                raise InputError(f"{where} is {text!r}, not a finite number")
        elif tag in NUMBER_OR_PROPERTY_TAGS or tag in NUMBER_TAGS or unit is not None:
            if not (_finite(text) or _PROPERTY.match(text)):
                raise InputError(f"{where} is {text!r}, neither a finite number nor a property")


#: Free text is allowed only inside these: documentation, and the conditions of a <test>
#: (text and nested tests mixed).
_PROSE = frozenset({"fileheader", "documentation", "description", "limitation", "notes",
                    "test", "condition"})  # fmt: skip
#: What a JSBSim systems file holds at its top level and in a channel (JSBSim 1.3: FGFCS and
#: FGFCSChannel; anything else is ignored there, so a typo silently removes a component).
SYSTEM_CHILDREN = frozenset({"fileheader", "documentation", "description", "limitation",
                             "property", "channel", "function", "sensor"})  # fmt: skip
COMPONENTS = frozenset({
    "accelerometer", "actuator", "aerosurface_scale", "angle", "deadband", "distributor",
    "fcs_function", "filter", "gyro", "integrator", "kinematic", "lag_filter", "lead_lag_filter",
    "linear_actuator", "magnetometer", "pid", "pure_gain", "scheduled_gain",
    "second_order_filter", "sensor", "summer", "switch", "washout_filter", "waypoint_distance",
    "waypoint_heading", "documentation", "description",
})  # fmt: skip
#: Root elements of engine and thruster files JSBSim loads (a wrong one segfaulted JSBSim).
ROOT_TAGS = {
    "systems file": frozenset({"system"}),
    "engine file": frozenset({"turbine_engine", "piston_engine", "rocket_engine",
                              "turboprop_engine", "electric_engine", "brushless_dc_motor"}),
    "thruster file": frozenset({"direct", "nozzle", "propeller", "rotor"}),
}  # fmt: skip


def check_structure(root: ET.Element, path: Path, what: str) -> None:
    """The root element is one JSBSim loads as ``what``; no stray text between elements; in a
    systems file, only known top-level elements and channel components."""
    allowed = ROOT_TAGS.get(what)
    if allowed is not None and root.tag not in allowed:
        raise InputError(
            f"{what} {path}: root element is <{root.tag}>, expected <{'> or <'.join(sorted(allowed))}>"
        )
    stack = [root]
    while stack:
        el = stack.pop()
        if el.tag in _PROSE or not len(el):
            continue
        stray = [t.strip() for t in [el.text, *(c.tail for c in el)] if t and t.strip()]
        if stray:
            raise InputError(f"{what} {path}: stray text {stray[0][:40]!r} inside <{el.tag}>")
        stack.extend(el)
    if what == "systems file":
        for child in root:
            if child.tag not in SYSTEM_CHILDREN:
                raise InputError(f"{what} {path}: unknown element <{child.tag}> in <system>")
            if child.tag == "channel":
                for comp in child:
                    if comp.tag not in COMPONENTS:
                        raise InputError(
                            f"{what} {path}: unknown component <{comp.tag}> in channel "
                            f"{child.get('name', '')!r}"
                        )


def _parse_checked(path: Path, what: str, *, strict: bool = True) -> ET.Element:
    root = _parse(path, what)
    check_structure(root, path, what)
    check_numbers(root, path, what, strict=strict)
    return root


def _include(kind: str, name: str, aircraft: Path, root_dir: Path) -> Path:
    """The file JSBSim loads for ``<system|engine|thruster file=NAME>`` (its search order)."""
    base = name if name.endswith(".xml") else f"{name}.xml"
    if kind == "system":
        candidates = [aircraft.parent / "Systems" / base, root_dir / "systems" / base,
                      aircraft.parent / base]  # fmt: skip
    else:
        candidates = [aircraft.parent / "Engines" / base, root_dir / "engine" / base,
                      aircraft.parent / base]  # fmt: skip
    for c in candidates:
        if c.is_file():
            return c
    raise InputError(
        f"aircraft file {aircraft}: <{kind} file={name!r}> not found "
        f"(looked in {', '.join(str(c.parent) for c in candidates[:2])})"
    )


def validate_included_files(aircraft: Path, root: ET.Element, root_dir: Path) -> list[Path]:
    """Check every system, engine and thruster file the aircraft names; their paths."""
    files = []
    for kind, what in (("system", "systems file"), ("engine", "engine file"),
                       ("thruster", "thruster file")):  # fmt: skip
        for el in root.iter(kind):
            name = el.get("file")
            if not name:
                continue
            path = _include(kind, name, aircraft, root_dir)
            if path not in files:
                _parse_checked(path, what, strict=kind != "system")
                files.append(path)
    return files


@dataclass(frozen=True, slots=True)
class ScriptFiles:
    """The files one JSBSim script uses."""

    script: Path
    aircraft_name: str
    aircraft: Path
    initialize: Path


def _parse(path: Path, what: str) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except OSError as exc:
        raise InputError(f"{what} {path}: cannot read: {exc.strerror or exc}") from None
    except ET.ParseError as exc:
        raise InputError(f"{what} {path}: malformed XML: {exc}") from None


def _finite(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def validate_aircraft(path: Path) -> ET.Element:
    """The aircraft file parses and is a JSBSim ``fdm_config``."""
    if not path.is_file():
        raise InputError(f"aircraft file {path} not found")
    root = _parse_checked(path, "aircraft file")
    if root.tag != "fdm_config":
        raise InputError(
            f"aircraft file {path}: root element is <{root.tag}>, expected <fdm_config>"
        )
    for tag in ("metrics", "mass_balance", "aerodynamics"):
        if root.find(tag) is None:
            raise InputError(f"aircraft file {path}: missing <{tag}> section")
    return root


def validate_initialize(path: Path) -> None:
    """Every value of an IC file is a finite number (a non-numeric one aborts JSBSim)."""
    if not path.is_file():
        raise InputError(f"initial-condition file {path} not found")
    root = _parse(path, "initial-condition file")
    if root.tag != "initialize":
        raise InputError(
            f"initial-condition file {path}: root element is <{root.tag}>, expected <initialize>"
        )
    for el in root.iter():
        if el is root or len(el):
            continue
        text = (el.text or "").strip()
        if not text:
            continue
        if not _finite(text):
            raise InputError(
                f"initial-condition file {path}: <{el.tag}> is {text!r}, not a finite number"
            )
        unit = el.get("unit")
        allowed = IC_UNITS.get(el.tag, KNOWN_UNITS)
        if unit is not None and unit not in allowed:
            raise InputError(
                f"initial-condition file {path}: <{el.tag} unit={unit!r}> is not a unit JSBSim "
                f"converts there (use one of {', '.join(sorted(allowed))})"
            )
        if el.tag in NON_NEGATIVE_IC and float(text) < 0:
            raise InputError(
                f"initial-condition file {path}: <{el.tag}> is negative ({text}); speeds must be >= 0"
            )


def validate_script(path: Path, root_dir: Path) -> ScriptFiles:
    """Check a JSBSim script and the aircraft and IC files it names."""
    if not path.is_file():
        raise InputError(f"JSBSim script {path} not found")
    root = _parse(path, "JSBSim script")
    if root.tag != "runscript":
        raise InputError(
            f"JSBSim script {path}: root element is <{root.tag}>, expected <runscript>"
        )
    use = root.find("use")
    if use is None or not use.get("aircraft") or not use.get("initialize"):
        raise InputError(f"JSBSim script {path}: needs <use aircraft=... initialize=.../>")
    name = use.get("aircraft", "")
    aircraft = root_dir / "aircraft" / name / f"{name}.xml"
    validate_included_files(aircraft, validate_aircraft(aircraft), root_dir)
    init_name = use.get("initialize", "")
    init = aircraft.parent / f"{init_name}.xml"
    if not init.is_file():
        init = aircraft.parent / init_name
    validate_initialize(init)
    run = root.find("run")
    if run is None:
        raise InputError(f"JSBSim script {path}: missing <run> element")
    for attr in ("start", "end", "dt"):
        value = run.get(attr)
        if value is not None and not _finite(value):
            raise InputError(f"JSBSim script {path}: <run {attr}={value!r}> is not a finite number")
    for el in root.iter():
        for attr in ("value",):
            value = el.get(attr)
            if value is not None and el.tag in ("set", "property") and not _finite(value):
                raise InputError(
                    f"JSBSim script {path}: <{el.tag} {attr}={value!r}> is not a finite number"
                )
        if el.tag == "property" and el.get("value") is None and el.text is None:
            raise InputError(f"JSBSim script {path}: empty <property> element")
    return ScriptFiles(path, name, aircraft, init)
