"""Cost and mimic error of the online mimetic learner on logged teacher flights, per schedule.

The ``rmnc-mimetic`` controller feeds ``MimeticLearner.step`` the three errors and the fuzzy
teacher's two outputs at every 40 Hz step of every vehicle. This replays exactly that stream
from a log of the default coordinated scenario flown by the ``fuzzy`` controller (flown here
into a temporary folder unless ``--log`` names one): the airborne steps of each vehicle, in
order, through a fresh learner per vehicle with the controller's settings
(``MimeticSettings``), once per schedule. The replay is open loop (the teacher flies the logged
trajectory even after the network would have taken command), so it measures the learner, not
the closed loop. One BLAS thread, as in ``coordland run``.

Per schedule it prints the learner's CPU per step (amortised over every step), the share of
the due update rounds that ran (the others were skipped: ``skip_below_frac``), the median of a
step with a round, the a-priori mimic error figure (``error_frac``: max over the outputs of the
RMS of teacher - network over the last 40 steps, divided by the 40 deg range) as median and 95th
percentile over the steps after the first 10 s of each vehicle, and when each vehicle's network
took command (hand-over rule as in the controller: below 2 % for 10 s) and how many times the
networks handed command back (error above 4 %).

    .venv/bin/python benchmarks/bench_mimetic.py [--log RUN.mcap]
        [--schedules 20x400x1x0.5x0,20x800x2x0.1,...]  # update_every x window x
                                        # lm_iterations [x mu_dec [x skip_below_frac]]
"""

from __future__ import annotations

import argparse
import math
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from coordland.blas import single_blas_thread
from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.controllers.rmnc.controller import MimeticSettings
from coordland.controllers.rmnc.mimetic import MimeticLearner
from coordland.controllers.rmnc.network import RoughNetConfig
from coordland.log.reader import read_topic
from coordland.paths import REPO_ROOT
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import load_scenario, resolve_scenario_path

VEHICLES = ("a1", "a2", "a3")
DT_S = 1.0 / 40.0
SKIP_S = 10.0  # the error statistics start after this much of each vehicle's flight


def teacher_log(out: Path) -> Path:
    scripts = REPO_ROOT / "scripts"
    scenario = load_scenario(resolve_scenario_path(None, scripts), scripts)
    make = controller_factory("fuzzy", ControllerOptions())
    path = out / "teacher.mcap"
    run_scenario(scenario, make, "fuzzy", RunOptions(path))
    return path


def streams(log: Path) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Per vehicle: (t_s, x (n, 3), u_teacher (n, 2)) of the airborne steps."""
    out = {}
    for v in VEHICLES:
        d = read_topic(log, f"/{v}/controller")
        d = d[~d["on_ground"].astype(bool)]
        x = d[["e_alpha_deg", "e_gamma_deg", "e_hdot_fps"]].to_numpy(dtype=float)
        u = d[["u_tvc_deg", "u_elevator_deg"]].to_numpy(dtype=float)
        out[v] = (d["t_s"].to_numpy(dtype=float), x, u)
    return out


def replay(
    data,
    update_every: int,
    window: int,
    lm_iterations: int,
    mu_dec: float,
    skip: float,
    seed: int = 2,
):  # type: ignore[no-untyped-def]
    s = MimeticSettings()
    cpu: list[float] = []
    upd: list[float] = []
    errs: list[float] = []
    handover: dict[str, float | None] = {}
    handbacks = 0
    due = 0
    for v, (t, x, u) in data.items():
        ml = MimeticLearner(
            RoughNetConfig(n_hidden=s.n_hidden), window=window, update_every=update_every,
            threshold_rms_frac=s.threshold_rms_frac, hold_s=s.hold_s,
            lm_iterations=lm_iterations, mu_dec=mu_dec, skip_below_frac=skip, seed=seed,
        )  # fmt: skip
        xs, us = x.tolist(), u.tolist()
        first = None
        n_upd = 0
        for k in range(len(xs)):
            c0 = time.process_time()
            st = ml.step(t[k], xs[k], us[k])
            dt = time.process_time() - c0
            cpu.append(dt)
            if st.n_updates > n_upd:
                upd.append(dt)
            n_upd = st.n_updates
            if t[k] - t[0] >= SKIP_S and st.error_frac == st.error_frac:
                errs.append(st.error_frac)
            if first is None and st.in_command:
                first = t[k]
        handover[v] = first
        handbacks += ml.n_handbacks
        due += len(xs) // update_every
    return cpu, upd, errs, handover, handbacks, len(upd) / max(due, 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--log", type=Path, default=None, help="a fuzzy run of the default scenario")
    s = MimeticSettings()
    ap.add_argument(
        "--schedules",
        default=f"{s.update_every}x{s.window}x{s.lm_iterations}x{s.mu_dec:g}x{s.skip_below_frac:g}",
        help="comma-separated update_every x window x lm_iterations x mu_dec x skip_below_frac",
    )
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-mimetic-") as tmp:
        log = args.log if args.log is not None else teacher_log(Path(tmp))
        data = streams(log)
    n = sum(len(t) for t, _, _ in data.values())
    print(
        f"teacher: {log if args.log else 'fuzzy run of the default scenario'}; {n} airborne steps"
    )
    print(
        f"{'schedule':>20s} {'us/step':>8s} {'rounds %':>8s} {'update ms':>9s} {'err p50 %':>10s} "
        f"{'err p95 %':>10s} {'err max %':>10s} {'backs':>5s}  hand-over t_s (a1, a2, a3)"
    )
    for sched in args.schedules.split(","):
        parts = sched.split("x")
        every, window, iters = (int(v) for v in parts[:3])
        mu_dec = float(parts[3]) if len(parts) > 3 else s.mu_dec
        skip = float(parts[4]) if len(parts) > 4 else s.skip_below_frac
        with single_blas_thread():  # as the runner flies (coordland/blas.py)
            cpu, upd, errs, ho, backs, run_frac = replay(data, every, window, iters, mu_dec, skip)
        p50, p95, top = np.percentile(errs, [50, 95, 100]) * 100
        hos = ", ".join("-" if ho[v] is None else f"{ho[v]:.1f}" for v in VEHICLES)
        print(
            f"{sched:>20s} {1e6 * statistics.fmean(cpu):8.1f} {100 * run_frac:8.1f} {1e3 * statistics.median(upd) if upd else math.nan:9.2f} "
            f"{p50:10.5f} {p95:10.5f} {top:10.5f} {backs:5d}  {hos}"
        )


if __name__ == "__main__":
    main()
