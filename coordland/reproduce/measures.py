"""Per-vehicle figures of one flight, read from its log, that the claims are judged on.

Beyond :mod:`coordland.metrics` (touchdown, load factor, J1/J2, Table 2), three quantities the
paper's claims speak of (docs/reproduction.md, "How the claims are decided"):

* oscillation index of a signal: the RMS of the signal minus its centred 2-s moving average,
  from the start of the flight to the flare (``coordland.metrics``' steady-descent window end),
  so that the consensus phase, where the agents settle on the agreed altitude, is included.
  The moving average keeps the manoeuvres (slower than about 0.5 Hz); what is left is the
  oscillation the paper attributes to chattering. Taken of the altitude h itself ("small
  oscillations around the agreed altitude", Fig. 7a) and of the pitch rate q (Fig. 7b). Not of
  the tracking error h - h_ref: the consensus layer updates h_ref at 10 Hz and holds it, so
  the error carries a sawtooth of about 0.3 ft RMS in descent whatever the controller does
  (seen in the first smoke run, where both controllers measured 0.2831 ft; the window was
  widened from the steady-descent window at the same time, from the paper's wording).
* mean |γ| over the airborne part of the flight (Figs 6d, 7d: "the gamma angle values
  throughout the mission").
* RMS altitude-tracking error h - h_ref over coordland.metrics' Table 2 window (since issue 8
  it starts at the first sample, so the consensus manoeuvre, common to every controller, is in it).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.ndimage import uniform_filter1d

OSCILLATION_WINDOW_S = 2.0  # the moving average's length (project choice, stated above)


def oscillation_index(
    t_s: np.ndarray, x: np.ndarray, window_s: float = OSCILLATION_WINDOW_S
) -> float:
    """RMS of ``x`` minus its centred moving average of ``window_s``, over the samples where the
    average has a full window (NaN if there are none)."""
    t_s, x = np.asarray(t_s, dtype=float), np.asarray(x, dtype=float)
    if x.size < 3 or not np.all(np.isfinite(x)):
        return math.nan
    dt = float(np.median(np.diff(t_s)))
    n = max(3, int(round(window_s / dt)) | 1)  # odd, so the average is centred
    smooth = uniform_filter1d(x, size=n, mode="nearest")
    inner = slice(n // 2, x.size - n // 2)  # where the average has a full window
    resid = (x - smooth)[inner]
    return float(np.sqrt(np.mean(resid**2))) if resid.size else math.nan


def _window(frame: pd.DataFrame, start_s: float, end_s: float) -> pd.DataFrame:
    if not (math.isfinite(start_s) and math.isfinite(end_s)) or end_s <= start_s:
        return frame.iloc[0:0]
    t = frame["t_s"]
    return frame[(t >= start_s) & (t < end_s)]


def vehicle_measures(
    frame: pd.DataFrame, start_s: float, end_s: float, touchdown_s: float
) -> dict[str, float]:
    """The quantities above for one vehicle's state table: the steady-descent window is
    [start_s, end_s); the oscillation indices run from the first sample to ``end_s`` (the
    flare, else touchdown), so the consensus phase around the agreed altitude is included."""
    win = _window(frame, start_s, end_s)
    err = (win["h_agl_ft"] - win["h_ref_ft"]).to_numpy(dtype=float)
    first = float(frame["t_s"].iloc[0]) if len(frame) else math.nan
    osc = _window(frame, first, end_s)
    t = osc["t_s"].to_numpy(dtype=float)
    airborne = frame[frame["t_s"] < touchdown_s] if math.isfinite(touchdown_s) else frame
    gamma = airborne["gamma_deg"].to_numpy(dtype=float)
    return {
        "q_osc_dps": oscillation_index(t, osc["q_dps"].to_numpy(dtype=float)),
        "h_osc_ft": oscillation_index(t, osc["h_agl_ft"].to_numpy(dtype=float)),
        "h_track_rms_ft": float(np.sqrt(np.mean(err**2))) if err.size else math.nan,
        "gamma_abs_mean_deg": float(np.mean(np.abs(gamma))) if gamma.size else math.nan,
    }


#: Table 2 rows as (constraint name, limit, unit), the limits of coordland.metrics.Table2Limits
#: in the paper's units (X_hdot read as m/s; SSE relative to the step).
def table2_rows() -> list[tuple[str, float, str]]:
    from coordland.metrics import Table2Limits

    lim = Table2Limits()
    rows = [
        ("X_theta", lim.theta_dev_deg, "deg"), ("X_gamma", lim.gamma_dev_deg, "deg"),
        ("X_nz", lim.nz_dev_g, "g"), ("X_q", lim.q_dev_dps, "deg/s"),
        ("X_hdot", lim.hdot_dev_mps, "m/s"), ("X_h", lim.h_dev_m, "m"),
        ("X_alpha", lim.alpha_dev_deg, "deg"), ("delta_E", lim.elevator_max_abs_deg, "deg"),
        ("delta_T", lim.tvc_max_abs_deg, "deg"),
    ]  # fmt: skip
    for kind, limit, unit in (("PO", lim.overshoot_max_pct, "%"), ("SSE", lim.sse_max, ""),
                              ("TR", lim.rise_time_max_s, "s")):  # fmt: skip
        for var in ("theta", "gamma", "nz", "q", "hdot", "h", "alpha"):
            rows.append((f"{kind}_{var}", limit, unit))
    return rows


def flight_rows(log_path: str) -> list[dict[str, Any]]:
    """One row per vehicle: touchdown, load factor, J1/J2, chatter, the measures above and
    every Table 2 constraint value ``G_<name>`` (G = value / limit - 1, <= 0 met)."""
    from coordland.log.reader import read_run
    from coordland.metrics import compute_metrics

    run = read_run(Path(log_path))
    m = compute_metrics(run)
    rows: list[dict[str, Any]] = []
    for name, v in m.vehicles.items():
        td = v.touchdown
        row: dict[str, Any] = {
            "vehicle": name, "end_reason": v.end_reason or "", "landed": bool(v.landed),
            "sink_rate_fps": td.sink_rate_fps, "touchdown_x_m": td.x_m, "touchdown_y_m": td.y_m,
            "touchdown_t_s": td.t_s, "nz_dev_peak_g": v.nz_dev_peak_airborne_g,
            "j1_deg2s": v.j1_elevator_deg2s, "j2_deg2s": v.j2_tvc_deg2s,
            "chatter_elevator_dps": v.chatter_elevator_dps, "chatter_tvc_dps": v.chatter_tvc_dps,
            "touchdown_spread_s": m.team.touchdown_spread_s,
        }  # fmt: skip
        row.update(vehicle_measures(run.state[name], v.window.start_s, v.window.end_s,
                                    td.t_s if td.touched_down else math.nan))  # fmt: skip
        for key, value in m.vehicle_constraint_values(name).items():
            row[f"G_{key}"] = value
        rows.append(row)
    return rows
