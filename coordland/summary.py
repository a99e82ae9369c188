"""The compact per-vehicle summary ``coordland run`` and ``coordland compare`` print."""

from __future__ import annotations

import math
from dataclasses import dataclass

import tomllib

from coordland.errors import InputError
from coordland.metrics import RunMetrics, Table2Limits, VehicleMetrics


def _f(value: float | None, fmt: str, missing: str = "n/a") -> str:
    """``value`` formatted, or ``missing`` (a word, never a bare dash) when it is undefined."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return missing
    return format(value, fmt)


def _cell(value: float | None, fmt: str) -> str:
    """A table cell: right-aligned to the width in ``fmt``, "n/a" when undefined."""
    width = "".join(ch for ch in fmt.split(".")[0] if ch.isdigit())
    return _f(value, fmt).rjust(int(width) if width else 0)


def run_summary(m: RunMetrics) -> str:
    """One line per vehicle, then the team: touchdown, sink, distance, cross-track, load factor
    (peak airborne, ``nz_air_g``, and peak from the first gear contact on, ``nz_td_g``), J1, J2."""
    head = (f"{'vehicle':8} {'touchdown_s':>11} {'sink_fps':>8} {'past_thr_m':>10} {'cross_m':>8} "
            f"{'nz_air_g':>8} {'nz_td_g':>8} {'J1_deg2s':>9} {'J2_deg2s':>9}  {'landed':6} end")  # fmt: skip
    lines = [head]
    for name, v in m.vehicles.items():
        td = v.touchdown
        lines.append(
            f"{name:8} {_cell(td.t_s, '11.2f')} {_cell(td.sink_rate_fps, '8.2f')} "
            f"{_cell(td.x_m, '10.0f')} {_cell(td.y_m, '+8.2f')} {_cell(v.nz_peak_airborne_g, '8.2f')} "
            f"{_cell(v.nz_peak_touchdown_g, '8.2f')} {_cell(v.j1_elevator_deg2s, '9.1f')} "
            f"{_cell(v.j2_tvc_deg2s, '9.1f')}  {'yes' if v.landed else 'NO':6} "
            f"{v.end_reason or 'no end event'}"
        )
    lines.append(team_line(m))
    trail = in_trail_line(m)
    if trail:
        lines.append(trail)
    return "\n".join(lines)


def team_line(m: RunMetrics) -> str:
    t = m.team
    obj = m.objectives()
    spread = (
        f"touchdown spread {t.touchdown_spread_s:.2f} s"
        if math.isfinite(t.touchdown_spread_s)
        else f"touchdown spread undefined ({t.n_touched_down} touched down)"
    )
    if in_trail_offsets(m):
        consensus = "consensus of altitude and speed not sought (in trail)"
    elif math.isfinite(t.consensus_s):
        consensus = f"time to consensus {t.consensus_s:.1f} s"
    else:
        consensus = "altitude and speed consensus never reached"
    return (
        f"team: {t.n_landed}/{t.n_vehicles} landed, {spread}, {consensus}, "
        f"J1 {_f(obj['J1_elevator_deg2s'], '.1f')}, J2 {_f(obj['J2_tvc_deg2s'], '.1f')} deg²·s"
    )


def in_trail_offsets(m: RunMetrics) -> dict[str, float]:
    """The scenario's in-trail slots (``[coordination] time_offsets_s``), from the log's own
    copy of the scenario; {} when it has none (or coordination is off)."""
    text = m.metadata.get("scenario_toml", "") if m.metadata else ""
    try:
        coordination = tomllib.loads(text).get("coordination", {})
    except tomllib.TOMLDecodeError:
        return {}
    offsets = coordination.get("time_offsets_s", {})
    if not coordination.get("enabled", True) or not isinstance(offsets, dict):
        return {}
    return {str(k): float(v) for k, v in offsets.items() if isinstance(v, int | float) and v}


def in_trail_line(m: RunMetrics) -> str:
    """For an in-trail scenario: each vehicle's touchdown after the first one's, against its slot."""
    offsets = in_trail_offsets(m)
    if not offsets:
        return ""
    times = {n: v.touchdown.t_s for n, v in m.vehicles.items()}
    leader = min(m.vehicles, key=lambda n: offsets.get(n, 0.0))
    t0 = times[leader]
    parts, errors = [], []
    for name in m.vehicles:
        if name == leader:
            continue
        slot = offsets.get(name, 0.0) - offsets.get(leader, 0.0)
        if math.isfinite(t0) and math.isfinite(times[name]):
            gap = times[name] - t0
            errors.append(abs(gap - slot))
            parts.append(f"{name} {gap:+.2f} s (slot {slot:+g} s)")
        else:
            parts.append(f"{name} no touchdown to compare (slot {slot:+g} s)")
    worst = f"; largest slot error {max(errors):.2f} s" if errors else ""
    return f"in trail: touchdowns after {leader}: {', '.join(parts)}{worst}"


@dataclass(frozen=True)
class Table2Failure:
    """One violated Table 2 constraint of one vehicle: its value against its limit."""

    vehicle: str
    name: str
    value: float  # NaN: undefined (no window, no data, rise never reached)
    limit: float
    unit: str
    g: float  # the constraint value, G = value / limit - 1 > 0

    def to_dict(self) -> dict[str, object]:
        return {"vehicle": self.vehicle, "name": self.name, "value": _finite(self.value),
                "limit": _finite(self.limit), "unit": self.unit, "g": _finite(self.g)}  # fmt: skip


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def _value_and_limit(
    vm: VehicleMetrics, name: str, limits: Table2Limits
) -> tuple[float, float, str]:
    """What constraint ``name`` compares (as coordland.metrics.constraints builds it)."""
    try:
        if name == "delta_E":
            return vm.elevator_max_abs_deg, limits.elevator_max_abs_deg, "deg"
        if name == "delta_T":
            return vm.tvc_max_abs_deg, limits.tvc_max_abs_deg, "deg"
        kind, _, variable = name.partition("_")
        var = vm.variable(variable)
        if kind == "X":
            return var.deviation, var.band, var.unit
        if kind == "PO":
            return var.step.overshoot_pct, limits.overshoot_max_pct, "%"
        if kind == "SSE":
            return var.step.sse, limits.sse_max, "of the step"
        if kind == "TR":
            return var.step.rise_time_s, limits.rise_time_max_s, "s"
    except (AttributeError, InputError):
        pass
    return math.nan, math.nan, ""


def table2_failures(m: RunMetrics) -> list[Table2Failure]:
    """Every violated Table 2 constraint (G > 0 by ``RunMetrics.vehicle_constraint_values``)."""
    out = []
    for name, vm in m.vehicles.items():
        for cname, g in m.vehicle_constraint_values(name).items():
            if g > 0.0:
                value, limit, unit = _value_and_limit(vm, cname, m.config.limits)
                out.append(Table2Failure(name, cname, value, limit, unit, g))
    return out


def table2_report(failures: list[Table2Failure], n_constraints: int) -> str:
    """One line per violated constraint: name, then each vehicle's value against the limit."""
    if not failures:
        return f"Table 2: all {n_constraints} constraints met by every vehicle"
    by_name: dict[str, list[Table2Failure]] = {}
    for f in failures:
        by_name.setdefault(f.name, []).append(f)
    lines = [f"Table 2: {len(by_name)} of {n_constraints} constraints violated"]
    for name, items in by_name.items():
        cells = []
        for f in items:
            value = f"{f.value:.3g}" if math.isfinite(f.value) else "undefined"
            cells.append(f"{f.vehicle} {value}")
        limit = f"{items[0].limit:.3g}" if math.isfinite(items[0].limit) else "?"
        lines.append(f"  {name:9} {', '.join(cells)}  (limit {limit} {items[0].unit})")
    return "\n".join(lines)


CHECKS = ("touchdown", "table2", "all")


@dataclass(frozen=True)
class Verdict:
    passed: bool
    line: str
    touchdown_ok: bool
    table2_ok: bool

    def to_dict(self) -> dict[str, object]:
        return {"passed": self.passed, "line": self.line, "touchdown_ok": self.touchdown_ok,
                "table2_ok": self.table2_ok}  # fmt: skip


def verdict(m: RunMetrics, failures: list[Table2Failure], check: str = "all") -> Verdict:
    """The one-line verdict under ``check`` (touchdown criteria, Table 2, or both)."""
    if check not in CHECKS:
        raise InputError(f"--check {check!r}: valid: {', '.join(CHECKS)}")
    t = m.team
    touchdown_ok = t.n_landed == t.n_vehicles
    table2_ok = not failures
    names = sorted({f.name for f in failures})
    td_text = f"touchdown criteria met by {t.n_landed}/{t.n_vehicles}"
    t2_text = "Table 2 met" if table2_ok else f"Table 2 violated ({', '.join(names)})"
    passed = {"touchdown": touchdown_ok, "table2": table2_ok, "all": touchdown_ok and table2_ok}[
        check
    ]
    judged = {"touchdown": td_text, "table2": t2_text, "all": f"{td_text}; {t2_text}"}[check]
    return Verdict(passed, f"verdict ({check}): {'PASS' if passed else 'FAIL'}: {judged}",
                   touchdown_ok, table2_ok)  # fmt: skip


def _nanmax(values: list[float]) -> float:
    finite = [v for v in values if v == v]
    return max(finite) if finite else float("nan")


def compare_row(controller: str, m: RunMetrics) -> dict[str, float | str]:
    vs = list(m.vehicles.values())
    sinks = [v.touchdown.sink_rate_fps for v in vs]
    obj = m.objectives()
    return {
        "controller": controller,
        "landed": f"{m.team.n_landed}/{m.team.n_vehicles}",
        "J1_deg2s": obj["J1_elevator_deg2s"],
        "J2_deg2s": obj["J2_tvc_deg2s"],
        "nz_air_g": _nanmax([v.nz_peak_airborne_g for v in vs]),
        "nz_td_g": _nanmax([v.nz_peak_touchdown_g for v in vs]),
        "nz_dev_air_g": _nanmax([v.nz_dev_peak_airborne_g for v in vs]),
        "chatter_elevator_dps": _nanmax([v.chatter_elevator_dps for v in vs]),
        "chatter_tvc_dps": _nanmax([v.chatter_tvc_dps for v in vs]),
        "sink_mean_fps": sum(sinks) / len(sinks),
        "sink_max_fps": _nanmax(sinks),
        "touchdown_spread_s": m.team.touchdown_spread_s,
    }


def format_compare(rows: list[dict[str, float | str]]) -> str:
    keys = list(rows[0])
    width = {k: max(len(k), 9) for k in keys}
    out = ["  ".join(k.rjust(width[k]) for k in keys)]
    for row in rows:
        cells = []
        for k in keys:
            v = row[k]
            cells.append((v if isinstance(v, str) else _f(float(v), ".3g")).rjust(width[k]))
        out.append("  ".join(cells))
    return "\n".join(out)
