"""Team metrics: touchdown spread, altitude and speed consensus, number landed.

Vehicles are aligned on the first vehicle's ``t_s``: every other vehicle's ``h_agl_ft`` and
``vc_kts`` are interpolated linearly onto it (NaN outside that vehicle's time range), so a
slight misalignment of the sample clocks does not bias the spreads.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from coordland.metrics.config import ConsensusTolerances
from coordland.metrics.signal import NAN, FloatArray
from coordland.metrics.vehicle import ScalarValue, VehicleMetrics

CONSENSUS_COLUMNS: tuple[str, ...] = (
    "t_s",
    "h_spread_ft",
    "h_std_ft",
    "vc_spread_kts",
    "vc_std_kts",
)


@dataclass(frozen=True, eq=False)
class TeamMetrics:
    """Metrics of the team (docs/metrics.md). ``consensus`` holds the time series
    (CONSENSUS_COLUMNS): spread = max - min across vehicles, std = population std (ddof 0);
    NaN at a sample where any vehicle has no data."""

    n_vehicles: int
    n_touched_down: int
    n_landed: int
    first_touchdown_s: float
    touchdown_spread_s: float  # max - min touchdown time; NaN with fewer than two touchdowns
    consensus_s: float  # time to consensus, NaN if never
    h_spread_initial_ft: float  # first sample where every vehicle has data
    h_spread_final_ft: float  # last such sample before the first touchdown (or the end)
    vc_spread_initial_kts: float
    vc_spread_final_kts: float
    consensus: pd.DataFrame

    def to_dict(self) -> dict[str, ScalarValue]:
        """Scalars only (the time series stays in ``consensus``)."""
        return {
            "n_vehicles": self.n_vehicles,
            "n_touched_down": self.n_touched_down,
            "n_landed": self.n_landed,
            "first_touchdown_s": self.first_touchdown_s,
            "touchdown_spread_s": self.touchdown_spread_s,
            "consensus_t_s": self.consensus_s,
            "h_spread_initial_ft": self.h_spread_initial_ft,
            "h_spread_final_ft": self.h_spread_final_ft,
            "vc_spread_initial_kts": self.vc_spread_initial_kts,
            "vc_spread_final_kts": self.vc_spread_final_kts,
        }


def _aligned(t_ref: FloatArray, frames: Sequence[pd.DataFrame], column: str) -> FloatArray:
    """Array (n_vehicles, n_samples) of ``column`` interpolated onto ``t_ref``."""
    rows = []
    for frame in frames:
        t = frame["t_s"].to_numpy(dtype=float)
        y = frame[column].to_numpy(dtype=float)
        if t.size == 0:
            rows.append(np.full(t_ref.shape, NAN))
        else:
            rows.append(np.interp(t_ref, t, y, left=NAN, right=NAN))
    return np.vstack(rows)


def consensus_series(frames: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """Altitude and speed spread and std across vehicles on the first vehicle's time base."""
    t_ref = frames[0]["t_s"].to_numpy(dtype=float)
    out: dict[str, FloatArray] = {"t_s": t_ref}
    for column, tag in (("h_agl_ft", "h"), ("vc_kts", "vc")):
        unit = "ft" if tag == "h" else "kts"
        values = _aligned(t_ref, frames, column)
        out[f"{tag}_spread_{unit}"] = np.max(values, axis=0) - np.min(values, axis=0)
        out[f"{tag}_std_{unit}"] = np.std(values, axis=0)
    return pd.DataFrame(out, columns=list(CONSENSUS_COLUMNS))


def time_to_consensus_s(series: pd.DataFrame, until_s: float, tol: ConsensusTolerances) -> float:
    """First sample time after which both spreads stay within tolerance (NaN spreads count as
    outside) on every sample before ``until_s``; NaN if the last such sample is outside."""
    t = series["t_s"].to_numpy(dtype=float)
    before = t < until_s if math.isfinite(until_s) else np.ones(t.shape, dtype=bool)
    t = t[before]
    h = np.nan_to_num(series["h_spread_ft"].to_numpy(dtype=float)[before], nan=np.inf)
    v = np.nan_to_num(series["vc_spread_kts"].to_numpy(dtype=float)[before], nan=np.inf)
    ok = (h <= tol.h_spread_ft) & (v <= tol.vc_spread_kts)
    if t.size == 0 or not ok[-1]:
        return NAN
    bad = np.flatnonzero(~ok)
    return float(t[0]) if bad.size == 0 else float(t[int(bad[-1]) + 1])


def team_metrics(
    vehicles: Sequence[VehicleMetrics],
    frames: Mapping[str, pd.DataFrame],
    tol: ConsensusTolerances,
) -> TeamMetrics:
    """Team metrics from the per-vehicle metrics and the state tables (in vehicle order)."""
    ordered = [frames[vm.vehicle] for vm in vehicles]
    series = consensus_series(ordered)
    td_times = [vm.touchdown.t_s for vm in vehicles if vm.touchdown.touched_down]
    td_finite = [t for t in td_times if math.isfinite(t)]
    first_td_s = min(td_finite) if td_finite else NAN
    spread_s = max(td_finite) - min(td_finite) if len(td_finite) >= 2 else NAN
    t = series["t_s"].to_numpy(dtype=float)
    before = t < first_td_s if math.isfinite(first_td_s) else np.ones(t.shape, dtype=bool)

    def _ends(column: str) -> tuple[float, float]:
        """First and last finite value before the first touchdown (all vehicles present)."""
        values = series[column].to_numpy(dtype=float)[before]
        values = values[np.isfinite(values)]
        return (float(values[0]), float(values[-1])) if values.size else (NAN, NAN)

    h0, h1 = _ends("h_spread_ft")
    v0, v1 = _ends("vc_spread_kts")
    return TeamMetrics(
        n_vehicles=len(vehicles),
        n_touched_down=len(td_times),
        n_landed=sum(1 for vm in vehicles if vm.touchdown.landed),
        first_touchdown_s=first_td_s,
        touchdown_spread_s=spread_s,
        consensus_s=time_to_consensus_s(series, first_td_s, tol),
        h_spread_initial_ft=h0,
        h_spread_final_ft=h1,
        vc_spread_initial_kts=v0,
        vc_spread_final_kts=v1,
        consensus=series,
    )
