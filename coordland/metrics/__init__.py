"""Landing metrics from a run's MCAP log alone: vehicle, team, signal, Table 2 constraints, output.

The entry points live in :mod:`coordland.metrics.run` and are re-exported here.
"""

from coordland.metrics.run import (
    CONSTRAINT_NAMES,
    ConsensusTolerances,
    MetricsConfig,
    RunLogLike,
    RunMetrics,
    SteadyDescentWindow,
    StepMetrics,
    Table2Limits,
    TeamMetrics,
    TouchdownCriteria,
    VehicleMetrics,
    compute_metrics,
    metrics_from_file,
    step_metrics,
    write_metrics,
)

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
