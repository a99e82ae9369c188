"""Campaign statistics: what a certification engineer reads from a Monte Carlo table.

Per controller (rows whose process finished; failed runs are listed, not scored):

* landing rate (vehicle landings / vehicle flights) with the 95 % **Wilson score interval**
  (key ``ci95``), and the team rate (all vehicles of a run landed);
* sink rate at touchdown: mean, p95, p99, each with a 95 % **bootstrap** interval;
* touchdown x and y: mean, standard deviation (the dispersion), 2.5 / 97.5 percentiles;
* touchdown spread of the team, J1 and J2 (team sums per run), peak nz airborne and in the
  first second after touchdown (named apart);
* the touchdown timing's scatter inside a run (:func:`within_run_sd`): the pooled standard
  deviation of each vehicle's touchdown time about its run's mean, with a bootstrap interval. The
  spread of a run is the range of its vehicles' times, so this is the quantity the spread grows
  with; what the vehicles of a run share (the run's wind, a common bias of the team time) cancels
  in it. For three vehicles with independent normal errors of sd sigma the expected range is
  1.69 sigma, and P(range > 1.0 s) is 0.4 % at sigma = 0.22 s, 4.8 % at 0.30 s, 11 % at 0.35 s;
* paired differences between controllers (same run index = same draws): mean difference and
  its bootstrap interval;
* the AC 120-28D touchdown box extrapolated to 1e-6 (see :func:`ac120_28d`).

Bootstrap: percentile intervals from ``BOOTSTRAP_SAMPLES`` resamples **of runs** (a run's
vehicles share its wind and turbulence, so they are resampled together), with a generator
seeded from the campaign seed, so the summary is reproducible.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from coordland.metrics.config import TouchdownCriteria

Z95 = 1.959963984540054
BOOTSTRAP_SAMPLES = 2000
_BOOT_CHUNK = 200
FT_TO_M = 0.3048
#: AC 120-28D (Criteria for approval of Category III weather minima), section 4.4 / Appendix 3:
#: touchdown no earlier than 200 ft past the threshold, no later than 2700 ft, outboard main
#: gear no more than 70 ft from the centreline, each exceeded with probability <= 1e-6.
AC_X_MIN_M = 200.0 * FT_TO_M
AC_X_MAX_M = 2700.0 * FT_TO_M
AC_Y_GEAR_MAX_M = 70.0 * FT_TO_M
AC_PROBABILITY = 1e-6
#: Half the main-gear track of the ce500tvc (aircraft/ce500tvc/ce500tvc.xml: mains at y = +-1.95 m):
#: the outboard gear is this far beyond the CG's cross-track position.
HALF_MAIN_TRACK_M = 1.95
AC_METHOD = (
    "Normal tail extrapolation: x (touchdown distance past the threshold) and y (cross-track of "
    "the CG) of the touchdowns are each fitted with a normal distribution (sample mean and "
    "standard deviation); P(x < 200 ft) + P(x > 2700 ft) + P(|y| + 1.95 m > 70 ft) is the "
    "probability of leaving the AC 120-28D box (a union bound; the outboard gear is 1.95 m, half "
    "the main-gear track, beyond the CG). Assumptions: touchdowns are independent and identically "
    "distributed over the campaign's dispersions, which stand for the operating conditions; the "
    "tails are normal (nothing in a sample of this size shows them to be; a heavier tail makes the "
    "true probability larger). Vehicles that did not touch down are counted outside the box in "
    "the empirical figure and left out of the fit. The empirical rate and its Wilson upper bound "
    "show what the sample itself supports."
)


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion k/n (NaN, NaN when n = 0)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, centre - half), min(1.0, centre + half))


def _by_run(frame: pd.DataFrame, column: str, runs: np.ndarray, width: int) -> np.ndarray:
    """A runs x width matrix of ``column`` (NaN-padded), one row per run in ``runs``."""
    out = np.full((len(runs), width), np.nan)
    index = {r: i for i, r in enumerate(runs)}
    counts = np.zeros(len(runs), dtype=int)
    for r, v in zip(frame["run"].to_numpy(), frame[column].to_numpy(dtype=float), strict=True):
        i = index[r]
        if counts[i] < width:
            out[i, counts[i]] = v
            counts[i] += 1
    return out


def bootstrap_ci(matrix: np.ndarray, stat: Callable[[np.ndarray], np.ndarray], rng: np.random.Generator,
                 samples: int = BOOTSTRAP_SAMPLES) -> tuple[float, float]:  # fmt: skip
    """95 % percentile interval of ``stat`` over resamples of the rows (runs) of ``matrix``.

    ``stat`` maps a (B, n_runs * width) array (NaN = no value) to B statistics."""
    n = matrix.shape[0]
    if n < 2 or np.isfinite(matrix).sum() < 2:
        return (math.nan, math.nan)
    values = []
    for start in range(0, samples, _BOOT_CHUNK):
        b = min(_BOOT_CHUNK, samples - start)
        idx = rng.integers(0, n, size=(b, n))
        values.append(stat(matrix[idx].reshape(b, -1)))
    v = np.concatenate(values)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return (math.nan, math.nan)
    lo, hi = np.percentile(v, [2.5, 97.5])
    return (float(lo), float(hi))


def _nanmean(a: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        return np.nanmean(a, axis=1)


def _nanq(q: float) -> Callable[[np.ndarray], np.ndarray]:
    def f(a: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                return np.nanpercentile(a, q, axis=1)

    return f


def within_run_sd(matrix: np.ndarray, rng: np.random.Generator) -> dict[str, Any]:
    """The pooled within-run standard deviation of a runs x vehicles matrix of touchdown times
    (NaN = no touchdown), with its bootstrap interval over runs: sqrt(sum over runs of
    sum (t - run mean)^2 / sum over runs of (n_run - 1)), runs with fewer than two touchdowns left
    out (the square root of a one-way analysis of variance's within-group mean square)."""
    stat = _within_run_sd_of(matrix.shape[1])
    value = float(stat(matrix.reshape(1, -1))[0])
    runs = int((np.isfinite(matrix).sum(axis=1) >= 2).sum())
    return {"sd": value, "sd_ci95": list(bootstrap_ci(matrix, stat, rng)), "runs": runs}


def _within_run_sd_of(width: int) -> Callable[[np.ndarray], np.ndarray]:
    """The statistic of :func:`within_run_sd` over bootstrap rows of ``runs * width`` values."""

    def stat(flat: np.ndarray) -> np.ndarray:
        m = flat.reshape(flat.shape[0], -1, width)  # (B, runs, vehicles)
        ok = np.isfinite(m)
        n = ok.sum(axis=2)
        with np.errstate(all="ignore"):
            mean = np.where(n > 0, np.nansum(m, axis=2) / np.maximum(n, 1), np.nan)
            dev2 = np.where(ok, (m - mean[..., None]) ** 2, 0.0).sum(axis=2)
            use = n >= 2
            ss = np.where(use, dev2, 0.0).sum(axis=1)
            dof = np.where(use, n - 1, 0).sum(axis=1)
            return np.where(dof > 0, np.sqrt(ss / np.maximum(dof, 1)), np.nan)

    return stat


def describe(
    matrix: np.ndarray, rng: np.random.Generator, quantiles: tuple[int, ...] = (95, 99)
) -> dict[str, Any]:
    """n, mean, sd, min, max and the quantiles of the finite values, with bootstrap intervals."""
    flat = matrix[np.isfinite(matrix)]
    if flat.size == 0:
        return {"n": 0}
    out: dict[str, Any] = {
        "n": int(flat.size), "mean": float(flat.mean()),
        "mean_ci95": list(bootstrap_ci(matrix, _nanmean, rng)),
        "sd": float(flat.std(ddof=1)) if flat.size > 1 else math.nan,
        "min": float(flat.min()), "max": float(flat.max()),
    }  # fmt: skip
    for q in quantiles:
        out[f"p{q}"] = float(np.percentile(flat, q))
        out[f"p{q}_ci95"] = list(bootstrap_ci(matrix, _nanq(q), rng))
    return out


def dispersion(values: np.ndarray) -> dict[str, Any]:
    v = values[np.isfinite(values)]
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "mean": float(v.mean()), "sd": float(v.std(ddof=1)) if v.size > 1 else math.nan,
            "p2_5": float(np.percentile(v, 2.5)), "p97_5": float(np.percentile(v, 97.5)),
            "min": float(v.min()), "max": float(v.max())}  # fmt: skip


def ac120_28d(x_m: np.ndarray, y_m: np.ndarray, n_flights: int) -> dict[str, Any]:
    """P(touchdown outside the AC 120-28D box), extrapolated to 1e-6 by normal tails (AC_METHOD)."""
    ok = np.isfinite(x_m) & np.isfinite(y_m)
    x, y = x_m[ok], y_m[ok]
    outside = int(
        np.sum(
            (x < AC_X_MIN_M) | (x > AC_X_MAX_M) | (np.abs(y) + HALF_MAIN_TRACK_M > AC_Y_GEAR_MAX_M)
        )
    )
    outside += n_flights - int(ok.sum())  # no touchdown counts as outside
    out: dict[str, Any] = {
        "method": AC_METHOD, "limit_probability": AC_PROBABILITY,
        "box": {"x_min_m": AC_X_MIN_M, "x_max_m": AC_X_MAX_M, "outboard_gear_y_max_m": AC_Y_GEAR_MAX_M},
        "empirical_outside": outside, "flights": n_flights,
        "empirical_rate": outside / n_flights if n_flights else math.nan,
        "empirical_ci95": list(wilson(outside, n_flights)),
    }  # fmt: skip
    if x.size < 3 or not (np.std(x) > 0 and np.std(y) > 0):
        out["fitted"] = None
        return out
    mx, sx = float(x.mean()), float(x.std(ddof=1))
    my, sy = float(y.mean()), float(y.std(ddof=1))
    y_lim = AC_Y_GEAR_MAX_M - HALF_MAIN_TRACK_M
    p_short = float(stats.norm.cdf(AC_X_MIN_M, mx, sx))
    p_long = float(stats.norm.sf(AC_X_MAX_M, mx, sx))
    p_lat = float(stats.norm.sf(y_lim, my, sy) + stats.norm.cdf(-y_lim, my, sy))
    total = p_short + p_long + p_lat
    zq = float(stats.norm.isf(AC_PROBABILITY))
    out["fitted"] = {
        "x_mean_m": mx, "x_sd_m": sx, "y_mean_m": my, "y_sd_m": sy,
        "p_short": p_short, "p_long": p_long, "p_lateral": p_lat, "p_outside": total,
        "meets_1e-6": bool(total <= AC_PROBABILITY),
        "x_at_1e-6_m": [mx - zq * sx, mx + zq * sx], "y_at_1e-6_m": [my - zq * sy, my + zq * sy],
    }  # fmt: skip
    return out


def _controller_stats(rows: pd.DataFrame, runs: np.ndarray, width: int, rng: np.random.Generator,
                      criteria: TouchdownCriteria,
                      timing_rng: np.random.Generator) -> dict[str, Any]:  # fmt: skip
    landed = rows["landed"].to_numpy(dtype=bool)
    n, k = len(rows), int(landed.sum())
    team = rows.groupby("run")["landed"].all()
    td = rows[rows["touched_down"].to_numpy(dtype=bool)]
    per_run = rows.groupby("run", sort=True).first()
    team_runs = np.array(sorted(per_run.index))

    def run_matrix(col: str) -> np.ndarray:
        return per_run.loc[team_runs, col].to_numpy(dtype=float).reshape(-1, 1)

    j = rows.groupby("run", sort=True)[["j1_deg2s", "j2_deg2s"]].sum(min_count=1)
    return {
        "flights": n,
        "landing_rate": {"landed": k, "flights": n, "rate": k / n if n else math.nan, "ci95": list(wilson(k, n))},
        "team_landing_rate": {"landed": int(team.sum()), "runs": int(team.size),
                              "rate": float(team.mean()) if team.size else math.nan,
                              "ci95": list(wilson(int(team.sum()), int(team.size)))},
        "sink_rate_fps": describe(_by_run(td, "sink_rate_fps", runs, width), rng),
        "sink_over_limit": {"limit_fps": criteria.sink_max_fps,
                            "count": int((td["sink_rate_fps"] > criteria.sink_max_fps).sum())},
        "touchdown_x_m": dispersion(td["touchdown_x_m"].to_numpy(dtype=float)),
        "touchdown_y_m": dispersion(td["touchdown_y_m"].to_numpy(dtype=float)),
        "touchdown_spread_s": describe(run_matrix("touchdown_spread_s"), rng, (95,)),
        "touchdown_time_within_run_s": within_run_sd(_by_run(td, "touchdown_t_s", runs, width), timing_rng),
        "nz_peak_airborne_g": describe(_by_run(rows, "nz_peak_airborne_g", runs, width), rng, (95, 99)),
        "nz_peak_touchdown_g": describe(_by_run(td, "nz_peak_touchdown_g", runs, width), rng, (95, 99)),
        "j1_deg2s_team": describe(j["j1_deg2s"].to_numpy(dtype=float).reshape(-1, 1), rng, (95,)),
        "j2_deg2s_team": describe(j["j2_deg2s"].to_numpy(dtype=float).reshape(-1, 1), rng, (95,)),
        "ac_120_28d": ac120_28d(rows["touchdown_x_m"].to_numpy(dtype=float),
                                rows["touchdown_y_m"].to_numpy(dtype=float), n),
    }  # fmt: skip


def _paired(
    a: pd.DataFrame, b: pd.DataFrame, rng: np.random.Generator, width: int
) -> dict[str, Any]:
    keys = ["run", "vehicle"]
    m = a.merge(b, on=keys, suffixes=("_a", "_b"))
    runs = np.array(sorted(m["run"].unique()))
    out: dict[str, Any] = {"pairs": int(len(m)), "runs": int(len(runs))}
    if not len(m):
        return out
    m["landed_diff"] = m["landed_a"].astype(float) - m["landed_b"].astype(float)
    both = m["touched_down_a"].astype(bool) & m["touched_down_b"].astype(bool)
    for col in ("sink_rate_fps", "touchdown_x_m", "nz_peak_touchdown_g"):
        m[f"{col}_diff"] = np.where(both, m[f"{col}_a"] - m[f"{col}_b"], np.nan)
    m["nz_peak_airborne_g_diff"] = m["nz_peak_airborne_g_a"] - m["nz_peak_airborne_g_b"]
    for col in (
        "landed",
        "sink_rate_fps",
        "touchdown_x_m",
        "nz_peak_airborne_g",
        "nz_peak_touchdown_g",
    ):
        mat = _by_run(m, f"{col}_diff", runs, width)
        flat = mat[np.isfinite(mat)]
        out[f"{col}_diff"] = {"n": int(flat.size), "mean": float(flat.mean()) if flat.size else math.nan,
                              "ci95": list(bootstrap_ci(mat, _nanmean, rng))}  # fmt: skip
    out["landed_discordant"] = {"a_only": int(((m["landed_a"]) & ~(m["landed_b"])).sum()),
                                "b_only": int((~(m["landed_a"]) & (m["landed_b"])).sum())}  # fmt: skip
    ja = m.groupby("run", sort=True)[["j1_deg2s_a", "j2_deg2s_a", "j1_deg2s_b", "j2_deg2s_b"]].sum(
        min_count=1
    )
    for jn in ("j1", "j2"):
        d = (ja[f"{jn}_deg2s_a"] - ja[f"{jn}_deg2s_b"]).to_numpy(dtype=float).reshape(-1, 1)
        flat = d[np.isfinite(d)]
        out[f"{jn}_deg2s_team_diff"] = {"n": int(flat.size), "mean": float(flat.mean()) if flat.size else math.nan,
                                        "ci95": list(bootstrap_ci(d, _nanmean, rng))}  # fmt: skip
    return out


def campaign_summary(
    table: Path | pd.DataFrame, spec: Any, vehicles: tuple[str, ...]
) -> dict[str, Any]:
    """The summary of a campaign table (``mc_runs.parquet`` or its frame); see the module doc."""
    cols = ["run", "controller", "vehicle", "process_ok", "landed", "touched_down", "sink_rate_fps",
            "touchdown_x_m", "touchdown_y_m", "touchdown_t_s", "touchdown_spread_s", "nz_peak_airborne_g",
            "nz_peak_touchdown_g", "j1_deg2s", "j2_deg2s"]  # fmt: skip
    frame = table if isinstance(table, pd.DataFrame) else pd.read_parquet(table, columns=cols)
    rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(2**31 - 1,)))
    # a generator of its own for the timing statistic (added later), so the other intervals
    # stay what they were for the same campaign
    timing_rng = np.random.default_rng(np.random.SeedSequence(spec.seed, spawn_key=(2**31 - 2,)))
    criteria = TouchdownCriteria()
    width = max(len(vehicles), 1)
    flown = frame[frame["process_ok"].to_numpy(dtype=bool)]
    per: dict[str, Any] = {}
    for c in spec.controllers:
        rows = flown[flown["controller"] == c]
        runs = np.array(sorted(rows["run"].unique()))
        per[c] = (
            _controller_stats(rows, runs, width, rng, criteria, timing_rng)
            if len(rows)
            else {"flights": 0}
        )
    paired: dict[str, Any] = {}
    for i, a in enumerate(spec.controllers):
        for b in spec.controllers[i + 1 :]:
            ra, rb = flown[flown["controller"] == a], flown[flown["controller"] == b]
            paired[f"{a} - {b}"] = _paired(ra, rb, rng, width)
    return {
        "campaign": spec.to_dict(),
        "criteria": {"sink_max_fps": criteria.sink_max_fps, "x_min_m": criteria.x_min_m,
                     "x_max_m": criteria.x_max_m, "y_max_abs_m": criteria.y_max_abs_m},
        "statistics": {"interval": "95 %", "landing_rate": "Wilson score interval",
                       "others": f"percentile bootstrap over runs, {BOOTSTRAP_SAMPLES} resamples, "
                                 "seeded from the campaign seed"},
        "controllers": per,
        "paired_differences": paired,
    }  # fmt: skip


def _ci(d: dict[str, Any], key: str, fmt: str = "{:.2f}") -> str:
    v, ci = d.get(key), d.get(f"{key}_ci95", [math.nan, math.nan])
    if v is None:
        return "-"
    lo, hi = (
        (math.nan, math.nan) if ci is None else ((c if c is not None else math.nan) for c in ci)
    )
    return f"{fmt.format(v)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def format_summary(summary: dict[str, Any]) -> str:
    """The printed table: one block per controller, then the paired differences."""
    lines = []
    for c, s in summary["controllers"].items():
        if not s.get("flights"):
            lines.append(f"{c}: no run flown")
            continue
        lr = s["landing_rate"]
        lo, hi = lr["ci95"]
        sink, x, y = s["sink_rate_fps"], s["touchdown_x_m"], s["touchdown_y_m"]
        ac = s["ac_120_28d"]
        fit = ac.get("fitted") or {}
        lines += [
            f"{c}: landed {lr['landed']}/{lr['flights']} = {100 * lr['rate']:.1f} % (95 % Wilson {100 * lo:.1f}-{100 * hi:.1f} %), "
            f"team {s['team_landing_rate']['landed']}/{s['team_landing_rate']['runs']}",
            f"  sink ft/s: mean {_ci(sink, 'mean')}, p95 {_ci(sink, 'p95')}, p99 {_ci(sink, 'p99')}",
            f"  touchdown x m: mean {x.get('mean', math.nan):.0f}, sd {x.get('sd', math.nan):.0f}; "
            f"y m: mean {y.get('mean', math.nan):+.2f}, sd {y.get('sd', math.nan):.2f}; "
            f"spread s: mean {_ci(s['touchdown_spread_s'], 'mean')}, "
            f"max {s['touchdown_spread_s'].get('max', math.nan):.2f}; touchdown time sd within a run "
            f"{_ci(s['touchdown_time_within_run_s'], 'sd')} s",
            f"  nz peak g: airborne p95 {_ci(s['nz_peak_airborne_g'], 'p95')}, "
            f"touchdown p95 {_ci(s['nz_peak_touchdown_g'], 'p95')}",
            f"  J1 team deg2s {_ci(s['j1_deg2s_team'], 'mean', '{:.0f}')}, "
            f"J2 team deg2s {_ci(s['j2_deg2s_team'], 'mean', '{:.0f}')}",
            f"  AC 120-28D box: {ac['empirical_outside']}/{ac['flights']} outside; normal-tail "
            + (f"P(outside) {fit['p_outside']:.2e} ({'meets' if fit['meets_1e-6'] else 'exceeds'} 1e-6)" if fit else "fit undefined"),
        ]  # fmt: skip
    for pair, p in summary.get("paired_differences", {}).items():
        if not p.get("pairs"):
            continue

        def fmt(key: str, f: str = "{:+.2f}", p: dict[str, Any] = p) -> str:
            d = p[key]
            lo, hi = ((v if v is not None else math.nan) for v in d["ci95"])
            return f"{f.format(d['mean'] if d['mean'] is not None else math.nan)} [{f.format(lo)}, {f.format(hi)}]"

        lines.append(
            f"paired {pair} ({p['runs']} runs): landed {fmt('landed_diff', '{:+.3f}')}, sink ft/s "
            f"{fmt('sink_rate_fps_diff')}, x m {fmt('touchdown_x_m_diff', '{:+.0f}')}, J1 "
            f"{fmt('j1_deg2s_team_diff', '{:+.0f}')}, J2 {fmt('j2_deg2s_team_diff', '{:+.0f}')}"
        )
    return "\n".join(lines)
