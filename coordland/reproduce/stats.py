"""Paired comparisons: per-run values of two controllers on the same draws, and their interval.

The interval of a mean paired difference is the campaign statistics' (coordland/metrics/
campaign.py): a 95 % percentile bootstrap over runs, ``BOOTSTRAP_SAMPLES`` resamples, from a
seeded generator (reproducible); a share of vehicles gets the Wilson score interval.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coordland.metrics.campaign import bootstrap_ci, wilson

HOLDS, REVERSED, UNCLEAR = "holds", "reversed", "unclear"
#: A difference smaller than this fraction of the larger of the two means is "no practical
#: difference" (pre-declared; docs/reproduction.md).
REL_TOL = 0.05
CONFIDENCE = 0.95
SEED = 2  # root of the bootstrap generator (the campaigns' seed)


@dataclass(frozen=True, slots=True)
class PairedDiff:
    n: int
    mean_a: float
    mean_b: float
    diff: float  # mean of a - b over the pairs
    lo: float  # 95 % interval of the mean difference (t; a point when n = 1 or no spread)
    hi: float


def _mean_rows(a: np.ndarray) -> np.ndarray:
    with np.errstate(all="ignore"):
        return np.nanmean(a, axis=1)


def mean_ci(values: np.ndarray, seed: int = SEED) -> tuple[float, float, float]:
    """(mean, lo, hi) of the finite ``values`` (one per run): the bootstrap interval; a point
    when there is one value or no spread; NaNs when there is none."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return (math.nan, math.nan, math.nan)
    mean = float(np.mean(v))
    if v.size < 2 or float(np.ptp(v)) == 0.0:
        return (mean, mean, mean)
    lo, hi = bootstrap_ci(v.reshape(-1, 1), _mean_rows, np.random.default_rng(seed))
    return (mean, lo, hi)


def paired_diff(a: np.ndarray, b: np.ndarray, seed: int = SEED) -> PairedDiff:
    """Mean difference a - b over the pairs where both are finite, with its bootstrap interval."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    n = int(a.size)
    if n == 0:
        return PairedDiff(0, math.nan, math.nan, math.nan, math.nan, math.nan)
    mean, lo, hi = mean_ci(a - b, seed)
    return PairedDiff(n, float(np.mean(a)), float(np.mean(b)), mean, lo, hi)


def share_ci(k: int, n: int) -> tuple[float, float, float]:
    """(k / n, Wilson lo, hi) of a share of vehicles."""
    lo, hi = wilson(k, n)
    return (k / n if n else math.nan, lo, hi)


def outcome(p: PairedDiff, rel_tol: float = REL_TOL, scale: float | None = None) -> str:
    """``holds`` when the interval lies wholly above 0 (the claim says a > b) and the difference
    is practical (>= rel_tol of the larger mean's magnitude); ``reversed`` when wholly below 0
    and practical; ``unclear`` otherwise (no pairs, interval across 0, difference too small).
    ``scale`` replaces the larger mean as the yardstick of "practical" (for differences of
    changes, whose means may both be near zero: the level they change from)."""
    if p.n == 0 or not math.isfinite(p.diff):
        return UNCLEAR
    if scale is None:
        scale = max(abs(p.mean_a), abs(p.mean_b))
    if not scale or abs(p.diff) < rel_tol * scale:
        return UNCLEAR
    if p.lo > 0:
        return HOLDS
    if p.hi < 0:
        return REVERSED
    return UNCLEAR
