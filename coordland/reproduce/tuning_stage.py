"""Stages 1 and 3: NSGA-II tuning (``coordland.tuning.driver.tune``) and the member chosen.

The chosen member (pre-declared, docs/reproduction.md): the feasible front member with the
lowest J1 + J2 (both deg^2 s: the least total control effort of Eq. 20); ties to the lower J1.
When no member is feasible, the front's single least-violating member (``tune``'s knee then)
is taken and the report says it is infeasible.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from coordland.errors import InputError

if TYPE_CHECKING:
    from coordland.tuning.driver import GenerationStats


@dataclass(frozen=True, slots=True)
class Chosen:
    controller: str
    params: Path  # parameter file of the chosen member
    j1: float
    j2: float
    feasible: bool
    member: int  # row of front.csv
    generation: int
    index: int


def run_tuning(
    controller: str,
    scenario: Path,
    out_dir: Path,
    *,
    pop: int,
    generations: int,
    workers: int,
    scheduler: str | None,
    on_generation: Callable[[GenerationStats], None] | None = None,
) -> dict[str, object]:
    """Tune ``controller`` into ``out_dir`` (resuming tune's own checkpoint if there is one);
    return the figures the report needs (evaluations, eval rate)."""
    from coordland.tuning.config import TuneConfig
    from coordland.tuning.driver import RUN_FILE, tune

    config = TuneConfig(controller, scenario, seed=1, sim_seed=2, pop_size=pop, n_gen=generations)
    result = tune(config, out_dir, resume=(out_dir / RUN_FILE).exists(), workers=workers,
                  scheduler=scheduler, progress=on_generation)  # fmt: skip
    evaluated = sum(s.evaluated for s in result.history)
    elapsed = sum(s.elapsed_s for s in result.history)
    return {
        "evaluations": result.evaluations, "generations": result.generations,
        "evaluated_this_session": evaluated, "evaluation_wall_s": elapsed,
        "eval_per_s": evaluated / elapsed if elapsed > 0 else math.nan,
        "front_size": result.front_size, "feasible": result.feasible,
        "knee_json": str(result.knee_json),
    }  # fmt: skip


def front_rows(front_csv: Path) -> list[dict[str, str]]:
    try:
        with front_csv.open(newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))
    except OSError as exc:
        raise InputError(f"{front_csv}: cannot read ({exc.strerror})") from None


def choose(rows: list[dict[str, str]]) -> int:
    """Row index of the chosen member (module docstring)."""
    if not rows:
        raise InputError("front.csv: no members")
    feasible = [i for i, r in enumerate(rows) if r["feasible"] == "1"]
    if not feasible:
        knee = [i for i, r in enumerate(rows) if r["knee"] == "1"]
        return knee[0] if knee else 0
    return min(feasible, key=lambda i: (float(rows[i]["J1_elevator_deg2s"]) + float(rows[i]["J2_tvc_deg2s"]),
                                        float(rows[i]["J1_elevator_deg2s"])))  # fmt: skip


def write_chosen(controller: str, tune_dir: Path, target: Path) -> Chosen:
    """Write the chosen member's parameter file to ``target``."""
    from coordland.tuning.space import parameter_space, write_parameter_file

    rows = front_rows(tune_dir / "front.csv")
    i = choose(rows)
    space = parameter_space(controller, None, None)
    row = rows[i]
    x = np.array([float(row[n]) for n in space.names])
    j1, j2 = float(row["J1_elevator_deg2s"]), float(row["J2_tvc_deg2s"])
    feasible = row["feasible"] == "1"
    note = (f"coordland reproduce: {controller} member {i} of {tune_dir / 'front.csv'} "
            f"(lowest J1 + J2 of the feasible front: J1 {j1:.6g}, J2 {j2:.6g} deg^2 s)"
            if feasible else f"coordland reproduce: {controller}, NO FEASIBLE MEMBER, least violation")  # fmt: skip
    tmp = target.with_name(target.stem + ".partial.json")
    write_parameter_file(controller, space.base_params, x, tmp, note)
    tmp.replace(target)
    return Chosen(
        controller, target, j1, j2, feasible, i, int(row["generation"]), int(row["index"])
    )


def chosen_to_dict(c: Chosen) -> dict[str, object]:
    return {"controller": c.controller, "params": str(c.params), "j1": c.j1, "j2": c.j2,
            "feasible": c.feasible, "member": c.member, "generation": c.generation, "index": c.index}  # fmt: skip


def chosen_from_dict(d: dict[str, Any]) -> Chosen:
    return Chosen(
        str(d["controller"]),
        Path(str(d["params"])),
        float(d["j1"]),
        float(d["j2"]),
        bool(d["feasible"]),
        int(d["member"]),
        int(d["generation"]),
        int(d["index"]),
    )


def evaluations(tune_dir: Path) -> list[dict[str, Any]]:
    """Every evaluation of a tuning run (cache.jsonl): J1, J2, feasible, generation, index."""
    out: list[dict[str, Any]] = []
    path = tune_dir / "cache.jsonl"
    if not path.exists():
        return out
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.strip():
            continue
        try:
            d = json.loads(line)
        except json.JSONDecodeError:
            continue  # a torn last line: tune's own loader drops it too
        out.append({"J1": d["F"][0], "J2": d["F"][1], "feasible": all(g <= 0 for g in d["G"]),
                    "ok": d["ok"], "generation": d["generation"], "index": d["index"]})  # fmt: skip
    return out
