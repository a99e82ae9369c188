"""Configuration of the landing metrics: touchdown criteria, the paper's Table 2 limits, the
steady-descent window and the team consensus tolerances. Every number carries its source.

Paper: "Coordinated landing ... rough mimetic neural controller and sliding mode controller"
(/work/shared/paper/coordinated-landing-rmnc-smc.md), Eq. (20)-(22) and Table 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from coordland.errors import InputError

M_PER_FT = 0.3048  # international foot, exact (NIST SP 811)
FT_PER_M = 1.0 / M_PER_FT


def _require_positive(obj: object, names: tuple[str, ...]) -> None:
    """Raise InputError unless each named attribute of ``obj`` is finite and > 0."""
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise InputError(
                f"{type(obj).__name__}.{name}: must be a finite number > 0, got {value!r}"
            )


@dataclass(frozen=True)
class TouchdownCriteria:
    """When a touchdown counts as a landing.

    Attributes
    ----------
    sink_max_fps
        Largest touchdown sink rate that counts as landed: 6 ft/s, the average touchdown sink
        rate allowed by the FAA landing-distance test conditions (the AC 25-7 flight test
        guide's measured-air-distance method), as recorded in the project notes
        (/work/shared/notes/aircraft-and-controllers.md); not re-checked against the AC text.
    sink_structural_fps
        Limit descent velocity of 14 CFR 25.473(a)(1), 10 ft/s: above it the landing is
        flagged ``hard_landing`` (structural design limit exceeded).
    x_min_m, x_max_m
        Touchdown box along the lane, past the threshold: AC 120-28D (autoland certification)
        200 ft to 2700 ft, i.e. 60.96 m to 822.96 m (about 60-820 m).
    y_max_abs_m
        Largest cross-track distance of the centre of gravity: 10 m, a project choice, stricter
        than AC 120-28D's 70 ft (21.3 m) for the outboard main gear.
    """

    sink_max_fps: float = 6.0
    sink_structural_fps: float = 10.0
    x_min_m: float = 200.0 * M_PER_FT
    x_max_m: float = 2700.0 * M_PER_FT
    y_max_abs_m: float = 10.0

    def __post_init__(self) -> None:
        _require_positive(self, ("sink_max_fps", "sink_structural_fps", "x_max_m", "y_max_abs_m"))
        if not (math.isfinite(self.x_min_m) and self.x_min_m < self.x_max_m):
            raise InputError(
                f"TouchdownCriteria.x_min_m: must be finite and below x_max_m={self.x_max_m}, "
                f"got {self.x_min_m!r}"
            )


@dataclass(frozen=True)
class Table2Limits:
    """The constraint limits of the paper's Table 2 (Eq. 22), half-widths of symmetric bands.

    All values: paper, Table 2 "Optimization problem constraints". The paper gives X_hdot as
    "[-0.5, 0.5] m"; read here as 0.5 m/s (a rate). The paper gives SSE <= 0.02 without a
    unit; read here as relative to the size of the step (normalised step response), the same
    normalisation as the overshoot percentage. PO is read as PO <= 10 %.
    """

    theta_dev_deg: float = 0.5  # X_theta
    gamma_dev_deg: float = 0.5  # X_gamma
    nz_dev_g: float = 1.0  # X_nz (paper: [-1, 1], no unit; load factor in g)
    q_dev_dps: float = 0.5  # X_q, deg/s
    hdot_dev_mps: float = 0.5  # X_hdot (paper writes m; read as m/s)
    h_dev_m: float = 0.5  # X_h, m
    alpha_dev_deg: float = 5.0  # X_alpha
    elevator_max_abs_deg: float = 20.0  # delta_E in [-20, 20] deg
    tvc_max_abs_deg: float = 20.0  # delta_T in [-20, 20] deg
    overshoot_max_pct: float = 10.0  # PO
    sse_max: float = 0.02  # SSE, relative to the step size
    rise_time_max_s: float = 30.0  # TR

    def __post_init__(self) -> None:
        _require_positive(self, tuple(f.name for f in fields(self)))

    @property
    def hdot_dev_fps(self) -> float:
        """X_hdot in the log's unit (ft/s)."""
        return self.hdot_dev_mps * FT_PER_M

    @property
    def h_dev_ft(self) -> float:
        """X_h in the log's unit (ft)."""
        return self.h_dev_m * FT_PER_M


@dataclass(frozen=True)
class SteadyDescentWindow:
    """The window over which deviations and chattering are measured.

    It ends at the flare start (first state sample with ``flare`` true), else at touchdown,
    else at the last sample. It starts at glide-path capture: the first time after which, for
    at least ``capture_hold_s`` without a break and before the window end,

    - the altitude error ``|h_agl_ft - h_ref_ft| <= capture_h_tol_ft`` (on the reference), and
    - ``gamma_d_deg`` and ``hdot_cmd_fps`` are within ``capture_gamma_tol_deg`` and
      ``capture_hdot_tol_fps`` of their values at the window end (the commanded path has
      become the final glide; a command that is not logged, NaN there, is not checked).

    Without a capture it starts ``fallback_start_s`` after the first sample. A late capture
    shortens the window; its slowness is judged by the rise-time constraints, not by the
    deviations.

    Attributes
    ----------
    capture_h_tol_ft, capture_gamma_tol_deg, capture_hdot_tol_fps
        Table 2's X_h = 0.5 m (1.64 ft), X_gamma = 0.5 deg and X_hdot = 0.5 m/s (1.64 ft/s):
        captured means inside the bands the constraints allow, so a run that meets them in
        steady descent is captured and its window holds no capture transient. Why the
        commands too: with the coordination layer a vehicle can sit on its altitude reference
        while that reference still levels off and pushes over (measured: the SMC run of the
        default scenario, a2 "captured" at t = 0 in level flight by the altitude test alone).
        Why not wider: with 5 ft the baseline's steady ~5.4 ft offset made capture chance.
    capture_hold_s
        5 s: project choice, a few seconds of steady flight at the controller rate.
    fallback_start_s
        30 s after the first sample when there is no capture: Table 2's TR.
    from_capture
        False (default, the binding reading of Eq. 22, docs/metrics.md): the window starts at
        the first sample, i.e. it is the whole airborne mission up to the flare and every
        manoeuvre the coordination layer asks for is in it; the capture time above is still
        computed and reported. True: the earlier reading, from the capture (or the fallback).
    alpha_trim_span_s
        Width of the centred moving mean of α that estimates the trim angle of attack of the
        current flight phase, for θ's equilibrium γ_air,d + α_trim (γ_air,d = asin(ḣ_d /
        V_true)): 20 s, project choice (longer than the short period and the coordination
        manoeuvres' transients, shorter than a phase). The logged α_d is the level-flight trim of the start, not the descent's.
    final_span_s
        The last 5 s of the step-response span (start to window end) give the final value
        used for the steady-state error (averaging out chattering). Project choice.
    """

    capture_h_tol_ft: float = 0.5 * FT_PER_M
    capture_gamma_tol_deg: float = 0.5
    capture_hdot_tol_fps: float = 0.5 * FT_PER_M
    capture_hold_s: float = 5.0
    fallback_start_s: float = 30.0
    final_span_s: float = 5.0
    from_capture: bool = False
    alpha_trim_span_s: float = 20.0

    def __post_init__(self) -> None:
        _require_positive(
            self,
            (
                "capture_h_tol_ft",
                "capture_gamma_tol_deg",
                "capture_hdot_tol_fps",
                "fallback_start_s",
                "final_span_s",
                "alpha_trim_span_s",
            ),
        )
        if not (math.isfinite(self.capture_hold_s) and self.capture_hold_s >= 0):
            raise InputError(
                f"SteadyDescentWindow.capture_hold_s: must be finite and >= 0, "
                f"got {self.capture_hold_s!r}"
            )


@dataclass(frozen=True)
class ConsensusTolerances:
    """Team consensus: the altitude and speed spreads (max - min across vehicles) that count
    as agreement. 50 ft and 5 kt: project choices (about one wingspan of height, and the
    usual +/-5 kt approach-speed tolerance of stabilised-approach criteria)."""

    h_spread_ft: float = 50.0
    vc_spread_kts: float = 5.0

    def __post_init__(self) -> None:
        _require_positive(self, ("h_spread_ft", "vc_spread_kts"))


@dataclass(frozen=True)
class MetricsConfig:
    """Everything ``compute_metrics`` can be told; the defaults are the documented ones."""

    criteria: TouchdownCriteria = field(default_factory=TouchdownCriteria)
    limits: Table2Limits = field(default_factory=Table2Limits)
    window: SteadyDescentWindow = field(default_factory=SteadyDescentWindow)
    consensus: ConsensusTolerances = field(default_factory=ConsensusTolerances)
    undefined_g: float = 1.0e6
    """Constraint value reported where a metric is undefined (no window, no samples): a
    violation, finite so that pymoo's constraint-violation sums stay finite."""
    step_reference: str = "manoeuvre"
    """What the step-response metrics measure (docs/metrics.md): "manoeuvre" (default: each
    variable's response to the coordination manoeuvre its reference makes, from the first
    sample to the window end: overshoot beyond the reference's own peak, rise-time lag behind
    the reference, final error, all relative to the manoeuvre's size), "tracking" (the
    tracking error x - x_ref of every variable with a logged reference, gamma, hdot, h, alpha,
    and of theta against theta_d = gamma_air_d + alpha_d; the coordination layer shapes the
    references, and "final" would measure the reference's own manoeuvre, not the controller)
    or "final" (each variable from its start value toward its final reference; h as its
    tracking error)."""

    def __post_init__(self) -> None:
        _require_positive(self, ("undefined_g",))
        if self.step_reference not in STEP_REFERENCES:
            raise InputError(
                f"MetricsConfig.step_reference: {self.step_reference!r} is not one of "
                f"{', '.join(STEP_REFERENCES)}"
            )


STEP_REFERENCES: tuple[str, ...] = ("final", "tracking", "manoeuvre")
