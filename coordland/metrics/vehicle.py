"""Per-vehicle landing metrics from one vehicle's state table, touchdown record and events.

Definitions, windows and units: docs/metrics.md. Every figure that cannot be defined for a
run (no touchdown, no steady-descent window, a non-finite sample) is NaN, never an exception.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from coordland.errors import InputError
from coordland.metrics.config import MetricsConfig, SteadyDescentWindow, TouchdownCriteria
from coordland.metrics.signal import (
    NAN,
    FloatArray,
    StepMetrics,
    integrate_until,
    manoeuvre_metrics,
    max_abs,
    max_value,
    step_metrics,
    total_variation_rate,
)

ScalarValue = float | int | str | bool | None


#: Seconds after the first gear contact over which the touchdown load factor is taken: the
#: main gear's impact (one definition for `coordland metrics`, `run`, `compare` and the Monte
#: Carlo table; the roll-out's later peaks, nose-gear contact and braking, are in
#: ``nz_peak_run_g``).
TOUCHDOWN_NZ_WINDOW_S = 1.0


@dataclass(frozen=True)
class TouchdownMetrics:
    """First ground contact.

    ``source`` is "fdm" (the 120 Hz touchdown record), "state" (estimated from the controller-
    rate state: contact placed midway between the last airborne and the first on-ground
    sample, ``hdot_fps``, ``x_m``, ``y_m`` interpolated linearly there) or "none".
    """

    touched_down: bool
    source: str
    t_s: float
    sink_rate_fps: float  # positive down
    x_m: float  # past the threshold
    y_m: float  # from the centreline, + right
    landed: bool  # touched down and inside every TouchdownCriteria limit
    hard_landing: bool  # sink above the 14 CFR 25.473 limit descent velocity


@dataclass(frozen=True)
class DescentWindow:
    """The steady-descent window [start_s, end_s] (see SteadyDescentWindow)."""

    capture_s: float  # glide-path capture, NaN if never
    flare_s: float  # first sample with flare true, NaN if none
    start_s: float
    end_s: float
    end_inclusive: bool  # False when the window ends at the flare or touchdown sample

    @property
    def valid(self) -> bool:
        """True when the window has positive length."""
        return (
            math.isfinite(self.start_s)
            and math.isfinite(self.end_s)
            and (self.end_s > self.start_s)
        )

    def mask(self, t_s: FloatArray) -> np.ndarray:
        """Boolean mask of the samples inside the window."""
        if not self.valid:
            return np.zeros(t_s.shape, dtype=bool)
        upper = t_s <= self.end_s if self.end_inclusive else t_s < self.end_s
        return (t_s >= self.start_s) & upper

    def span_mask(self, t_s: FloatArray) -> np.ndarray:
        """Samples from the start of the run to the window end (the step-response span)."""
        if not self.valid:
            return np.zeros(t_s.shape, dtype=bool)
        return t_s <= self.end_s if self.end_inclusive else t_s < self.end_s


@dataclass(frozen=True)
class VariableSpec:
    """One Table 2 variable: its state column, reference and step-response form."""

    name: str
    column: str
    unit: str
    reference: str  # a state column, "const:<value>" or "window_mean"
    error_form: bool  # True: step metrics of the tracking error (reference keeps moving)
    #: reference of the step metrics in "tracking" mode when ``reference`` is not logged: a
    #: state column or a sum "a+b" of state columns (θ: θ_d = γ_air,d + α_d, wings level)
    tracking_reference: str = ""

    @property
    def logged_reference(self) -> bool:
        """True when the reference is a state column (not a constant or the window mean)."""
        return not (self.reference.startswith("const:") or self.reference == "window_mean")


TABLE2_VARIABLES: tuple[VariableSpec, ...] = (
    # θ = γ_air + α wings level: θ_d is built from the air-path angle of ḣ_d (gamma_air_d_deg),
    # not from gamma_d_deg, the ground-path angle the controllers fly (they differ in wind)
    VariableSpec(
        "theta",
        "theta_deg",
        "deg",
        "gamma_air_d_deg+alpha_trim_deg",
        False,
        "gamma_air_d_deg+alpha_d_deg",
    ),  # fmt: skip
    VariableSpec("gamma", "gamma_deg", "deg", "gamma_d_deg", False),
    VariableSpec("nz", "nz_g", "g", "const:1.0", False),
    VariableSpec("q", "q_dps", "dps", "const:0.0", False),
    VariableSpec("hdot", "hdot_fps", "fps", "hdot_cmd_fps", False),
    VariableSpec("h", "h_agl_ft", "ft", "h_d_ft", True),
    VariableSpec("alpha", "alpha_deg", "deg", "alpha_d_deg", False),
)


@dataclass(frozen=True)
class VariableMetrics:
    """Deviation and step response of one Table 2 variable, in the log's unit."""

    name: str
    unit: str
    reference: str
    step_form: str  # "value" (x toward its final reference) or "error" (x - x_ref toward 0)
    deviation: float  # max |x - x_ref| in the steady-descent window
    band: float  # Table 2 half-width X_i in the same unit
    step: StepMetrics

    @property
    def step_vacuous(self) -> bool:
        """True when the variable's total change is inside its Table 2 band (no step)."""
        return math.isfinite(self.step.step) and abs(self.step.step) <= self.band


@dataclass(frozen=True)
class VehicleMetrics:
    """Every per-vehicle metric of one run (docs/metrics.md)."""

    vehicle: str
    end_reason: str | None  # text after "end:" of the vehicle's end event
    touchdown: TouchdownMetrics
    window: DescentWindow
    nz_peak_airborne_g: float
    nz_dev_peak_airborne_g: float  # max |nz - 1| before touchdown
    nz_peak_run_g: float
    nz_dev_peak_run_g: float
    j1_elevator_deg2s: float  # Eq. 20, airborne part
    j2_tvc_deg2s: float
    elevator_max_abs_deg: float  # airborne part
    tvc_max_abs_deg: float
    chatter_elevator_dps: float  # total variation per second in the window
    chatter_tvc_dps: float
    chatter_q_dps2: float  # total variation of the pitch rate per second, same window
    variables: tuple[VariableMetrics, ...]
    #: peak load factor in the TOUCHDOWN_NZ_WINDOW_S after the first gear contact (the main
    #: gear's impact, not the roll-out's derotation or braking); NaN without a touchdown
    nz_peak_touchdown_g: float = NAN

    @property
    def landed(self) -> bool:
        """Touched down inside every TouchdownCriteria limit."""
        return self.touchdown.landed

    def variable(self, name: str) -> VariableMetrics:
        """The Table 2 variable called ``name`` (theta, gamma, nz, q, hdot, h, alpha)."""
        for var in self.variables:
            if var.name == name:
                return var
        valid = ", ".join(v.name for v in self.variables)
        raise InputError(f"variable {name!r}: unknown, valid: {valid}")

    def to_dict(self) -> dict[str, ScalarValue]:
        """Flat dict of scalars (column names of ``RunMetrics.to_frame``)."""
        td, win = self.touchdown, self.window
        out: dict[str, ScalarValue] = {
            "vehicle": self.vehicle,
            "end_status": end_status(self.end_reason),
            "end_reason": self.end_reason,
            "touched_down": td.touched_down,
            "touchdown_source": td.source,
            "touchdown_t_s": td.t_s,
            "sink_rate_fps": td.sink_rate_fps,
            "touchdown_x_m": td.x_m,
            "touchdown_y_m": td.y_m,
            "landed": td.landed,
            "hard_landing": td.hard_landing,
            "capture_t_s": win.capture_s,
            "flare_t_s": win.flare_s,
            "window_start_s": win.start_s,
            "window_end_s": win.end_s,
            "nz_peak_airborne_g": self.nz_peak_airborne_g,
            "nz_dev_peak_airborne_g": self.nz_dev_peak_airborne_g,
            "nz_peak_run_g": self.nz_peak_run_g,
            "nz_dev_peak_run_g": self.nz_dev_peak_run_g,
            "nz_peak_touchdown_g": self.nz_peak_touchdown_g,
            "j1_elevator_deg2s": self.j1_elevator_deg2s,
            "j2_tvc_deg2s": self.j2_tvc_deg2s,
            "elevator_max_abs_deg": self.elevator_max_abs_deg,
            "tvc_max_abs_deg": self.tvc_max_abs_deg,
            "chatter_elevator_dps": self.chatter_elevator_dps,
            "chatter_tvc_dps": self.chatter_tvc_dps,
            "chatter_q_dps2": self.chatter_q_dps2,
        }
        for var in self.variables:
            out[f"{var.name}_dev_{var.unit}"] = var.deviation
            out[f"{var.name}_overshoot_pct"] = var.step.overshoot_pct
            out[f"{var.name}_rise_time_s"] = var.step.rise_time_s
            out[f"{var.name}_sse"] = var.step.sse
            out[f"{var.name}_step_{var.unit}"] = var.step.step
        return out


def _col(frame: pd.DataFrame, name: str) -> FloatArray:
    return frame[name].to_numpy(dtype=float)


def _flag(frame: pd.DataFrame, name: str) -> np.ndarray:
    """A bool column; missing values (None/NaN) read as False."""
    return frame[name].fillna(False).to_numpy(dtype=bool)


def touchdown_metrics(
    frame: pd.DataFrame,
    record: Mapping[str, float] | None,
    criteria: TouchdownCriteria,
    where: str,
) -> TouchdownMetrics:
    """First contact from the touchdown record, else from the state table (see class doc)."""
    if record is not None:
        missing = [k for k in ("t_s", "sink_rate_fps", "x_m", "y_m") if k not in record]
        if missing:
            raise InputError(f"{where}: touchdown record lacks {', '.join(missing)}")
        source = "fdm"
        t_s, sink, x_m, y_m = (
            float(record["t_s"]),
            float(record["sink_rate_fps"]),
            float(record["x_m"]),
            float(record["y_m"]),
        )
    else:
        on_ground = np.flatnonzero(_flag(frame, "wow"))
        if on_ground.size == 0:
            return TouchdownMetrics(False, "none", NAN, NAN, NAN, NAN, False, False)
        source = "state"
        g = int(on_ground[0])
        idx = [g] if g == 0 else [g - 1, g]  # contact midway between the two samples
        t_s = float(np.mean(_col(frame, "t_s")[idx]))
        sink = -float(np.mean(_col(frame, "hdot_fps")[idx]))
        x_m = float(np.mean(_col(frame, "x_m")[idx]))
        y_m = float(np.mean(_col(frame, "y_m")[idx]))
    landed = bool(
        sink <= criteria.sink_max_fps
        and criteria.x_min_m <= x_m <= criteria.x_max_m
        and abs(y_m) <= criteria.y_max_abs_m
    )
    hard = bool(sink > criteria.sink_structural_fps)
    return TouchdownMetrics(True, source, t_s, sink, x_m, y_m, landed, hard)


def _capture_time_s(t_s: FloatArray, ok: np.ndarray, hold_s: float) -> float:
    """Start of the first run of consecutive ``ok`` samples lasting at least ``hold_s``."""
    start: int | None = None
    for i, good in enumerate(ok):
        if not good:
            start = None
            continue
        if start is None:
            start = i
        if t_s[i] - t_s[start] >= hold_s:
            return float(t_s[start])
    return NAN


def descent_window(
    frame: pd.DataFrame, touchdown_s: float, cfg: SteadyDescentWindow
) -> DescentWindow:
    """The steady-descent window of one vehicle (SteadyDescentWindow's definition)."""
    t_s = _col(frame, "t_s")
    if t_s.size == 0:
        return DescentWindow(NAN, NAN, NAN, NAN, True)
    flare_idx = np.flatnonzero(_flag(frame, "flare"))
    flare_s = float(t_s[flare_idx[0]]) if flare_idx.size else NAN
    ends = [(s, False) for s in (flare_s, touchdown_s) if math.isfinite(s)]
    end_s, inclusive = min(ends) if ends else (float(t_s[-1]), True)
    before_end = t_s <= end_s if inclusive else t_s < end_s
    err_ft = np.abs(_col(frame, "h_agl_ft") - _col(frame, "h_ref_ft"))
    ok = before_end & (np.nan_to_num(err_ft, nan=np.inf) <= cfg.capture_h_tol_ft)
    if np.any(before_end):
        last = int(np.flatnonzero(before_end)[-1])
        for column, tol in (
            ("gamma_d_deg", cfg.capture_gamma_tol_deg),
            ("hdot_cmd_fps", cfg.capture_hdot_tol_fps),
        ):
            command = _col(frame, column)
            if math.isfinite(command[last]):
                off = np.abs(command - command[last])
                ok &= np.nan_to_num(off, nan=np.inf) <= tol
    capture_s = _capture_time_s(t_s, ok, cfg.capture_hold_s)
    start_s = capture_s if math.isfinite(capture_s) else float(t_s[0]) + cfg.fallback_start_s
    if not cfg.from_capture:  # Eq. 22 over the whole airborne mission up to the flare
        start_s = float(t_s[0])
    return DescentWindow(capture_s, flare_s, start_s, end_s, inclusive)


def alpha_trim_deg(frame: pd.DataFrame, span_s: float, before_end: np.ndarray) -> FloatArray:
    """The trim angle of attack of the current flight phase, estimated from the log: the
    centred moving mean of ``alpha_deg`` over ``span_s`` (fewer samples at the ends), over the
    samples before the window end only (the flare's α is not the approach's trim); NaN after."""
    t_s = _col(frame, "t_s")
    out = np.full(t_s.shape, NAN)
    idx = np.flatnonzero(before_end)
    if idx.size == 0:
        return out
    alpha = pd.Series(_col(frame, "alpha_deg")[idx])
    dt = float(np.median(np.diff(t_s[idx]))) if idx.size > 1 else 1.0
    n = max(1, int(round(span_s / dt))) if dt > 0 else 1
    out[idx] = alpha.rolling(n, center=True, min_periods=1).mean().to_numpy(dtype=float)
    return out


def air_path_angle_deg(frame: pd.DataFrame) -> FloatArray:
    """The air-path angle of the commanded climb rate, asin(ḣ_cmd / V_true) (deg): with the
    angle of attack it makes the pitch attitude, θ = γ_air + α, wings level and without
    sideslip. The logged γ_d is the ground-path angle atan(ḣ_d / V_g), as JSBSim's γ; in calm
    air the two agree where ḣ = ḣ_d."""
    ratio = _col(frame, "hdot_cmd_fps") / np.maximum(_col(frame, "vt_fps"), 1.0)
    return np.degrees(np.arcsin(np.clip(ratio, -1.0, 1.0)))


def commanded_altitude_ft(frame: pd.DataFrame) -> FloatArray:
    """h_d: the altitude the guidance and coordination rate commands define,
    ``h - ∫(ḣ - ḣ_cmd) dt`` (trapezoidal from the first sample), i.e. ``h(t0) + ∫ḣ_cmd dt`` for
    a log whose ḣ is the rate of its h; ``h - h_d`` is the altitude the rate-tracking errors
    add up to. NaN from the first non-finite sample on. See docs/metrics.md for why not the
    coordination layer's altitude target ``h_ref_ft``."""
    t_s = _col(frame, "t_s")
    if t_s.size == 0:
        return np.zeros(0)
    err = _col(frame, "hdot_fps") - _col(frame, "hdot_cmd_fps")
    steps = np.concatenate(([0.0], 0.5 * (err[1:] + err[:-1]) * np.diff(t_s)))
    return _col(frame, "h_agl_ft") - np.cumsum(steps)


def _reference(frame: pd.DataFrame, spec: VariableSpec, win_mask: np.ndarray) -> FloatArray:
    """The reference of ``spec`` at every sample (constant for const: and window_mean)."""
    n = len(frame)
    if spec.reference.startswith("const:"):
        return np.full(n, float(spec.reference.split(":", 1)[1]))
    if spec.reference == "window_mean":
        x_win = _col(frame, spec.column)[win_mask]
        ok = x_win.size > 0 and bool(np.all(np.isfinite(x_win)))
        return np.full(n, float(np.mean(x_win)) if ok else NAN)
    if "+" in spec.reference:
        parts = [_col(frame, c.strip()) for c in spec.reference.split("+")]
        return np.sum(parts, axis=0)
    return _col(frame, spec.reference)


def variable_metrics(
    frame: pd.DataFrame,
    spec: VariableSpec,
    window: DescentWindow,
    band: float,
    final_span_s: float,
    tracking: bool = False,
    manoeuvre: bool = False,
) -> VariableMetrics:
    """Deviation in the window and step response over [run start, window end] of one variable.

    Deviation: max |x - x_ref| over the window samples where the reference is finite (NaN if
    none, or if x is non-finite there). Step response, value form: x from x(t0) toward the
    final reference (median of x_ref over the window). Error form (``spec.error_form``, or
    ``tracking`` and a logged reference): the tracking error x - x_ref from its initial value
    toward 0.
    """
    error_form = spec.error_form or (
        tracking and (spec.logged_reference or bool(spec.tracking_reference))
    )
    if manoeuvre:
        tracking = False
    t_s = _col(frame, "t_s")
    x = _col(frame, spec.column)
    win = window.mask(t_s)
    ref = _reference(frame, spec, win)
    step_ref = ref
    if tracking and spec.tracking_reference:  # deviation stays against ``reference``
        step_ref = _reference(frame, replace(spec, reference=spec.tracking_reference), win)
    deviation = NAN
    usable = win & np.isfinite(ref)
    if np.any(usable):
        deviation = max_abs(x[usable] - ref[usable])
    span = window.span_mask(t_s)
    ref_win = ref[win]
    ref_win = ref_win[np.isfinite(ref_win)]
    if not np.any(span) or ref_win.size == 0:
        step = StepMetrics(NAN, NAN, NAN, NAN)
    elif manoeuvre:
        error_form = False
        step = manoeuvre_metrics(
            t_s[span], x[span], ref[span], final_span_s=final_span_s, min_step=band
        )
    elif error_form:
        err = x[span] - step_ref[span]
        step = step_metrics(
            t_s[span], err, 0.0, float(err[0]), final_span_s=final_span_s, min_step=band
        )
    else:
        step = step_metrics(
            t_s[span],
            x[span],
            float(np.median(ref_win)),
            float(x[span][0]),
            final_span_s=final_span_s,
            min_step=band,
        )
    form = "error" if error_form else "value"
    return VariableMetrics(spec.name, spec.unit, spec.reference, form, deviation, band, step)


RUN_EVENT_OWNERS: tuple[str, ...] = ("", "runner", "*", "all", "run")
"""Event ``vehicle`` values that mean the whole run (the writer names run events "runner")."""


def end_reason(events: pd.DataFrame, vehicle: str) -> str | None:
    """Text after "end:" of the vehicle's last end event (else the run's last end event), or
    None. The runner writes e.g. "end: time limit: not landed after 300 s"."""
    text = events["text"].astype(str)
    is_end = text.str.strip().str.lower().str.startswith("end:")
    owner = events["vehicle"].fillna("").astype(str)
    for rows in (is_end & (owner == vehicle), is_end & owner.isin(RUN_EVENT_OWNERS)):
        if rows.any():
            last = text[rows].iloc[-1].strip()
            return last.split(":", 1)[1].strip()
    return None


def end_status(reason: str | None) -> str | None:
    """The part of an end reason before its first ":" ("time limit: ..." -> "time limit")."""
    return None if reason is None else reason.split(":", 1)[0].strip()


def _band(cfg: MetricsConfig, name: str) -> float:
    lim = cfg.limits
    bands = {
        "theta": lim.theta_dev_deg,
        "gamma": lim.gamma_dev_deg,
        "nz": lim.nz_dev_g,
        "q": lim.q_dev_dps,
        "hdot": lim.hdot_dev_fps,
        "h": lim.h_dev_ft,
        "alpha": lim.alpha_dev_deg,
    }
    return bands[name]


def vehicle_metrics(
    vehicle: str,
    frame: pd.DataFrame,
    record: Mapping[str, float] | None,
    events: pd.DataFrame,
    cfg: MetricsConfig,
    where: str,
) -> VehicleMetrics:
    """All metrics of one vehicle (the frame has been checked by ``check_run``)."""
    td = touchdown_metrics(frame, record, cfg.criteria, where)
    window = descent_window(frame, td.t_s, cfg.window)
    t_s = _col(frame, "t_s")
    frame = frame.assign(
        alpha_trim_deg=alpha_trim_deg(frame, cfg.window.alpha_trim_span_s, window.span_mask(t_s)),
        h_d_ft=commanded_altitude_ft(frame),
        gamma_air_d_deg=air_path_angle_deg(frame),
    )
    airborne = t_s < td.t_s if td.touched_down else np.ones(t_s.shape, dtype=bool)
    t_end_s = td.t_s if td.touched_down else (float(t_s[-1]) if t_s.size else NAN)
    nz = _col(frame, "nz_g")
    de = _col(frame, "elevator_deg")
    dt = _col(frame, "tvc_deg")
    win = window.mask(t_s)
    return VehicleMetrics(
        vehicle=vehicle,
        end_reason=end_reason(events, vehicle),
        touchdown=td,
        window=window,
        nz_peak_airborne_g=max_value(nz[airborne]),
        nz_dev_peak_airborne_g=max_abs(nz[airborne] - 1.0),
        nz_peak_run_g=max_value(nz),
        nz_dev_peak_run_g=max_abs(nz - 1.0),
        nz_peak_touchdown_g=(
            max_value(nz[(t_s >= td.t_s) & (t_s <= td.t_s + TOUCHDOWN_NZ_WINDOW_S)])
            if td.touched_down
            else NAN
        ),
        j1_elevator_deg2s=integrate_until(t_s, de**2, t_end_s),
        j2_tvc_deg2s=integrate_until(t_s, dt**2, t_end_s),
        elevator_max_abs_deg=max_abs(de[airborne]),
        tvc_max_abs_deg=max_abs(dt[airborne]),
        chatter_elevator_dps=total_variation_rate(t_s[win], de[win]),
        chatter_tvc_dps=total_variation_rate(t_s[win], dt[win]),
        chatter_q_dps2=total_variation_rate(t_s[win], _col(frame, "q_dps")[win]),
        variables=tuple(
            variable_metrics(
                frame,
                spec,
                window,
                _band(cfg, spec.name),
                cfg.window.final_span_s,
                tracking=cfg.step_reference == "tracking",
                manoeuvre=cfg.step_reference == "manoeuvre",
            )
            for spec in TABLE2_VARIABLES
        ),
    )
