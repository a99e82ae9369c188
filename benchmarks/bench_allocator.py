"""Per-step cost of the elevator/TVC allocator against scipy's lsq_linear (bvls), one run.

Usage: .venv/bin/python benchmarks/bench_allocator.py [--steps N] [--seed S]

A 40 Hz sequence of realistic steps (effectiveness from pitch_effectiveness over a range of
dynamic pressure, thrust and nozzle angle; a moment demand that sweeps into saturation) is
allocated by

1. ``PitchAllocator.allocate`` (the full API: input checks, scaling, solve, Allocation),
2. ``solve_box_wls`` alone on the recorded normalised problems (plain Python floats),
3. the same closed form written with numpy 2-element arrays (to show the small-array overhead),
4. ``scipy.optimize.lsq_linear(method="bvls")`` on the stacked form of the same problems,
5. where it is built, the compiled solver (controllers/allocation/_wls.c) on the same problems,
   and the runner's whole allocation step both ways: the Python path of ``runner._apply``
   (``pitch_effectiveness_pair``, ``control_moment``, ``allocate``, the active limits joined)
   against the compiled step's ``apply`` on the same inputs (same bits: the row is checked),

and the microseconds per step, the ratio to lsq_linear and the largest disagreement with it
(normalised variables) are printed. Timings are the best of five passes (one pass for lsq_linear).
"""

from __future__ import annotations

import argparse
import math
import time
from collections import Counter

import numpy as np
from scipy.optimize import lsq_linear

from coordland.controllers.allocation import allocator as allocator_module
from coordland.controllers.allocation.allocator import (
    AllocatorConfig,
    PitchAllocator,
    compiled_step,
    control_moment,
    solve_box_wls,
)
from coordland.controllers.allocation.effectiveness import (
    pitch_effectiveness,
    pitch_effectiveness_pair,
)

DT_S = 0.025  # 40 Hz controller step
# Ce500-like reference geometry (shared/notes/aircraft-and-controllers.md): S = 24.2 m^2,
# cbar = 2.022 m, Cm_de = -1.553; nozzle 20 ft aft of the CG, 0.5 ft below (our assumption).
WING_AREA_FT2 = 24.2 * 10.7639
CHORD_FT = 2.022 / 0.3048
CM_DE_PER_RAD = -1.553


RAW: list[tuple[float, float, float]] = []  # (qbar_psf, thrust_lbs, tvc_deg) of make_steps


def make_steps(n: int, seed: int) -> list[tuple[np.ndarray, float, tuple[float, float]]]:
    """Slowly varying flight condition and demand, with noise; a stretch with no thrust."""
    rng = np.random.default_rng(seed)
    steps = []
    RAW.clear()
    for k in range(n):
        t_s = k * DT_S
        qbar = 80.0 + 30.0 * math.sin(2.0 * math.pi * t_s / 60.0)
        thrust = 0.0 if 0.4 * n <= k < 0.45 * n else 1500.0 + 1000.0 * math.sin(t_s / 7.0)
        tvc_rad = 0.2 * math.sin(2.0 * math.pi * t_s / 13.0)
        b = pitch_effectiveness(
            CM_DE_PER_RAD, qbar, WING_AREA_FT2, CHORD_FT, thrust, 20.0, 0.5, tvc_rad
        )
        v = 0.6 * math.sin(2.0 * math.pi * t_s / 10.0) + float(rng.normal(0.0, 0.005))
        pref = (2.0 * math.sin(2.0 * math.pi * t_s / 30.0), 0.0)
        steps.append((b, v, pref))
        RAW.append((qbar, thrust, math.degrees(tvc_rad)))
    return steps


def normalised_problem(alloc: PitchAllocator, b: np.ndarray, v: float, pref) -> tuple:
    """The normalised problem of the allocator's next step (scaling as in docs/allocation.md)."""
    cfg = alloc.config
    (elo, ehi), (tlo, thi) = cfg.elevator_limits_deg, cfg.tvc_limits_deg
    s1, s2 = (ehi - elo) / 2.0, (thi - tlo) / 2.0
    u1, u2 = alloc.last_deg
    lo1 = max(elo, u1 - cfg.elevator_rate_dps * DT_S)
    hi1 = min(ehi, u1 + cfg.elevator_rate_dps * DT_S)
    lo2 = max(tlo, u2 - cfg.tvc_rate_dps * DT_S)
    hi2 = min(thi, u2 + cfg.tvc_rate_dps * DT_S)
    bt1, bt2 = b[0] * math.radians(s1), b[1] * math.radians(s2)
    beta = math.hypot(bt1, bt2) or 1.0
    prob = (
        cfg.weight_elevator**2,
        cfg.weight_tvc**2,
        pref[0] / s1,
        pref[1] / s2,
        bt1 / beta,
        bt2 / beta,
        v / beta,
        cfg.gamma,
        lo1 / s1,
        hi1 / s1,
        lo2 / s2,
        hi2 / s2,
    )
    return tuple(float(x) for x in prob), (s1, s2)  # plain floats, as the allocator uses


def solve_numpy(a, p, b, v, gamma, lo, hi) -> np.ndarray:
    """The closed form of solve_box_wls with numpy arrays (timing comparison only)."""
    c = b / a
    x = p + c * ((v - b @ p) / (b @ c + 1.0 / gamma))
    if np.all(lo <= x) and np.all(x <= hi):
        return x
    cand = np.empty((4, 2))
    cand[0:2, 0] = lo[0], hi[0]
    cand[2:4, 1] = lo[1], hi[1]
    cand[0:2, 1] = (a[1] * p[1] + gamma * b[1] * (v - b[0] * cand[0:2, 0])) / (
        a[1] + gamma * b[1] ** 2
    )
    cand[2:4, 0] = (a[0] * p[0] + gamma * b[0] * (v - b[1] * cand[2:4, 1])) / (
        a[0] + gamma * b[0] ** 2
    )
    np.clip(cand, lo, hi, out=cand)
    e = cand - cand[0]
    s = cand + cand[0]
    diff = (a * e * (s - 2.0 * p)).sum(axis=1) + gamma * (e @ b) * (s @ b - 2.0 * v)
    return cand[int(np.argmin(diff))]


def oracle(prob) -> np.ndarray:
    a1, a2, p1, p2, b1, b2, v, gamma, lo1, hi1, lo2, hi2 = prob
    sg = math.sqrt(gamma)
    rows = np.array([[sg * b1, sg * b2], [math.sqrt(a1), 0.0], [0.0, math.sqrt(a2)]])
    rhs = np.array([sg * v, math.sqrt(a1) * p1, math.sqrt(a2) * p2])
    return lsq_linear(rows, rhs, bounds=([lo1, lo2], [hi1, hi2]), method="bvls", tol=1e-15).x


def best_of(passes: int, fn) -> float:
    times = []
    for _ in range(passes):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=2)
    args = parser.parse_args()
    n = args.steps
    steps = make_steps(n, args.seed)
    cfg = AllocatorConfig()

    # record the normalised problem of every step (the rate box depends on the state)
    alloc = PitchAllocator(cfg)
    probs, scales, outs = [], [], []
    for b, v, pref in steps:
        prob, s = normalised_problem(alloc, b, v, pref)
        probs.append(prob)
        scales.append(s)
        outs.append(alloc.allocate(b, v, pref, DT_S))
    n_sat = sum(1 for o in outs if o.active_limits)
    by_limit = Counter(name for o in outs for name in o.active_limits)

    def run_api() -> None:
        al = PitchAllocator(cfg)
        for b, v, pref in steps:
            al.allocate(b, v, pref, DT_S)

    def run_solver() -> None:
        for prob in probs:
            solve_box_wls(*prob)

    np_probs = [
        (
            np.array(p[0:2]),
            np.array(p[2:4]),
            np.array(p[4:6]),
            p[6],
            p[7],
            np.array([p[8], p[10]]),
            np.array([p[9], p[11]]),
        )
        for p in probs
    ]

    def run_numpy() -> None:
        for a, p, b, v, g, lo, hi in np_probs:
            solve_numpy(a, p, b, v, g, lo, hi)

    ref = [oracle(p) for p in probs[: min(n, 2000)]]
    t_api = best_of(5, run_api) / n * 1e6
    t_solver = best_of(5, run_solver) / n * 1e6
    t_numpy = best_of(5, run_numpy) / n * 1e6
    m = len(ref)
    t_lsq = best_of(1, lambda: [oracle(p) for p in probs[:m]]) / m * 1e6

    err_api = max(
        max(abs(o.elevator_deg / s[0] - r[0]), abs(o.tvc_deg / s[1] - r[1]))
        for o, s, r in zip(outs[:m], scales[:m], ref, strict=True)
    )
    err_np = max(
        float(np.max(np.abs(solve_numpy(*q) - r))) for q, r in zip(np_probs[:m], ref, strict=True)
    )
    print(
        f"steps: {n} at dt = {DT_S} s; {n_sat} ({100.0 * n_sat / n:.0f} %) on a limit {dict(by_limit)}"
    )
    print(f"PitchAllocator.allocate (full API):  {t_api:8.2f} us/step  ratio {t_lsq / t_api:6.1f}x")
    print(
        f"solve_box_wls (plain floats):        {t_solver:8.2f} us/step  ratio {t_lsq / t_solver:6.1f}x"
    )
    print(
        f"same closed form, numpy arrays:      {t_numpy:8.2f} us/step  ratio {t_lsq / t_numpy:6.1f}x"
    )
    print(f"scipy lsq_linear bvls (stacked):     {t_lsq:8.2f} us/step  (over {m} steps)")
    print(f"max |x - x_lsq| (normalised): API {err_api:.1e}, numpy form {err_np:.1e}")
    kernel = allocator_module._kernel_module
    if kernel is None:
        print(f"compiled allocation: not built ({allocator_module._kernel_problem})")
        return
    t_csolver = best_of(5, lambda: [kernel.solve_box_wls(*p) for p in probs]) / n * 1e6
    print(f"solve_box_wls compiled:              {t_csolver:8.2f} us/step")
    # the runner's step: an increment demand dcm over the last deflections (the SMC's kind)
    z_e = -0.5
    inputs = [
        (k * DT_S, q, t, d, pref[0], pref[1], 0.05 * v)
        for k, ((q, t, d), (_, v, pref)) in enumerate(zip(RAW, steps, strict=True))
    ]

    def runner_python() -> list[tuple]:
        al = PitchAllocator(cfg)
        rows = []
        for t_s, q, t, d, p1, p2, dcm in inputs:
            b = pitch_effectiveness_pair(
                CM_DE_PER_RAD, max(q, 1.0), WING_AREA_FT2, CHORD_FT, max(t, 0.0), 20.0, z_e,
                math.radians(d),
            )  # fmt: skip
            a = al.allocate(b, control_moment(b, *al.last_deg) + dcm, (p1, p2), DT_S)
            rows.append((t_s, False, p1, p2, a.elevator_deg, a.tvc_deg, a.v_demand,
                         a.v_achieved, ",".join(a.active_limits)))  # fmt: skip
        return rows

    def runner_compiled() -> list[tuple]:
        step = compiled_step(PitchAllocator(cfg), CM_DE_PER_RAD, WING_AREA_FT2, CHORD_FT, 20.0, z_e)
        apply = step.apply
        return [apply(t_s, q, t, d, p1, p2, dcm, DT_S) for t_s, q, t, d, p1, p2, dcm in inputs]

    same = runner_python() == runner_compiled()
    t_rp = best_of(5, runner_python) / n * 1e6
    t_rc = best_of(5, runner_compiled) / n * 1e6
    print(
        f"runner's allocation step: Python {t_rp:.2f} us/step, compiled {t_rc:.2f} us/step "
        f"({t_rp / t_rc:.1f}x); same rows: {same}"
    )


if __name__ == "__main__":
    main()
