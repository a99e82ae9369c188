"""Flying controllers over a condition: one Monte Carlo campaign per (stage, condition).

A thin layer over :func:`coordland.montecarlo.run_campaign` (docs/montecarlo.md): paired draws,
one process per flight, exact resume, the campaign table (touchdown, load factor, J1/J2 per
vehicle) and its summary with intervals. On top of the campaign's columns each log is scored
once more for the figures the claims need (:func:`coordland.reproduce.measures.flight_rows`:
oscillation indices, mean |γ|, tracking error, Table 2 values), in child processes, stored
beside the log as ``mc_KKKK.measures.json`` so a resumed stage does not read a log twice.

Rows come back labelled with the report's names (:class:`Flyer` ``label``) and the condition.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from coordland.reproduce.conditions import Condition

#: Wall-time limit of one flight (its process is killed beyond it; the flight counts as failed).
FLIGHT_TIMEOUT_S = 1800.0


@dataclass(frozen=True, slots=True)
class Flyer:
    """A controller as flown: registry name, files, and the label the report uses."""

    label: str
    controller: str
    params: str | None = None
    weights: str | None = None


def campaign_spec(condition: Condition, flyers: Sequence[Flyer], runs: int, scenario: Path) -> Any:
    """The :class:`CampaignSpec` of ``runs`` draws of ``condition`` for ``flyers``."""
    from coordland.montecarlo import CampaignSpec

    return CampaignSpec(
        scenario=str(scenario), controllers=tuple(f.controller for f in flyers), runs=runs,
        seed=condition.seed, dispersions=dict(condition.dispersions), faults=condition.faults,
        timeout_s=FLIGHT_TIMEOUT_S,
        params={f.controller: f.params for f in flyers if f.params},
        weights={f.controller: f.weights for f in flyers if f.weights},
        source=f"reproduce condition {condition.name}",
    )  # fmt: skip


def measures_path(log: Path) -> Path:
    return log.with_name(log.name.removesuffix(".mcap") + ".measures.json")


def score(log: str) -> list[dict[str, Any]]:
    """The measures of one log (in a child process), stored beside it."""
    from coordland.reproduce.measures import flight_rows

    rows = flight_rows(log)
    target = measures_path(Path(log))
    tmp = target.with_name(target.name + ".partial")
    tmp.write_text(json.dumps(rows, allow_nan=True) + "\n", encoding="utf-8")
    os.replace(tmp, target)
    return rows


def fly_condition(
    condition: Condition,
    flyers: Sequence[Flyer],
    runs: int,
    scenario: Path,
    out_dir: Path,
    *,
    workers: int,
    scheduler: str | None,
    quiet: bool,
    measures: bool = True,
) -> pd.DataFrame:
    """Fly (or resume) the campaign of ``condition`` into ``out_dir``; one row per flight and
    vehicle: the campaign's columns, the measures, ``condition`` and ``controller`` = label.

    A flight that could not be flown keeps the campaign's row (``process_ok`` False, ``landed``
    False, ``end_reason`` "run failed: ..."), without measures. ``measures`` False: the
    campaign's columns alone (no log is read again)."""
    from coordland.batch import run_batch
    from coordland.montecarlo import run_campaign

    spec = campaign_spec(condition, flyers, runs, scenario)
    resume = (out_dir / "campaign.json").exists()
    if not resume and out_dir.exists():  # killed before its campaign.json: nothing complete in it
        shutil.rmtree(out_dir)
    result = run_campaign(spec, out_dir, workers=workers, scheduler=scheduler, resume=resume,
                          progress=not quiet)  # fmt: skip
    table = pd.read_csv(result.csv_path)
    logs = sorted({str(out_dir / p) for p in table.loc[table["process_ok"].astype(bool), "log"]})
    todo = [p for p in logs if measures and not measures_path(Path(p)).exists()]
    if todo:
        for o in run_batch(score, todo, workers=workers, scheduler=scheduler, timeout_s=600.0,
                           preload=("pandas", "coordland.metrics", "coordland.log.reader")):  # fmt: skip
            if not o.ok:
                raise RuntimeError(f"scoring {todo[o.index]} failed: {o.error.splitlines()[0]}")
    extra: list[dict[str, Any]] = []
    for p in logs if measures else []:
        for r in json.loads(measures_path(Path(p)).read_text(encoding="utf-8")):
            extra.append({"log": str(Path(p).relative_to(out_dir)), **r})
    label = {f.controller: f.label for f in flyers}
    table["controller"] = table["controller"].map(label)
    table["condition"] = condition.name
    table["log"] = table["log"].astype(object)
    if extra:
        ex = pd.DataFrame(extra)
        keep = [c for c in ex.columns if c not in table.columns or c in ("log", "vehicle")]
        table = table.merge(ex[keep], on=["log", "vehicle"], how="left")
    table["log"] = [str(out_dir / p) if isinstance(p, str) and p else "" for p in table["log"]]
    table.attrs["summary"] = result.summary
    return table
