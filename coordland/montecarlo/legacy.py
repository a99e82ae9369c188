"""The single-controller API of the first ``coordland mc``, kept for callers built on it
(``coordland.reproduce.flights``): ``McConfig``, ``McJob``, ``draw_jobs`` and ``atmosphere``
with their old draws (one generator per run, ``SeedSequence(seed, spawn_key=(k,))``: wind
speed, then direction), so those callers' flights do not change. New code uses
:func:`coordland.montecarlo.run_campaign` (paired controllers, per-key streams).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordland.errors import InputError
from coordland.montecarlo.draws import run_seed
from coordland.montecarlo.inject import atmosphere as _atmosphere


@dataclass(frozen=True, slots=True)
class McConfig:
    runs: int
    controller: str = "baseline"
    scenario: str | None = None
    seed: int = 2
    wind_max_kts: float = 10.0
    turbulence_severity: int = 0  # Milspec severity 0 (off) .. 7
    turbulence_wind_kts: float = 15.0
    workers: int = 1
    scheduler: str | None = None
    timeout_s: float = 900.0
    params: str | None = None
    weights: str | None = None

    def __post_init__(self) -> None:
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
        rng = np.random.default_rng(np.random.SeedSequence(config.seed, spawn_key=(k,)))
        wind = float(rng.uniform(0.0, config.wind_max_kts))
        wind_from = float(rng.uniform(0.0, 360.0))
        path = str(out_dir / "runs" / f"mc_{k:04d}.mcap")
        jobs.append(McJob(k, run_seed(config.seed, k), wind, wind_from, path, config))
    return jobs


def atmosphere(job: McJob) -> tuple[tuple[str, float], ...]:
    """JSBSim properties of the job's steady wind and (with a severity) Milspec turbulence."""
    c = job.config
    return _atmosphere({"wind_kts": job.wind_kts, "wind_from_deg": job.wind_from_deg,
                        "turbulence_severity": float(c.turbulence_severity),
                        "turbulence_wind_kts": c.turbulence_wind_kts})  # fmt: skip
