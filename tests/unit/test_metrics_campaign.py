"""Campaign statistics: Wilson intervals, run-level bootstrap, paired differences, AC 120-28D."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from coordland.metrics.campaign import (
    AC_X_MAX_M,
    AC_X_MIN_M,
    ac120_28d,
    bootstrap_ci,
    campaign_summary,
    describe,
    format_summary,
    wilson,
    within_run_sd,
)
from coordland.montecarlo import CampaignSpec

pytestmark = pytest.mark.unit


def test_wilson_interval_reference_values() -> None:
    # Wilson (1927) / Newcombe (1998) Table I: 0/10 -> 0-0.2775, 5/10 -> 0.2366-0.7634
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(10, 10)[1] == pytest.approx(1.0) and math.isnan(wilson(0, 0)[0])


def test_bootstrap_interval_covers_the_mean_and_is_reproducible() -> None:
    rng = np.random.default_rng(1)
    m = rng.normal(3.0, 1.0, size=(200, 3))
    f = lambda a: np.nanmean(a, axis=1)  # noqa: E731
    ci1 = bootstrap_ci(m, f, np.random.default_rng(5))
    ci2 = bootstrap_ci(m, f, np.random.default_rng(5))
    assert ci1 == ci2 and ci1[0] < m.mean() < ci1[1]
    se = m.std() / math.sqrt(m.size)
    assert (ci1[1] - ci1[0]) == pytest.approx(2 * 1.96 * se, rel=0.25)
    d = describe(m, np.random.default_rng(5))
    assert d["n"] == 600 and d["p95_ci95"][0] < d["p95"] < d["p95_ci95"][1]


def test_normal_tail_extrapolation_matches_the_fitted_normal() -> None:
    rng = np.random.default_rng(3)
    x = rng.normal(400.0, 80.0, 5000)
    y = rng.normal(0.0, 1.0, 5000)
    r = ac120_28d(x, y, 5000)
    fit = r["fitted"]
    expect = stats.norm.cdf(AC_X_MIN_M, fit["x_mean_m"], fit["x_sd_m"]) + stats.norm.sf(
        AC_X_MAX_M, fit["x_mean_m"], fit["x_sd_m"]
    )
    assert fit["p_short"] + fit["p_long"] == pytest.approx(expect)
    assert fit["p_outside"] > 1e-6 and not fit["meets_1e-6"]  # 61 m is 4.2 sd below 400 m: 1e-5
    tight = ac120_28d(rng.normal(400.0, 20.0, 500), rng.normal(0.0, 1.0, 500), 502)
    assert (
        tight["fitted"]["meets_1e-6"] and tight["empirical_outside"] == 2
    )  # two never touched down
    assert "normal" in r["method"].lower() and "assum" in r["method"].lower()


def _table() -> pd.DataFrame:
    rng = np.random.default_rng(0)
    rows = []
    for run in range(40):
        for c, shift in (("a", 0.0), ("b", 1.0)):
            for v in ("a1", "a2", "a3"):
                sink = 2.0 + shift + rng.normal(0, 0.3)
                rows.append({"run": run, "controller": c, "vehicle": v, "process_ok": True,
                             "landed": bool(sink < 6.0) and not (c == "b" and run < 4 and v == "a1"),
                             "touched_down": True, "sink_rate_fps": sink, "touchdown_x_m": 400 + rng.normal(0, 30),
                             "touchdown_y_m": rng.normal(0, 0.5), "touchdown_spread_s": 0.5,
                             "touchdown_t_s": 200.0 + run + rng.normal(0, 0.2 + 0.2 * shift),
                             "nz_peak_airborne_g": 1.2, "nz_peak_touchdown_g": 1.5, "j1_deg2s": 1000.0 + 100 * shift,
                             "j2_deg2s": 50.0})  # fmt: skip
    return pd.DataFrame(rows)


def test_summary_per_controller_and_paired_differences() -> None:
    spec = CampaignSpec("three_ship", ("a", "b"), runs=40, seed=1)
    s = campaign_summary(_table(), spec, ("a1", "a2", "a3"))
    a, b = s["controllers"]["a"], s["controllers"]["b"]
    assert a["landing_rate"]["landed"] == 120 and b["landing_rate"]["landed"] == 116
    assert a["landing_rate"]["ci95"] == list(wilson(120, 120))
    assert b["team_landing_rate"]["landed"] == 36
    p = s["paired_differences"]["a - b"]
    lo, hi = p["sink_rate_fps_diff"]["ci95"]
    assert lo < -1.0 < hi and p["sink_rate_fps_diff"]["mean"] == pytest.approx(-1.0, abs=0.1)
    assert p["j1_deg2s_team_diff"]["mean"] == pytest.approx(-300.0)  # team sums: 3 x -100
    assert p["landed_discordant"] == {"a_only": 4, "b_only": 0}
    assert s == campaign_summary(_table(), spec, ("a1", "a2", "a3"))  # reproducible
    text = format_summary(s)
    assert "95 % Wilson" in text and "paired a - b" in text


def test_within_run_sd_is_the_anova_within_group_mean_square() -> None:
    # scipy's one-way ANOVA gives F = MS_between / MS_within: MS_within = MS_between / F, an
    # independent route to the pooled within-run variance
    rng = np.random.default_rng(7)
    m = 200.0 + rng.normal(0.0, 2.0, size=(30, 1)) + rng.normal(0.0, 0.3, size=(30, 3))
    groups = list(m)
    grand = m.mean()
    msb = sum(3 * (g.mean() - grand) ** 2 for g in groups) / (len(groups) - 1)
    f = stats.f_oneway(*groups).statistic
    r = within_run_sd(m, np.random.default_rng(1))
    assert r["sd"] == pytest.approx(math.sqrt(msb / f), rel=1e-12)
    assert r["runs"] == 30 and r["sd_ci95"][0] < r["sd"] < r["sd_ci95"][1]
    assert r["sd_ci95"][0] < 0.3 < r["sd_ci95"][1]  # the run offsets (sd 2 s) cancel
    assert r == within_run_sd(m, np.random.default_rng(1))  # reproducible


def test_within_run_sd_leaves_out_runs_with_fewer_than_two_touchdowns() -> None:
    m = np.array(
        [[1.0, 2.0, 3.0], [5.0, np.nan, np.nan], [np.nan, np.nan, np.nan], [0.0, 2.0, np.nan]]
    )
    r = within_run_sd(m, np.random.default_rng(0))
    # run 0: squares 1 + 0 + 1 over 2 dof; run 3: 1 + 1 over 1 dof -> sqrt(4 / 3)
    assert r["sd"] == pytest.approx(math.sqrt(4.0 / 3.0)) and r["runs"] == 2
    none = within_run_sd(np.array([[1.0, np.nan], [np.nan, 2.0]]), np.random.default_rng(0))
    assert math.isnan(none["sd"]) and none["runs"] == 0


def test_summary_reports_the_timing_scatter_inside_a_run() -> None:
    spec = CampaignSpec("three_ship", ("a", "b"), runs=40, seed=1)
    s = campaign_summary(_table(), spec, ("a1", "a2", "a3"))
    a = s["controllers"]["a"]["touchdown_time_within_run_s"]
    b = s["controllers"]["b"]["touchdown_time_within_run_s"]
    # the table's own sd: 0.2 s for a, 0.4 s for b, each run shifted by its index (cancels)
    assert a["sd_ci95"][0] < 0.2 < a["sd_ci95"][1] and b["sd_ci95"][0] < 0.4 < b["sd_ci95"][1]
    assert a["runs"] == 40 and "touchdown time sd within a run" in format_summary(s)
