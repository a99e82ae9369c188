"""Tuning throughput: evaluations per second with 1 and 2 local workers, and what the paper's
full NSGA-II budget (Table 3: 70 x 1000 evaluations) would cost.

    .venv/bin/python benchmarks/bench_tune.py                 # real closed loop (default)
    .venv/bin/python benchmarks/bench_tune.py --duration 60   # shorter flights (say so!)
    .venv/bin/python benchmarks/bench_tune.py --synthetic     # ZDT1 stand-in: machinery only

Both worker counts evaluate the same candidates: one NSGA-II initial population (``--pop``,
seed 1; its first member is the untuned default vector, the rest uniform in the bounds box),
each time through ``coordland.tuning.driver.tune`` with one generation into a fresh temporary
directory, so the figure includes the batch isolation, cache and checkpoint, not just the
flights. The extrapolation assumes (printed with the result): every evaluation costs what the
1-worker mean did here; no cache hits (NSGA-II eliminates duplicate offspring); one Dask
worker thread per core, each as fast as one core here, plus the measured start-up of a Dask
task (a fork of the worker thread's warm zygote, coordland/zygote.py; the fresh interpreter
per task it replaced is printed beside it); and generational NSGA-II, so a generation of 70
evaluations on 64 cores takes ceil(70 / 64) = 2 waves of the slowest evaluation.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from coordland import zygote
from coordland.batch import isolated_call
from coordland.paths import jsbsim_root
from coordland.tuning.config import PAPER_N_GEN, PAPER_POP_SIZE, TuneConfig
from coordland.tuning.driver import tune
from coordland.tuning.evaluate import ClosedLoopEvaluator, EvalJob, Evaluator
from coordland.tuning.space import parameter_space
from coordland.tuning.synthetic import SyntheticEvaluator

CLUSTER_CORES = 64


def start_up_s(controller: str, evaluator: Evaluator) -> tuple[float, float]:
    """(fresh-interpreter, warm-zygote) seconds of a Dask task that fails right after start."""
    space = parameter_space(controller)
    with tempfile.TemporaryDirectory(prefix="bench-tune-") as tmp:
        jobs = [
            EvalJob(controller, tuple(space.default), str(Path(tmp) / "missing.toml"), 1,
                    str(Path(tmp) / f"s{i}.mcap"), str(space.base_params))
            for i in range(4)
        ]  # fmt: skip
        t0 = time.perf_counter()
        for i in range(2):
            isolated_call(evaluator, jobs[i], i, 120.0)
        fresh = (time.perf_counter() - t0) / 2
        zygote.isolated_call(evaluator, jobs[2], 2, 120.0)  # starts this thread's zygote
        t0 = time.perf_counter()
        zygote.isolated_call(evaluator, jobs[3], 3, 120.0)
        warm = time.perf_counter() - t0
    return fresh, warm


def measure(
    config: TuneConfig, evaluator: Evaluator, workers: int
) -> tuple[float, float, list[str]]:
    """(wall s, evaluation s as timed by the dispatcher, end reasons) of one generation."""
    with tempfile.TemporaryDirectory(prefix="bench-tune-") as tmp:
        t0 = time.perf_counter()
        result = tune(config, Path(tmp) / "run", evaluate=evaluator, workers=workers, progress=None)
        wall = time.perf_counter() - t0
        rows = [json.loads(r) for r in (Path(tmp) / "run" / "cache.jsonl").read_text().splitlines()]
        reasons = [r["end_reason"] if r["ok"] else "failed" for r in rows]
    return wall, result.history[0].elapsed_s, reasons


def _cpu_s() -> float:
    t = os.times()  # this process and its waited-for children (the log writer's process)
    return t.user + t.system + t.children_user + t.children_system


def metrics_share(config: TuneConfig) -> tuple[float, float, float, float]:
    """(flight wall s, flight CPU s, metrics-read wall s, metrics-read CPU s) of one
    evaluation of the default candidate, flown in this process as an evaluation flies (the log
    written in the same process), the log read back from disk."""
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.metrics import MetricsConfig, metrics_from_file
    from coordland.runner import RunOptions, run_scenario
    from coordland.scenario import load_scenario
    from coordland.tuning.evaluate import FAIL_G

    scenario = load_scenario(config.scenario, jsbsim_root() / "scripts")
    make = controller_factory(config.controller, ControllerOptions())
    with tempfile.TemporaryDirectory(prefix="bench-tune-") as tmp:
        out = Path(tmp) / "one.mcap"
        w0, c0 = time.perf_counter(), _cpu_s()
        run_scenario(
            scenario, make, config.controller,
            RunOptions(out, duration_s=config.duration_s, log_in_process=True),
        )  # fmt: skip
        w1, c1 = time.perf_counter(), _cpu_s()
        metrics_from_file(out, MetricsConfig(undefined_g=FAIL_G))
        w2, c2 = time.perf_counter(), _cpu_s()
    return w1 - w0, c1 - c0, w2 - w1, c2 - c1


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pop", type=int, default=4, help="evaluations per measurement (4)")
    parser.add_argument(
        "--duration", type=float, default=None, help="flight time limit override (s)"
    )
    parser.add_argument("--synthetic", action="store_true", help="ZDT1 stand-in, no flights")
    parser.add_argument("--controller", default="smc", choices=("smc", "fuzzy"))
    args = parser.parse_args()

    root = jsbsim_root()
    scenario = root / "scripts" / "three_ship.toml"
    config = TuneConfig(
        args.controller, scenario, seed=1, pop_size=args.pop, n_gen=1, duration_s=args.duration
    )
    space = parameter_space(args.controller)
    evaluator: Evaluator
    if args.synthetic:
        evaluator = SyntheticEvaluator(tuple(space.lower), tuple(space.upper))
        label = "SYNTHETIC evaluator (ZDT1 of the vector, fake log; no flight): machinery only"
    else:
        evaluator = ClosedLoopEvaluator()
        limit = (
            f"{args.duration:g} s time limit (SHORTENED)"
            if args.duration
            else "the scenario's own time limit"
        )
        label = f"real closed loop: {scenario.name}, 3 vehicles, {args.controller}, {limit}"
    print(f"bench_tune: {label}")
    print(f"  {args.pop} candidates: the NSGA-II initial population of seed 1 (member 0 = default)")
    print(
        f"  python {sys.version.split()[0]}, {time.strftime('%Y-%m-%d %H:%M')}, load average "
        f"{os.getloadavg()[0]:.1f} ({os.cpu_count()} cores)"
    )

    if not args.synthetic:
        shares = [metrics_share(config) for _ in range(2)]
        fw, fc, mw, mc = min(shares, key=lambda x: x[0])
        print(
            f"  one evaluation in this process: flight {fw:.2f} s ({fc:.2f} s CPU), metrics read "
            f"{mw:.2f} s ({mc:.2f} s CPU) = {100 * mw / fw:.0f} % of the flight "
            f"({100 * mc / fc:.0f} % by CPU; target <= 10 %)"
        )
    per_eval: dict[int, float] = {}
    for workers in (1, 2):
        wall, eval_s, reasons = measure(config, evaluator, workers)
        rate = args.pop / eval_s
        per_eval[workers] = eval_s / args.pop
        print(
            f"workers={workers}: {args.pop} evaluations in {eval_s:.1f} s (tune wall {wall:.1f} s)"
            f" -> {rate:.3f} eval/s, {eval_s / args.pop * workers:.2f} s per evaluation per worker"
        )
        if workers == 1:
            counts = Counter(reasons)
            print(f"  end reasons: {', '.join(f'{k} x{v}' for k, v in sorted(counts.items()))}")
    print(f"  speed-up with 2 workers: {per_eval[1] / per_eval[2]:.2f}")

    # start-up of one Dask task: an evaluation that fails at once (no such scenario) after its
    # imports; through a fresh interpreter per task (the old way) and through the worker
    # thread's warm zygote (coordland/zygote.py, what _run_dask submits now)
    fresh_s, startup_s = start_up_s(args.controller, evaluator)
    print(
        f"  Dask task start-up: fresh interpreter {fresh_s:.2f} s, reused zygote {startup_s:.3f} s"
    )

    print(f"  load average at the end: {os.getloadavg()[0]:.1f}")
    budget = PAPER_POP_SIZE * PAPER_N_GEN
    t_eval = per_eval[1]
    one_core_s = budget * t_eval
    waves = math.ceil(PAPER_POP_SIZE / CLUSTER_CORES)
    cluster_s = PAPER_N_GEN * waves * (t_eval + startup_s)
    print(f"paper budget (Table 3): {PAPER_POP_SIZE} x {PAPER_N_GEN} = {budget} evaluations")
    print(
        f"  one core: {budget} x {t_eval:.2f} s = {one_core_s / 3600:.1f} h ({one_core_s / 86400:.1f} days)"
    )
    print(
        f"  {CLUSTER_CORES}-core Dask cluster: {PAPER_N_GEN} generations x {waves} waves x "
        f"({t_eval:.2f} s + {startup_s:.3f} s task start-up) = {cluster_s / 3600:.1f} h"
    )
    print(
        "  assumptions: every evaluation as long as the 1-worker mean here; no cache hits; one "
        "Dask thread per core as fast as one core here; generational NSGA-II (a generation "
        f"waits for its slowest evaluation; {PAPER_POP_SIZE} on {CLUSTER_CORES} cores = {waves} waves)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
