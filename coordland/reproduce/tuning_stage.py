"""Stages 1 and 3: NSGA-II tuning (``coordland.tuning.driver.tune``) and the member chosen.

The chosen member (pre-declared, docs/reproduction.md): the feasible front members are ranked
by J1 + J2 (both deg^2 s: the least total control effort of Eq. 20; ties to the lower J1), not
by the knee; the first of them, at most ``screen_candidates`` tried, that passes the robustness
screen of :mod:`coordland.reproduce.screen` is chosen and may be shipped. When none of those
passes, the lowest-J1 + J2 feasible member is flown in the campaign (the claims need a tuned
controller) but marked *not shippable*. When no member is feasible, the front's single
least-violating member (``tune``'s knee then) is flown, marked infeasible, and not screened.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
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
    screen_passed: bool = False  # passed the robustness screen: shippable
    screened: tuple[dict[str, Any], ...] = ()  # every candidate screened, in order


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
    base_params: Path | None = None,
) -> dict[str, object]:
    """Tune ``controller`` into ``out_dir`` (resuming tune's own checkpoint if there is one);
    return the figures the report needs (evaluations, eval rate)."""
    from coordland.tuning.config import TuneConfig
    from coordland.tuning.driver import RUN_FILE, tune

    config = TuneConfig(controller, scenario, seed=1, sim_seed=2, pop_size=pop, n_gen=generations,
                        base_params=base_params)  # fmt: skip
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


def untuned_params(controller: str) -> Path | None:
    """The hand-chosen starting point of ``controller``'s tuning: ``controllers/data/
    <controller>_untuned.json`` when the shipped default is a tuned set (then this file keeps
    the hand-chosen one, so a reproduction starts where the first one did), else None (the
    shipped default, which is then the hand-chosen set)."""
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH

    path = Path(DEFAULT_SPEC_PATH).parent / f"{controller}_untuned.json"
    return path if path.is_file() else None


def front_rows(front_csv: Path) -> list[dict[str, str]]:
    try:
        with front_csv.open(newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))
    except OSError as exc:
        raise InputError(f"{front_csv}: cannot read ({exc.strerror})") from None


def candidates(rows: list[dict[str, str]]) -> list[int]:
    """Row indices of the feasible members, lowest J1 + J2 first (ties: lower J1, then row)."""
    feasible = [i for i, r in enumerate(rows) if r["feasible"] == "1"]
    return sorted(feasible, key=lambda i: (float(rows[i]["J1_elevator_deg2s"]) + float(rows[i]["J2_tvc_deg2s"]),
                                           float(rows[i]["J1_elevator_deg2s"]), i))  # fmt: skip


def choose(rows: list[dict[str, str]]) -> int:
    """Row index of the member flown before any screen: the first candidate, or without a
    feasible member the least-violating one (module docstring)."""
    if not rows:
        raise InputError("front.csv: no members")
    ranked = candidates(rows)
    if not ranked:
        knee = [i for i, r in enumerate(rows) if r["knee"] == "1"]
        return knee[0] if knee else 0
    return ranked[0]


#: A screen: (candidate index, its parameter file) -> (passed, record of the screen).
Screen = Callable[[int, Path], tuple[bool, dict[str, Any]]]


def choose_screened(
    controller: str, tune_dir: Path, target: Path, screen: Screen, max_candidates: int
) -> Chosen:
    """The chosen member by the module docstring's rule; its parameter file at ``target``.

    ``screen(i, params)`` flies the screen of front row ``i`` whose file is ``params``."""
    rows = front_rows(tune_dir / "front.csv")
    first = choose(rows)
    screened: list[dict[str, Any]] = []
    picked, passed = first, False
    for i in candidates(rows)[:max_candidates]:
        path = tune_dir / f"candidate_{i:03d}.json"
        if not path.exists():
            _write_member(controller, rows, i, path)
        ok, record = screen(i, path)
        screened.append({"member": i, "J1": float(rows[i]["J1_elevator_deg2s"]),
                         "J2": float(rows[i]["J2_tvc_deg2s"]), "passed": ok, **record})  # fmt: skip
        if ok:
            picked, passed = i, True
            break
    chosen = write_chosen(controller, tune_dir, target, member=picked, screen_passed=passed)
    return replace(chosen, screened=tuple(screened))


def _write_member(
    controller: str, rows: list[dict[str, str]], i: int, path: Path, note: str = ""
) -> None:
    from coordland.tuning.space import parameter_space, write_parameter_file

    space = parameter_space(controller, None, untuned_params(controller))
    x = np.array([float(rows[i][n]) for n in space.names])
    tmp = path.with_name(path.stem + ".partial.json")
    write_parameter_file(controller, space.base_params, x, tmp, note or f"front.csv row {i}")
    tmp.replace(path)


def write_chosen(
    controller: str,
    tune_dir: Path,
    target: Path,
    member: int | None = None,
    screen_passed: bool = False,
    command: str | None = None,
) -> Chosen:
    """Write the parameter file of front row ``member`` (default: :func:`choose`) to ``target``,
    its notes naming the member, the rule and the command that regenerates it."""
    rows = front_rows(tune_dir / "front.csv")
    i = choose(rows) if member is None else member
    row = rows[i]
    j1, j2 = float(row["J1_elevator_deg2s"]), float(row["J2_tvc_deg2s"])
    feasible = row["feasible"] == "1"
    command = command or regenerate_command()
    if not feasible:
        rule = "NO FEASIBLE MEMBER: the least-violating one; not shippable"
    elif screen_passed:
        rule = ("the feasible member with the lowest J1 + J2 that passed the robustness screen "
                "(coordland/reproduce/screen.py)")  # fmt: skip
    else:
        rule = "the feasible member with the lowest J1 + J2; FAILED the robustness screen: not shippable"
    note = (f"Tuned by `{command}` (NSGA-II, docs/reproduction.md): {controller} member {i} of "
            f"tune_{controller}/front.csv, {rule}; J1 {j1:.6g}, J2 {j2:.6g} deg^2 s (team, calm air, seed 2).")  # fmt: skip
    _write_member(controller, rows, i, target, note)
    return Chosen(controller, target, j1, j2, feasible, i, int(row["generation"]),
                  int(row["index"]), screen_passed and feasible)  # fmt: skip


def regenerate_command() -> str:
    """``coordland reproduce ...`` as this process was started (the budget and --out)."""
    import shlex
    import sys

    args = sys.argv[1:]
    if args[:1] != ["reproduce"]:
        return "coordland reproduce"
    return "coordland " + " ".join(shlex.quote(a) for a in args if a != "--resume")


def chosen_to_dict(c: Chosen) -> dict[str, object]:
    return {"controller": c.controller, "params": str(c.params), "j1": c.j1, "j2": c.j2,
            "feasible": c.feasible, "member": c.member, "generation": c.generation, "index": c.index,
            "screen_passed": c.screen_passed, "screened": list(c.screened)}  # fmt: skip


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
        bool(d.get("screen_passed", False)),
        tuple(d.get("screened", ())),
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
