"""The paper's Eq. (22) constraints with the Table 2 limits, as pymoo-style values: G <= 0 is
satisfied. Each value is normalised by its limit, ``G = value / limit - 1``, so that the
constraints are commensurable when pymoo sums their violations.

Names: ``X_<var>`` (max deviation in the steady-descent window), ``delta_E`` / ``delta_T``
(max |actuator position| while airborne), ``PO_<var>``, ``SSE_<var>``, ``TR_<var>`` (step
response), for var in theta, gamma, nz, q, hdot, h, alpha.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from coordland.metrics.config import Table2Limits
from coordland.metrics.vehicle import TABLE2_VARIABLES, VehicleMetrics

CONSTRAINT_NAMES: tuple[str, ...] = (
    tuple(f"X_{v.name}" for v in TABLE2_VARIABLES)
    + ("delta_E", "delta_T")
    + tuple(f"{kind}_{v.name}" for kind in ("PO", "SSE", "TR") for v in TABLE2_VARIABLES)
)


def _g(value: float, limit: float, undefined_g: float) -> float:
    return value / limit - 1.0 if math.isfinite(value) else undefined_g


def vehicle_constraints(
    vm: VehicleMetrics, limits: Table2Limits, undefined_g: float
) -> dict[str, float]:
    """Constraint values of one vehicle, keyed by ``CONSTRAINT_NAMES``.

    A metric that is undefined (NaN: no window, non-finite data, rise never reached 90 %)
    gives ``undefined_g`` (a violation). A step-response constraint of a variable whose total
    change lies inside its Table 2 band (no step to respond to) is satisfied: G = -1.
    """
    out: dict[str, float] = {}
    for var in vm.variables:
        out[f"X_{var.name}"] = _g(var.deviation, var.band, undefined_g)
    out["delta_E"] = _g(vm.elevator_max_abs_deg, limits.elevator_max_abs_deg, undefined_g)
    out["delta_T"] = _g(vm.tvc_max_abs_deg, limits.tvc_max_abs_deg, undefined_g)
    step_limits = (
        ("PO", "overshoot_pct", limits.overshoot_max_pct),
        ("SSE", "sse", limits.sse_max),
        ("TR", "rise_time_s", limits.rise_time_max_s),
    )
    for kind, attr, limit in step_limits:
        for var in vm.variables:
            if var.step_vacuous:
                out[f"{kind}_{var.name}"] = -1.0
            else:
                out[f"{kind}_{var.name}"] = _g(getattr(var.step, attr), limit, undefined_g)
    return {name: out[name] for name in CONSTRAINT_NAMES}


def run_constraints(
    vehicles: Iterable[VehicleMetrics], limits: Table2Limits, undefined_g: float
) -> dict[str, float]:
    """The worst vehicle per constraint (a run satisfies a constraint when all vehicles do)."""
    per_vehicle = [vehicle_constraints(vm, limits, undefined_g) for vm in vehicles]
    if not per_vehicle:
        return {name: undefined_g for name in CONSTRAINT_NAMES}
    return {name: max(g[name] for g in per_vehicle) for name in CONSTRAINT_NAMES}
