"""One evaluation: parameter file -> three-vehicle flight -> MCAP log -> objectives and constraints.

An evaluator is a picklable callable (an instance of a top-level class) that runs in a batch
child process (:mod:`coordland.batch`); it takes an :class:`EvalJob` (controller, parameter
vector, scenario path, seed, output path) and returns an :class:`EvalResult`. The driver never
trusts it to succeed: a child that dies, raises or times out is scored by :func:`failed_result`.

Scoring (:func:`score_metrics`), from the log alone via ``coordland.metrics``:

* objectives (paper Eq. 20-21): J1 = sum over vehicles of the integral of elevator angle
  squared, J2 = the same for the TVC nozzle angle (deg^2 s, airborne part; ``RunMetrics.
  objectives``). The **sum** over the team, not the mean.
* constraints G <= 0 (paper Eq. 22, Table 2): the 30 values of ``RunMetrics.constraint_values``
  (worst vehicle; ``G = value / limit - 1``), then the touchdown criteria of
  ``coordland.metrics.config.TouchdownCriteria`` for the worst vehicle (``TD_sink``,
  ``TD_x_min``, ``TD_x_max``, ``TD_y``, each normalised the same way) and ``landed``
  (-1 when every vehicle landed, else ``FAIL_G`` times the fraction that did not).

A metric that is undefined scores ``FAIL_G`` (metrics' ``undefined_g``), and every value is
capped at ``FAIL_G``, so a failed evaluation (every constraint at ``FAIL_G``) is never better
than any flown one. A failed evaluation's objectives are ``FAIL_F``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar, Protocol

import numpy as np

from coordland.live.options import LiveOptions
from coordland.tuning.space import write_parameter_file

if TYPE_CHECKING:
    from coordland.metrics import RunMetrics

#: Constraint value of a failed criterion (crashed run, undefined metric, vehicle not landed).
FAIL_G = 1.0e3
#: Objective value of a failed evaluation (finite, so sorting and plots stay defined).
FAIL_F = 1.0e9

TOUCHDOWN_CONSTRAINTS: tuple[str, ...] = ("landed", "TD_sink", "TD_x_min", "TD_x_max", "TD_y")
OBJECTIVE_NAMES: tuple[str, str] = ("J1_elevator_deg2s", "J2_tvc_deg2s")


def closed_loop_constraint_names() -> tuple[str, ...]:
    from coordland.metrics import CONSTRAINT_NAMES

    return tuple(CONSTRAINT_NAMES) + TOUCHDOWN_CONSTRAINTS


@dataclass(frozen=True, slots=True)
class EvalJob:
    """What one evaluation flies (picklable; paths as strings)."""

    controller: str
    x: tuple[float, ...]
    scenario_path: str
    seed: int
    out_path: str  # the log to write (the parameter file goes beside it)
    base_params: str
    duration_s: float | None = None
    note: str = ""  # e.g. "generation 3, candidate 12"
    live: LiveOptions | None = None  # serve this evaluation live (coordland.live); no effect on it


@dataclass(frozen=True, slots=True)
class EvalResult:
    """Objectives (J1, J2), constraints by name, and the log that was scored."""

    objectives: tuple[float, float]
    constraints: Mapping[str, float]
    log_path: str | None
    ok: bool = True
    error: str = ""
    end_reason: str = ""


class Evaluator(Protocol):
    """What the driver needs of an evaluation function."""

    @property
    def tag(self) -> str:
        """Identifies what the evaluator computes (cache key and checkpoint header)."""
        ...

    @property
    def constraint_names(self) -> tuple[str, ...]: ...

    def __call__(self, job: EvalJob) -> EvalResult: ...


def failed_result(
    constraint_names: tuple[str, ...], error: str, log_path: str | None = None
) -> EvalResult:
    """An infeasible result: every constraint ``FAIL_G``, both objectives ``FAIL_F``."""
    return EvalResult(
        (FAIL_F, FAIL_F), dict.fromkeys(constraint_names, FAIL_G), log_path, False, error
    )


def _cap(value: float) -> float:
    return min(float(value), FAIL_G) if math.isfinite(value) else FAIL_G


def score_metrics(metrics: RunMetrics) -> tuple[tuple[float, float], dict[str, float]]:
    """Objectives and constraints of a scored run (module docstring for the definitions)."""
    obj = metrics.objectives()
    j1, j2 = obj["J1_elevator_deg2s"], obj["J2_tvc_deg2s"]
    objectives = (
        j1 if math.isfinite(j1) else FAIL_F,
        j2 if math.isfinite(j2) else FAIL_F,
    )
    g = {k: _cap(v) for k, v in metrics.constraint_values().items()}
    crit = metrics.config.criteria
    vms = list(metrics.vehicles.values())
    n = max(len(vms), 1)
    not_landed = sum(not vm.landed for vm in vms) if vms else 1
    g["landed"] = -1.0 if not_landed == 0 else FAIL_G * not_landed / n

    def worst(values: list[float]) -> float:
        if not values or not all(math.isfinite(v) for v in values):
            return FAIL_G
        return _cap(max(values))

    tds = [vm.touchdown for vm in vms]
    g["TD_sink"] = worst([td.sink_rate_fps / crit.sink_max_fps - 1.0 for td in tds])
    g["TD_x_min"] = worst([1.0 - td.x_m / crit.x_min_m for td in tds])
    g["TD_x_max"] = worst([td.x_m / crit.x_max_m - 1.0 for td in tds])
    g["TD_y"] = worst([abs(td.y_m) / crit.y_max_abs_m - 1.0 for td in tds])
    return objectives, g


def params_path_for(log_path: Path) -> Path:
    """The parameter file written beside a log: ``gGGG_iIII.mcap`` -> ``gGGG_iIII.params.json``."""
    return log_path.with_name(log_path.name.split(".")[0] + ".params.json")


@dataclass(frozen=True, slots=True)
class ClosedLoopEvaluator:
    """Fly the full scenario with the candidate's parameters and score its MCAP log.

    ``coordland.runner.run_scenario`` with ``controller_factory(controller,
    ControllerOptions(params=<the candidate's file>))`` on ``load_scenario(job.scenario_path)``;
    then ``metrics_from_file`` with ``undefined_g = FAIL_G``. Exceptions propagate: the batch
    child turns them into a failed outcome and the driver into :func:`failed_result`.
    """

    #: Modules the batch's forkserver imports once, so each evaluation starts with them loaded.
    preload: ClassVar[tuple[str, ...]] = (
        "jsbsim", "pandas", "coordland.runner", "coordland.metrics", "coordland.log.reader",
        "coordland.controllers.registry", "coordland.controllers.smc.controller", "coordland.controllers.fuzzy.engine",
    )  # fmt: skip

    @property
    def tag(self) -> str:
        from coordland import __version__

        return f"closed-loop/coordland-{__version__}"

    @property
    def constraint_names(self) -> tuple[str, ...]:
        return closed_loop_constraint_names()

    def __call__(self, job: EvalJob) -> EvalResult:
        from coordland.controllers.registry import ControllerOptions, controller_factory
        from coordland.metrics import MetricsConfig, metrics_from_file
        from coordland.paths import jsbsim_root
        from coordland.runner import RunOptions, run_scenario
        from coordland.scenario import load_scenario

        out = Path(job.out_path)
        params_path = params_path_for(out)
        write_parameter_file(
            job.controller, Path(job.base_params), np.array(job.x), params_path, job.note
        )
        root = jsbsim_root()
        scenario = load_scenario(Path(job.scenario_path), root / "scripts")
        make = controller_factory(job.controller, ControllerOptions(params=params_path))
        text = json.dumps({"params": str(params_path), "tuning": job.note})
        result = run_scenario(
            scenario,
            make,
            job.controller,
            RunOptions(
                out,
                seed=job.seed,
                parameters=text,
                duration_s=job.duration_s,
                live=job.live,
                log_in_process=True,  # one core per evaluation: the batch fills the cores
            ),
        )
        metrics = metrics_from_file(out, MetricsConfig(undefined_g=FAIL_G))
        objectives, g = score_metrics(metrics)
        return EvalResult(objectives, g, str(out), True, "", result.end_reason)
