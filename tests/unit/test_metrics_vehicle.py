"""Per-vehicle metrics on synthetic logs with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_metrics_synth import events_frame, make_run, state_frame, times, touchdown_record

from coordland.errors import InputError
from coordland.metrics import MetricsConfig, TouchdownCriteria, compute_metrics
from coordland.metrics.config import SteadyDescentWindow

#: The earlier reading of Eq. 22 (window from glide capture, tracking-error step metrics), kept
#: as options; the tests of the capture logic and of the tracking form use it.
FROM_CAPTURE = MetricsConfig(
    window=SteadyDescentWindow(from_capture=True), step_reference="tracking"
)


@pytest.mark.unit
def test_touchdown_from_the_fdm_record() -> None:
    t = times(100.0)
    frame = state_frame(t, wow=t >= 95.0)
    rec = touchdown_record(t_s=94.99, sink_rate_fps=3.2, x_m=300.0, y_m=1.5)
    vm = compute_metrics(make_run({"A": frame}, {"A": rec})).vehicles["A"]
    td = vm.touchdown
    assert (td.source, td.t_s, td.sink_rate_fps, td.x_m, td.y_m) == ("fdm", 94.99, 3.2, 300.0, 1.5)
    assert td.landed and vm.landed and not td.hard_landing


@pytest.mark.unit
def test_touchdown_estimated_from_state_midway() -> None:
    """No record: contact midway between the last airborne sample (t=50, hdot=-4, x=200) and
    the first on-ground one (t=50.025, hdot=-2, x=201.5): t=50.0125, sink 3 ft/s, x=200.75."""
    t = times(60.0)
    wow = t >= 50.02
    hdot = np.where(t < 50.0, -5.0, np.where(wow, -2.0, -4.0))
    x = 200.0 + 60.0 * (t - 50.0)
    frame = state_frame(t, wow=wow, hdot_fps=hdot, x_m=x, y_m=-2.0)
    td = compute_metrics(make_run({"A": frame})).vehicles["A"].touchdown
    assert td.source == "state"
    assert td.t_s == pytest.approx(50.0125)
    assert td.sink_rate_fps == pytest.approx(3.0)
    assert td.x_m == pytest.approx(200.75)
    assert td.y_m == pytest.approx(-2.0)
    assert td.landed


@pytest.mark.unit
@pytest.mark.parametrize(
    ("sink_fps", "x_m", "y_m", "landed", "hard"),
    [
        (5.9, 300.0, 0.0, True, False),
        (6.1, 300.0, 0.0, False, False),  # above the 6 ft/s test average
        (10.5, 300.0, 0.0, False, True),  # above the 14 CFR 25.473 limit
        (2.0, 50.0, 0.0, False, False),  # short of the AC 120-28D box (60.96 m)
        (2.0, 830.0, 0.0, False, False),  # long (822.96 m)
        (2.0, 300.0, -10.5, False, False),  # off the centreline
        (2.0, 61.0, 9.9, True, False),
    ],
)
def test_touchdown_criteria(
    sink_fps: float, x_m: float, y_m: float, landed: bool, hard: bool
) -> None:
    frame = state_frame(times(10.0))
    rec = touchdown_record(t_s=9.0, sink_rate_fps=sink_fps, x_m=x_m, y_m=y_m)
    td = compute_metrics(make_run({"A": frame}, {"A": rec})).vehicles["A"].touchdown
    assert (td.landed, td.hard_landing) == (landed, hard)


@pytest.mark.unit
def test_custom_criteria_and_their_validation() -> None:
    frame = state_frame(times(10.0))
    rec = touchdown_record(t_s=9.0, sink_rate_fps=7.0)
    cfg = MetricsConfig(criteria=TouchdownCriteria(sink_max_fps=8.0))
    assert compute_metrics(make_run({"A": frame}, {"A": rec}), cfg).vehicles["A"].landed
    with pytest.raises(InputError, match="sink_max_fps"):
        TouchdownCriteria(sink_max_fps=-1.0)
    with pytest.raises(InputError, match="x_min_m"):
        TouchdownCriteria(x_min_m=900.0)


@pytest.mark.unit
def test_vehicle_that_never_lands() -> None:
    t = times(80.0)
    frame = state_frame(t, elevator_deg=1.0)
    run = make_run({"A": frame}, events=events_frame([(80.0, "A", "end: timeout")]))
    vm = compute_metrics(run).vehicles["A"]
    td = vm.touchdown
    assert not td.touched_down and not vm.landed and td.source == "none"
    assert all(math.isnan(v) for v in (td.t_s, td.sink_rate_fps, td.x_m, td.y_m))
    assert vm.end_reason == "timeout"
    assert vm.j1_elevator_deg2s == pytest.approx(80.0)  # whole run: 1 deg^2 over 80 s
    assert vm.window.end_s == pytest.approx(80.0)


@pytest.mark.unit
def test_effort_and_peaks_stop_at_touchdown() -> None:
    """delta_e = 2 deg for the first 10 s (J1 = 40), then 5 deg on the ground (not counted);
    delta_T = 3 sin(2 pi t / 2.5) (J2 = 9 * 10 / 2); n_z peaks at 1.4 in the air, 2.5 at
    ground contact."""
    t = times(20.0)
    on_ground = t > 10.0
    elevator = np.where(on_ground, 5.0, 2.0)
    tvc = np.where(on_ground, -7.0, 3.0 * np.sin(2 * np.pi * t / 2.5))
    nz = np.where(np.isclose(t, 5.0), 1.4, 1.0)
    nz = np.where(np.isclose(t, 10.5), 2.5, nz)
    nz = np.where(np.isclose(t, 4.0), 0.3, nz)
    frame = state_frame(t, elevator_deg=elevator, tvc_deg=tvc, nz_g=nz, wow=on_ground)
    rec = touchdown_record(t_s=10.0)
    vm = compute_metrics(make_run({"A": frame}, {"A": rec})).vehicles["A"]
    assert vm.j1_elevator_deg2s == pytest.approx(40.0)
    assert vm.j2_tvc_deg2s == pytest.approx(45.0, rel=1e-9)
    assert vm.elevator_max_abs_deg == 2.0
    assert vm.tvc_max_abs_deg == pytest.approx(3.0, abs=1e-9)
    assert vm.nz_peak_airborne_g == 1.4 and vm.nz_dev_peak_airborne_g == pytest.approx(0.7)
    assert vm.nz_peak_run_g == 2.5 and vm.nz_dev_peak_run_g == pytest.approx(1.5)
    assert vm.nz_peak_touchdown_g == 2.5  # in the second after first contact: the gear loads


@pytest.mark.unit
def test_the_touchdown_load_is_the_impact_not_the_roll_out() -> None:
    """The story: ``coordland metrics`` took the touchdown load factor over the whole ground
    roll and the Monte Carlo table over the first second after contact, under one name; in a
    campaign (seed 42, smc) they differed by up to 0.74 g (2.33 against 1.59: a peak during
    the roll-out). Now one definition: the TOUCHDOWN_NZ_WINDOW_S after first contact."""
    from coordland.metrics.vehicle import TOUCHDOWN_NZ_WINDOW_S

    t = times(20.0)
    on_ground = t > 10.0
    nz = np.where(np.isclose(t, 10.5), 1.8, 1.0)  # the main gear's impact
    nz = np.where(np.isclose(t, 14.0), 2.6, nz)  # later on the runway (derotation, braking)
    frame = state_frame(t, nz_g=nz, wow=on_ground)
    vm = compute_metrics(make_run({"A": frame}, {"A": touchdown_record(t_s=10.0)})).vehicles["A"]
    assert TOUCHDOWN_NZ_WINDOW_S == 1.0
    assert vm.nz_peak_touchdown_g == 1.8
    assert vm.nz_peak_run_g == 2.6


@pytest.mark.unit
def test_window_from_capture_to_flare() -> None:
    """100 ft off the glide path until 12 s, on it after; flare from 70 s."""
    t = times(90.0)
    h_ref = 1500.0 - 15.0 * t
    h = h_ref + np.where(t < 12.0, 100.0, 0.0)
    frame = state_frame(t, h_agl_ft=h, h_ref_ft=h_ref, flare=t >= 70.0)
    win = compute_metrics(make_run({"A": frame}), FROM_CAPTURE).vehicles["A"].window
    assert win.capture_s == pytest.approx(12.0)
    assert (win.start_s, win.flare_s, win.end_s) == (pytest.approx(12.0), 70.0, 70.0)


@pytest.mark.unit
def test_window_starts_at_a_late_capture() -> None:
    """Captured at 50 s (after the 30 s fallback): the window starts at the capture."""
    t = times(90.0)
    frame = state_frame(t, h_agl_ft=np.where(t < 50.0, 1100.0, 1000.0), h_ref_ft=1000.0)
    vm = compute_metrics(make_run({"A": frame}), FROM_CAPTURE).vehicles["A"]
    assert vm.window.capture_s == vm.window.start_s == pytest.approx(50.0)
    assert vm.variable("h").deviation == 0.0  # the 100 ft before capture is outside


@pytest.mark.unit
def test_window_starts_30_s_in_without_capture() -> None:
    t = times(90.0)
    frame = state_frame(t, h_agl_ft=900.0, h_ref_ft=1000.0)
    win = compute_metrics(make_run({"A": frame}), FROM_CAPTURE).vehicles["A"].window
    assert math.isnan(win.capture_s) and win.start_s == 30.0
    # a capture that does not hold for 5 s is not a capture
    h = np.where((t > 40.0) & (t < 43.0), 1000.0, 900.0)
    frame = state_frame(t, h_agl_ft=h, h_ref_ft=1000.0)
    win = compute_metrics(make_run({"A": frame}), FROM_CAPTURE).vehicles["A"].window
    assert math.isnan(win.capture_s)


@pytest.mark.unit
def test_deviations_use_the_logged_references() -> None:
    """Window [30 s, 60 s) (no capture, flare at 60 s). In it: gamma 0.3 deg above gamma_d,
    hdot 2 fps off hdot_cmd, alpha 1 deg off alpha_d, q peaks at -0.4 deg/s, n_z at 1.2,
    theta alternates 2 +/- 0.25 deg around gamma_d + alpha (its trim); outside the window large errors that
    must not count."""
    t = times(80.0)
    inside = (t >= 30.0) & (t < 60.0)
    big = np.where(inside, 0.0, 50.0)
    frame = state_frame(
        t,
        h_agl_ft=900.0,
        h_ref_ft=1000.0,
        gamma_deg=-2.7 + big,
        gamma_d_deg=-3.0,
        hdot_fps=-12.0 + big,
        hdot_cmd_fps=-10.0,
        alpha_deg=5.0,  # (not "+ big": its 20 s mean is theta's trim; see the theta test below)
        alpha_d_deg=4.0,
        q_dps=np.where(np.isclose(t, 45.0), -0.4, 0.1) + big,
        nz_g=np.where(np.isclose(t, 50.0), 1.2, 1.0) + big,
        theta_deg=2.0 + 0.25 * np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0) + big,
        flare=t >= 60.0,
    )
    vm = compute_metrics(make_run({"A": frame}), FROM_CAPTURE).vehicles["A"]
    got = {v.name: v.deviation for v in vm.variables}
    assert got["gamma"] == pytest.approx(0.3)
    assert got["hdot"] == pytest.approx(2.0)
    assert got["alpha"] == pytest.approx(1.0)
    assert got["q"] == pytest.approx(0.4)
    assert got["nz"] == pytest.approx(0.2)
    assert got["theta"] == pytest.approx(0.25)
    # h: the accumulated hdot error, not h - h_ref_ft (test_h_d_is_the_altitude_...)
    assert got["h"] > 100.0


@pytest.mark.unit
def test_missing_reference_gives_nan_not_an_error() -> None:
    frame = state_frame(times(60.0), alpha_d_deg=np.nan)
    vm = compute_metrics(make_run({"A": frame})).vehicles["A"]
    assert math.isnan(vm.variable("alpha").deviation)
    assert math.isnan(vm.variable("alpha").step.sse)
    with pytest.raises(InputError, match="unknown"):
        vm.variable("beta")


@pytest.mark.unit
def test_step_response_of_gamma_from_level_flight() -> None:
    """gamma from 0 deg to gamma_d = -3 deg (a step of the reference at t = 0) as a first-order
    lag with tau = 4 s: 90 % of the manoeuvre 4 ln 10 s after the reference; theta keeps 1 deg
    (a step smaller than its band: undefined, not a failure)."""
    tau_s = 4.0
    t = times(100.0)
    frame = state_frame(t, gamma_deg=-3.0 * (1.0 - np.exp(-t / tau_s)), flare=t >= 90.0)
    gamma = compute_metrics(make_run({"A": frame})).vehicles["A"].variable("gamma")
    assert gamma.step.step == pytest.approx(-3.0)
    assert gamma.step.rise_time_s == pytest.approx(tau_s * math.log(10.0), abs=0.01)
    assert gamma.step.overshoot_pct == 0.0
    assert gamma.step.sse == pytest.approx(0.0, abs=1e-6)


@pytest.mark.unit
def test_chattering_index_of_a_square_wave_in_the_window() -> None:
    """Elevator +/-0.5 deg square wave at 2 Hz inside the window [0, 60] s: 4 A f = 4 deg/s;
    a 10 deg jump after the flare (outside the window) must not count."""
    t = times(80.0)
    elevator = 0.5 * np.sign(np.sin(2 * np.pi * 2.0 * t + 0.1))
    elevator = np.where(t > 60.0, 10.0, elevator)
    frame = state_frame(t, elevator_deg=elevator, tvc_deg=2.0, flare=t > 60.0)
    vm = compute_metrics(make_run({"A": frame})).vehicles["A"]
    assert vm.window.end_s == pytest.approx(60.025)
    assert vm.chatter_elevator_dps == pytest.approx(4.0 * 0.5 * 2.0, rel=1e-12)
    assert vm.chatter_tvc_dps == 0.0


@pytest.mark.unit
def test_end_reason_falls_back_to_the_run_event() -> None:
    ev = events_frame(
        [
            (1.0, "A", "flare"),
            (5.0, "runner", "end: envelope"),
            (4.0, "B", "End: time limit: not landed after 4 s"),
        ]
    )
    frames = {"A": state_frame(times(5.0)), "B": state_frame(times(5.0))}
    m = compute_metrics(make_run(frames, events=ev))
    assert m.vehicles["A"].end_reason == "envelope"
    assert m.vehicles["B"].end_reason == "time limit: not landed after 4 s"
    assert m.vehicles["B"].to_dict()["end_status"] == "time limit"
    assert compute_metrics(make_run(frames)).vehicles["A"].end_reason is None


@pytest.mark.unit
def test_bad_logs_are_input_errors() -> None:
    frame = state_frame(times(5.0))
    with pytest.raises(InputError, match="lacks column"):
        compute_metrics(make_run({"A": frame.drop(columns=["tvc_deg"])}))
    shuffled = frame.iloc[::-1].reset_index(drop=True)
    with pytest.raises(InputError, match="strictly increasing"):
        compute_metrics(make_run({"A": shuffled}))
    with pytest.raises(InputError, match="no vehicles"):
        compute_metrics(make_run({}))
    bad_record = {"A": {"t_s": 1.0}}
    with pytest.raises(InputError, match="touchdown record"):
        compute_metrics(make_run({"A": frame}, bad_record))


@pytest.mark.unit
def test_empty_state_table_gives_nan() -> None:
    frame = state_frame(times(5.0)).iloc[0:0]
    vm = compute_metrics(make_run({"A": frame})).vehicles["A"]
    assert not vm.landed and math.isnan(vm.j1_elevator_deg2s)
    assert math.isnan(vm.variable("gamma").deviation)


@pytest.mark.unit
def test_tracking_mode_measures_the_error_not_the_reference_shape() -> None:
    """gamma_d is shaped (0 -> -3 deg with tau 20 s, the coordination layer's job); gamma starts
    1 deg above it and the error decays with tau 2 s. "final" measures gamma's own way from
    0 to -3 deg (rise time ~ 20 ln 9); "tracking" measures the error (rise time 2 ln 9)."""
    t = times(150.0)
    gamma_d = -3.0 * (1.0 - np.exp(-t / 20.0))
    gamma = gamma_d + 1.0 * np.exp(-t / 2.0)
    frame = state_frame(t, gamma_deg=gamma, gamma_d_deg=gamma_d, flare=t >= 140.0)
    run = make_run({"A": frame})
    final = (
        compute_metrics(run, MetricsConfig(step_reference="final")).vehicles["A"].variable("gamma")
    )
    tracking = compute_metrics(run, MetricsConfig(step_reference="tracking")).vehicles["A"]
    err = tracking.variable("gamma")
    assert (final.step_form, err.step_form) == ("value", "error")
    assert err.step.step == pytest.approx(-1.0)
    assert err.step.rise_time_s == pytest.approx(2.0 * math.log(9.0), abs=0.01)
    assert final.step.rise_time_s > 30.0
    # theta has no logged reference of its own; in tracking mode it is measured against
    # theta_d = gamma_d + alpha_d. (With "final" as the default, every real coordinated run was
    # infeasible on PO_theta, PO_gamma and PO_hdot: the metric measured the coordination
    # layer's manoeuvre, 14-21 times the 10 % limit, and NSGA-II had nothing to select on.)
    assert tracking.variable("theta").step_form == "error"
    assert final.step_form == "value"
    with pytest.raises(InputError, match="step_reference"):
        MetricsConfig(step_reference="error")


@pytest.mark.unit
def test_capture_waits_for_the_glide_commands() -> None:
    """On the altitude reference from t = 0, but gamma_d is 0 until 20 s and -3 deg after,
    hdot_cmd 0 until 25 s and -10 ft/s after: captured at 25 s, not at 0. A command logged as
    NaN at the window end is not checked."""
    t = times(90.0)
    gamma_d = np.where(t < 20.0, 0.0, -3.0)
    hdot_cmd = np.where(t < 25.0, 0.0, -10.0)
    frame = state_frame(t, gamma_d_deg=gamma_d, hdot_cmd_fps=hdot_cmd, flare=t >= 80.0)
    assert compute_metrics(make_run({"A": frame})).vehicles["A"].window.capture_s == 25.0
    frame = state_frame(t, gamma_d_deg=gamma_d, hdot_cmd_fps=np.nan, flare=t >= 80.0)
    assert compute_metrics(make_run({"A": frame})).vehicles["A"].window.capture_s == 20.0


# --- Eq. 22 read so that it binds (issue 8): the whole mission up to the flare -----------------


@pytest.mark.unit
def test_deviation_window_is_the_whole_airborne_mission_up_to_the_flare() -> None:
    """Regression: the deviations were measured only after glide capture, and capture was
    defined by the altitude band itself, so X_h was about 0 by construction and a transient
    before the capture never counted (all four controllers met all 30 constraints). Now a 1 deg
    flight-path error at 10 s, long before any capture, is the deviation; the flare is not."""
    t = times(90.0)
    gamma = np.where((t > 9.0) & (t < 11.0), -2.0, -3.0)
    gamma = np.where(t >= 80.0, 5.0, gamma)  # the flare: judged by the touchdown criteria
    h_ref = np.where(t < 12.0, 1100.0, 1000.0)  # off the altitude target: captured at 12 s
    frame = state_frame(t, gamma_deg=gamma, gamma_d_deg=-3.0, h_ref_ft=h_ref, flare=t >= 80.0)
    vm = compute_metrics(make_run({"A": frame})).vehicles["A"]
    assert vm.window.start_s == 0.0 and vm.window.end_s == pytest.approx(80.0)
    assert vm.variable("gamma").deviation == pytest.approx(1.0)
    old = compute_metrics(make_run({"A": frame}), FROM_CAPTURE).vehicles["A"]
    assert old.window.start_s > 11.0 and old.variable("gamma").deviation == pytest.approx(0.0)


@pytest.mark.unit
def test_h_d_is_the_altitude_the_rate_commands_define() -> None:
    """h_d = h(t0) + ∫ḣ_cmd dt, not the coordination layer's altitude target h_ref_ft (which
    jumps to the consensus altitude faster than any vehicle may climb): a vehicle that flies
    its ḣ command exactly has X_h = 0 whatever h_ref_ft does; one that lags a 10 ft/s step by
    1 s is 10 ft off."""
    t = times(60.0)
    hdot_cmd = np.where(t < 10.0, 0.0, -10.0)
    h_exact = 1000.0 - 10.0 * np.clip(t - 10.0, 0.0, None)
    far = dict(h_ref_ft=np.where(t < 5.0, 1000.0, 1500.0), flare=t >= 50.0)
    exact = state_frame(t, h_agl_ft=h_exact, hdot_fps=hdot_cmd, hdot_cmd_fps=hdot_cmd, **far)
    assert compute_metrics(make_run({"A": exact})).vehicles["A"].variable(
        "h"
    ).deviation == pytest.approx(0.0, abs=1e-9)
    late = state_frame(
        t, h_agl_ft=1000.0 - 10.0 * np.clip(t - 11.0, 0.0, None),
        hdot_fps=np.where(t < 11.0, 0.0, -10.0), hdot_cmd_fps=hdot_cmd, **far,
    )  # fmt: skip
    h = compute_metrics(make_run({"A": late})).vehicles["A"].variable("h")
    assert h.deviation == pytest.approx(10.0, abs=0.3)


@pytest.mark.unit
def test_theta_equilibrium_is_the_phase_trim() -> None:
    """θ's equilibrium is γ_air,d + α_trim (γ_air,d = asin(ḣ_d / V_true), −3° here),
    α_trim the 20 s centred mean of α (the logged α_d is
    the level-flight trim of the start): in a steady descent at α = 3.6 deg with α_d = 2.9 deg,
    θ = γ + α has no deviation; a 0.3 deg pitch wobble with α (the short period) has 0.3."""
    t = times(120.0)
    wobble = 0.3 * np.where((t > 60.0) & (t < 61.0), 1.0, 0.0)
    alpha = 3.6 + wobble
    frame = state_frame(
        t, gamma_deg=-3.0, gamma_d_deg=-3.0, alpha_deg=alpha, alpha_d_deg=2.9,
        theta_deg=-3.0 + alpha, flare=t >= 110.0,
    )  # fmt: skip
    theta = compute_metrics(make_run({"A": frame})).vehicles["A"].variable("theta")
    assert theta.deviation == pytest.approx(0.3, abs=0.02)


@pytest.mark.unit
def test_theta_reference_is_the_air_path_angle_in_wind() -> None:
    """Regression (2026-12-17, tenth session): γ_d is logged as the ground-path angle
    atan(ḣ_d / V_g), as JSBSim's γ, but the pitch attitude is the air-path angle plus α. In a
    15 kt headwind a -10 ft/s command at 191 ft/s true is a -3.0° path through the air and
    -3.4° over the ground; θ = -3.0 + α has no deviation (built from γ_d it would read 0.4°),
    while γ is judged against the logged ground-path γ_d."""
    t = times(120.0)
    frame = state_frame(
        t, gamma_deg=-3.4, gamma_d_deg=-3.4, alpha_deg=3.6, alpha_d_deg=2.9, theta_deg=0.6,
        flare=t >= 110.0,
    )  # fmt: skip
    vehicle = compute_metrics(make_run({"A": frame})).vehicles["A"]
    assert vehicle.variable("theta").deviation == pytest.approx(0.0, abs=1e-9)
    assert vehicle.variable("gamma").deviation == pytest.approx(0.0, abs=1e-9)


@pytest.mark.unit
def test_manoeuvre_step_metrics_judge_the_controller_not_the_reference() -> None:
    """ḣ_d makes the coordination layer's manoeuvre: 0 -> -25 ft/s, then back to -10 ft/s
    (a reference that itself overshoots its final value by 150 %). A response that follows it
    with a 2 s first-order lag has no overshoot of its own, reaches 90 % of the manoeuvre
    2 ln(25/16) s after the reference does, and has no final error; one that dips 3 ft/s beyond the reference's peak
    has a 30 % overshoot (of the 10 ft/s manoeuvre)."""
    t = times(120.0)
    hdot_d = np.where(t < 10.0, 0.0, np.where(t < 40.0, -25.0, -10.0))
    lagged = np.zeros_like(t)
    for i in range(1, t.size):
        dt = t[i] - t[i - 1]
        lagged[i] = lagged[i - 1] + dt / 2.0 * (hdot_d[i - 1] - lagged[i - 1])
    frame = state_frame(t, hdot_fps=lagged, hdot_cmd_fps=hdot_d, flare=t >= 110.0)
    hdot = compute_metrics(make_run({"A": frame})).vehicles["A"].variable("hdot")
    assert hdot.step.step == pytest.approx(-10.0)
    assert hdot.step.overshoot_pct == pytest.approx(0.0, abs=1e-9)
    # r_ref reaches 0.9 at 10 s; r = lagged/-10 reaches 0.9 when 25 (1 - e^(-s/2)) = 9
    assert hdot.step.rise_time_s == pytest.approx(-2.0 * math.log(1.0 - 9.0 / 25.0), abs=0.03)
    assert hdot.step.sse == pytest.approx(0.0, abs=1e-6)
    dip = lagged - 3.0 * np.exp(-((t - 38.0) ** 2) / 0.5)
    frame = state_frame(t, hdot_fps=dip, hdot_cmd_fps=hdot_d, flare=t >= 110.0)
    hdot = compute_metrics(make_run({"A": frame})).vehicles["A"].variable("hdot")
    assert hdot.step.overshoot_pct == pytest.approx(30.0, abs=1.0)
