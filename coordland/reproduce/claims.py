"""The paper's claims (a)-(e), judged from the campaign's per-vehicle rows by pre-declared rules.

Every claim is a list of paired comparisons "controller A's value exceeds controller B's" on
per-run values (the same draw flown by both). A comparison *holds*, is *reversed* or is
*unclear* (:func:`coordland.reproduce.stats.outcome`). A claim is **reproduced** when all its
deciding comparisons hold, **refuted** when any is reversed, **inconclusive** otherwise.

* (a) SMC's pitch-rate and altitude oscillation indices exceed the R-MNC's (team mean), in calm
  air and in moderate turbulence.
* (b) the 2400-ft agent's peak |n_z - 1| (airborne) is higher under SMC than under the R-MNC,
  calm and turbulence.
* (c) the 2400-ft agent's J2 is higher under the R-MNC, calm and turbulence.
* (d) mean |γ| over the airborne flight (team mean) is higher under the R-MNC, calm and turbulence.
* (e) in each perturbed condition (turbulence, a2's elevator stuck) the R-MNC lands a larger share of
  the team inside the criteria; when that comparison is unclear (e.g. both land everything),
  the condition is decided by the degradation from calm of the RMS altitude-tracking error,
  which must be larger under SMC.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from coordland.reproduce.stats import HOLDS, REVERSED, UNCLEAR, PairedDiff, outcome, paired_diff

RMNC, SMC = "rmnc", "smc_tuned"
SAMPLE_AGENT = "a3"  # the 2400-ft agent of scripts/three_ship.toml (paper Fig. 9)
REPRODUCED, REFUTED, INCONCLUSIVE = "reproduced", "refuted", "inconclusive"

CLAIM_TEXT = {
    "a": "the R-MNC reaches consensus and lands without oscillations; the SMC's chattering leaves "
    "small oscillations around the agreed altitude and persists in the pitch rate (Figs 6-7)",
    "b": "the load factor of the 2400-ft agent is lower under the R-MNC (Fig. 9a)",
    "c": "the R-MNC's TVC control effort J2 is higher than the SMC's (Fig. 9b)",
    "d": "the SMC keeps the flight-path angle lower over the mission (Figs 6d, 7d)",
    "e": "the R-MNC shows superior adaptability in dynamic environments, under varying conditions",
}


@dataclass(frozen=True, slots=True)
class Comparison:
    quantity: str  # what is compared, with its unit
    condition: str
    a: str  # the claim says a's value exceeds b's
    b: str
    diff: PairedDiff
    outcome: str


@dataclass(frozen=True, slots=True)
class Verdict:
    letter: str
    claim: str
    comparisons: tuple[Comparison, ...]  # the deciding ones
    verdict: str
    why: str


def per_run(rows: pd.DataFrame, metric: str, condition: str, controller: str,
            vehicle: str | None = None) -> pd.Series:  # fmt: skip
    """Per-run value of ``metric``: the vehicle's, or the team mean (NaN for a failed run)."""
    sel = rows[(rows["condition"] == condition) & (rows["controller"] == controller)]
    if vehicle is not None:
        sel = sel[sel["vehicle"] == vehicle]
    if metric == "landed_fraction":
        values = sel.assign(v=sel["landed"].astype(bool).astype(float)).groupby("run")["v"].mean()
        return values
    if metric not in sel.columns:
        return pd.Series(dtype=float)
    return sel.assign(v=pd.to_numeric(sel[metric], errors="coerce")).groupby("run")["v"].mean()


def compare(rows: pd.DataFrame, quantity: str, metric: str, condition: str, a: str, b: str,
            vehicle: str | None = None, relative_to: str | None = None) -> Comparison:  # fmt: skip
    """a's per-run value against b's on the same runs; with ``relative_to`` a condition, each
    controller's value minus its own mean in that condition (the degradation; "practical" is
    then judged against the larger of the two reference levels)."""
    va = per_run(rows, metric, condition, a, vehicle)
    vb = per_run(rows, metric, condition, b, vehicle)
    scale = None
    if relative_to is not None:
        ref_a = _mean(per_run(rows, metric, relative_to, a, vehicle))
        ref_b = _mean(per_run(rows, metric, relative_to, b, vehicle))
        va, vb = va - ref_a, vb - ref_b
        scale = max(abs(ref_a), abs(ref_b)) if np.isfinite([ref_a, ref_b]).all() else None
    runs = sorted(set(va.index) & set(vb.index))
    d = paired_diff(va.reindex(runs).to_numpy(), vb.reindex(runs).to_numpy())
    return Comparison(quantity, condition, a, b, d, outcome(d, scale=scale))


def _mean(values: pd.Series) -> float:
    v = values.to_numpy(dtype=float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else float("nan")


def decide(comparisons: Sequence[Comparison]) -> tuple[str, str]:
    """(verdict, one sentence why) by the rule of the module docstring."""
    if not comparisons:
        return INCONCLUSIVE, "No comparison could be made."
    rev = [c for c in comparisons if c.outcome == REVERSED]
    unclear = [c for c in comparisons if c.outcome == UNCLEAR]
    held = [c for c in comparisons if c.outcome == HOLDS]
    if rev:
        also = f"; it held for {_where(held)}" if held else ""
        return REFUTED, f"The opposite of the claim was measured for {_where(rev)}{also}."
    if unclear:
        rest = f"; it held for {_where(held)}" if held else ""
        return INCONCLUSIVE, f"No clear difference for {_where(unclear)}{rest}."
    return REPRODUCED, f"The claim held for {_where(comparisons)}."


def _where(comparisons: Sequence[Comparison]) -> str:
    """ "q in calm and turbulence; h in turbulence" (quantities without units, in order)."""
    by: dict[str, list[str]] = {}
    for c in comparisons:
        by.setdefault(c.quantity.rsplit(" (", 1)[0], []).append(
            c.condition if c.diff.n else f"{c.condition} (no paired runs)"
        )
    return "; ".join(f"{q} in {' and '.join(conds)}" for q, conds in by.items())


FIGURE_CONDITIONS = ("calm", "turbulence")
PERTURBED_CONDITIONS = ("turbulence", "elevator_stuck")


def evaluate_claims(rows: pd.DataFrame, rmnc: str = RMNC, smc: str = SMC) -> list[Verdict]:
    """The five verdicts from the campaign rows (columns of measures.flight_rows + condition,
    controller, run)."""
    out: list[Verdict] = []

    def verdict(letter: str, comps: list[Comparison]) -> None:
        v, why = decide(comps)
        out.append(Verdict(letter, CLAIM_TEXT[letter], tuple(comps), v, why))

    verdict("a", [compare(rows, q, m, cond, smc, rmnc)
                  for q, m in (("pitch-rate oscillation index (deg/s)", "q_osc_dps"),
                               ("altitude oscillation index (ft)", "h_osc_ft"))
                  for cond in FIGURE_CONDITIONS])  # fmt: skip
    verdict("b", [compare(rows, "a3 peak abs(nz - 1) airborne (g)", "nz_dev_peak_g", cond, smc, rmnc,
                          vehicle=SAMPLE_AGENT) for cond in FIGURE_CONDITIONS])  # fmt: skip
    verdict("c", [compare(rows, "a3 J2 (deg^2 s)", "j2_deg2s", cond, rmnc, smc, vehicle=SAMPLE_AGENT)
                  for cond in FIGURE_CONDITIONS])  # fmt: skip
    verdict("d", [compare(rows, "mean abs(gamma) airborne (deg)", "gamma_abs_mean_deg", cond, rmnc, smc)
                  for cond in FIGURE_CONDITIONS])  # fmt: skip
    deciding = []
    for cond in PERTURBED_CONDITIONS:
        primary = compare(rows, "share of the team landed inside the criteria", "landed_fraction",
                          cond, rmnc, smc)  # fmt: skip
        if primary.outcome != UNCLEAR:
            deciding.append(primary)
        else:
            deciding.append(compare(rows, "RMS altitude-tracking error, rise from calm (ft)",
                                    "h_track_rms_ft", cond, smc, rmnc, relative_to="calm"))  # fmt: skip
    verdict("e", deciding)
    return out


__all__ = [
    "HOLDS",
    "REVERSED",
    "UNCLEAR",
    "Comparison",
    "Verdict",
    "evaluate_claims",
    "decide",
    "compare",
]
