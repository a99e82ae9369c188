"""Stage 5: the figures and report.md from the outputs of stages 1-4 (logs and files in DIR)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from coordland.reproduce import figures
from coordland.reproduce.claims import RMNC, SAMPLE_AGENT, SMC, evaluate_claims
from coordland.reproduce.conditions import CAMPAIGN_CONDITIONS
from coordland.reproduce.departures import departures
from coordland.reproduce.measures import table2_rows
from coordland.reproduce.report import ReportInputs, write_report

if TYPE_CHECKING:
    from coordland.reproduce.pipeline import Settings

FIGURE_FILES = {
    "fig1": "fig1_gamma_membership.png", "fig4": "fig4_training_error.png",
    "fig5": "fig5_training_fit.png", "fig6": "fig6_rmnc.png", "fig7": "fig7_smc.png",
    "fig9": "fig9_load_factor_j2.png", "pareto_fuzzy": "pareto_fuzzy.png",
    "pareto_smc": "pareto_smc.png", "mc": "mc_comparison.png",
}  # fmt: skip


def _calm_log(rows: pd.DataFrame, controller: str) -> str:
    sel = rows[
        (rows["condition"] == "calm") & (rows["controller"] == controller) & (rows["run"] == 0)
    ]
    logs = [p for p in sel["log"].dropna().unique() if Path(p).exists()]
    if not logs:
        raise FileNotFoundError(f"no calm-air log of {controller}")
    return str(logs[0])


def draw_figures(
    out: Path, rows: pd.DataFrame, results: dict[str, dict[str, Any]]
) -> tuple[dict[str, str], list[str]]:
    """Every figure; a figure that cannot be drawn is left out and named in the notes."""
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH
    from coordland.reproduce.tuning_stage import evaluations, front_rows

    made: dict[str, str] = {}
    notes: list[str] = []

    def attempt(key: str, draw: Any) -> None:
        try:
            draw(out / FIGURE_FILES[key])
            made[key] = FIGURE_FILES[key]
        except (FileNotFoundError, KeyError, ValueError, OSError) as exc:
            notes.append(f"figure {FIGURE_FILES[key]} not drawn: {exc}")

    # the hand-chosen set: fuzzy_untuned.json once a tuned set is the shipped default
    untuned = Path(DEFAULT_SPEC_PATH).parent / "fuzzy_untuned.json"
    untuned = untuned if untuned.is_file() else Path(DEFAULT_SPEC_PATH)
    attempt("fig1", lambda p: figures.membership(untuned, Path(results["tune_fuzzy"]["params"]), p))

    def training(_: Path) -> None:
        figures.training(
            Path(results["train"]["record"]), out / FIGURE_FILES["fig4"], out / FIGURE_FILES["fig5"]
        )

    attempt("fig4", training)
    if "fig4" in made:
        made["fig5"] = FIGURE_FILES["fig5"]
    attempt(
        "fig6", lambda p: figures.six_panels(_calm_log(rows, RMNC), 6, "R-MNC (network alone)", p)
    )
    attempt("fig7", lambda p: figures.six_panels(_calm_log(rows, SMC), 7, "SMC (tuned)", p))
    attempt("fig9", lambda p: figures.load_factor_j2(
        {"R-MNC": _calm_log(rows, RMNC), "SMC": _calm_log(rows, SMC)}, SAMPLE_AGENT, p))  # fmt: skip
    for ctrl in ("fuzzy", "smc"):
        key = f"pareto_{ctrl}"
        tune_dir = out / f"tune_{ctrl}"
        attempt(key, lambda p, d=tune_dir, c=ctrl: figures.pareto(
            evaluations(d), front_rows(d / "front.csv"), int(results[f"tune_{c}"]["member"]),
            f"{c}: {len(evaluations(d))} evaluations", p))  # fmt: skip
    from coordland.reproduce.pipeline import CONTROLLERS

    attempt(
        "mc",
        lambda p: figures.monte_carlo(rows, CONTROLLERS, [c.name for c in CAMPAIGN_CONDITIONS], p),
    )
    return made, notes


def _path(results: dict[str, dict[str, Any]], stage: str) -> Path | None:
    p = results.get(stage, {}).get("params")
    return Path(p) if p else None


def build_report(
    out: Path, s: Settings, results: dict[str, dict[str, Any]], resumed: list[str]
) -> Path:
    from coordland.reproduce.pipeline import CONTROLLERS, load_rows, projection

    rows = load_rows(out)
    made, notes = draw_figures(out, rows, results)
    verdicts = evaluate_claims(rows)
    marker = json.loads((out / "reproduce.json").read_text(encoding="utf-8"))
    tuning = {c: {**results[f"tune_{c}"]} for c in ("fuzzy", "smc") if f"tune_{c}" in results}
    walls = {k: float(v["wall_s"]) for k, v in results.items() if "wall_s" in v}
    loads = {
        k: float(v["load_average_1min"]) for k, v in results.items() if "load_average_1min" in v
    }
    failed = int(results["campaign"].get("failed", 0))
    if failed:
        notes.append(
            f"{failed} campaign flight(s) failed (process died or timed out); they count as not landed"
        )
    inputs = ReportInputs(
        budget=s.budget.to_dict(), command=marker.get("command", "coordland reproduce"),
        workers=s.workers, scheduler=s.scheduler, stage_walls=walls, stage_loads=loads, resumed=resumed,
        tuning=tuning, training=results.get("train", {}), rows=rows, controllers=CONTROLLERS,
        conditions={c.name: c.description for c in CAMPAIGN_CONDITIONS}, verdicts=verdicts,
        figures=made, table2=table2_rows(), projection=projection(results, s.workers), notes=notes,
        departures=departures(_path(results, "tune_fuzzy"), _path(results, "tune_smc")),
    )  # fmt: skip
    return write_report(inputs, out / "report.md")
