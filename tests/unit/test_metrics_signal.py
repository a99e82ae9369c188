"""Signal functions of the metrics on responses with closed-form answers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal
from scipy.optimize import brentq

from coordland.errors import InputError
from coordland.metrics.signal import (
    integrate_until,
    max_abs,
    step_metrics,
    total_variation_rate,
)


@pytest.mark.unit
@pytest.mark.parametrize("tau_s", [0.5, 2.0, 7.0])
def test_first_order_rise_time_is_tau_ln9(tau_s: float) -> None:
    t = np.linspace(0.0, 12.0 * tau_s, 40001)
    m = step_metrics(t, 1.0 - np.exp(-t / tau_s), 1.0, 0.0)
    assert m.rise_time_s == pytest.approx(tau_s * math.log(9.0), rel=1e-5)
    assert m.overshoot_pct == 0.0
    assert m.sse == pytest.approx(math.exp(-12.0), abs=1e-9)
    assert m.step == 1.0


@pytest.mark.unit
def test_first_order_step_down_with_offset() -> None:
    """Sign and offset invariance: gamma from 0 deg toward -3 deg, settling at -2.94 deg."""
    tau_s = 3.0
    t = np.linspace(0.0, 60.0, 24001)
    y = -2.94 * (1.0 - np.exp(-t / tau_s))
    m = step_metrics(t, y, -3.0, 0.0, final_span_s=5.0)
    assert m.sse == pytest.approx(0.06 / 3.0, rel=1e-6)  # 2 % of the step
    t10 = -tau_s * math.log(1.0 - 0.3 / 2.94)
    t90 = -tau_s * math.log(1.0 - 2.7 / 2.94)
    assert m.rise_time_s == pytest.approx(t90 - t10, rel=1e-5)


@pytest.mark.unit
@pytest.mark.parametrize("zeta", [0.2, 0.5, 0.7])
def test_second_order_overshoot_and_rise_time(zeta: float) -> None:
    wn = 1.5
    t = np.linspace(0.0, 40.0, 80001)
    # The response from scipy (not our formula), the overshoot from the textbook closed form.
    _, y = signal.step(signal.TransferFunction([wn**2], [1.0, 2 * zeta * wn, wn**2]), T=t)
    m = step_metrics(t, y, 1.0, 0.0, final_span_s=1.0)
    expected_pct = 100.0 * math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta**2))
    assert m.overshoot_pct == pytest.approx(expected_pct, rel=1e-4)
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)

    def r(tt: float) -> float:
        return 1.0 - math.exp(-zeta * wn * tt) / math.sqrt(1 - zeta**2) * math.sin(wd * tt + phi)

    t_peak = math.pi / wd
    t10 = brentq(lambda tt: r(tt) - 0.1, 1e-9, t_peak)
    t90 = brentq(lambda tt: r(tt) - 0.9, 1e-9, t_peak)
    assert m.rise_time_s == pytest.approx(t90 - t10, rel=1e-4)


@pytest.mark.unit
def test_saturating_ramp() -> None:
    """y = t / T until T, then 1: rise time 0.8 T, no overshoot, no error."""
    ramp_s = 20.0
    t = np.linspace(0.0, 40.0, 1601)
    m = step_metrics(t, np.minimum(t / ramp_s, 1.0), 1.0, 0.0)
    assert m.rise_time_s == pytest.approx(0.8 * ramp_s, rel=1e-9)
    assert m.overshoot_pct == 0.0 and m.sse == 0.0


@pytest.mark.unit
def test_ramp_that_never_reaches_90_percent() -> None:
    t = np.linspace(0.0, 10.0, 101)
    m = step_metrics(t, 0.05 * t, 1.0, 0.0)  # ends at 0.5
    assert math.isnan(m.rise_time_s)
    assert m.sse == pytest.approx(0.5)
    assert m.overshoot_pct == 0.0


@pytest.mark.unit
def test_ramp_overshooting_its_target() -> None:
    t = np.linspace(0.0, 10.0, 101)
    m = step_metrics(t, 0.15 * t, 1.0, 0.0)  # ends at 1.5
    assert m.overshoot_pct == pytest.approx(50.0)
    assert m.rise_time_s == pytest.approx((0.9 - 0.1) / 0.15)


@pytest.mark.unit
def test_tracking_error_of_a_moving_reference() -> None:
    """A ramp reference h_ref = 1000 - 10 t tracked with an initial 200 ft offset decaying
    with tau: the error form's rise time is tau ln 9 even though h itself never settles."""
    tau_s = 4.0
    t = np.linspace(0.0, 60.0, 2401)
    h_ref = 1000.0 - 10.0 * t
    h = h_ref + 200.0 * np.exp(-t / tau_s)
    err = h - h_ref
    m = step_metrics(t, err, 0.0, float(err[0]))
    assert m.rise_time_s == pytest.approx(tau_s * math.log(9.0), rel=1e-3)
    assert m.step == -200.0 and m.overshoot_pct == 0.0


@pytest.mark.unit
def test_no_step_and_bad_samples_are_undefined() -> None:
    t = np.linspace(0.0, 1.0, 11)
    flat = step_metrics(t, np.zeros_like(t), 0.0, 0.0)
    assert math.isnan(flat.overshoot_pct) and math.isnan(flat.rise_time_s)
    small = step_metrics(t, t * 0.3, 0.3, 0.0, min_step=0.5)
    assert math.isnan(small.sse) and small.step == 0.3
    with_nan = step_metrics(t, np.where(t > 0.5, np.nan, t), 1.0, 0.0)
    assert math.isnan(with_nan.sse)
    empty = step_metrics([], [], 1.0, 0.0)
    assert math.isnan(empty.rise_time_s)
    with pytest.raises(InputError):
        step_metrics(t, t[:-1], 1.0, 0.0)
    with pytest.raises(InputError):
        step_metrics(t[::-1], t, 1.0, 0.0)


@pytest.mark.unit
def test_effort_of_constant_and_sine() -> None:
    t = np.linspace(0.0, 10.0, 401)
    assert integrate_until(t, np.full_like(t, 2.0) ** 2, 10.0) == pytest.approx(40.0)
    # A sin(w t) over whole periods: A^2 T / 2 (trapezoid is exact to ~1e-12 on periodic data).
    amp, period = 3.0, 2.5
    u = amp * np.sin(2 * np.pi * t / period)
    assert integrate_until(t, u**2, 10.0) == pytest.approx(amp**2 * 10.0 / 2.0, rel=1e-9)


@pytest.mark.unit
def test_effort_stops_between_samples() -> None:
    """The integral stops at t_end inside a sample interval, interpolating the integrand."""
    t = np.array([0.0, 1.0, 2.0])
    y = np.array([0.0, 2.0, 4.0])  # y = 2 t
    assert integrate_until(t, y, 1.5) == pytest.approx(1.5**2)
    assert integrate_until(t, y, 5.0) == pytest.approx(4.0)  # clipped to the record
    assert math.isnan(integrate_until(t, y, 0.0))
    assert math.isnan(integrate_until(t[:1], y[:1], 1.0))
    assert math.isnan(integrate_until(t, np.array([0.0, np.nan, 1.0]), 2.0))


@pytest.mark.unit
def test_total_variation_of_a_square_wave() -> None:
    """+/-A at f Hz sampled at 40 Hz over 60 s: 2 f transitions of 2 A per second = 4 A f."""
    amp, freq_hz = 1.5, 1.0
    t = np.arange(0, 2401) / 40.0
    u = amp * np.sign(np.sin(2 * np.pi * freq_hz * t + 0.1))
    assert total_variation_rate(t, u) == pytest.approx(4 * amp * freq_hz, rel=1e-12)
    assert total_variation_rate(t, np.full_like(t, 3.0)) == 0.0
    assert math.isnan(total_variation_rate(t[:1], u[:1]))


@pytest.mark.unit
def test_max_abs_is_undefined_on_divergence() -> None:
    assert max_abs([1.0, -3.0, 2.0]) == 3.0
    assert math.isnan(max_abs([1.0, np.inf]))
    assert math.isnan(max_abs([]))
