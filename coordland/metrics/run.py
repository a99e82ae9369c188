"""Landing metrics of a coordland run, computed from its MCAP log alone (issue 4).

Entry points: ``compute_metrics(run)`` for a read log (``coordland.log.reader.RunLog`` or any
object of that shape, see ``RunLogLike``) and ``metrics_from_file(path)`` for an MCAP file.
Definitions, windows, units and sources: docs/metrics.md. Paper: Eq. (20)-(22), Table 2.

Examples
--------
>>> from coordland.metrics import metrics_from_file  # doctest: +SKIP
>>> m = metrics_from_file("runs/three_ship_smc_s2.mcap")  # doctest: +SKIP
>>> print(m.format_table())  # doctest: +SKIP
>>> g = m.constraint_values()  # pymoo: feasible where every value <= 0  # doctest: +SKIP
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from coordland.errors import InputError
from coordland.metrics.config import (
    ConsensusTolerances,
    MetricsConfig,
    SteadyDescentWindow,
    Table2Limits,
    TouchdownCriteria,
)
from coordland.metrics.constraints import CONSTRAINT_NAMES, run_constraints, vehicle_constraints
from coordland.metrics.output import format_rows, json_safe, write_outputs
from coordland.metrics.runlog import RunLogLike, check_run
from coordland.metrics.signal import StepMetrics, step_metrics
from coordland.metrics.team import TeamMetrics, team_metrics
from coordland.metrics.vehicle import VehicleMetrics, vehicle_metrics

__all__ = [
    "CONSTRAINT_NAMES",
    "ConsensusTolerances",
    "MetricsConfig",
    "RunLogLike",
    "RunMetrics",
    "SteadyDescentWindow",
    "StepMetrics",
    "Table2Limits",
    "TeamMetrics",
    "TouchdownCriteria",
    "VehicleMetrics",
    "compute_metrics",
    "metrics_from_file",
    "step_metrics",
    "write_metrics",
]


@dataclass(frozen=True, eq=False)
class RunMetrics:
    """The metrics of one run: per vehicle (in log order), team, and the settings used."""

    path: str
    complete: bool
    metadata: Mapping[str, str]
    config: MetricsConfig
    vehicles: Mapping[str, VehicleMetrics]
    team: TeamMetrics

    def constraint_values(self) -> dict[str, float]:
        """Eq. (22) / Table 2 constraints, G <= 0 satisfied, worst vehicle per name
        (``CONSTRAINT_NAMES``; ``G = value / limit - 1``; see coordland.metrics.constraints)."""
        return run_constraints(self.vehicles.values(), self.config.limits, self.config.undefined_g)

    def vehicle_constraint_values(self, vehicle: str) -> dict[str, float]:
        """The constraints of one vehicle."""
        if vehicle not in self.vehicles:
            valid = ", ".join(self.vehicles)
            raise InputError(f"vehicle {vehicle!r}: not in the run, valid: {valid}")
        return vehicle_constraints(
            self.vehicles[vehicle], self.config.limits, self.config.undefined_g
        )

    def objectives(self) -> dict[str, float]:
        """Eq. (20)-(21) objectives of the team: J1 and J2 summed over vehicles (deg^2 s);
        NaN if any vehicle's integral is undefined."""
        j1 = [vm.j1_elevator_deg2s for vm in self.vehicles.values()]
        j2 = [vm.j2_tvc_deg2s for vm in self.vehicles.values()]
        return {"J1_elevator_deg2s": float(np.sum(j1)), "J2_tvc_deg2s": float(np.sum(j2))}

    def team_row(self) -> dict[str, Any]:
        """The team row of ``to_frame``: team scalars, summed J1/J2, all-landed flag, worst
        actuator excursion."""
        vms = list(self.vehicles.values())
        row: dict[str, Any] = {"vehicle": "team", **self.team.to_dict()}
        obj = self.objectives()
        row["j1_elevator_deg2s"] = obj["J1_elevator_deg2s"]
        row["j2_tvc_deg2s"] = obj["J2_tvc_deg2s"]
        row["landed"] = all(vm.landed for vm in vms)
        row["elevator_max_abs_deg"] = float(np.max([vm.elevator_max_abs_deg for vm in vms]))
        row["tvc_max_abs_deg"] = float(np.max([vm.tvc_max_abs_deg for vm in vms]))
        return row

    def to_frame(self) -> pd.DataFrame:
        """One row per vehicle plus a final "team" row; NaN where undefined."""
        rows = self._rows()
        return pd.DataFrame(rows, columns=_union_keys(rows))

    def to_dict(self) -> dict[str, Any]:
        """Everything as plain JSON-ready data; undefined numbers (NaN) are None."""
        return json_safe(
            {
                "run": {
                    "path": self.path,
                    "complete": self.complete,
                    "metadata": dict(self.metadata),
                },
                "config": asdict(self.config),
                "vehicles": {name: vm.to_dict() for name, vm in self.vehicles.items()},
                "team": self.team_row(),
                "objectives": self.objectives(),
                "constraints": self.constraint_values(),
            }
        )

    def format_table(self) -> str:
        """A terminal table: one line per metric, one column per vehicle and the team."""
        rows = self._rows()
        return format_rows(_union_keys(rows), rows)

    def _rows(self) -> list[dict[str, Any]]:
        rows: list[dict[str, Any]] = [vm.to_dict() for vm in self.vehicles.values()]
        rows.append(self.team_row())
        return rows


def _union_keys(rows: list[dict[str, Any]]) -> list[str]:
    """Keys of all rows, in first-seen order."""
    columns: list[str] = []
    for row in rows:
        columns.extend(k for k in row if k not in columns)
    return columns


def compute_metrics(run: RunLogLike, config: MetricsConfig | None = None) -> RunMetrics:
    """All metrics of a read run log.

    Parameters
    ----------
    run
        A ``RunLog`` (or any object with its attributes).
    config
        Criteria, limits, window and tolerances; the documented defaults when None.

    Raises
    ------
    InputError
        If the log lacks a vehicle's state table, a column the metrics read, or has
        non-increasing time. A vehicle that never lands is not an error (NaN metrics).
    """
    cfg = config if config is not None else MetricsConfig()
    check_run(run)
    where = f"run log {run.path}"
    vehicles = {
        name: vehicle_metrics(
            name,
            run.state[name],
            run.touchdown.get(name),
            run.events,
            cfg,
            f"{where}, vehicle {name!r}",
        )
        for name in run.vehicles
    }
    team = team_metrics(list(vehicles.values()), run.state, cfg.consensus)
    return RunMetrics(
        path=str(run.path),
        complete=bool(run.complete),
        metadata=dict(run.metadata),
        config=cfg,
        vehicles=vehicles,
        team=team,
    )


def metrics_from_file(
    path: str | Path, config: MetricsConfig | None = None, *, allow_incomplete: bool = False
) -> RunMetrics:
    """Read an MCAP run log and compute its metrics.

    Raises InputError for a missing, foreign or unreadable file, and for an incomplete log
    (truncated: no MCAP footer; or aborted) unless ``allow_incomplete``, in which case the
    completely written chunks are measured and ``RunMetrics.complete`` is False.
    """
    from coordland.log.reader import read_run

    run = read_run(Path(path), allow_partial=allow_incomplete, commands=False)  # unused here
    if not run.complete and not allow_incomplete:
        raise InputError(f"run log {path}: incomplete (truncated or unfinished run)")
    return compute_metrics(run, config)


def write_metrics(metrics: RunMetrics, out_dir: str | Path, stem: str) -> tuple[Path, Path]:
    """Write ``<stem>.csv`` (``to_frame``) and ``<stem>.json`` (``to_dict``, NaN as null)
    into ``out_dir``; InputError if either exists."""
    return write_outputs(metrics.to_frame(), metrics.to_dict(), Path(out_dir), stem)
