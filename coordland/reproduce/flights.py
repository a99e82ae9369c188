"""Flying a set of controllers over a set of conditions, each flight isolated, scored from its log.

A thin stage over the Monte Carlo machinery (:mod:`coordland.montecarlo`: the per-run draw and
the atmosphere properties; :mod:`coordland.batch`: one process per flight, local or Dask). Each
flight writes ``RUN.mcap`` and, when scored, ``RUN.rows.json`` (the rows of
:func:`coordland.reproduce.measures.flight_rows`) beside it; a flight whose rows file exists is
not flown again, so an interrupted stage resumes where it stopped.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from coordland.reproduce.conditions import Condition


@dataclass(frozen=True, slots=True)
class Flyer:
    """A controller as flown: registry name, files, and the label the report uses."""

    label: str
    controller: str
    params: str | None = None
    weights: str | None = None


@dataclass(frozen=True, slots=True)
class FlightJob:
    condition: Condition
    flyer: Flyer
    run: int
    seed: int
    wind_kts: float
    wind_from_deg: float
    scenario: str
    out_path: str


def draw(condition: Condition, runs: int) -> list[tuple[int, float, float]]:
    """(seed, wind speed kt, wind from deg) of each run: ``coordland.montecarlo.draw_jobs``."""
    from coordland.montecarlo import McConfig, draw_jobs

    config = McConfig(runs=runs, seed=condition.seed, wind_max_kts=condition.wind_max_kts)
    return [(j.seed, j.wind_kts, j.wind_from_deg) for j in draw_jobs(config, Path("."))]


def plan(
    conditions: Sequence[tuple[Condition, int]],
    flyers: Sequence[Flyer],
    scenario: Path,
    out_dir: Path,
) -> list[FlightJob]:
    """Every (condition, run, flyer), flyers innermost: run k of a condition is one draw."""
    jobs = []
    for condition, runs in conditions:
        for k, (seed, wind, wind_from) in enumerate(draw(condition, runs)):
            for flyer in flyers:
                path = out_dir / condition.name / flyer.label / f"run_{k:04d}.mcap"
                jobs.append(FlightJob(condition, flyer, k, seed, wind, wind_from, str(scenario), str(path)))  # fmt: skip
    return jobs


def atmosphere(job: FlightJob) -> tuple[tuple[str, float], ...]:
    from coordland.montecarlo import McConfig, McJob
    from coordland.montecarlo import atmosphere as mc_atmosphere

    c = job.condition
    config = McConfig(runs=1, wind_max_kts=c.wind_max_kts, turbulence_severity=c.turbulence_severity,
                      turbulence_wind_kts=c.turbulence_wind_kts)  # fmt: skip
    mc = McJob(job.run, job.seed, job.wind_kts, job.wind_from_deg, job.out_path, config)
    return mc_atmosphere(mc) + c.fault


def rows_path(log: Path) -> Path:
    return log.with_name(log.name.removesuffix(".mcap") + ".rows.json")


def fly(job: FlightJob) -> list[dict[str, Any]]:
    """One flight, in a child process: fly, score the log it wrote, store the rows."""
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.paths import jsbsim_root
    from coordland.reproduce.measures import flight_rows
    from coordland.runner import RunOptions, run_scenario
    from coordland.scenario import load_scenario

    f, c = job.flyer, job.condition
    root = jsbsim_root()
    scenario = load_scenario(Path(job.scenario), root / "scripts")
    make = controller_factory(f.controller, ControllerOptions(
        Path(f.params) if f.params else None, Path(f.weights) if f.weights else None))  # fmt: skip
    note = json.dumps({"reproduce": c.name, "run": job.run, "wind_kts": job.wind_kts,
                       "wind_from_deg": job.wind_from_deg, "params": f.params, "weights": f.weights})  # fmt: skip
    out = Path(job.out_path)
    run_scenario(scenario, make, f.controller,
                 RunOptions(out, seed=job.seed, parameters=note, properties=atmosphere(job)))  # fmt: skip
    rows = [{**_keys(job), **r} for r in flight_rows(str(out))]
    target = rows_path(out)
    tmp = target.with_name(target.name + ".partial")
    tmp.write_text(json.dumps(rows, allow_nan=True) + "\n", encoding="utf-8")
    os.replace(tmp, target)
    return rows


def _keys(job: FlightJob) -> dict[str, Any]:
    return {"condition": job.condition.name, "controller": job.flyer.label, "run": job.run,
            "seed": job.seed, "wind_kts": job.wind_kts, "wind_from_deg": job.wind_from_deg,
            "log": job.out_path}  # fmt: skip


def fly_all(
    jobs: Sequence[FlightJob],
    *,
    workers: int,
    scheduler: str | None,
    timeout_s: float = 1800.0,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Fly every job whose rows are not stored yet; return all rows (failed flights: one row
    with ``end_reason`` "run failed: ..." and ``landed`` False)."""
    from coordland.batch import run_batch

    todo = []
    for job in jobs:
        log = Path(job.out_path)
        if rows_path(log).exists():
            continue
        for stale in (log, log.with_name(log.name + ".partial")):  # left by an interrupted stage
            stale.unlink(missing_ok=True)
        log.parent.mkdir(parents=True, exist_ok=True)
        todo.append(job)
    failed: dict[str, str] = {}
    outcomes = [] if not todo else run_batch(fly, todo, workers=workers, scheduler=scheduler, timeout_s=timeout_s,
                         preload=("jsbsim", "pandas", "coordland.runner", "coordland.metrics"))  # fmt: skip
    for job, out in zip(todo, outcomes, strict=True):
        if not out.ok:
            failed[job.out_path] = (out.error or "failed").splitlines()[0]
    if progress is not None:
        progress(len(jobs), len(jobs))
    rows: list[dict[str, Any]] = []
    for job in jobs:
        path = rows_path(Path(job.out_path))
        if path.exists():
            rows += json.loads(path.read_text(encoding="utf-8"))
        else:
            rows.append({**_keys(job), "vehicle": "", "landed": False,
                         "end_reason": f"run failed: {failed.get(job.out_path, 'no result')}"})  # fmt: skip
    return pd.DataFrame(rows)
