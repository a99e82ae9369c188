"""Paired comparisons: per-run values of two controllers on the same draws, and their interval."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

HOLDS, REVERSED, UNCLEAR = "holds", "reversed", "unclear"
#: A difference smaller than this fraction of the larger of the two means is "no practical
#: difference" (pre-declared; docs/reproduction.md).
REL_TOL = 0.05
CONFIDENCE = 0.95


@dataclass(frozen=True, slots=True)
class PairedDiff:
    n: int
    mean_a: float
    mean_b: float
    diff: float  # mean of a - b over the pairs
    lo: float  # 95 % interval of the mean difference (t; a point when n = 1 or no spread)
    hi: float


def paired_diff(a: np.ndarray, b: np.ndarray) -> PairedDiff:
    """Mean difference a - b over the pairs where both are finite, with its t interval."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    n = int(a.size)
    if n == 0:
        return PairedDiff(0, math.nan, math.nan, math.nan, math.nan, math.nan)
    d = a - b
    mean = float(np.mean(d))
    sd = float(np.std(d, ddof=1)) if n > 1 else 0.0
    half = (
        float(stats.t.ppf(0.5 + CONFIDENCE / 2, n - 1)) * sd / math.sqrt(n)
        if n > 1 and sd > 0
        else 0.0
    )
    return PairedDiff(n, float(np.mean(a)), float(np.mean(b)), mean, mean - half, mean + half)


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
