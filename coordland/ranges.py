"""Physical ranges of every numeric scenario value, checked when a scenario is loaded.

The loader checks types and finiteness key by key; this module refuses values that are numbers
but make no physical sense for a light jet's automatic landing (issue 12, class 5): a glide slope
of −3° flew into the ground kilometres before the threshold and was still reported as landed; a
2300 epoch overflowed the int64 nanosecond log time; an epoch with a fraction of a second was
silently truncated in the log. Each range says why it is what it is.
"""

from __future__ import annotations

import math
import re
from datetime import UTC, datetime
from typing import TYPE_CHECKING

from coordland.errors import InputError

if TYPE_CHECKING:
    from coordland.scenario import Scenario

__all__ = [
    "COORDINATION_RANGES",
    "ENVELOPE_RANGES",
    "PROPERTY_RANGES",
    "RUNWAY_RANGES",
    "SCENARIO_RANGES",
    "VEHICLE_NAME",
    "check_epoch",
    "check_range",
    "check_scenario",
    "check_vehicle_name",
]

#: (lowest, highest, why), both ends included.
Range = tuple[float, float, str]

SCENARIO_RANGES: dict[str, Range] = {
    "duration_s": (1.0, 7200.0, "an approach from 2400 ft lasts minutes; 2 h is the limit"),
    "fdm_rate_hz": (30.0, 2000.0, "JSBSim integrates a jet stably from ~60 Hz (default 120)"),
    "controller_rate_hz": (1.0, 1000.0, "a digital flight-control loop runs at 1 Hz .. 1 kHz"),
}
RUNWAY_RANGES: dict[str, Range] = {
    "elevation_ft": (-1500.0, 15000.0, "airports lie between the Dead Sea and 14 500 ft"),
    "length_m": (900.0, 6000.0, "a Citation-class jet needs ~0.9 km to land; none is > 5.5 km"),
    "width_m": (10.0, 100.0, "runways are 18 .. 80 m wide"),
    "lane_spacing_m": (10.0, 10000.0, "parallel runways, at least a runway width apart"),
}
ENVELOPE_RANGES: dict[str, Range] = {
    "max_bank_deg": (5.0, 180.0, "a bank limit, degrees"),
    "max_alpha_deg": (1.0, 90.0, "an angle-of-attack upper limit above 0"),
    "min_alpha_deg": (-90.0, -1.0, "an angle-of-attack lower limit below 0"),
    "min_vc_kts_airborne": (0.0, 200.0, "a minimum airspeed below the approach speed"),
    "max_cross_track_m": (10.0, 20000.0, "a lateral corridor wider than the runway"),
    "max_h_agl_ft": (500.0, 60000.0, "above the highest start (2400 ft), below the ceiling"),
    "max_sink_rate_fps": (1.0, 50.0, "a touchdown sink limit (14 CFR 25.473: 10 ft/s)"),
}
COORDINATION_RANGES: dict[str, Range] = {
    "rate_hz": (0.1, 1000.0, "a data-link update rate"),
    "delay_s": (0.0, 10.0, "a one-way message delay"),
    "drop_probability": (0.0, 0.99, "a per-message loss probability below 1"),
    "approach_speed_kts": (80.0, 250.0, "a jet's approach speed (KCAS)"),
    "kappa_per_s": (0.0, 10.0, "a consensus gain"),
    "max_xi_rate_fps": (0.1, 200.0, "a consensus altitude rate limit"),
    "k_h_per_s": (0.001, 10.0, "an altitude-error gain"),
    "max_climb_fps": (0.1, 200.0, "a climb-rate limit"),
    "max_descent_fps": (0.1, 200.0, "a descent-rate limit"),
    "k_x_kts_per_m": (0.0, 10.0, "an along-track spacing gain"),
    "k_v": (0.0, 100.0, "a speed-consensus gain"),
    "max_speed_delta_kts": (0.0, 100.0, "a speed-adjustment limit"),
    "max_hdot_accel_fps2": (0.01, 32.2, "a slew limit of the sink-rate command, at most 1 g"),
    "freeze_below_ft": (0.0, 5000.0, "a height in the approach"),
    "glideslope_deg": (1.0, 6.0, "ILS glide paths are 2.5 .. 3.5 deg, steep approaches to 5.5"),
    "tch_ft": (0.0, 200.0, "threshold crossing heights are ~50 ft"),
}
#: Properties the shipped systems set with ``<property value=...>`` that have a physical range
#: (systems/autoland.xml: the baseline's glide path when the coordination layer is off).
PROPERTY_RANGES: dict[str, Range] = {
    "ap/glideslope/angle-deg": COORDINATION_RANGES["glideslope_deg"],
    "ap/glideslope/tch-ft": COORDINATION_RANGES["tch_ft"],
}
#: An in-trail slot: a vehicle lands up to this many seconds before or after the others.
MAX_TIME_OFFSET_S = 1800.0
#: Log time is int64 nanoseconds since 1970 (MCAP's uint64, pandas' int64): the last whole
#: second it holds is 2262-04-11T23:47:16Z.
MAX_LOG_TIME_NS = 2**63 - 1
#: Vehicle names become topic and frame names: what the log writer accepts (writer.py).
VEHICLE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,31}$")


def check_range(value: float, key: str, ranges: dict[str, Range], where: str) -> None:
    """InputError unless ``value`` lies in ``ranges[key]`` (keys without a range pass)."""
    if key not in ranges:
        return
    lo, hi, why = ranges[key]
    if not (math.isfinite(value) and lo <= value <= hi):
        raise InputError(f"{where}: '{key}' = {value:g} is outside {lo:g} .. {hi:g} ({why})")


def check_epoch(epoch: datetime, raw: object, duration_s: float, where: str) -> int:
    """The epoch in ns since 1970; InputError before 1970, with a fraction of a second (the log
    time keeps whole seconds of the epoch), or when the run's last log time would not fit."""
    fraction = re.search(r":\d\d[.,](\d+)", str(raw))  # digits beyond microseconds too
    if epoch.microsecond or (fraction and fraction.group(1).strip("0")):
        raise InputError(
            f"{where}: epoch {raw!r} has a fraction of a second; give whole seconds "
            "(the log time of t = 0 is a whole second)"
        )
    seconds = int((epoch - datetime(1970, 1, 1, tzinfo=UTC)).total_seconds())
    if seconds < 0:
        raise InputError(f"{where}: epoch {raw!r} is before 1970-01-01T00:00:00Z")
    epoch_ns = seconds * 1_000_000_000
    if epoch_ns + math.ceil(duration_s * 1e9) > MAX_LOG_TIME_NS:
        raise InputError(
            f"{where}: epoch {raw!r} plus the run's {duration_s:g} s is past 2262-04-11T23:47:16Z, "
            "the last time a nanosecond log time holds"
        )
    return epoch_ns


def check_vehicle_name(name: object, where: str) -> str:
    if not isinstance(name, str) or not VEHICLE_NAME.match(name):
        raise InputError(
            f"{where}: 'name' must be a letter followed by up to 31 letters, digits or '_' "
            f"(it names the log's topics), got {name!r}"
        )
    return name


#: Lane indices: lanes are parallel runways side by side; a few each side of the reference.
MAX_LANE_INDEX = 20


def check_scenario(scenario: Scenario, where: str) -> None:
    """Every numeric value of a loaded scenario in its physical range (one InputError line)."""
    for key in SCENARIO_RANGES:
        check_range(getattr(scenario, key), key, SCENARIO_RANGES, f"{where} [scenario]")
    runway = scenario.runway
    for key in RUNWAY_RANGES:
        check_range(getattr(runway, key), key, RUNWAY_RANGES, f"{where} [runway]")
    if runway.lane_spacing_m < runway.width_m:
        raise InputError(
            f"{where} [runway]: lane_spacing_m ({runway.lane_spacing_m:g}) is less than width_m "
            f"({runway.width_m:g}): the parallel runways would overlap"
        )
    for v in scenario.vehicles:
        if abs(v.lane) > MAX_LANE_INDEX:
            raise InputError(
                f"{where} [[vehicle]] {v.name}: lane {v.lane} is more than {MAX_LANE_INDEX} "
                "lanes from the reference lane"
            )
    for key, value in scenario.envelope.items():
        check_range(value, key, ENVELOPE_RANGES, f"{where} [envelope]")
    coordination = scenario.coordination
    for key in COORDINATION_RANGES:
        check_range(getattr(coordination, key), key, COORDINATION_RANGES, f"{where} [coordination]")
    for name, offset in coordination.time_offsets_s.items():
        if not abs(offset) <= MAX_TIME_OFFSET_S:
            raise InputError(
                f"{where} [coordination]: time_offsets_s {name} = {offset:g} s is beyond "
                f"±{MAX_TIME_OFFSET_S:g} s"
            )
