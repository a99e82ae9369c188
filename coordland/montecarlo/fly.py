"""One campaign run, in a batch child process: fly the draws with one controller, score the log.

The child writes its log under a name of its own (``.mc_KKKK.<token>.mcap`` beside the final
one); the supervising process renames it to ``mc_KKKK.mcap`` once the child has returned, so
only a live campaign ever creates a final name, and a run is idempotent: flown again it
writes the same bytes (the log holds no file name, no wall clock).
"""

from __future__ import annotations

import errno
import json
import math
import os
from dataclasses import dataclass, replace
from pathlib import Path

from coordland.live.options import LiveOptions
from coordland.montecarlo.draws import RunDraw
from coordland.scenario import Scenario

#: errno values that mean "the output cannot be written": the campaign stops with exit 2.
STORAGE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM)
STORAGE_TEXTS = tuple(os.strerror(e) for e in STORAGE_ERRNOS)


class StorageError(Exception):
    """The run's output could not be written (full disk, read-only or unwritable folder)."""


@dataclass(frozen=True, slots=True)
class FlyJob:
    """What one child flies (picklable; paths as strings)."""

    controller: str
    draw: RunDraw
    scenario_path: str
    out_path: str  # the child's own log name
    params: str | None = None
    weights: str | None = None
    duration_s: float | None = None
    #: serve this run live (``mc --live``: the one watched run); never part of the log
    live: LiveOptions | None = None


def run_parameters(job: FlyJob) -> str:
    """The ``parameters`` metadata of the log: the run's draws (no path, no clock)."""
    d = job.draw
    return json.dumps(
        {"monte_carlo_run": d.run, "campaign_seed": d.campaign_seed, "run_seed": d.seed,
         "draws": d.values, "vehicle_draws": d.vehicles, "faults": [f.label + f" on {f.spec.vehicle}" for f in d.faults],
         "params_file": Path(job.params).name if job.params else None,
         "weights_file": Path(job.weights).name if job.weights else None},
        sort_keys=True, default=lambda v: None,
    )  # fmt: skip


def fly_one(job: FlyJob) -> list[dict[str, object]]:
    """Fly, then score the log just written; one row of metrics per vehicle."""
    try:
        return _fly(job)
    except OSError as exc:
        if exc.errno in STORAGE_ERRNOS:
            raise StorageError(f"{exc.filename or job.out_path}: {exc.strerror}") from None
        raise
    except Exception as exc:  # the log writer reports a file it cannot create as InputError
        if any(text in str(exc) for text in STORAGE_TEXTS):
            raise StorageError(str(exc)) from None
        raise


def _fly(job: FlyJob) -> list[dict[str, object]]:
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.log.reader import read_run
    from coordland.metrics import compute_metrics
    from coordland.montecarlo.inject import CampaignHooks
    from coordland.paths import jsbsim_root
    from coordland.runner import RunOptions, run_scenario
    from coordland.scenario import load_scenario

    root = jsbsim_root()
    scenario = load_scenario(Path(job.scenario_path), root / "scripts")
    scenario = with_comm_draws(scenario, job.draw)
    names = tuple(v.name for v in scenario.vehicles)
    lanes = scenario.lanes()
    hooks = CampaignHooks(job.draw, names, [lanes[n].heading_deg for n in names])
    options = ControllerOptions(
        Path(job.params) if job.params else None, Path(job.weights) if job.weights else None
    )
    make = controller_factory(job.controller, options)
    out = Path(job.out_path)
    run_scenario(scenario, make, job.controller, RunOptions(
        out, seed=job.draw.seed, parameters=run_parameters(job), duration_s=job.duration_s, hooks=hooks,
        live=job.live, log_in_process=True,  # one core per run: the batch fills the cores
    ))  # fmt: skip
    run = read_run(out, commands=False)  # the rows below use no command table
    m = compute_metrics(run)
    rows: list[dict[str, object]] = []
    for name, v in m.vehicles.items():
        td = v.touchdown
        rows.append({
            "vehicle": name, "landed": bool(v.landed), "end_reason": v.end_reason or "",
            "touched_down": bool(td.touched_down), "sink_rate_fps": td.sink_rate_fps,
            "touchdown_x_m": td.x_m, "touchdown_y_m": td.y_m, "touchdown_t_s": td.t_s,
            "touchdown_spread_s": m.team.touchdown_spread_s, "nz_peak_g": v.nz_peak_run_g,
            "nz_peak_airborne_g": v.nz_peak_airborne_g,
            "nz_peak_touchdown_g": v.nz_peak_touchdown_g,
            "j1_deg2s": v.j1_elevator_deg2s, "j2_deg2s": v.j2_tvc_deg2s,
            "elevator_max_abs_deg": v.elevator_max_abs_deg, "tvc_max_abs_deg": v.tvc_max_abs_deg,
        })  # fmt: skip
    return rows


def with_comm_draws(scenario: Scenario, draw: RunDraw) -> Scenario:
    """The scenario with this run's data-link delay and loss (if the campaign draws them)."""
    delay, drop = draw.values["comm_delay_s"], draw.values["comm_drop_probability"]
    coord = scenario.coordination
    if math.isfinite(delay):
        coord = replace(coord, delay_s=delay)
    if math.isfinite(drop):
        coord = replace(coord, drop_probability=drop)
    if coord is scenario.coordination:
        return scenario
    coord.validate(tuple(v.name for v in scenario.vehicles))
    return replace(scenario, coordination=coord)
