"""Table 2 constraints: names, the G <= 0 convention, normalisation, undefined values."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from test_metrics_synth import SynthRun, make_run, state_frame, times

from coordland.errors import InputError
from coordland.metrics import CONSTRAINT_NAMES, MetricsConfig, Table2Limits, compute_metrics
from coordland.metrics.config import FT_PER_M


def _glide(**columns: Any) -> SynthRun:
    """A 100 s on-reference glide (flare at 90 s) with the given column overrides."""
    t = times(100.0)
    cols: dict[str, Any] = {"flare": t >= 90.0}
    cols.update({k: (v(t) if callable(v) else v) for k, v in columns.items()})
    return make_run({"A": state_frame(t, **cols)})


@pytest.mark.unit
def test_names_cover_table_2() -> None:
    names = set(CONSTRAINT_NAMES)
    for var in ("theta", "gamma", "nz", "q", "hdot", "h", "alpha"):
        assert {f"X_{var}", f"PO_{var}", f"SSE_{var}", f"TR_{var}"} <= names
    assert {"delta_E", "delta_T"} <= names and len(names) == len(CONSTRAINT_NAMES) == 30
    g = compute_metrics(_glide()).constraint_values()
    assert tuple(g) == CONSTRAINT_NAMES


@pytest.mark.unit
def test_on_reference_run_satisfies_everything() -> None:
    g = compute_metrics(_glide(elevator_deg=-3.0, tvc_deg=5.0)).constraint_values()
    assert all(v <= 0.0 for v in g.values()), {k: v for k, v in g.items() if v > 0}
    assert g["delta_E"] == pytest.approx(3.0 / 20.0 - 1.0)
    assert g["delta_T"] == pytest.approx(5.0 / 20.0 - 1.0)


@pytest.mark.unit
def test_violations_are_positive_and_normalised() -> None:
    """theta 0.75 deg from its trim gamma_d + alpha (limit 0.5: G = 0.5), elevator at 25 deg
    (G = 0.25), hdot 0.25 m/s off for 4 s, which puts h 1 m off h_d (limit 0.5 m: G = 1) and
    hdot 0.25 m/s off (limit 0.5 m/s: G = -0.5)."""
    t = times(100.0)
    theta = 1.0 + 0.75 * np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)
    run = _glide(
        theta_deg=theta,
        elevator_deg=np.where(t > 50.0, 25.0, 0.0),
        hdot_fps=-10.0 + np.where(t < 4.0, 0.25 * FT_PER_M, 0.0),
    )
    g = compute_metrics(run).constraint_values()
    assert g["X_theta"] == pytest.approx(0.5)
    assert g["delta_E"] == pytest.approx(0.25)
    assert g["X_h"] == pytest.approx(1.0, abs=0.01)  # trapezoid: half a sample at the edge
    assert g["X_hdot"] == pytest.approx(-0.5)
    assert g["X_gamma"] == pytest.approx(-1.0)


@pytest.mark.unit
def test_step_constraints_of_a_slow_overshooting_response() -> None:
    """gamma 0 -> -3 deg, a slow first-order rise behind a reference that steps at t = 0
    (tau 30 s: 90 % of the manoeuvre 30 ln 10 = 69 s after the reference) plus a
    0.6 deg dip at 170 s, where 3 exp(-17/3) deg of the rise is still missing: overshoot
    100 (0.6 - 3 exp(-17/3)) / 3 = 19.65 %. PO and TR violated, SSE satisfied."""
    t = times(200.0)
    tau_s = 30.0
    gamma = -3.0 * (1.0 - np.exp(-t / tau_s)) - 0.6 * np.exp(-((t - 170.0) ** 2) / 50.0)
    m = compute_metrics(make_run({"A": state_frame(t, gamma_deg=gamma, flare=t >= 190.0)}))
    step = m.vehicles["A"].variable("gamma").step
    g = m.constraint_values()
    assert step.overshoot_pct == pytest.approx(100 * (0.6 - 3 * math.exp(-17 / 3)) / 3, abs=0.01)
    assert g["PO_gamma"] == pytest.approx(step.overshoot_pct / 10.0 - 1.0)
    assert step.rise_time_s == pytest.approx(tau_s * math.log(10.0), abs=0.01)
    assert g["TR_gamma"] == pytest.approx(step.rise_time_s / 30.0 - 1.0) and g["TR_gamma"] > 0
    assert g["SSE_gamma"] < 0


@pytest.mark.unit
def test_undefined_metrics_count_as_violations() -> None:
    """No reference logged for alpha: X_alpha is undefined -> undefined_g, not NaN."""
    m = compute_metrics(_glide(alpha_d_deg=np.nan), MetricsConfig(undefined_g=123.0))
    g = m.constraint_values()
    assert g["X_alpha"] == 123.0
    assert not any(math.isnan(v) for v in g.values())


@pytest.mark.unit
def test_no_step_inside_the_band_is_satisfied() -> None:
    """q stays 0 (no step): its PO/SSE/TR are satisfied (-1), not undefined."""
    g = compute_metrics(_glide()).constraint_values()
    assert g["PO_q"] == g["SSE_q"] == g["TR_q"] == -1.0


@pytest.mark.unit
def test_run_value_is_the_worst_vehicle() -> None:
    t = times(100.0)
    frames = {
        "A": state_frame(t, elevator_deg=10.0, flare=t >= 90.0),
        "B": state_frame(t, elevator_deg=30.0, flare=t >= 90.0),
    }
    m = compute_metrics(make_run(frames))
    assert m.constraint_values()["delta_E"] == pytest.approx(0.5)
    assert m.vehicle_constraint_values("A")["delta_E"] == pytest.approx(-0.5)
    with pytest.raises(InputError, match="not in the run"):
        m.vehicle_constraint_values("Z")


@pytest.mark.unit
def test_limits_are_validated_and_converted() -> None:
    lim = Table2Limits()
    assert lim.h_dev_ft == pytest.approx(0.5 / 0.3048)
    assert lim.hdot_dev_fps == pytest.approx(0.5 / 0.3048)
    with pytest.raises(InputError, match="rise_time_max_s"):
        Table2Limits(rise_time_max_s=0.0)
    with pytest.raises(InputError, match="undefined_g"):
        MetricsConfig(undefined_g=math.nan)
