"""Scenario files: which vehicles fly, from which JSBSim scripts, onto which lanes, how fast the
loop runs. A scenario is TOML in scripts/ (beside the JSBSim scripts it names), loaded into frozen
dataclasses and validated before anything reaches JSBSim."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

import tomllib

from coordland.coordination import CoordinationConfig, coordination_from_table
from coordland.errors import InputError
from coordland.geo import Lane, lane_offset
from coordland.ranges import check_epoch, check_scenario, check_vehicle_name

DEFAULT_SCENARIO = "three_ship.toml"
NAME_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-")


@dataclass(frozen=True, slots=True)
class RunwaySpec:
    """Parallel lanes: the reference lane's threshold, the heading, and the lane spacing."""

    threshold_lat_deg: float
    threshold_lon_deg: float
    heading_deg: float  # true
    elevation_ft: float
    length_m: float
    width_m: float
    lane_spacing_m: float  # between adjacent lane centrelines, perpendicular to the heading

    def lane(self, index: int, name: str) -> Lane:
        """Lane ``index`` (0 = reference, negative = left, positive = right of the heading)."""
        lat, lon = lane_offset(
            self.threshold_lat_deg,
            self.threshold_lon_deg,
            self.heading_deg,
            index * self.lane_spacing_m,
        )
        return Lane(
            name, lat, lon, self.heading_deg, self.elevation_ft, self.length_m, self.width_m
        )


@dataclass(frozen=True, slots=True)
class VehicleSpec:
    name: str
    script: Path  # absolute path of the JSBSim script
    lane: int


@dataclass(frozen=True, slots=True)
class Scenario:
    name: str
    path: Path
    text: str  # the file as read, stored in the log's metadata
    epoch_ns: int  # log time of t = 0
    duration_s: float  # time limit
    fdm_rate_hz: float
    controller_rate_hz: float
    runway: RunwaySpec
    vehicles: tuple[VehicleSpec, ...]
    controller: str = "baseline"
    envelope: dict[str, float] = field(default_factory=dict)
    coordination: CoordinationConfig = field(
        default_factory=lambda: CoordinationConfig(enabled=False)
    )

    @property
    def substeps(self) -> int:
        """FDM steps per controller step."""
        return round(self.fdm_rate_hz / self.controller_rate_hz)

    def lanes(self) -> dict[str, Lane]:
        return {v.name: self.runway.lane(v.lane, v.name) for v in self.vehicles}


def _table(data: dict[str, Any], key: str, where: str) -> dict[str, Any]:
    value = data.get(key)
    if not isinstance(value, dict):
        raise InputError(f"{where}: missing [{key}] table")
    return value


def _number(
    table: dict[str, Any],
    key: str,
    where: str,
    *,
    positive: bool = False,
    default: float | None = None,
) -> float:
    if key not in table:
        if default is not None:
            return default
        raise InputError(f"{where}: missing '{key}'")
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{where}: '{key}' must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise InputError(f"{where}: '{key}' must be > 0, got {value!r}")
    return float(value)


def _check_keys(table: dict[str, Any], allowed: set[str], where: str) -> None:
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise InputError(
            f"{where}: unknown key(s) {', '.join(unknown)}; valid: {', '.join(sorted(allowed))}"
        )


def resolve_scenario_path(name: str | None, scripts_dir: Path) -> Path:
    """A scenario given as a path, or as a file name inside scripts/; the default when None."""
    candidate = Path(name) if name else scripts_dir / DEFAULT_SCENARIO
    if not candidate.exists() and not candidate.is_absolute():
        alt = scripts_dir / candidate
        if alt.exists():
            candidate = alt
        elif (scripts_dir / f"{candidate}.toml").exists():
            candidate = scripts_dir / f"{candidate}.toml"
    if not candidate.is_file():
        known = sorted(p.stem for p in scripts_dir.glob("*.toml"))
        raise InputError(
            f"unknown scenario {name!r}; known scenarios: {', '.join(known) or 'none'}"
        )
    return candidate.resolve()


def load_scenario(path: Path, scripts_dir: Path) -> Scenario:
    """Read and validate a scenario TOML file."""
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{where}: cannot read scenario: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{where}: malformed TOML: {exc}") from None
    _check_keys(data, {"scenario", "runway", "vehicle", "envelope", "coordination"}, where)
    sc = _table(data, "scenario", where)
    _check_keys(
        sc,
        {"name", "epoch", "duration_s", "fdm_rate_hz", "controller_rate_hz", "controller"},
        f"{where} [scenario]",
    )
    name = sc.get("name", path.stem)
    if not isinstance(name, str) or not name or set(name) - NAME_CHARS:
        raise InputError(
            f"{where}: scenario name must be letters, digits, '_' or '-', got {name!r}"
        )
    epoch_raw = sc.get("epoch", "2026-01-01T00:00:00Z")
    try:
        epoch = datetime.fromisoformat(str(epoch_raw).replace("Z", "+00:00"))
        if epoch.tzinfo is None:
            raise ValueError("no time zone")
    except ValueError as exc:
        raise InputError(
            f"{where}: epoch {epoch_raw!r} is not an ISO 8601 time with zone: {exc}"
        ) from None
    w = f"{where} [scenario]"
    duration = _number(sc, "duration_s", w, positive=True)
    epoch_ns = check_epoch(epoch, epoch_raw, duration, w)  # whole seconds, 1970 .. 2262
    fdm_rate = _number(sc, "fdm_rate_hz", w, positive=True, default=120.0)
    ctrl_rate = _number(sc, "controller_rate_hz", w, positive=True, default=40.0)
    ratio = fdm_rate / ctrl_rate
    if ratio < 1 or abs(ratio - round(ratio)) > 1e-9:
        raise InputError(
            f"{w}: fdm_rate_hz ({fdm_rate:g}) must be a whole multiple of controller_rate_hz ({ctrl_rate:g})"
        )
    controller = sc.get("controller", "baseline")
    if not isinstance(controller, str):
        raise InputError(f"{w}: 'controller' must be a string")

    rw = _table(data, "runway", where)
    w = f"{where} [runway]"
    _check_keys(
        rw,
        {
            "threshold_lat_deg",
            "threshold_lon_deg",
            "heading_deg",
            "elevation_ft",
            "length_m",
            "width_m",
            "lane_spacing_m",
        },
        w,
    )
    runway = RunwaySpec(
        threshold_lat_deg=_number(rw, "threshold_lat_deg", w),
        threshold_lon_deg=_number(rw, "threshold_lon_deg", w),
        heading_deg=_number(rw, "heading_deg", w),
        elevation_ft=_number(rw, "elevation_ft", w, default=0.0),
        length_m=_number(rw, "length_m", w, positive=True),
        width_m=_number(rw, "width_m", w, positive=True),
        lane_spacing_m=_number(rw, "lane_spacing_m", w, positive=True),
    )
    if not -80 <= runway.threshold_lat_deg <= 80 or not -180 <= runway.threshold_lon_deg <= 180:
        raise InputError(f"{w}: threshold position out of range (lat within ±80, lon within ±180)")
    if not 0 <= runway.heading_deg < 360:
        raise InputError(f"{w}: heading_deg must be in [0, 360), got {runway.heading_deg:g}")

    raw_vehicles = data.get("vehicle")
    if not isinstance(raw_vehicles, list) or not raw_vehicles:
        raise InputError(f"{where}: needs at least one [[vehicle]] table")
    vehicles = []
    for i, v in enumerate(raw_vehicles):
        w = f"{where} [[vehicle]] #{i + 1}"
        if not isinstance(v, dict):
            raise InputError(f"{w}: not a table")
        _check_keys(v, {"name", "script", "lane"}, w)
        vname = check_vehicle_name(v.get("name"), w)  # what the log writer accepts
        script = v.get("script")
        if not isinstance(script, str):
            raise InputError(f"{w}: 'script' must be a file name in scripts/")
        spath = (path.parent / script) if not Path(script).is_absolute() else Path(script)
        if not spath.is_file():
            spath = scripts_dir / script
        if not spath.is_file():
            raise InputError(
                f"{w}: JSBSim script {script!r} not found next to the scenario or in {scripts_dir}"
            )
        lane = v.get("lane", 0)
        if isinstance(lane, bool) or not isinstance(lane, int):
            raise InputError(
                f"{w}: 'lane' must be an integer (0 reference, -1 left, +1 right), got {lane!r}"
            )
        vehicles.append(VehicleSpec(vname, spath.resolve(), lane))
    names = [v.name for v in vehicles]
    if len(set(names)) != len(names):
        raise InputError(f"{where}: vehicle names must be unique, got {names}")
    lanes = [v.lane for v in vehicles]
    if len(set(lanes)) != len(lanes):
        raise InputError(f"{where}: two vehicles share a lane: {lanes}")
    env = data.get("envelope", {})
    if not isinstance(env, dict):
        raise InputError(f"{where}: [envelope] must be a table")
    envelope = {k: _number(env, k, f"{where} [envelope]") for k in env}
    unknown = set(envelope) - set(DEFAULT_ENVELOPE)
    if unknown:
        raise InputError(
            f"{where} [envelope]: unknown key(s) {', '.join(sorted(unknown))}; valid: {', '.join(DEFAULT_ENVELOPE)}"
        )
    coord_table = data.get("coordination", {"enabled": False})
    if not isinstance(coord_table, dict):
        raise InputError(f"{where}: [coordination] must be a table")
    try:
        coordination = coordination_from_table(coord_table, tuple(names))
    except InputError as exc:
        raise InputError(f"{where}: {exc}") from None
    coord_ratio = ctrl_rate / coordination.rate_hz
    if coord_ratio < 1 or abs(coord_ratio - round(coord_ratio)) > 1e-9:
        raise InputError(
            f"{where}: [coordination] rate_hz ({coordination.rate_hz:g}) must divide "
            f"controller_rate_hz ({ctrl_rate:g}) into a whole number"
        )
    scenario = Scenario(
        coordination=coordination,
        name=name,
        path=path,
        text=text,
        epoch_ns=epoch_ns,
        duration_s=duration,
        fdm_rate_hz=fdm_rate,
        controller_rate_hz=ctrl_rate,
        runway=runway,
        vehicles=tuple(vehicles),
        controller=controller,
        envelope={**DEFAULT_ENVELOPE, **envelope},
    )
    check_scenario(scenario, where)  # every number in its physical range
    return scenario


#: Envelope limits that end a vehicle's flight with "envelope exit" (airborne only where noted).
#: Chosen well outside a normal approach of a light jet (bank, alpha beyond stall, speed below
#: stall, far off the lane), so that they catch a controller that has lost the aircraft.
DEFAULT_ENVELOPE: dict[str, float] = {
    "max_bank_deg": 60.0,
    "max_alpha_deg": 25.0,
    "min_alpha_deg": -15.0,
    "min_vc_kts_airborne": 60.0,
    "max_cross_track_m": 600.0,
    "max_h_agl_ft": 10000.0,
    "max_sink_rate_fps": 10.0,  # at touchdown: 14 CFR 25.473 limit descent velocity
}
