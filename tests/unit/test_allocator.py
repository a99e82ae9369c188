"""Tests of the elevator/TVC allocator and the pitch effectiveness.

The oracle is scipy.optimize.lsq_linear (method "bvls", an active-set solver that ends on the
exact active set) applied to the stacked least-squares form of the normalised problem,

    [sqrt(gamma) b; diag(w)] x  ~  [sqrt(gamma) v_hat; diag(w) p],   lo <= x <= hi,

which is the problem docs/allocation.md and controllers/allocation/allocator.py define.
"""

from __future__ import annotations

import math
from fractions import Fraction

import jsbsim
import numpy as np
import pytest
from scipy.optimize import lsq_linear

from coordland.controllers.allocation import allocator as allocator_module
from coordland.controllers.allocation.allocator import (
    LIMIT_NAMES,
    Allocation,
    AllocatorConfig,
    PitchAllocator,
    control_moment,
    solve_box_wls,
)
from coordland.controllers.allocation.effectiveness import (
    pitch_effectiveness,
    tvc_pitch_moment_lbsft,
)
from coordland.errors import InputError

D2R = math.pi / 180.0


# ---------------------------------------------------------------- oracle helpers
def cost(x, a1, a2, p1, p2, b1, b2, v, gamma) -> float:
    return a1 * (x[0] - p1) ** 2 + a2 * (x[1] - p2) ** 2 + gamma * (b1 * x[0] + b2 * x[1] - v) ** 2


def oracle(a1, a2, p1, p2, b1, b2, v, gamma, lo1, hi1, lo2, hi2) -> np.ndarray:
    """lsq_linear on the stacked form; a degenerate interval is fixed and the rest reduced."""
    sg = math.sqrt(gamma)
    rows = np.array([[sg * b1, sg * b2], [math.sqrt(a1), 0.0], [0.0, math.sqrt(a2)]])
    rhs = np.array([sg * v, math.sqrt(a1) * p1, math.sqrt(a2) * p2])
    lo, hi = np.array([lo1, lo2]), np.array([hi1, hi2])
    fixed = lo == hi  # lsq_linear requires lb < ub strictly
    if fixed.all():
        return lo.copy()
    free = ~fixed
    res = lsq_linear(
        rows[:, free],
        rhs - rows[:, fixed] @ lo[fixed],
        bounds=(lo[free], hi[free]),
        method="bvls",
        tol=1e-15,
    )
    x = lo.copy()
    x[free] = res.x
    return x


def random_problem(rng: np.random.Generator) -> tuple[float, ...]:
    """A normalised problem: |b| = 1 (or b = 0), weights 0.1..10, boxes inside [-1, 1]."""
    a1, a2 = (10.0 ** rng.uniform(-1.0, 1.0, 2)) ** 2
    th = rng.uniform(0.0, 2.0 * math.pi)
    b1, b2 = math.cos(th), math.sin(th)
    kind = rng.integers(0, 10)
    if kind == 0:  # TVC without thrust
        b1, b2 = math.copysign(1.0, b1), 0.0
    elif kind == 1:  # nearly no thrust
        b1, b2 = math.copysign(1.0, b1), b2 * 10.0 ** rng.uniform(-14.0, -4.0)
    elif kind == 2:  # nothing effective at all
        b1, b2 = 0.0, 0.0
    elif kind == 3:  # elevator nearly ineffective
        b1, b2 = b1 * 1e-10, math.copysign(1.0, b2)
    v = rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-3.0, 1.0)  # up to 10: heavily saturated
    p1, p2 = rng.uniform(-2.0, 2.0, 2)
    lo1, hi1 = np.sort(rng.uniform(-1.0, 1.0, 2))
    lo2, hi2 = np.sort(rng.uniform(-1.0, 1.0, 2))
    if rng.random() < 0.05:
        hi1 = lo1  # degenerate (dt = 0, or a rate box at a limit)
    if rng.random() < 0.05:
        lo2 = hi2
    if rng.random() < 0.3:  # often the full position box
        lo1, hi1 = -1.0, 1.0
    gamma = float(10.0 ** rng.choice([0, 3, 6, 6, 6, 8]))
    return (a1, a2, p1, p2, b1, b2, v, gamma, lo1, hi1, lo2, hi2)


# ---------------------------------------------------------------- the exact solver
#: The Python solver and, where it is built, the compiled one of controllers/allocation/_wls.c
#: (the runner flies that; tests/unit/test_allocation_kernel.py checks it is the same bits)
SOLVERS = [pytest.param(solve_box_wls, id="python")]
if allocator_module._kernel_module is not None:
    SOLVERS.append(pytest.param(allocator_module._kernel_module.solve_box_wls, id="compiled"))


@pytest.mark.unit
@pytest.mark.parametrize("solve_box_wls", SOLVERS)
def test_solver_matches_lsq_linear_on_5000_random_problems(solve_box_wls):
    rng = np.random.default_rng(20240503)
    worst_x = 0.0
    n_outside = 0
    for _ in range(5000):
        prob = random_problem(rng)
        a1, a2, p1, p2, b1, b2, v, gamma, lo1, hi1, lo2, hi2 = prob
        x = solve_box_wls(*prob)
        ref = oracle(*prob)
        assert lo1 <= x[0] <= hi1 and lo2 <= x[1] <= hi2, prob
        err = float(np.max(np.abs(np.array(x) - ref)))
        worst_x = max(worst_x, err)
        assert err <= 1e-9, (prob, x, ref)
        j, j_ref = cost(x, *prob[:8]), cost(ref, *prob[:8])
        # never (meaningfully) worse than the oracle, and the same optimum
        assert j <= j_ref + 1e-12 * max(1.0, j_ref), (prob, j, j_ref)
        assert abs(j - j_ref) <= 1e-9 * max(1.0, j_ref), (prob, j, j_ref)
        c1 = b1 / a1
        c2 = b2 / a2
        k = (v - b1 * p1 - b2 * p2) / (b1 * c1 + b2 * c2 + 1.0 / gamma)
        n_outside += not (lo1 <= p1 + c1 * k <= hi1 and lo2 <= p2 + c2 * k <= hi2)
    # the sample must exercise the constrained branch heavily, not only the easy one
    assert n_outside > 3000


@pytest.mark.unit
@pytest.mark.parametrize("solve_box_wls", SOLVERS)
def test_near_corner_saturated_case_picks_the_right_edge(solve_box_wls):
    # Story: the obvious edge selection compares the four candidates' total costs. Here the
    # elevator is saturated (the demand is 33x what it can give), the nozzle has almost no
    # thrust (b2 = 1e-12) and its preferred point sits 4.4e-4 inside its upper limit. The
    # total cost is ~1e9, so its rounding (~1e-7) swamps the ~1.7e-7 cost difference between
    # the optimum (x2 just above p2) and the corner (x2 = 1): comparing totals returned the
    # corner, 4.1e-4 off the lsq_linear optimum (found by a random search in a scratch
    # comparison before this solver was committed). Comparing the exact cost difference
    # J(x) - J(y), whose rounding scales with |x - y|, keeps the optimum.
    prob = (1.0, 1.0, 0.19852238642775233, 0.9995610543517675, 1.0, 1e-12, 32.83636623118884)
    box = (-1.0, 1.0, -1.0, 1.0)
    x = solve_box_wls(*prob, 1e6, *box)
    ref = oracle(*prob, 1e6, *box)
    assert x[0] == 1.0
    # on the edge x1 = 1: x2 = (a2 p2 + gamma b2 (v - b1)) / (a2 + gamma b2^2), here in exact
    # rational arithmetic (lsq_linear itself is 1.2e-12 off this)
    p2, b2, v = (Fraction(z) for z in (prob[3], prob[5], prob[6]))
    exact_x2 = (p2 + 10**6 * b2 * (v - 1)) / (1 + 10**6 * b2 * b2)
    assert x[1] == float(exact_x2)
    assert np.max(np.abs(np.array(x) - ref)) < 1e-9
    assert 1.0 - x[1] > 4e-4
    # the trap: in double precision the corner's total cost is not larger than the optimum's
    assert cost((1.0, 1.0), *prob, 1e6) <= cost(x, *prob, 1e6)


@pytest.mark.unit
def test_solver_degenerate_box_returns_the_point():
    x = solve_box_wls(1.0, 1.0, 0.5, -0.5, 0.6, 0.8, 3.0, 1e6, 0.25, 0.25, -0.1, -0.1)
    assert x == (0.25, -0.1)


# ---------------------------------------------------------------- the allocator, physical units
def normalised(cfg: AllocatorConfig, b, v, pref_deg, prev_deg, dt_s):
    """The normalised problem exactly as docs/allocation.md states the scaling."""
    (elo, ehi), (tlo, thi) = cfg.elevator_limits_deg, cfg.tvc_limits_deg
    s_deg = np.array([(ehi - elo) / 2.0, (thi - tlo) / 2.0])
    bt = np.asarray(b) * s_deg * D2R
    beta = float(np.hypot(*bt)) or 1.0
    lo = np.maximum(
        [elo, tlo], np.array(prev_deg) - np.array([cfg.elevator_rate_dps, cfg.tvc_rate_dps]) * dt_s
    )
    hi = np.minimum(
        [ehi, thi], np.array(prev_deg) + np.array([cfg.elevator_rate_dps, cfg.tvc_rate_dps]) * dt_s
    )
    prob = (
        cfg.weight_elevator**2,
        cfg.weight_tvc**2,
        pref_deg[0] / s_deg[0],
        pref_deg[1] / s_deg[1],
        bt[0] / beta,
        bt[1] / beta,
        v / beta,
        cfg.gamma,
        lo[0] / s_deg[0],
        hi[0] / s_deg[0],
        lo[1] / s_deg[1],
        hi[1] / s_deg[1],
    )
    return prob, s_deg


def random_config(rng: np.random.Generator) -> AllocatorConfig:
    elo = -rng.uniform(5.0, 30.0)
    tlo = -rng.uniform(5.0, 30.0)
    return AllocatorConfig(
        elevator_limits_deg=(elo, elo + rng.uniform(5.0, 60.0)),
        tvc_limits_deg=(tlo, tlo + rng.uniform(5.0, 60.0)),
        elevator_rate_dps=rng.uniform(10.0, 80.0),
        tvc_rate_dps=rng.uniform(10.0, 80.0),
        weight_elevator=float(10.0 ** rng.uniform(-1, 1)),
        weight_tvc=float(10.0 ** rng.uniform(-1, 1)),
        gamma=float(10.0 ** rng.choice([3, 6, 8])),
    )


@pytest.mark.unit
def test_allocator_matches_lsq_linear_in_normalised_variables():
    rng = np.random.default_rng(7)
    for _ in range(1000):
        cfg = random_config(rng)
        alloc = PitchAllocator(cfg)
        prev = (
            rng.uniform(*cfg.elevator_limits_deg),
            rng.uniform(*cfg.tvc_limits_deg),
        )
        alloc.reset(*prev)
        b = np.array(
            [-rng.uniform(0.3, 2.0), -rng.uniform(0.0, 0.5) * rng.choice([0.0, 1e-9, 1.0])]
        )
        v = rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-4.0, 0.0)
        pref = (rng.uniform(-25.0, 25.0), rng.uniform(-25.0, 25.0))
        dt = float(rng.choice([0.0, 0.025, 0.1, 1.0]))
        out = alloc.allocate(b, v, pref, dt)
        prob, s_deg = normalised(cfg, b, v, pref, prev, dt)
        ref = oracle(*prob)
        x = np.array([out.elevator_deg, out.tvc_deg]) / s_deg
        assert np.max(np.abs(x - ref)) <= 1e-9, (cfg, b, v, pref, prev, dt, out, ref * s_deg)
        assert out.v_achieved == pytest.approx(
            (b[0] * out.elevator_deg + b[1] * out.tvc_deg) * D2R, rel=1e-12, abs=1e-15
        )
        assert out.v_demand == v


@pytest.mark.unit
def test_unconstrained_case_matches_closed_form():
    # u* = u_p + W^-1 B^T (B W^-1 B^T + 1/gamma')^-1 (v - B u_p), in radians, with the
    # normalisation written back into physical weights: W = diag((w_i / s_i)^2) and
    # gamma' = gamma / beta^2 (docs/allocation.md, "Scaling").
    rng = np.random.default_rng(11)
    n_checked = 0
    for _ in range(300):
        cfg = random_config(rng)
        alloc = PitchAllocator(cfg)
        b = np.array([-rng.uniform(0.3, 2.0), -rng.uniform(0.01, 0.5)])
        pref = (rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0))
        v = rng.uniform(-0.02, 0.02)
        out = alloc.allocate(b, v, pref, dt_s=10.0)  # rate box wider than the position box
        s_rad = np.array([np.ptp(cfg.elevator_limits_deg), np.ptp(cfg.tvc_limits_deg)]) / 2.0 * D2R
        beta = float(np.hypot(*(b * s_rad)))
        w_inv = np.diag((s_rad / np.array([cfg.weight_elevator, cfg.weight_tvc])) ** 2)
        up = np.array(pref) * D2R
        bb = b.reshape(1, 2)
        gain = w_inv @ bb.T / (bb @ w_inv @ bb.T + beta**2 / cfg.gamma)
        u_star = up + (gain * (v - float(b @ up))).ravel()
        inside = (
            cfg.elevator_limits_deg[0] < u_star[0] / D2R < cfg.elevator_limits_deg[1]
            and cfg.tvc_limits_deg[0] < u_star[1] / D2R < cfg.tvc_limits_deg[1]
        )
        if not inside:
            continue
        n_checked += 1
        assert out.active_limits == ()
        np.testing.assert_allclose(
            [out.elevator_deg * D2R, out.tvc_deg * D2R], u_star, rtol=1e-12, atol=1e-14
        )
        # gamma large: the demand is missed only by the (beta^2/gamma)-sized regularisation
        miss = abs(v - float(b @ up)) * (beta**2 / cfg.gamma) / (bb @ w_inv @ bb.T).item()
        assert abs(out.v_achieved - v) <= miss * (1.0 + 1e-6) + 1e-15
    assert n_checked > 100


@pytest.mark.unit
def test_rate_and_position_limits_hold_over_a_sequence():
    cfg = AllocatorConfig()
    alloc = PitchAllocator(cfg)
    alloc.reset(5.0, -3.0)
    rng = np.random.default_rng(5)
    dt = 0.025
    prev = alloc.last_deg
    seen: set[str] = set()
    for k in range(600):
        b = pitch_effectiveness(
            -1.553, 80.0, 260.5, 6.634, 2000.0 * (k % 50 != 0), 20.0, 0.5, prev[1] * D2R
        )
        # a slow sweep to twice what the actuators can give, plus noise
        v = 1.2 * math.sin(2.0 * math.pi * k / 150.0) + rng.normal(0.0, 0.05)
        out = alloc.allocate(b, v, (rng.uniform(-30, 30), rng.uniform(-30, 30)), dt)
        u = (out.elevator_deg, out.tvc_deg)
        assert -20.0 <= u[0] <= 20.0 and -20.0 <= u[1] <= 20.0
        assert abs(u[0] - prev[0]) <= cfg.elevator_rate_dps * dt + 1e-12
        assert abs(u[1] - prev[1]) <= cfg.tvc_rate_dps * dt + 1e-12
        for name in out.active_limits:
            assert name in LIMIT_NAMES
        if "elevator_rate" in out.active_limits:
            assert abs(abs(u[0] - prev[0]) - cfg.elevator_rate_dps * dt) < 1e-12
        if "tvc_max" in out.active_limits:
            assert u[1] == 20.0
        if "elevator_min" in out.active_limits:
            assert u[0] == -20.0
        seen.update(out.active_limits)
        prev = u
        assert alloc.last_deg == u
    assert seen == set(LIMIT_NAMES)  # every limit was reached at some step


@pytest.mark.unit
def test_position_and_rate_limit_reached_together_are_both_reported():
    alloc = PitchAllocator(AllocatorConfig(elevator_rate_dps=40.0))
    alloc.reset(19.0, 0.0)
    # 1 deg left to the limit, 40 deg/s * 0.025 s = 1 deg of rate: both bounds coincide
    out = alloc.allocate(np.array([-1.5, 0.0]), -10.0, (0.0, 0.0), 0.025)
    assert out.elevator_deg == 20.0
    assert out.active_limits == ("elevator_max", "elevator_rate")


@pytest.mark.unit
def test_determinism():
    rng = np.random.default_rng(3)
    steps = [
        (
            np.array([-rng.uniform(0.5, 2), -rng.uniform(0, 0.4)]),
            rng.normal(0, 0.1),
            tuple(rng.uniform(-25, 25, 2)),
        )
        for _ in range(300)
    ]
    runs = []
    for _ in range(2):
        alloc = PitchAllocator(AllocatorConfig())
        alloc.reset(1.0, -1.0)
        runs.append([alloc.allocate(b, v, p, 0.025) for b, v, p in steps])
    assert runs[0] == runs[1]
    assert all(isinstance(a, Allocation) for a in runs[0])


@pytest.mark.unit
def test_zero_thrust_leaves_the_nozzle_at_its_preferred_angle():
    b = pitch_effectiveness(-1.553, 80.0, 260.5, 6.634, 0.0, 20.0, 0.5, 0.1)
    assert b[1] == 0.0
    alloc = PitchAllocator(AllocatorConfig())
    out = alloc.allocate(b, -0.05, (0.0, 3.0), dt_s=1.0)
    assert out.tvc_deg == 3.0  # TVC does nothing: its own cost alone decides it
    assert out.v_achieved == pytest.approx(-0.05, rel=1e-5)


@pytest.mark.unit
def test_no_effectiveness_at_all_gives_the_clipped_preference():
    alloc = PitchAllocator(AllocatorConfig())
    alloc.reset(0.0, 0.0)
    out = alloc.allocate(np.zeros(2), 0.3, (25.0, -0.5), dt_s=0.025)
    assert (out.elevator_deg, out.tvc_deg) == (1.0, -0.5)  # rate box [-1, 1] for 40 deg/s
    assert out.active_limits == ("elevator_rate",)
    assert out.v_achieved == 0.0


@pytest.mark.unit
def test_zero_dt_holds_the_last_position():
    alloc = PitchAllocator(AllocatorConfig())
    alloc.reset(4.0, -2.0)
    out = alloc.allocate(np.array([-1.5, -0.2]), 0.4, (0.0, 0.0), dt_s=0.0)
    assert (out.elevator_deg, out.tvc_deg) == (4.0, -2.0)
    assert set(out.active_limits) == {"elevator_rate", "tvc_rate"}


@pytest.mark.unit
def test_an_increment_demand_is_an_increment_over_the_last_deflections():
    # the sliding-mode path: its demand is dCm over the present deflections
    alloc = PitchAllocator(AllocatorConfig())
    alloc.reset(3.0, -1.0)
    b = np.array([-1.553, -0.29])
    before = control_moment(b, *alloc.last_deg)
    assert before == pytest.approx((-1.553 * 3.0 + 0.29) * D2R, rel=1e-15)
    out = alloc.allocate(b, before - 0.004, (3.0, -1.0), dt_s=0.025)
    assert out.active_limits == ()
    assert out.v_achieved - before == pytest.approx(-0.004, rel=1e-5)
    assert out.elevator_deg > 3.0 and out.tvc_deg > -1.0  # both move nose-down (+)


# ---------------------------------------------------------------- honour()
@pytest.mark.unit
def test_honour_returns_a_feasible_request_unchanged():
    alloc = PitchAllocator(AllocatorConfig())
    alloc.reset(2.0, 1.0)
    b = np.array([-1.553, -0.29])
    out = alloc.honour((2.7, 0.4), b, 0.025)  # moves of 0.7 and 0.6 deg: inside both boxes
    assert (out.elevator_deg, out.tvc_deg) == (2.7, 0.4)
    assert out.active_limits == ()
    assert out.v_achieved == out.v_demand == (b[0] * 2.7 + b[1] * 0.4) * D2R


@pytest.mark.unit
def test_honour_moves_a_saturated_elevator_request_onto_the_nozzle():
    alloc = PitchAllocator(AllocatorConfig())
    alloc.reset(19.5, 0.0)
    b = np.array([-1.553, -0.29])
    out = alloc.honour((23.0, 0.0), b, 1.0)  # elevator asked 3 deg past its limit
    assert out.elevator_deg == 20.0
    assert "elevator_max" in out.active_limits
    # the missing elevator moment comes from the nozzle, deflected the same (nose-down) way
    assert out.tvc_deg == pytest.approx(3.0 * 1.553 / 0.29, rel=1e-4)
    # missed only by the gamma regularisation: a2 / (a2 + gamma b2_hat^2) of the 3 deg ~ 3e-5
    assert out.v_achieved == pytest.approx(out.v_demand, rel=1e-4)
    prob, s_deg = normalised(alloc.config, b, out.v_demand, (23.0, 0.0), (19.5, 0.0), 1.0)
    ref = oracle(*prob) * s_deg
    np.testing.assert_allclose([out.elevator_deg, out.tvc_deg], ref, atol=1e-8)


# ---------------------------------------------------------------- validation
@pytest.mark.unit
@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("elevator_limits_deg", (20.0, -20.0)),
        ("elevator_limits_deg", (5.0, 5.0)),
        ("tvc_limits_deg", (-20.0, float("nan"))),
        ("tvc_limits_deg", (-20.0,)),
        ("elevator_rate_dps", 0.0),
        ("tvc_rate_dps", -30.0),
        ("tvc_rate_dps", float("inf")),
        ("weight_elevator", 0.0),
        ("weight_tvc", -1.0),
        ("gamma", 0.0),
        ("gamma", "1e6"),
    ],
)
def test_config_validation_names_the_field(field, value):
    with pytest.raises(InputError, match=field):
        AllocatorConfig(**{field: value})


@pytest.mark.unit
def test_step_input_validation_names_the_input():
    alloc = PitchAllocator(AllocatorConfig())
    b = np.array([-1.5, -0.2])
    with pytest.raises(InputError, match="v_demand"):
        alloc.allocate(b, float("nan"), (0.0, 0.0), 0.025)
    with pytest.raises(InputError, match="preferred_deg"):
        alloc.allocate(b, 0.0, (0.0, float("inf")), 0.025)
    with pytest.raises(InputError, match="dt_s"):
        alloc.allocate(b, 0.0, (0.0, 0.0), -0.025)
    with pytest.raises(InputError, match="b_per_rad"):
        alloc.allocate(np.array([-1.5, -0.2, 0.0]), 0.0, (0.0, 0.0), 0.025)
    with pytest.raises(InputError, match="b_per_rad"):
        alloc.allocate(np.array([-1.5, np.nan]), 0.0, (0.0, 0.0), 0.025)
    with pytest.raises(InputError, match="preferred_deg"):
        alloc.allocate(b, 0.0, (0.0,), 0.025)
    with pytest.raises(InputError, match="v_demand"):
        alloc.allocate(b, "up", (0.0, 0.0), 0.025)
    with pytest.raises(InputError, match="dt_s"):
        alloc.honour((0.0, 0.0), b, None)
    with pytest.raises(InputError, match="request_deg"):
        alloc.honour((1.0,), b, 0.025)
    with pytest.raises(InputError, match="elevator_deg"):
        alloc.reset(25.0, 0.0)
    with pytest.raises(InputError, match="tvc_deg"):
        alloc.reset(0.0, float("nan"))
    with pytest.raises(InputError, match="config"):
        PitchAllocator({"gamma": 1e6})  # type: ignore[arg-type]
    assert alloc.last_deg == (0.0, 0.0)  # failed calls changed nothing


# ---------------------------------------------------------------- effectiveness
@pytest.mark.unit
def test_tvc_column_is_the_slope_of_the_nozzle_moment():
    qbar, area, chord = 75.0, 260.5, 6.634
    for thrust, arm, z_e, d in [
        (2500.0, 18.0, 0.0, 0.0),
        (2500.0, 18.0, 1.2, 0.2),
        (900.0, 12.0, -0.8, -0.3),
    ]:
        b = pitch_effectiveness(-1.2, qbar, area, chord, thrust, arm, z_e, d)
        h = 1e-6
        slope = (
            tvc_pitch_moment_lbsft(thrust, arm, z_e, d + h)
            - tvc_pitch_moment_lbsft(thrust, arm, z_e, d - h)
        ) / (2 * h)
        assert b[0] == -1.2
        assert b[1] == pytest.approx(slope / (qbar * area * chord), rel=1e-8)
        assert b[1] < 0.0  # a positive nozzle angle pitches nose down for an aft nozzle


@pytest.mark.unit
@pytest.mark.parametrize(
    ("name", "index", "value"),
    [
        ("qbar_psf", 1, 0.0),
        ("wing_area_ft2", 2, -1.0),
        ("chord_ft", 3, float("nan")),
        ("nozzle_arm_ft", 5, -3.0),
        ("tvc_rad", 7, float("inf")),
    ],
)
def test_effectiveness_validation(name, index, value):
    args = [-1.5, 80.0, 260.5, 6.634, 2000.0, 20.0, 0.0, 0.0]
    args[index] = value
    with pytest.raises(InputError, match=name):
        pitch_effectiveness(*args)


@pytest.mark.sim
def test_tvc_moment_matches_jsbsim():
    # JSBSim 1.3.3's shipped T37 has two direct thrusters 40 in aft of the CG and 8.8 in above
    # it. Rotating both by pitch-angle-rad must give the body force T(cos d, 0, -sin d) and the
    # pitching moment tvc_pitch_moment_lbsft predicts: this pins our sign convention to
    # FGForce's transform, not to a derivation on paper.
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    assert fdm.load_model("T37")
    fdm["ic/h-sl-ft"] = 5000.0
    fdm["ic/vc-kts"] = 200.0
    assert fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    for i in range(2):
        fdm[f"fcs/throttle-cmd-norm[{i}]"] = 0.9
    for _ in range(300):
        fdm.run()
    for deg in (-20.0, -5.0, 0.0, 7.0, 20.0):
        d = deg * D2R
        for i in range(2):
            fdm[f"propulsion/engine[{i}]/pitch-angle-rad"] = d
        fdm.run()
        thrust = fdm["propulsion/engine[0]/thrust-lbs"] + fdm["propulsion/engine[1]/thrust-lbs"]
        assert thrust > 500.0
        arm_ft = (40.0 - fdm["inertia/cg-x-in"]) / 12.0  # structural x is aft
        z_ft = fdm["inertia/cg-z-in"] / 12.0  # nozzle at z = 0; structural z up, body z down
        assert fdm["forces/fbz-prop-lbs"] == pytest.approx(-thrust * math.sin(d), abs=1e-6)
        assert fdm["moments/m-prop-lbsft"] == pytest.approx(
            tvc_pitch_moment_lbsft(thrust, arm_ft, z_ft, d), rel=1e-9, abs=1e-6
        )
