"""The claim evaluators of `coordland reproduce` on synthetic campaign rows.

Each test builds rows where the truth is known by construction (one controller's value is
shifted against the other's on every draw) and checks the verdict the pre-declared rules give:
a claim that holds is reproduced, one that is reversed is refuted, noise is inconclusive.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from coordland.reproduce.claims import (
    INCONCLUSIVE,
    REFUTED,
    REPRODUCED,
    compare,
    decide,
    evaluate_claims,
)
from coordland.reproduce.stats import HOLDS, REVERSED, UNCLEAR, outcome, paired_diff

pytestmark = pytest.mark.unit

METRICS = (
    "q_osc_dps",
    "h_osc_ft",
    "nz_dev_peak_g",
    "j2_deg2s",
    "gamma_abs_mean_deg",
    "h_track_rms_ft",
)


def rows_for(values: dict[tuple[str, str], dict[str, np.ndarray]], landed: dict[tuple[str, str], np.ndarray] | None = None,
             vehicles: tuple[str, ...] = ("a1", "a2", "a3")) -> pd.DataFrame:  # fmt: skip
    """Rows (condition, controller, run, vehicle, metrics...) from per-run arrays; every
    vehicle of a run gets the run's value."""
    out = []
    for (cond, ctrl), metrics in values.items():
        n = len(next(iter(metrics.values())))
        for k in range(n):
            for v in vehicles:
                row = {"condition": cond, "controller": ctrl, "run": k, "vehicle": v,
                       "landed": bool(landed[(cond, ctrl)][k]) if landed else True}  # fmt: skip
                row.update({m: float(a[k]) for m, a in metrics.items()})
                out.append(row)
    return pd.DataFrame(out)


def campaign(
    rng: np.random.Generator, smc_shift: dict[str, float], n: int = 8, noise: float = 0.01
) -> pd.DataFrame:
    """R-MNC values ~1 (+ noise), SMC = R-MNC + shift (per metric) on the same draws."""
    values = {}
    for cond in ("calm", "turbulence", "elevator_stuck"):
        runs = 1 if cond == "calm" else n
        base = {m: 1.0 + noise * rng.standard_normal(runs) for m in METRICS}
        values[(cond, "rmnc")] = base
        # the tracking error's shift is a degradation: it appears off calm only
        shift = {
            m: 0.0 if (cond, m) == ("calm", "h_track_rms_ft") else v for m, v in smc_shift.items()
        }
        values[(cond, "smc_tuned")] = {
            m: base[m] + shift.get(m, 0.0) + noise * rng.standard_normal(runs) for m in METRICS
        }
    return rows_for(values)


def test_paired_interval_covers_a_known_shift():
    rng = np.random.default_rng(3)
    a = rng.normal(1.0, 0.1, 200)
    p = paired_diff(a + 0.5, a)
    assert p.n == 200 and p.lo <= 0.5 <= p.hi
    assert outcome(p) == HOLDS
    assert outcome(paired_diff(a, a + 0.5)) == REVERSED


def test_small_or_straddling_differences_are_unclear():
    rng = np.random.default_rng(4)
    a = rng.normal(1.0, 0.1, 10)
    assert outcome(paired_diff(a + 0.01, a)) == UNCLEAR  # 1 % of the mean: below the 5 % rule
    noisy = paired_diff(a + rng.normal(0.0, 1.0, 10), a)
    if noisy.lo < 0 < noisy.hi:
        assert outcome(noisy) == UNCLEAR
    assert outcome(paired_diff(np.array([np.nan]), np.array([1.0]))) == UNCLEAR


def test_one_run_has_a_point_interval():
    p = paired_diff(np.array([2.0]), np.array([1.0]))
    assert (p.n, p.lo, p.hi) == (1, 1.0, 1.0)
    assert outcome(p) == HOLDS


def test_claims_follow_the_data_both_ways():
    rng = np.random.default_rng(5)
    # SMC oscillates more, loads a3 more, spends less J2, flies lower |gamma|, tracks worse:
    # every claim of the paper true by construction.
    true_rows = campaign(rng, {"q_osc_dps": 0.5, "h_osc_ft": 0.5, "nz_dev_peak_g": 0.5,
                               "j2_deg2s": -0.5, "gamma_abs_mean_deg": -0.5, "h_track_rms_ft": 0.5})  # fmt: skip
    verdicts = {v.letter: v.verdict for v in evaluate_claims(true_rows)}
    assert verdicts == dict.fromkeys("abcde", REPRODUCED)
    # The mirror image: every claim false.
    false_rows = campaign(rng, {"q_osc_dps": -0.5, "h_osc_ft": -0.5, "nz_dev_peak_g": -0.5,
                                "j2_deg2s": 0.5, "gamma_abs_mean_deg": 0.5, "h_track_rms_ft": -0.5})  # fmt: skip
    verdicts = {v.letter: v.verdict for v in evaluate_claims(false_rows)}
    assert verdicts == dict.fromkeys("abcde", REFUTED)
    # No difference at all: nothing can be decided.
    verdicts = {v.letter: v.verdict for v in evaluate_claims(campaign(rng, {}))}
    assert verdicts == dict.fromkeys("abcde", INCONCLUSIVE)


def test_one_reversed_part_refutes_the_claim():
    rng = np.random.default_rng(6)
    rows = campaign(rng, {"q_osc_dps": 0.5, "h_osc_ft": -0.5})  # q as claimed, altitude reversed
    a = next(v for v in evaluate_claims(rows) if v.letter == "a")
    assert a.verdict == REFUTED
    assert "altitude" in a.why


def test_adaptability_is_decided_by_landings_first():
    rng = np.random.default_rng(7)
    rows = campaign(rng, {"h_track_rms_ft": -0.5})  # SMC tracks better ...
    n = 8
    landed_rmnc, landed_smc = np.ones(n, bool), np.zeros(n, bool)  # ... but never lands
    for cond in ("turbulence", "elevator_stuck"):
        rows.loc[(rows.condition == cond) & (rows.controller == "smc_tuned"), "landed"] = False
        rows.loc[(rows.condition == cond) & (rows.controller == "rmnc"), "landed"] = True
    assert landed_rmnc.all() and not landed_smc.any()
    e = next(v for v in evaluate_claims(rows) if v.letter == "e")
    assert e.verdict == REPRODUCED
    assert all("landed" in c.quantity for c in e.comparisons)


def test_degradation_is_measured_from_each_controllers_own_calm_value():
    # SMC is worse than the R-MNC by 0.5 ft everywhere, calm included: no extra degradation.
    values = {}
    for cond, runs in (("calm", 1), ("turbulence", 6)):
        values[(cond, "rmnc")] = {"h_track_rms_ft": np.linspace(1.0, 1.5, runs)}
        values[(cond, "smc_tuned")] = {"h_track_rms_ft": np.linspace(1.0, 1.5, runs) + 0.5}
    rows = rows_for(values)
    c = compare(
        rows, "rise", "h_track_rms_ft", "turbulence", "smc_tuned", "rmnc", relative_to="calm"
    )
    assert c.diff.diff == pytest.approx(0.0) and c.outcome == UNCLEAR
    direct = compare(rows, "level", "h_track_rms_ft", "turbulence", "smc_tuned", "rmnc")
    assert direct.outcome == HOLDS


def test_the_sample_agent_alone_decides_b_and_c():
    values = {(c, k): {m: np.ones(1 if c == "calm" else 4) for m in METRICS}
              for c in ("calm", "turbulence") for k in ("rmnc", "smc_tuned")}  # fmt: skip
    rows = rows_for(values)
    # Only a3's J2 differs (R-MNC higher); the others say the opposite.
    rows.loc[(rows.vehicle == "a3") & (rows.controller == "rmnc"), "j2_deg2s"] = 3.0
    rows.loc[(rows.vehicle != "a3") & (rows.controller == "smc_tuned"), "j2_deg2s"] = 9.0
    c = next(v for v in evaluate_claims(rows) if v.letter == "c")
    assert c.verdict == REPRODUCED


def test_decide_with_nothing_is_inconclusive():
    assert decide([])[0] == INCONCLUSIVE
