"""The reproduction pipeline: five checkpointed stages in one output directory.

Layout of DIR::

    reproduce.json           what this reproduction is (budget, scenario hash, version)
    stages/NAME.json         a finished stage: its outputs and wall time (skipped on --resume)
    tune_fuzzy/, tune_smc/   coordland tune runs (their own checkpoint: resumed mid-run)
    screen/CONTROLLER/...    the robustness screens of the candidates (campaigns)
    teacher/CONDITION/       the tuned teacher's flights (campaigns: runs/fuzzy/mc_KKKK.mcap)
    rmnc.json, rmnc.png, rmnc_training.npz, fuzzy_tuned.json, smc_tuned.json
    campaign/CONDITION/      one campaign per condition (runs/CONTROLLER/mc_KKKK.mcap,
                             .rows.json, .measures.json; mc_runs.csv, mc_summary.json)
    campaign_rows.csv, campaign_summaries.json
    report.md, fig*.png, pareto_*.png, mc_comparison.png

Without ``resume`` DIR must not hold a reproduction; with it, DIR's ``reproduce.json`` must
name the same budget and scenario (InputError otherwise, nothing touched).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

from coordland.errors import InputError
from coordland.reproduce.budget import PAPER_GENERATIONS, PAPER_POP, Budget
from coordland.reproduce.conditions import (
    CAMPAIGN_CONDITIONS,
    TEACHER,
    TEACHER_CALM,
    TEACHER_OOD,
    Condition,
)
from coordland.reproduce.flights import Flyer

if TYPE_CHECKING:
    from coordland.tuning.driver import GenerationStats

FORMAT = "coordland-reproduce/1"
STAGES = ("tune_fuzzy", "train", "tune_smc", "campaign", "report")
CONTROLLERS = ("baseline", "fuzzy_tuned", "rmnc", "rmnc_mimetic", "smc_tuned")


@dataclass(frozen=True, slots=True)
class Settings:
    out_dir: Path
    budget: Budget
    scenario: Path
    workers: int = 1
    scheduler: str | None = None
    resume: bool = False
    quiet: bool = False


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _atomic_json(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(data, indent=2, default=str) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def identity(s: Settings) -> dict[str, Any]:
    from coordland import __version__

    return {"format": FORMAT, "budget": s.budget.to_dict(), "scenario_sha256": _sha256(s.scenario),
            "coordland": __version__}  # fmt: skip


def prepare(s: Settings) -> None:
    """Check DIR against ``resume`` and write reproduce.json (before anything else)."""
    out = s.out_dir
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: exists and is not a directory")
    marker = out / "reproduce.json"
    want = identity(s)
    if not s.resume:
        if marker.exists() or (out / "stages").exists():
            raise InputError(
                f"--out {out}: already holds a reproduction; add --resume to continue it or choose another directory"
            )
        busy = [
            n
            for n in ("tune_fuzzy", "tune_smc", "teacher", "screen", "campaign", "report.md")
            if (out / n).exists()
        ]
        if busy:
            raise InputError(f"--out {out}: holds {busy[0]}; choose an empty directory")
    else:
        if not marker.exists():
            raise InputError(f"--resume: {out} holds no reproduction (reproduce.json missing)")
        try:
            have = json.loads(marker.read_text(encoding="utf-8"))["identity"]
        except (OSError, json.JSONDecodeError, KeyError, TypeError):
            raise InputError(f"--resume: {marker} is unreadable or malformed") from None
        for key in want:
            if have.get(key) != want[key]:
                raise InputError(f"--resume: {out} holds a reproduction with another {key} "
                                 f"({have.get(key)!r} there, {want[key]!r} here)")  # fmt: skip
    try:
        (out / "stages").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot create directory: {exc.strerror}") from None
    if not marker.exists():
        command = "coordland " + " ".join(shlex.quote(a) for a in sys.argv[1:])
        _atomic_json(marker, {"identity": want, "command": command, "scenario": str(s.scenario)})


class Pipeline:
    def __init__(self, s: Settings, say: Callable[[str], None]):
        self.s = s
        self.say = say
        self.out = s.out_dir
        self.resumed: list[str] = []

    # -- stage bookkeeping ---------------------------------------------------------------
    def done(self, stage: str) -> dict[str, Any] | None:
        path = self.out / "stages" / f"{stage}.json"
        if not path.exists():
            return None
        loaded: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        return loaded

    def stage(self, name: str, work: Callable[[], dict[str, Any]]) -> dict[str, Any]:
        have = self.done(name)
        if have is not None:
            self.say(f"stage {name}: done earlier ({have['wall_s']:.0f} s), skipped")
            return have
        if self.s.resume:
            self.resumed.append(name)
        self.say(f"stage {name}: starting")
        t0 = time.monotonic()
        result = work()
        result["wall_s"] = time.monotonic() - t0
        result["load_average_1min"] = os.getloadavg()[0]  # the machine is shared: say how busy
        result["resumed"] = self.s.resume
        _atomic_json(self.out / "stages" / f"{name}.json", result)
        self.say(f"stage {name}: done in {result['wall_s']:.0f} s")
        return result

    # -- stages --------------------------------------------------------------------------
    def screen(self, label: str, controller: str, params: str | None, weights: str | None,
               out_dir: Path) -> tuple[bool, dict[str, Any]]:  # fmt: skip
        from coordland.reproduce.screen import screen

        self.say(f"screen {label}: {self.s.budget.screen_runs} run(s) at wind 0-15 kt, severity 3")
        r = screen(label, controller, params, weights, self.s.budget.screen_runs, self.s.scenario,
                   out_dir, workers=self.s.workers, scheduler=self.s.scheduler, quiet=self.s.quiet)  # fmt: skip
        self.say(f"screen {label}: {'passed' if r.passed else 'FAILED'} ({r.why})")
        return r.passed, r.to_dict()

    def tune(self, controller: str) -> dict[str, Any]:
        from coordland.progress import Progress
        from coordland.reproduce.tuning_stage import (
            choose_screened,
            chosen_to_dict,
            evaluations,
            run_tuning,
            untuned_params,
        )

        b = self.s.budget
        tune_dir = self.out / f"tune_{controller}"
        with Progress(total=b.tune_generations, description=f"tune {controller}", unit="generations",
                      enabled=not self.s.quiet) as bar:  # fmt: skip

            def on_generation(stats: GenerationStats) -> None:
                bar.update(completed=stats.generation, status=(
                    f"{stats.evaluated} new, feasible {stats.feasible}/{stats.population}, "
                    f"{stats.evals_per_s:.3f} eval/s"))  # fmt: skip

            figures = run_tuning(controller, self.s.scenario, tune_dir, pop=b.tune_pop,
                                 generations=b.tune_generations, workers=self.s.workers,
                                 scheduler=self.s.scheduler, on_generation=on_generation,
                                 base_params=untuned_params(controller))  # fmt: skip

        def screen(i: int, params: Path) -> tuple[bool, dict[str, Any]]:
            return self.screen(f"{controller} member {i}", controller, str(params), None,
                               self.out / "screen" / controller / f"member_{i:03d}")  # fmt: skip

        chosen = choose_screened(controller, tune_dir, self.out / f"{controller}_tuned.json",
                                 screen, b.screen_candidates)  # fmt: skip
        base = [e for e in evaluations(tune_dir) if e["generation"] == 1 and e["index"] == 0]
        untuned = (base[0]["J1"], base[0]["J2"]) if base else (math.nan, math.nan)
        return {
            **figures,
            **chosen_to_dict(chosen),
            "untuned_j1": untuned[0],
            "untuned_j2": untuned[1],
        }

    def teacher_logs(self, fuzzy_params: Path, condition: Condition, runs: int) -> list[Path]:
        from coordland.reproduce.flights import fly_condition

        teacher = Flyer("teacher", "fuzzy", params=str(fuzzy_params))
        out = self.out / "teacher" / condition.name
        rows = fly_condition(condition, [teacher], runs, self.s.scenario, out, workers=self.s.workers,
                             scheduler=self.s.scheduler, quiet=self.s.quiet, measures=False)  # fmt: skip
        flown = rows[rows["process_ok"].astype(bool)]
        return [Path(p) for p in sorted(set(flown["log"]))]

    def train(self, fuzzy_params: Path) -> dict[str, Any]:
        from coordland.reproduce.training_stage import train_rmnc
        from coordland.reproduce.tuning_stage import regenerate_command

        b = self.s.budget
        logs = self.teacher_logs(fuzzy_params, TEACHER_CALM, 1)
        if b.teacher_flights > 1:
            logs += self.teacher_logs(fuzzy_params, TEACHER, b.teacher_flights - 1)
        ood = self.teacher_logs(fuzzy_params, TEACHER_OOD, b.ood_flights)
        if not logs:
            raise InputError("train: no teacher flight completed")
        weights = self.out / "rmnc.json"
        summary = train_rmnc(logs, ood, fuzzy_params, weights, self.out / "rmnc_training.npz",
                             hidden=b.train_hidden, epochs=b.train_epochs,
                             command=f"{regenerate_command()} (stage train)", progress=not self.s.quiet)  # fmt: skip
        passed, record = self.screen("rmnc", "rmnc", str(fuzzy_params), str(weights),
                                     self.out / "screen" / "rmnc")  # fmt: skip
        summary["screen_passed"] = passed
        summary["screen"] = record
        summary["teacher_logs"] = len(logs) + len(ood)
        return summary

    def campaign(self, fuzzy: Path, smc: Path, weights: Path) -> dict[str, Any]:
        from coordland.reproduce.flights import fly_condition

        b = self.s.budget
        flyers = [
            Flyer("baseline", "baseline"),
            Flyer("fuzzy_tuned", "fuzzy", params=str(fuzzy)),
            Flyer("rmnc", "rmnc", params=str(fuzzy), weights=str(weights)),
            Flyer("rmnc_mimetic", "rmnc-mimetic", params=str(fuzzy), weights=str(weights)),
            Flyer("smc_tuned", "smc", params=str(smc)),
        ]
        # The mimetic mode (stage 2: "flown both mimetic and plain") flies calm air only: its
        # online learning costs several plain flights, and the claims judge the network alone.
        tables = []
        summaries: dict[str, Any] = {}
        for c in CAMPAIGN_CONDITIONS:
            calm = c.name == "calm"
            chosen = flyers if calm else [f for f in flyers if f.label != "rmnc_mimetic"]
            runs = b.calm_runs if calm else b.perturbed_runs
            t = fly_condition(c, chosen, runs, self.s.scenario, self.out / "campaign" / c.name,
                              workers=self.s.workers, scheduler=self.s.scheduler, quiet=self.s.quiet)  # fmt: skip
            summaries[c.name] = t.attrs.get("summary", {})
            t.attrs = {}
            tables.append(t)
        rows = pd.concat(tables, ignore_index=True)
        path = self.out / "campaign_rows.csv"
        tmp = path.with_name(path.name + ".partial")
        rows.to_csv(tmp, index=False)
        tmp.replace(path)
        spath = self.out / "campaign_summaries.json"
        from coordland.montecarlo.campaign import clean_json

        _atomic_json(spath, clean_json(summaries))
        failed = int((~rows["process_ok"].astype(bool)).groupby([rows["condition"], rows["controller"], rows["run"]]).any().sum())  # fmt: skip
        return {"rows": str(path), "summaries": str(spath), "flights": int(rows.groupby(["condition", "controller", "run"]).ngroups),
                "failed": failed}  # fmt: skip

    def report(self, results: dict[str, dict[str, Any]]) -> dict[str, Any]:
        from coordland.reproduce.build import build_report

        path = build_report(self.out, self.s, results, self.resumed)
        return {"report": str(path)}

    def run(self) -> Path:
        prepare(self.s)
        r: dict[str, dict[str, Any]] = {}
        r["tune_fuzzy"] = self.stage("tune_fuzzy", lambda: self.tune("fuzzy"))
        fuzzy = Path(r["tune_fuzzy"]["params"])
        r["train"] = self.stage("train", lambda: self.train(fuzzy))
        r["tune_smc"] = self.stage("tune_smc", lambda: self.tune("smc"))
        smc, weights = Path(r["tune_smc"]["params"]), Path(r["train"]["weights"])
        r["campaign"] = self.stage("campaign", lambda: self.campaign(fuzzy, smc, weights))
        r["report"] = self.stage("report", lambda: self.report(r))
        return Path(r["report"]["report"])


def projection(
    results: dict[str, dict[str, Any]], workers: int, cluster: int = 64
) -> dict[str, Any]:
    """The ``paper`` budget's wall time on ``cluster`` workers, from this run's evaluation rate.

    Seconds per evaluation per worker = workers / (measured evaluations per second) of the two
    tuning stages (evaluation wall time only). Generational NSGA-II: each of the 1000
    generations of 70 needs ceil(70 / cluster) waves; the campaign and teacher flights of the
    paper budget cost the same per flight; training as measured here, times the epoch ratio.
    """
    from coordland.reproduce.budget import BUDGETS

    rates = [
        results[k].get("eval_per_s", math.nan) for k in ("tune_fuzzy", "tune_smc") if k in results
    ]
    rates = [float(x) for x in rates if isinstance(x, int | float) and math.isfinite(x) and x > 0]
    if not rates:
        return {}
    s_per_eval = workers / (sum(rates) / len(rates))
    paper = BUDGETS["paper"]
    waves_tune = 2 * PAPER_GENERATIONS * math.ceil(PAPER_POP / cluster)
    teacher = paper.teacher_flights + paper.ood_flights
    screens = (2 * paper.screen_candidates + 1) * paper.screen_runs  # at most
    campaign = (
        len(CONTROLLERS) * paper.calm_runs + 2 * (len(CONTROLLERS) - 1) * paper.perturbed_runs
    )
    flights = teacher + screens + campaign
    waves_flights = (math.ceil(teacher / cluster) + (2 * paper.screen_candidates + 1)
                     * math.ceil(paper.screen_runs / cluster) + math.ceil(campaign / cluster))  # fmt: skip
    train_s = float(results.get("train", {}).get("train_wall_s", 0.0)) * paper.train_epochs / max(
        1, int(results.get("train", {}).get("epochs_run", 1)))  # fmt: skip
    seconds = (waves_tune + waves_flights) * s_per_eval + train_s
    return {"workers": cluster, "s_per_eval": s_per_eval, "hours": seconds / 3600.0,
            "explain": f"2 × 1000 generations × {math.ceil(PAPER_POP / cluster)} waves of up to {cluster} "
                       f"evaluations, {flights} teacher, screen (at most) and campaign flights in {waves_flights} waves, "
                       f"training ≈ {train_s:.0f} s; one evaluation per worker at a time, as fast as "
                       f"one core here, no cache hits, no scheduling overhead"}  # fmt: skip


def load_rows(out: Path) -> pd.DataFrame:
    return pd.read_csv(out / "campaign_rows.csv")
