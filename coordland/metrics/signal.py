"""Signal functions behind the landing metrics: step-response metrics, effort integrals,
total variation. Pure numpy; every function returns NaN where its result is undefined and
never raises on short or empty input (bad *shapes* raise InputError)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.integrate import trapezoid

from coordland.errors import InputError

FloatArray = npt.NDArray[np.float64]
NAN = float("nan")


def as_series(t: npt.ArrayLike, y: npt.ArrayLike, name: str) -> tuple[FloatArray, FloatArray]:
    """Return ``t`` and ``y`` as float arrays, checking equal length and non-decreasing time."""
    t_arr = np.asarray(t, dtype=float)
    y_arr = np.asarray(y, dtype=float)
    if t_arr.ndim != 1 or y_arr.shape != t_arr.shape:
        raise InputError(
            f"{name}: time and values must be 1-D of equal length, got {t_arr.shape} and "
            f"{y_arr.shape}"
        )
    if t_arr.size > 1 and not np.all(np.diff(t_arr) >= 0):
        raise InputError(f"{name}: time must be non-decreasing")
    return t_arr, y_arr


@dataclass(frozen=True)
class StepMetrics:
    """Step-response figures of one signal.

    Attributes
    ----------
    overshoot_pct
        ``100 * max(0, max_t r(t) - 1)`` with the normalised response
        ``r = (y - y0) / (y_ref_final - y0)``.
    rise_time_s
        Time from ``r`` first reaching 0.1 to ``r`` first reaching 0.9 (crossings
        interpolated linearly between samples); NaN if ``r`` never reaches 0.9.
    sse
        Relative steady-state error ``|y_final - y_ref_final| / |y_ref_final - y0|``, with
        ``y_final`` the mean of ``y`` over the last ``final_span_s`` of the record (the last
        sample when 0).
    step
        ``y_ref_final - y0`` in the signal's unit. All three figures are NaN when
        ``|step| <= min_step`` (no step to respond to).
    """

    overshoot_pct: float
    rise_time_s: float
    sse: float
    step: float


def _first_crossing_s(t: FloatArray, r: FloatArray, level: float) -> float:
    """First time at which ``r`` reaches ``level`` (linear interpolation), NaN if never."""
    above = np.flatnonzero(r >= level)
    if above.size == 0:
        return NAN
    i = int(above[0])
    if i == 0:
        return float(t[0])
    r0, r1 = r[i - 1], r[i]
    frac = (level - r0) / (r1 - r0)
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def step_metrics(
    t: npt.ArrayLike,
    y: npt.ArrayLike,
    y_ref_final: float,
    y0: float,
    *,
    final_span_s: float = 0.0,
    min_step: float = 0.0,
) -> StepMetrics:
    """Overshoot, 10-90 % rise time and relative steady-state error of a step response.

    Parameters
    ----------
    t, y
        Sample times (s, non-decreasing) and values of the response.
    y_ref_final
        The value the response should settle at.
    y0
        The value the response starts from (usually ``y[0]``).
    final_span_s
        Length of the tail averaged for the final value (0: the last sample).
    min_step
        Steps with ``|y_ref_final - y0| <= min_step`` are not measured (all NaN).

    Returns
    -------
    StepMetrics
        NaN entries where undefined: no samples, any non-finite sample, or no step
        (``|step| <= min_step``; a zero step is always undefined).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 20.0, 20001)
    >>> m = step_metrics(t, 1.0 - np.exp(-t / 2.0), 1.0, 0.0)
    >>> round(m.rise_time_s, 3)  # 2 * ln 9
    4.394
    """
    t_arr, y_arr = as_series(t, y, "step_metrics")
    step = float(y_ref_final) - float(y0)
    finite = bool(np.all(np.isfinite(t_arr)) and np.all(np.isfinite(y_arr)))
    if t_arr.size == 0 or not finite or not math.isfinite(step) or abs(step) <= min_step:
        return StepMetrics(NAN, NAN, NAN, step)
    r = (y_arr - float(y0)) / step
    overshoot_pct = 100.0 * max(0.0, float(np.max(r)) - 1.0)
    t10 = _first_crossing_s(t_arr, r, 0.1)
    t90 = _first_crossing_s(t_arr, r, 0.9)
    rise_time_s = t90 - t10 if math.isfinite(t90) else NAN
    tail = t_arr >= t_arr[-1] - final_span_s if final_span_s > 0 else t_arr == t_arr[-1]
    y_final = float(np.mean(y_arr[tail]))
    sse = abs(y_final - float(y_ref_final)) / abs(step)
    return StepMetrics(overshoot_pct, rise_time_s, sse, step)


def integrate_until(t: npt.ArrayLike, y: npt.ArrayLike, t_end_s: float) -> float:
    """Trapezoidal integral of ``y`` dt from ``t[0]`` to ``min(t_end_s, t[-1])``.

    The integrand is interpolated linearly at ``t_end_s`` when it falls between samples.
    NaN with fewer than two samples up to ``t_end_s`` or any non-finite sample there.
    """
    t_arr, y_arr = as_series(t, y, "integrate_until")
    if t_arr.size < 2 or not math.isfinite(t_end_s) or t_end_s <= t_arr[0]:
        return NAN
    inside = t_arr <= t_end_s
    tt, yy = t_arr[inside], y_arr[inside]
    if t_end_s < t_arr[-1] and tt[-1] < t_end_s:
        y_end = float(np.interp(t_end_s, t_arr, y_arr))
        tt = np.append(tt, t_end_s)
        yy = np.append(yy, y_end)
    if tt.size < 2 or not np.all(np.isfinite(yy)):
        return NAN
    return float(trapezoid(yy, tt))


def total_variation_rate(t: npt.ArrayLike, u: npt.ArrayLike) -> float:
    """Chattering index: total variation per unit time, ``sum |u[k+1] - u[k]| / (t[-1] - t[0])``.

    NaN with fewer than two samples, zero duration or non-finite values.
    """
    t_arr, u_arr = as_series(t, u, "total_variation_rate")
    if t_arr.size < 2 or not np.all(np.isfinite(u_arr)):
        return NAN
    duration_s = float(t_arr[-1] - t_arr[0])
    if duration_s <= 0:
        return NAN
    return float(np.sum(np.abs(np.diff(u_arr))) / duration_s)


def max_abs(values: npt.ArrayLike) -> float:
    """Largest absolute value; NaN when empty or when any value is non-finite (a diverged
    signal has no meaningful peak)."""
    arr = np.asarray(values, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        return NAN
    return float(np.max(np.abs(arr)))


def max_value(values: npt.ArrayLike) -> float:
    """Largest value; NaN when empty or when any value is non-finite."""
    arr = np.asarray(values, dtype=float)
    if arr.size == 0 or not np.all(np.isfinite(arr)):
        return NAN
    return float(np.max(arr))


def manoeuvre_metrics(
    t: npt.ArrayLike,
    y: npt.ArrayLike,
    y_ref: npt.ArrayLike,
    *,
    final_span_s: float,
    min_step: float,
) -> StepMetrics:
    """Response of ``y`` to the manoeuvre its reference ``y_ref`` makes over the record.

    The manoeuvre's size is ``step = ȳ_ref,final - y[0]`` (ȳ_ref,final: the mean of ``y_ref``
    over the last ``final_span_s``); ``r = (y - y[0]) / step`` and ``r_ref`` likewise.

    - ``overshoot_pct = 100 * max(0, max r - max(1, max r_ref))``: how far the response goes
      beyond the reference's own peak (a reference that itself overshoots its final value,
      as the coordination layer's altitude-rate command does, is not the controller's
      overshoot);
    - ``rise_time_s = max(0, t90(r) - t90(r_ref))``: how long after the reference the response
      reaches 90 % of the manoeuvre (its lag); NaN if ``r`` never reaches 0.9;
    - ``sse = |mean(y - y_ref)| / |step|`` over the last ``final_span_s``.

    All NaN when ``|step| <= min_step`` (no manoeuvre), with non-finite samples, or no samples.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 60.0, 6001)
    >>> ref = np.where(t < 10.0, 0.0, 1.0)
    >>> y = np.where(t < 10.0, 0.0, 1.0 - np.exp(-(t - 10.0) / 2.0))
    >>> m = manoeuvre_metrics(t, y, ref, final_span_s=5.0, min_step=0.1)
    >>> round(m.rise_time_s, 2)  # 2 ln 10 behind the reference's step
    4.61
    """
    t_arr, y_arr = as_series(t, y, "manoeuvre_metrics")
    _, ref_arr = as_series(t, y_ref, "manoeuvre_metrics reference")
    if t_arr.size == 0 or not (np.all(np.isfinite(y_arr)) and np.all(np.isfinite(ref_arr))):
        return StepMetrics(NAN, NAN, NAN, NAN)
    tail = t_arr >= t_arr[-1] - final_span_s
    y0 = float(y_arr[0])
    step = float(np.mean(ref_arr[tail])) - y0
    if abs(step) <= min_step:
        return StepMetrics(NAN, NAN, NAN, step)
    r = (y_arr - y0) / step
    r_ref = (ref_arr - y0) / step
    overshoot_pct = 100.0 * max(0.0, float(np.max(r)) - max(1.0, float(np.max(r_ref))))
    lag = _first_crossing_s(t_arr, r, 0.9) - _first_crossing_s(t_arr, r_ref, 0.9)
    rise_time_s = max(0.0, lag) if math.isfinite(lag) else NAN
    sse = abs(float(np.mean(y_arr[tail] - ref_arr[tail]))) / abs(step)
    return StepMetrics(overshoot_pct, rise_time_s, sse, step)
