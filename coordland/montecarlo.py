"""``coordland mc``: batch Monte Carlo of a scenario under dispersed wind and turbulence.

Run k gets its own seed, ``SeedSequence(seed, spawn_key=(k,))``, which draws its wind (speed
uniform in [0, wind_max_kts], from a uniform direction) and seeds JSBSim's turbulence and the
communication losses. Each run flies in its own process (coordland.batch), writes its MCAP log,
and is scored *from that log* in the child; a run whose process dies (a JSBSim abort) is recorded
as failed and the batch goes on. Outputs in DIR: ``runs/mc_KKKK.mcap``, ``mc_runs.csv`` (one row
per run and vehicle) and ``mc_summary.json``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from coordland.batch import run_batch
from coordland.errors import InputError
from coordland.live.options import LiveOptions

KTS_TO_FPS = 6076.11549 / 3600.0
MILSPEC = 3.0  # atmosphere/turb-type: 3 = Milspec Dryden (JSBSim FGWinds)


@dataclass(frozen=True, slots=True)
class McConfig:
    runs: int
    controller: str = "baseline"
    scenario: str | None = None  # path or name in scripts/; None: the default
    seed: int = 2
    wind_max_kts: float = 10.0
    turbulence_severity: int = 0  # Milspec severity 0 (off) .. 7
    turbulence_wind_kts: float = 15.0  # windspeed_at_20ft_AGL of the turbulence model
    workers: int = 1
    scheduler: str | None = None
    timeout_s: float = 900.0
    params: str | None = None
    weights: str | None = None
    #: serve run ``live_run`` live over the Foxglove WebSocket protocol (coordland.live)
    live: LiveOptions | None = None
    live_run: int = 0

    def __post_init__(self) -> None:
        if self.live is not None and not 0 <= self.live_run < self.runs:
            raise InputError(f"--live-run {self.live_run}: must be 0..{self.runs - 1}")
        if self.runs < 1:
            raise InputError(f"--runs must be >= 1, got {self.runs}")
        if not (math.isfinite(self.wind_max_kts) and self.wind_max_kts >= 0):
            raise InputError(f"--wind-max-kts must be >= 0, got {self.wind_max_kts}")
        if not 0 <= self.turbulence_severity <= 7:
            raise InputError(
                f"--turbulence must be a Milspec severity 0..7, got {self.turbulence_severity}"
            )
        if not (math.isfinite(self.turbulence_wind_kts) and self.turbulence_wind_kts >= 0):
            raise InputError(f"--turbulence-wind-kts must be >= 0, got {self.turbulence_wind_kts}")


@dataclass(frozen=True, slots=True)
class McJob:
    index: int
    seed: int
    wind_kts: float
    wind_from_deg: float
    out_path: str
    config: McConfig


def draw_jobs(config: McConfig, out_dir: Path) -> list[McJob]:
    jobs = []
    for k in range(config.runs):
        ss = np.random.SeedSequence(config.seed, spawn_key=(k,))
        rng = np.random.default_rng(ss)
        run_seed = int(ss.generate_state(1)[0] % 2_000_000_000) + 2
        wind = float(rng.uniform(0.0, config.wind_max_kts))
        wind_from = float(rng.uniform(0.0, 360.0))
        jobs.append(
            McJob(k, run_seed, wind, wind_from, str(out_dir / "runs" / f"mc_{k:04d}.mcap"), config)
        )
    return jobs


def atmosphere(job: McJob) -> tuple[tuple[str, float], ...]:
    """JSBSim properties of this run's atmosphere: a steady wind (blowing *from* wind_from_deg)
    and, with a severity, Milspec turbulence."""
    speed = job.wind_kts * KTS_TO_FPS
    to = math.radians(job.wind_from_deg + 180.0)  # JSBSim's wind vector points where the air goes
    props = [
        ("atmosphere/wind-north-fps", speed * math.cos(to)),
        ("atmosphere/wind-east-fps", speed * math.sin(to)),
    ]
    c = job.config
    if c.turbulence_severity > 0:
        props += [
            ("atmosphere/turb-type", MILSPEC),
            (
                "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
                c.turbulence_wind_kts * KTS_TO_FPS,
            ),
            ("atmosphere/turbulence/milspec/severity", float(c.turbulence_severity)),
        ]
    return tuple(props)


def fly_one(job: McJob) -> list[dict[str, object]]:
    """One run, in a child process: fly, then score the log it wrote."""
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.metrics import metrics_from_file
    from coordland.paths import jsbsim_root
    from coordland.runner import RunOptions, run_scenario
    from coordland.scenario import load_scenario, resolve_scenario_path

    c = job.config
    root = jsbsim_root()
    scenario = load_scenario(resolve_scenario_path(c.scenario, root / "scripts"), root / "scripts")
    options = ControllerOptions(
        Path(c.params) if c.params else None, Path(c.weights) if c.weights else None
    )
    make = controller_factory(c.controller, options)
    params = json.dumps({"monte_carlo_run": job.index, "wind_kts": job.wind_kts, "wind_from_deg": job.wind_from_deg,
                         "turbulence_severity": c.turbulence_severity})  # fmt: skip
    run_scenario(scenario, make, c.controller,
                 RunOptions(Path(job.out_path), seed=job.seed, parameters=params, properties=atmosphere(job),
                            live=c.live if job.index == c.live_run else None))  # fmt: skip
    m = metrics_from_file(job.out_path)
    rows: list[dict[str, object]] = []
    for name, v in m.vehicles.items():
        td = v.touchdown
        rows.append({
            "vehicle": name, "end_reason": v.end_reason or "", "landed": v.landed,
            "sink_rate_fps": td.sink_rate_fps, "touchdown_x_m": td.x_m, "touchdown_y_m": td.y_m,
            "touchdown_t_s": td.t_s, "nz_peak_g": v.nz_peak_run_g, "j1_deg2s": v.j1_elevator_deg2s,
            "j2_deg2s": v.j2_tvc_deg2s, "touchdown_spread_s": m.team.touchdown_spread_s,
        })  # fmt: skip
    return rows


def monte_carlo(config: McConfig, out_dir: Path) -> dict[str, object]:
    csv_path, json_path = out_dir / "mc_runs.csv", out_dir / "mc_summary.json"
    for p in (csv_path, json_path, out_dir / "runs"):
        if p.exists():
            raise InputError(
                f"{p} exists; refusing to overwrite a Monte Carlo run (choose another --out)"
            )
    (out_dir / "runs").mkdir(parents=True)
    jobs = draw_jobs(config, out_dir)
    t0 = time.perf_counter()
    outcomes = run_batch(fly_one, jobs, workers=config.workers, scheduler=config.scheduler,
                         timeout_s=config.timeout_s, preload=("jsbsim", "coordland.runner"))  # fmt: skip
    wall_s = time.perf_counter() - t0
    rows = []
    for job, out in zip(jobs, outcomes, strict=True):
        base = {"run": job.index, "seed": job.seed, "wind_kts": job.wind_kts, "wind_from_deg": job.wind_from_deg,
                "process_ok": out.ok, "log": job.out_path}  # fmt: skip
        if out.ok and out.result is not None:
            rows += [{**base, **r} for r in out.result]
        else:
            first_line = out.error.splitlines()[0] if out.error else "failed"
            rows.append(
                {**base, "vehicle": "", "end_reason": f"run failed: {first_line}", "landed": False}
            )
    frame = pd.DataFrame(rows)
    frame.to_csv(csv_path, index=False)
    ok = frame[frame["process_ok"]]
    sink = ok["sink_rate_fps"].dropna() if "sink_rate_fps" in ok else pd.Series(dtype=float)
    summary: dict[str, object] = {
        "config": asdict(config),
        "runs": config.runs,
        "runs_failed": int(sum(not o.ok for o in outcomes)),
        "vehicle_landings": int(frame["landed"].astype(bool).sum()),
        "vehicle_flights": int(len(frame)),
        "landing_rate": float(frame["landed"].astype(bool).mean()),
        "sink_rate_fps": _stats(sink),
        "touchdown_x_m": _stats(ok["touchdown_x_m"].dropna()) if "touchdown_x_m" in ok else None,
        "abs_touchdown_y_m_max": float(ok["touchdown_y_m"].abs().max())
        if "touchdown_y_m" in ok
        else None,
        "touchdown_spread_s": _stats(ok.groupby("run")["touchdown_spread_s"].first().dropna())
        if len(ok)
        else None,
        "wall_s": wall_s,
    }
    json_path.write_text(json.dumps(summary, indent=2, default=_nan_none) + "\n")
    return summary


def _stats(series: pd.Series) -> dict[str, float] | None:
    if series.empty:
        return None
    return {"mean": float(series.mean()), "std": float(series.std(ddof=0)), "p95": float(series.quantile(0.95)),
            "max": float(series.max()), "min": float(series.min())}  # fmt: skip


def _nan_none(value: object) -> object:
    return None if isinstance(value, float) and math.isnan(value) else str(value)


def format_summary(s: dict[str, object]) -> str:
    sink = s.get("sink_rate_fps") or {}
    x = s.get("touchdown_x_m") or {}
    spread = s.get("touchdown_spread_s") or {}
    assert isinstance(sink, dict) and isinstance(x, dict) and isinstance(spread, dict)
    y = s.get("abs_touchdown_y_m_max")
    y_max = float(y) if isinstance(y, int | float) else float("nan")
    return "\n".join([
        f"runs {s['runs']} ({s['runs_failed']} failed), landings {s['vehicle_landings']}/{s['vehicle_flights']} "
        f"inside the criteria ({100 * float(s['landing_rate']):.1f} %)",  # type: ignore[arg-type]
        f"sink rate ft/s: mean {sink.get('mean', float('nan')):.2f}, p95 {sink.get('p95', float('nan')):.2f}, "
        f"max {sink.get('max', float('nan')):.2f}",
        f"touchdown past threshold m: mean {x.get('mean', float('nan')):.0f}, std {x.get('std', float('nan')):.0f}; "
        f"max |cross-track| {y_max:.2f} m",
        f"touchdown spread s: mean {spread.get('mean', float('nan')):.2f}, max {spread.get('max', float('nan')):.2f}; "
        f"wall {float(s['wall_s']):.1f} s",  # type: ignore[arg-type]
    ])  # fmt: skip
