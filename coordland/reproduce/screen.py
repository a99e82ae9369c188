"""The robustness screen a tuned member (or the trained network) must pass to be shipped.

Rule (fixed before any run, docs/reproduction.md): a candidate flies ``screen_runs`` seeded
runs of :data:`coordland.reproduce.conditions.SCREEN` (steady wind 0-15 kt, Milspec severity 3:
issue 8's turbulence acceptance conditions). It **passes** when every run was flown, every
vehicle of every run landed inside the touchdown criteria (sink <= 6 ft/s, 60.96-822.96 m past
the threshold, within 10 m of the centreline: ``coordland.metrics`` ``landed``) and every
run's touchdown spread is at most :data:`SPREAD_MAX_S`. Every candidate of a controller flies
the same draws.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import pandas as pd

SPREAD_MAX_S = 1.0  # issue 8's acceptance: touchdowns of the team within 1 s


@dataclass(frozen=True, slots=True)
class ScreenResult:
    passed: bool
    runs: int
    runs_flown: int
    vehicles_landed: int
    vehicles: int
    spread_max_s: float
    why: str

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def judge(rows: pd.DataFrame, runs: int) -> ScreenResult:
    """The verdict of the rule above from a campaign table of one controller."""
    flown = rows[rows["process_ok"].astype(bool)]
    runs_flown = int(flown["run"].nunique())
    landed = int(flown["landed"].astype(bool).sum())
    vehicles = int(len(flown))
    spreads = pd.to_numeric(flown.groupby("run")["touchdown_spread_s"].first(), errors="coerce")
    spread = float(spreads.max()) if spreads.notna().any() else math.nan
    problems = []
    if runs_flown < runs:
        problems.append(f"{runs - runs_flown} of {runs} runs not flown")
    if landed < vehicles:
        problems.append(f"{landed}/{vehicles} vehicles inside the criteria")
    if spreads.isna().any() or not spread <= SPREAD_MAX_S:
        problems.append(f"touchdown spread max {spread:.2f} s > {SPREAD_MAX_S:g} s"
                        if math.isfinite(spread) else "touchdown spread undefined")  # fmt: skip
    passed = not problems and vehicles > 0
    why = (
        f"{landed}/{vehicles} vehicles inside the criteria, spread max {spread:.2f} s"
        if passed
        else "; ".join(problems) or "nothing flown"
    )
    return ScreenResult(passed, runs, runs_flown, landed, vehicles, spread, why)


def screen(
    label: str,
    controller: str,
    params: str | None,
    weights: str | None,
    runs: int,
    scenario: Path,
    out_dir: Path,
    *,
    workers: int,
    scheduler: str | None,
    quiet: bool,
) -> ScreenResult:
    """Fly the screen of one candidate into ``out_dir`` (resumable) and judge it."""
    from coordland.reproduce.conditions import SCREEN
    from coordland.reproduce.flights import Flyer, fly_condition

    rows = fly_condition(SCREEN, [Flyer(label, controller, params, weights)], runs, scenario,
                         out_dir, workers=workers, scheduler=scheduler, quiet=quiet, measures=False)  # fmt: skip
    return judge(rows, runs)
