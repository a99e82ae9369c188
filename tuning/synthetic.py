"""A cheap stand-in for the closed loop: a ZDT1-like score of the parameter vector.

Used by the tests and, clearly labelled, by the benchmark when no real loop is wanted. It goes
through the same motions as :class:`coordland.tuning.evaluate.ClosedLoopEvaluator`: it writes
a "log" (JSON, beside the requested ``.mcap`` path, never an MCAP file), reads it back and
scores what it read. Optionally it calls ``os.abort()`` (the way JSBSim dies on bad input) for
vectors whose first normalised coordinate is below ``abort_below``, or sleeps ``delay_s``.

ZDT1 (Zitzler, Deb, Thiele 2000) on u = (x - lower) / (upper - lower) in [0, 1]^n:
f1 = u0, g = 1 + 9 mean(u1..), f2 = g (1 - sqrt(f1 / g)). Constraint ``c_mean``: mean(u) - 0.8
<= 0 (a feasible region that excludes part of the box); ``landed``: -1.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordland.tuning.evaluate import EvalJob, EvalResult

SYNTHETIC_CONSTRAINTS: tuple[str, ...] = ("c_mean", "landed")


def zdt1(u: np.ndarray) -> tuple[float, float]:
    f1 = float(u[0])
    g = 1.0 + 9.0 * float(np.mean(u[1:])) if u.size > 1 else 1.0
    return f1, g * (1.0 - math.sqrt(f1 / g))


@dataclass(frozen=True, slots=True)
class SyntheticEvaluator:
    """ZDT1 of the normalised vector, written as a fake log and scored from it."""

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    abort_below: float | None = None
    delay_s: float = 0.0

    @property
    def tag(self) -> str:
        return f"synthetic-zdt1/abort_below={self.abort_below}"

    @property
    def constraint_names(self) -> tuple[str, ...]:
        return SYNTHETIC_CONSTRAINTS

    def __call__(self, job: EvalJob) -> EvalResult:
        lo, hi = np.array(self.lower), np.array(self.upper)
        u = (np.array(job.x, dtype=np.float64) - lo) / (hi - lo)
        if self.abort_below is not None and u[0] < self.abort_below:
            os.abort()
        log = Path(job.out_path).with_suffix(".synthetic.json")
        f1, f2 = zdt1(u)
        # like the MCAP writer: NAME.partial while writing, renamed at the end, never over a file
        # that appeared meanwhile (what an orphan of a killed run would do to a resumed one)
        partial = log.with_name(log.name + ".partial")
        existed = log.exists()
        with open(partial, "w", encoding="utf-8") as f:
            f.write(
                json.dumps(
                    {"x": list(job.x), "f": [f1, f2], "mean_u": float(u.mean()), "pid": os.getpid()}
                )
            )
            f.flush()
        if self.delay_s > 0:
            time.sleep(self.delay_s)
        if not existed and log.exists():
            raise RuntimeError(f"{log} appeared while writing")
        os.replace(partial, log)
        data = json.loads(log.read_text())
        g = {"c_mean": data["mean_u"] - 0.8, "landed": -1.0}
        return EvalResult((data["f"][0], data["f"][1]), g, str(log), True, "", "synthetic")
