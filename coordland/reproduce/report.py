"""``report.md``: the claims table, the Table 2 table, the campaign tables and the figures.

:func:`write_report` is a pure function of :class:`ReportInputs` (no flights, no logs read), so
it is tested on synthetic data. Numbers are printed with 4 significant digits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import cast

import numpy as np
import pandas as pd

from coordland.reproduce.claims import Verdict
from coordland.reproduce.departures import CLAIM_DEPARTURES, default_departures
from coordland.reproduce.stats import mean_ci, share_ci

UNDEFINED_G = (
    1.0e5  # a constraint value at or above this is an undefined metric (metrics' undefined_g)
)


@dataclass(frozen=True)
class ReportInputs:
    budget: Mapping[str, object]
    command: str
    workers: int
    scheduler: str | None
    stage_walls: Mapping[str, float]  # stage name -> wall s of the session that finished it
    stage_loads: Mapping[str, float]  # stage name -> 1-min load average when it finished
    resumed: Sequence[str]  # stages finished in a resumed session
    tuning: Mapping[str, Mapping[str, object]]  # "fuzzy"/"smc" -> run figures + chosen member
    training: Mapping[str, object]
    rows: pd.DataFrame  # campaign rows
    controllers: Sequence[str]  # campaign labels, report order
    conditions: Mapping[str, str]  # name -> description
    verdicts: Sequence[Verdict]
    figures: Mapping[str, str]  # key -> relative path
    table2: Sequence[tuple[str, float, str]]  # (constraint, limit, unit)
    projection: Mapping[str, float] = field(default_factory=dict)
    notes: Sequence[str] = ()
    departures: Mapping[str, str] = field(default_factory=dict)  # default: the shipped files'


def fmt(x: object) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int | np.integer):
        return str(int(x))
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return str(x)
    if not math.isfinite(v):
        return "–"
    return f"{v:.4g}"


def _hms(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "–"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h} h {m:02d} min {s:02d} s" if h else f"{m} min {s:02d} s"


def claims_table(verdicts: Sequence[Verdict]) -> list[str]:
    lines = [
        "| claim | the paper says | measured (mean A, mean B; A − B with 95 % interval, n runs) | verdict | why | departures |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for v in verdicts:
        parts = []
        for c in v.comparisons:
            d = c.diff
            if d.n == 0:
                parts.append(f"{c.quantity}, {c.condition}: no paired runs")
                continue
            ci = (
                f"[{fmt(d.lo)}, {fmt(d.hi)}]"
                if d.n > 1 and d.lo != d.hi
                else "(no spread: no interval)"
            )
            parts.append(f"{c.quantity}, {c.condition}: {c.a} {fmt(d.mean_a)}, {c.b} {fmt(d.mean_b)}; "
                         f"A − B {fmt(d.diff)} {ci}, n={d.n} → {c.outcome}")  # fmt: skip
        deps = ", ".join(CLAIM_DEPARTURES.get(v.letter, ()))
        cells = [v.claim, "<br>".join(parts), f"**{v.verdict}**", v.why, deps]
        lines.append(f"| ({v.letter}) | " + " | ".join(_cell(c) for c in cells) + " |")
    return lines


def _cell(text: str) -> str:
    """Text safe inside a Markdown table cell (a bare | would end the cell)."""
    return text.replace("|", "\\|").replace("\n", " ")


def table2_table(rows: pd.DataFrame, controllers: Sequence[str], limits: Sequence[tuple[str, float, str]],
                 condition: str = "calm") -> list[str]:  # fmt: skip
    """Each constraint, its limit and the measured worst-vehicle value per controller in one
    calm run (value = (G + 1) × limit; "no step" where the variable did not change by more
    than its band; ✗ marks a violation)."""
    calm = rows[(rows["condition"] == condition) & (rows["run"] == 0)]
    header = "| constraint | limit | " + " | ".join(controllers) + " |"
    lines = [header, "| --- | --- |" + " --- |" * len(controllers)]
    for name, limit, unit in limits:
        cells = []
        for c in controllers:
            col = f"G_{name}"
            sel = calm[calm["controller"] == c]
            g = pd.to_numeric(sel[col], errors="coerce") if col in sel else pd.Series(dtype=float)
            if g.empty or g.isna().all():
                cells.append("–")
                continue
            worst = float(g.max())
            if worst >= UNDEFINED_G:
                cells.append("undefined ✗")
            elif worst == -1.0 and name.split("_")[0] in ("PO", "SSE", "TR"):
                cells.append("no step")
            else:
                cells.append(f"{fmt((worst + 1.0) * limit)}{'' if worst <= 0 else ' ✗'}")
        lim = f"{fmt(limit)} {unit}".strip()
        lines.append(f"| {name} | {lim} | " + " | ".join(cells) + " |")
    return lines


def _ci_text(values: np.ndarray) -> str:
    mean, lo, hi = mean_ci(np.asarray(values, dtype=float))
    if not math.isfinite(mean):
        return "–"
    if math.isfinite(lo) and lo != hi:
        return f"{fmt(mean)} [{fmt(lo)}, {fmt(hi)}]"
    return fmt(mean)


def _share_text(landed: pd.Series) -> str:
    k, n = int(landed.astype(bool).sum()), int(len(landed))
    p, lo, hi = share_ci(k, n)
    return f"{k}/{n} = {fmt(100 * p)} % [{fmt(100 * lo)}, {fmt(100 * hi)}]" if n else "–"


def campaign_table(
    rows: pd.DataFrame, controllers: Sequence[str], conditions: Sequence[str]
) -> list[str]:
    lines = [
        "| condition | controller | runs | landed inside the criteria (vehicles, Wilson 95 %) | sink (ft/s) | past threshold (m) | a3 peak abs(nz − 1) (g) | a3 J2 (deg² s) | team J1 (deg² s) | pitch-rate oscillation (deg/s) | touchdown spread (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for cond in conditions:
        for c in controllers:
            sel = rows[(rows["condition"] == cond) & (rows["controller"] == c)]
            if sel.empty:
                continue
            runs = sel["run"].nunique()
            num = {k: pd.to_numeric(sel[k], errors="coerce") if k in sel else pd.Series(dtype=float)
                   for k in ("sink_rate_fps", "touchdown_x_m", "j1_deg2s", "q_osc_dps", "touchdown_spread_s")}  # fmt: skip
            a3 = sel[sel["vehicle"] == "a3"]
            nz = pd.to_numeric(a3.get("nz_dev_peak_g", pd.Series(dtype=float)), errors="coerce")
            j2 = pd.to_numeric(a3.get("j2_deg2s", pd.Series(dtype=float)), errors="coerce")
            team_j1 = sel.assign(v=num["j1_deg2s"]).groupby("run")["v"].sum(min_count=1)
            spread = sel.assign(v=num["touchdown_spread_s"]).groupby("run")["v"].first()
            lines.append(
                f"| {cond} | {c} | {runs} | {_share_text(sel['landed'])} | {_ci_text(num['sink_rate_fps'].to_numpy())} | "
                f"{_ci_text(num['touchdown_x_m'].to_numpy())} | {_ci_text(nz.to_numpy())} | {_ci_text(j2.to_numpy())} | "
                f"{_ci_text(team_j1.to_numpy())} | {_ci_text(num['q_osc_dps'].to_numpy())} | {_ci_text(spread.to_numpy())} |"
            )
    return lines


def _err_text(e: Mapping[str, object]) -> str:
    rms = e.get("rms_deg") or [math.nan, math.nan]
    frac = e.get("rms_frac") or [math.nan, math.nan]
    mx = e.get("max_abs_deg") or [math.nan, math.nan]
    return (f"{e.get('n_samples', 0)} samples, RMS error δT {fmt(rms[0])} deg ({fmt(100 * frac[0])} % of "  # type: ignore[index]
            f"range, largest {fmt(mx[0])}), δe {fmt(rms[1])} deg ({fmt(100 * frac[1])} %, largest {fmt(mx[1])})")  # type: ignore[index]  # fmt: skip


def _one_screen(r: Mapping[str, object], passed: bool) -> str:
    if not r:
        return "not run."
    return f"{'**passed**' if passed else '**failed**'} ({r.get('why', '')})."


def screen_text(screened: Sequence[Mapping[str, object]], passed: bool) -> str:
    """One sentence: each candidate screened and its outcome."""
    if not screened:
        return "Robustness screen: not run (no feasible member)."
    parts = [f"member {s.get('member')} (J1 + J2 {fmt(float(s.get('J1', math.nan)) + float(s.get('J2', math.nan)))}): "  # type: ignore[arg-type]
             f"{'passed' if s.get('passed') else 'failed'}, {s.get('why', '')}" for s in screened]  # fmt: skip
    verdict = "the first to pass is the one flown and shippable" if passed else (
        "none passed: the lowest-J1 + J2 member is flown, not shippable")  # fmt: skip
    return "Robustness screen, lowest J1 + J2 first: " + "; ".join(parts) + f" — {verdict}."


def shipping_text(
    tuning: Mapping[str, Mapping[str, object]], training: Mapping[str, object]
) -> str:
    """Which outputs passed the screen (may become the defaults in controllers/data/)."""
    ok = [f"`{c}_tuned.json`" for c in ("fuzzy", "smc") if tuning.get(c, {}).get("screen_passed")]
    bad = [
        f"`{c}_tuned.json`"
        for c in ("fuzzy", "smc")
        if c in tuning and not tuning[c].get("screen_passed")
    ]
    if training:
        (
            ok
            if training.get("screen_passed") and tuning.get("fuzzy", {}).get("screen_passed")
            else bad
        ).append("`rmnc.json`")
    text = ""
    if ok:
        text += f"{', '.join(ok)} passed the robustness screen: fit to ship as defaults. "
    if bad:
        text += (
            f"{', '.join(bad)} did not pass it (or, for the network, its teacher did not): "
            "not to be shipped."
        )
    return text.strip() or "nothing was tuned."  # fmt: skip


README_NAMES = {
    "baseline": "baseline (JSBSim autoland)", "fuzzy_tuned": "fuzzy (tuned)",
    "rmnc": "rmnc (trained on the tuned teacher)", "rmnc_mimetic": "rmnc-mimetic",
    "smc_tuned": "smc (tuned)",
}  # fmt: skip


def readme_table(
    rows: pd.DataFrame, controllers: Sequence[str], condition: str = "calm"
) -> list[str]:
    """The README's comparison table from run 0 of ``condition``: landed (inside the criteria),
    mean sink, mean distance past the threshold, mean |cross-track|, touchdown spread, team
    J1 / J2."""
    lines = [
        "| controller | landed | sink (ft/s) | past threshold (m) | off centreline (m) | touchdown spread (s) | J1 / J2 (deg²·s, team) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]  # fmt: skip
    sel0 = rows[(rows["condition"] == condition) & (rows["run"] == 0)]
    for c in controllers:
        sel = sel0[sel0["controller"] == c]
        if sel.empty:
            continue

        def num(col: str, sel: pd.DataFrame = sel) -> pd.Series:
            return (
                pd.to_numeric(sel[col], errors="coerce") if col in sel else pd.Series(dtype=float)
            )

        landed = f"{int(sel['landed'].astype(bool).sum())}/{len(sel)}"
        spread = num("touchdown_spread_s").max()
        j1, j2 = num("j1_deg2s").sum(min_count=1), num("j2_deg2s").sum(min_count=1)
        cells = [README_NAMES.get(c, c), landed, f"{num('sink_rate_fps').mean():.2f}",
                 f"{num('touchdown_x_m').mean():.0f}", f"{num('touchdown_y_m').abs().mean():.2f}",
                 f"{spread:.2f}", f"{j1:.0f} / {j2:.0f}"]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return lines


FIGURE_TITLES = (
    ("fig1", "Fig. 1: membership functions of γ, untuned and tuned"),
    ("fig4", "Fig. 4: training the rough network"),
    ("fig5", "Fig. 5: the network against its teacher on held-out flights"),
    ("fig6", "Fig. 6: R-MNC, calm air"),
    ("fig7", "Fig. 7: SMC, calm air"),
    ("fig9", "Fig. 9: load factor and J2 of the 2400-ft agent"),
    ("pareto_fuzzy", "NSGA-II: the fuzzy teacher's evaluations and front"),
    ("pareto_smc", "NSGA-II: the SMC's evaluations and front"),
    ("mc", "Monte Carlo comparison"),
)


def write_report(inputs: ReportInputs, path: Path) -> Path:
    b = inputs.budget
    paper_evals = 70 * 1000
    evals = int(b["tune_pop"]) * int(b["tune_generations"])  # type: ignore[call-overload]
    lines = [
        "# Reproduction: coordinated landing with the R-MNC and the SMC",
        "",
        f"Produced by `{inputs.command}` (budget **{b['name']}**, {inputs.workers} local worker(s)"
        + (f", Dask scheduler {inputs.scheduler}" if inputs.scheduler else "")
        + ").",
        "Paper: *Coordinated Landing Control of Multiple Vehicles using Rough Neural Network and "
        "Sliding Mode Methods* (section 4, Figs 1–9, Tables 1–3).",
        "",
        "## Budget",
        "",
        f"NSGA-II: population {b['tune_pop']} × {b['tune_generations']} generations = {evals} "
        f"evaluations per tuned controller, against the paper's 70 × 1000 = {paper_evals} "
        f"(Table 3): {100 * evals / paper_evals:.3g} % of it. Teacher flights {b['teacher_flights']} "
        f"(one calm, the others in light turbulence; vehicle a2 of each held out whole) and "
        f"{b['ood_flights']} in moderate turbulence (never trained on), at most {b['train_epochs']} "
        f"Levenberg–Marquardt epochs, {b['train_hidden']} rough neurons; robustness screen "
        f"{b['screen_runs']} run(s) per candidate, at most {b['screen_candidates']} candidate(s) per "
        f"tuned controller; Monte Carlo {b['calm_runs']} calm run(s) and "
        f"{b['perturbed_runs']} runs per perturbed condition for each controller.",
        "",
        "The machine is shared: the 1-min load average when each stage ended says how busy it was "
        "(2 cores: a load of 2 is a full machine).",
        "",
        "| stage | wall time | load average at its end |",
        "| --- | --- | --- |",
    ]
    for stage, wall in inputs.stage_walls.items():
        note = (
            " (finished in a resumed session: that session's time)"
            if stage in inputs.resumed
            else ""
        )
        load = inputs.stage_loads.get(stage, math.nan)
        lines.append(f"| {stage} | {_hms(wall)}{note} | {fmt(load)} |")
    total = sum(inputs.stage_walls.values())
    lines.append(f"| **total** | **{_hms(total)}** | |")
    if inputs.projection:
        p = inputs.projection
        lines += [
            "",
            f"Projected wall time of the `paper` budget on {int(p['workers'])} Dask workers, from the "
            f"measured {fmt(p['s_per_eval'])} s per evaluation per worker of this run: "
            f"**{fmt(p['hours'])} h** ({p['explain']}).",
        ]  # type: ignore[str-bytes-safe]
    lines += ["", "## Stages", ""]
    for ctrl in ("fuzzy", "smc"):
        t = inputs.tuning.get(ctrl)
        if not t:
            continue
        state = (
            "feasible"
            if t.get("feasible")
            else "**infeasible** (no feasible member; least violation)"
        )
        lines.append(
            f"- **{ctrl}** tuned: {t.get('evaluations')} distinct evaluations over {t.get('generations')} "
            f"generations ({fmt(t.get('eval_per_s'))} evaluations/s); front of {t.get('front_size')}; "
            f"flown: member {t.get('member')}, J1 {fmt(t.get('j1'))}, J2 {fmt(t.get('j2'))} deg² s, {state}; "
            f"untuned J1 {fmt(t.get('untuned_j1'))}, J2 {fmt(t.get('untuned_j2'))}. "
            + screen_text(t.get("screened") or [], bool(t.get("screen_passed")))  # type: ignore[arg-type]
        )
    tr = inputs.training
    if tr:
        ind = cast(Mapping[str, object], tr.get("in_distribution") or {})
        ood = cast(Mapping[str, object], tr.get("out_of_distribution") or {})
        lines.append(
            f"- **R-MNC** trained (as `coordland train` trains: inputs clipped to the teacher's input "
            f"box, scaled by its half-width) on {tr.get('n_train_samples')} samples of "
            f"{len(tr.get('train_flights') or [])} teacher flights, {tr.get('epochs_run')} epochs "  # type: ignore[arg-type]
            f"(kept epoch {tr.get('best_epoch')}, stop: {tr.get('stop_reason')}). "
            f"In distribution (vehicle {tr.get('holdout_vehicle')}'s whole flights, held out; they also "
            f"decided early stopping): {_err_text(ind)}. Out of distribution "
            f"({len(tr.get('ood_flights') or [])} flight(s) in moderate turbulence, never trained on): "  # type: ignore[arg-type]
            f"{_err_text(ood)}. Robustness screen: "
            + _one_screen(tr.get("screen") or {}, bool(tr.get("screen_passed")))  # type: ignore[arg-type]
        )
    lines += ["", "**Shipped?** " + shipping_text(inputs.tuning, inputs.training)]
    lines += [
        "",
        "## Claims",
        "",
        "Decided by the pre-declared rules below from the campaign's per-run values; A and B "
        "are named in each comparison (the claim says A's value exceeds B's).",
        "",
    ]
    lines += claims_table(inputs.verdicts)
    lines += [
        "",
        "**Rules** (fixed before any run). Each comparison pairs the two controllers' values on the "
        "same draws (run k of a condition). It *holds* when the 95 % interval of the mean "
        "difference A − B (percentile bootstrap over runs, 2000 resamples, seeded: "
        "coordland/metrics/campaign.py) lies wholly above zero and the difference is at least 5 % of the larger "
        "mean; *reversed* when it lies wholly below zero with the same 5 %; *unclear* otherwise "
        "(also when there are no paired runs). With one run, or no spread, the interval is the "
        "difference itself. A claim is **reproduced** when all its comparisons hold, **refuted** "
        "when any is reversed, **inconclusive** otherwise. (a)–(d) compare calm air and moderate "
        "turbulence; (e) compares each perturbed condition, first by the share landed inside the "
        "criteria and, when that is unclear, by the rise of the RMS altitude-tracking error from "
        "calm. R-MNC = `rmnc` (the trained network alone); SMC = the tuned SMC.",
        "",
        "## Table 2",
        "",
        "Calm air, worst vehicle, measured value against the paper's limit (✗: violated).",
        "",
    ]
    lines += table2_table(inputs.rows, inputs.controllers, inputs.table2)
    lines += ["", "## Calm air, run 0 (the README's comparison table)", ""]
    lines += readme_table(inputs.rows, inputs.controllers)
    lines += ["", "## Monte Carlo campaign", ""]
    for name, desc in inputs.conditions.items():
        lines.append(f"- **{name}**: {desc}")
    lines += [
        "",
        "Each condition is one Monte Carlo campaign (`coordland.montecarlo.run_campaign`, "
        "docs/montecarlo.md): run k draws its steady wind and its turbulence seed from "
        "`SeedSequence(seed, spawn_key=(k, ...))`, so every controller flies the same draws "
        "(paired). The fault is the campaign's `elevator_stuck` (JSBSim's own actuator "
        "malfunction) on a2 at t = 60 s. The per-vehicle dispersions of the campaign API (mass, "
        "CG, initial state, sensors, data link) are not used here. Each campaign's own summary "
        "(Wilson and bootstrap intervals, paired differences) is in `campaign_summaries.json`.",
    ]
    lines += [
        "",
        "Means over runs (team values) or over vehicles and runs, with 95 % percentile-bootstrap "
        "intervals where the values differ; landed shares with the Wilson interval. With few runs "
        "the percentile bootstrap interval is narrower than it should be: read it as a rough guide.",
        "",
    ]
    lines += campaign_table(inputs.rows, inputs.controllers, list(inputs.conditions))
    lines += ["", "## Figures", ""]
    for key, title in FIGURE_TITLES:
        if key in inputs.figures:
            lines += [f"### {title}", "", f"![{title}]({inputs.figures[key]})", ""]
    lines += [
        "## Outputs and how to regenerate them",
        "",
        "```",
        inputs.command + "              # this report",
        inputs.command
        + " --resume     # continue after an interruption (finished stages are skipped)",
        "```",
        "",
        "In the output directory: `report.md` and the figures; `fuzzy_tuned.json` and "
        "`smc_tuned.json` (the members flown, `coordland run --params`), `rmnc.json` (the trained "
        "network, `coordland run --controller rmnc --weights rmnc.json --params fuzzy_tuned.json`); "
        "`tune_fuzzy/`, `tune_smc/` (the `coordland tune` runs: `front.csv`, `cache.jsonl`, the "
        "screened `candidate_NNN.json`); `screen/` (the screens' campaigns); `teacher/` (the "
        "training flights, one campaign per condition); `campaign/CONDITION/` (one campaign each: "
        "`runs/CONTROLLER/mc_KKKK.mcap`, `mc_runs.csv`, `mc_summary.json`) and "
        "`campaign_rows.csv` (one row per vehicle and flight, everything the tables and claims are "
        "computed from); `stages/` (one file per finished stage, with its wall time).",
        "",
        "## Departures from the paper",
        "",
    ]
    for key, text in (inputs.departures or default_departures()).items():
        lines.append(f"- **{key}**. {text}")
    if inputs.notes:
        lines += ["", "## Notes", ""] + [f"- {n}" for n in inputs.notes]
    text = "\n".join(lines) + "\n"
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path
