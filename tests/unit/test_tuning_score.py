"""Scoring a run for NSGA-II: team objectives, Table 2 constraints, landing criteria, failures.

Runs are built in memory with the metrics tests' builders (tests/unit/test_metrics_synth.py)
and scored by coordland.metrics, so these tests check the tuner's use of the metrics, not the
metrics themselves.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from test_metrics_synth import make_run, state_frame, times, touchdown_record

from coordland.metrics import CONSTRAINT_NAMES, MetricsConfig, compute_metrics
from coordland.metrics.config import TouchdownCriteria
from coordland.tuning.evaluate import (
    FAIL_F,
    FAIL_G,
    TOUCHDOWN_CONSTRAINTS,
    closed_loop_constraint_names,
    failed_result,
    score_metrics,
)

CFG = MetricsConfig(undefined_g=FAIL_G)


def _vehicle(elevator_deg: float, tvc_deg: float, t_end_s: float = 100.0) -> pd.DataFrame:
    t = times(t_end_s)
    return state_frame(t, elevator_deg=elevator_deg, tvc_deg=tvc_deg, wow=t >= t_end_s)


@pytest.mark.unit
def test_objectives_are_team_sums_of_eq20() -> None:
    run = make_run(
        {"a1": _vehicle(2.0, 1.0), "a2": _vehicle(1.0, 3.0)},
        {"a1": touchdown_record(t_s=100.0), "a2": touchdown_record(t_s=100.0)},
    )
    (j1, j2), g = score_metrics(compute_metrics(run, CFG))
    # constant deflections up to touchdown at 100 s: sum of deg^2 * 100 s
    assert j1 == pytest.approx((4.0 + 1.0) * 100.0, rel=1e-9)
    assert j2 == pytest.approx((1.0 + 9.0) * 100.0, rel=1e-9)
    assert list(g) == list(closed_loop_constraint_names())


@pytest.mark.unit
def test_touchdown_constraints_are_normalised_by_the_criteria() -> None:
    crit = TouchdownCriteria()
    run = make_run(
        {"a1": _vehicle(0.0, 0.0), "a2": _vehicle(0.0, 0.0)},
        {
            "a1": touchdown_record(sink_rate_fps=3.0, x_m=300.0, y_m=2.0),
            "a2": touchdown_record(sink_rate_fps=1.5, x_m=500.0, y_m=-5.0),
        },
    )
    _, g = score_metrics(compute_metrics(run, CFG))
    assert g["landed"] == -1.0
    assert g["TD_sink"] == pytest.approx(3.0 / crit.sink_max_fps - 1.0)
    assert g["TD_x_min"] == pytest.approx(1.0 - 300.0 / crit.x_min_m)
    assert g["TD_x_max"] == pytest.approx(500.0 / crit.x_max_m - 1.0)
    assert g["TD_y"] == pytest.approx(5.0 / crit.y_max_abs_m - 1.0)
    assert all(g[k] <= 0 for k in TOUCHDOWN_CONSTRAINTS)


@pytest.mark.unit
def test_a_vehicle_that_never_touches_down_violates_landing() -> None:
    t = times(100.0)
    run = make_run(
        {"a1": _vehicle(1.0, 1.0), "a2": state_frame(t, elevator_deg=1.0, tvc_deg=1.0)},
        {"a1": touchdown_record()},
    )
    _, g = score_metrics(compute_metrics(run, CFG))
    assert g["landed"] == FAIL_G * 1 / 2
    assert g["TD_sink"] == g["TD_x_min"] == g["TD_x_max"] == g["TD_y"] == FAIL_G


@pytest.mark.unit
def test_hard_landing_outside_the_box_is_infeasible() -> None:
    run = make_run(
        {"a1": _vehicle(0.0, 0.0)}, {"a1": touchdown_record(sink_rate_fps=12.0, x_m=10.0)}
    )
    _, g = score_metrics(compute_metrics(run, CFG))
    assert g["landed"] == FAIL_G  # not landed: 1 of 1
    assert g["TD_sink"] == pytest.approx(1.0) and g["TD_x_min"] > 0


@pytest.mark.unit
def test_constraints_are_capped_so_a_crash_is_never_better_than_a_flight() -> None:
    t = times(100.0)
    wild = state_frame(
        t, h_agl_ft=1000.0 + 1e6 * np.sin(t), wow=t >= 100.0, elevator_deg=0.0, tvc_deg=0.0
    )
    run = make_run({"a1": wild}, {"a1": touchdown_record()})
    _, g = score_metrics(compute_metrics(run, CFG))
    assert max(g.values()) <= FAIL_G
    crashed = failed_result(closed_loop_constraint_names(), "died")
    assert all(crashed.constraints[k] >= g[k] for k in g)
    assert crashed.objectives == (FAIL_F, FAIL_F) and not crashed.ok


@pytest.mark.unit
def test_constraint_list_is_table2_then_landing() -> None:
    names = closed_loop_constraint_names()
    assert names[: len(CONSTRAINT_NAMES)] == tuple(CONSTRAINT_NAMES)
    assert names[len(CONSTRAINT_NAMES) :] == TOUCHDOWN_CONSTRAINTS
    assert {"X_theta", "X_h", "delta_E", "delta_T", "PO_gamma", "SSE_h", "TR_hdot"} <= set(names)
