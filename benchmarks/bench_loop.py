"""Cost of the closed loop, per controller, against stepping the three bare FGFDMExec.

What is compared (issue 11), for each controller, within this one run:

* **loop**: ``coordland run`` of the default coordinated scenario (three vehicles, logging on)
  flown to its end (the whole mission: approach, flare, touchdown, roll-out until every vehicle
  has slowed below 40 kt), minus the same run stopped after ``--short-s`` simulated seconds.
  The difference cancels the start-up (loading, trimming, the log's header and footer), so what
  remains is the cost of the simulated seconds in between.
* **bare**: the three FGFDMExec of the shipped approach scripts (``scripts/approach_a*.xml``,
  loaded and trimmed as the runner does, outside the timing), stepped in lockstep over the same
  window: each from ``--short-s`` to the time its vehicle ended in the loop's long run. Only
  ``fdm.run()`` is timed.

The ratio loop / bare is what to read, not the seconds: the two sides are interleaved (per
repeat: long, short, bare for every controller in turn), the ratio of each repeat is taken from
its three adjacent measurements and the median over ``--repeats`` is printed (with the ratio of
the best times beside it), so a machine shared with other work changes both sides alike. CPU-time ratios are
printed too: CPU of this process plus its waited-for children, so the log writer's process
(coordland/log/background.py) counts; they differ from the wall-clock ones by the work that runs
beside the stepping process rather than in it. "own cpu" is the stepping process's CPU alone.
The load average at the start and the end is printed: read the ratios beside it.
Target (issue 11): every ratio <= 1.5, and rmnc-mimetic's loop <= 2x plain rmnc's.

    .venv/bin/python benchmarks/bench_loop.py [--repeats 3] [--short-s 20]
                                              [--controllers baseline,smc,fuzzy,rmnc,rmnc-mimetic]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from coordland.controllers.registry import CONTROLLERS, ControllerOptions, controller_factory
from coordland.log.reader import read_run
from coordland.paths import REPO_ROOT
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import Scenario, load_scenario, resolve_scenario_path

jsbsim.FGJSBBase().debug_lvl = 0

DEFAULT_CONTROLLERS = ("baseline", "smc", "fuzzy", "rmnc", "rmnc-mimetic")


@dataclass(frozen=True, slots=True)
class Timing:
    wall_s: float
    cpu_s: float  # this process and its waited-for children
    own_cpu_s: float  # this process only (the stepping process)


def cpu_s() -> tuple[float, float]:
    """CPU seconds of this process and its waited-for children (the log writer's child), and
    of this process alone."""
    t = os.times()
    own = t.user + t.system
    return own + t.children_user + t.children_system, own


def _timed(fn) -> tuple[Timing, object]:
    w0, (c0, o0) = time.perf_counter(), cpu_s()
    value = fn()
    c1, o1 = cpu_s()
    return Timing(time.perf_counter() - w0, c1 - c0, o1 - o0), value


def loop_run(
    scenario: Scenario, controller: str, duration_s: float | None, out: Path
) -> tuple[Timing, dict[str, float], float]:
    """(time of the whole ``run_scenario`` call, per-vehicle end time, simulated end time)."""
    make = controller_factory(controller, ControllerOptions())
    timing, result = _timed(
        lambda: run_scenario(scenario, make, controller, RunOptions(out, duration_s=duration_s))
    )
    events = read_run(out).events
    ends: dict[str, float] = {}
    for v in (spec.name for spec in scenario.vehicles):
        rows = events[(events["vehicle"] == v) & events["text"].str.startswith("end: ")]
        ends[v] = float(rows["t_s"].iloc[0]) if len(rows) else result.sim_time_s  # type: ignore[attr-defined]
    return timing, ends, result.sim_time_s  # type: ignore[attr-defined]


@contextlib.contextmanager
def quiet_stdout():
    """JSBSim's script event notices go to the C-level stdout; keep the report readable."""
    sys.stdout.flush()
    saved, devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def bare_steps(scenario: Scenario, start_s: float, ends_s: dict[str, float]) -> Timing:
    """Step the bare FGFDMExec from ``start_s`` to each vehicle's end time; only stepping timed."""
    fdms = []
    for spec in scenario.vehicles:
        fdm = jsbsim.FGFDMExec(str(REPO_ROOT), None)
        fdm.set_debug_level(0)
        assert fdm.load_script(str(spec.script)), spec.script
        fdm.run_ic()
        fdm.do_trim(1)
        fdms.append(fdm)
    rate = scenario.fdm_rate_hz
    k0 = int(round(start_s * rate))
    for _ in range(k0):
        for fdm in fdms:
            fdm.run()
    stops = [int(round(ends_s[spec.name] * rate)) for spec in scenario.vehicles]
    k_end = max(stops)
    runs = [fdm.run for fdm in fdms]

    def step() -> None:
        active = list(zip(stops, runs, strict=True))
        for k in range(k0, k_end):
            if any(stop <= k for stop, _ in active):
                active = [(stop, run) for stop, run in active if stop > k]
            for _, run in active:
                run()

    return _timed(step)[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--short-s", type=float, default=20.0)
    ap.add_argument("--controllers", default=",".join(DEFAULT_CONTROLLERS))
    args = ap.parse_args()
    controllers = [c for c in args.controllers.split(",") if c]
    unknown = [c for c in controllers if c not in CONTROLLERS]
    if unknown:
        raise SystemExit(f"unknown controller(s) {unknown}; valid: {', '.join(CONTROLLERS)}")
    scripts = REPO_ROOT / "scripts"
    scenario = load_scenario(resolve_scenario_path(None, scripts), scripts)
    load_start = os.getloadavg()[0]
    rows: dict[str, list[tuple[Timing, Timing, Timing]]] = {c: [] for c in controllers}
    span_s: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="bench-loop-") as tmp:
        for r in range(args.repeats):
            for c in controllers:
                long_t, ends, sim_end = loop_run(
                    scenario, c, None, Path(tmp) / f"{c}_{r}_long.mcap"
                )
                short_t, _, _ = loop_run(
                    scenario, c, args.short_s, Path(tmp) / f"{c}_{r}_short.mcap"
                )
                with quiet_stdout():
                    bare_t = bare_steps(scenario, args.short_s, ends)
                rows[c].append((long_t, short_t, bare_t))
                span_s[c] = sim_end - args.short_s
                print(
                    f"  repeat {r + 1}/{args.repeats} {c:13s} long {long_t.wall_s:6.2f} s "
                    f"({long_t.cpu_s:6.2f} CPU), short {short_t.wall_s:5.2f} s "
                    f"({short_t.cpu_s:5.2f}), bare {bare_t.wall_s:5.2f} s ({bare_t.cpu_s:5.2f})",
                    flush=True,
                )
    print(
        f"\nbench_loop: default scenario, 3 vehicles, logging on; window {args.short_s:g} s .. end "
        f"of mission; {args.repeats} interleaved repeats; load average {load_start:.1f} at the "
        f"start, {os.getloadavg()[0]:.1f} at the end ({os.cpu_count()} cores)"
    )
    print(
        "ratio: median over the repeats of (long - short) / bare, each repeat's three runs "
        "adjacent in time; best: (best long - best short) / best bare"
    )
    print(
        f"{'controller':13s} {'window s':>8s} {'bare ms/s':>9s} {'loop ms/s':>9s} "
        f"{'ratio':>6s} {'best':>6s} {'cpu ratio':>9s} {'own cpu':>8s}"
    )
    loop_ms: dict[str, float] = {}
    for c in controllers:
        span = span_s[c]
        wall = [(lt.wall_s - st.wall_s) / bt.wall_s for lt, st, bt in rows[c]]
        cpu = [(lt.cpu_s - st.cpu_s) / bt.cpu_s for lt, st, bt in rows[c]]
        own = [(lt.own_cpu_s - st.own_cpu_s) / bt.own_cpu_s for lt, st, bt in rows[c]]
        loop_w = statistics.median(lt.wall_s - st.wall_s for lt, st, _ in rows[c])
        bare_w = statistics.median(bt.wall_s for _, _, bt in rows[c])
        best = (
            min(lt.wall_s for lt, _, _ in rows[c]) - min(st.wall_s for _, st, _ in rows[c])
        ) / min(bt.wall_s for _, _, bt in rows[c])
        loop_ms[c] = 1e3 * loop_w / span
        print(
            f"{c:13s} {span:8.1f} {1e3 * bare_w / span:9.2f} {loop_ms[c]:9.2f} "
            f"{statistics.median(wall):6.2f} {best:6.2f} {statistics.median(cpu):9.2f} "
            f"{statistics.median(own):8.2f}"
        )
    if "rmnc" in loop_ms and "rmnc-mimetic" in loop_ms:
        print(
            f"rmnc-mimetic / rmnc loop cost: {loop_ms['rmnc-mimetic'] / loop_ms['rmnc']:.2f} "
            "(target <= 2)"
        )
    print("targets: ratio <= 1.5 for every controller (issue 11)")


if __name__ == "__main__":
    main()
