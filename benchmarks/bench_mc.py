"""Monte Carlo throughput: vehicle landings per second per worker, and 1 -> 2 worker scaling.

    .venv/bin/python benchmarks/bench_mc.py                  # 4 runs x baseline, full flights
    .venv/bin/python benchmarks/bench_mc.py --runs 6 --rounds 2 --controller smc

Each measurement is a whole ``run_campaign`` (isolated processes, logs, scoring from each log,
table, summary and figures) into a fresh temporary folder, on the same draws (wind 0-15 kt,
Milspec severity 3). The 1- and 2-worker campaigns are interleaved ``--rounds`` times and the
best wall time of each is kept, so both see the same machine load. The scaling efficiency is
(landings/s with 2 workers) / (2 x landings/s with 1 worker); 1.0 is linear. On a shared
machine the figure says what this machine gave, not what the code can do.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from coordland.montecarlo import CampaignSpec, Distribution, run_campaign


def measure(spec: CampaignSpec, workers: int) -> tuple[float, int, int]:
    """(wall s, vehicle flights, landings) of one campaign."""
    with tempfile.TemporaryDirectory(prefix="bench-mc-") as tmp:
        t0 = time.perf_counter()
        result = run_campaign(spec, Path(tmp) / "mc", workers=workers, progress=False)
        wall = time.perf_counter() - t0
        lr = result.summary["controllers"][spec.controllers[0]]["landing_rate"]
    return wall, int(lr["flights"]), int(lr["landed"])


def main() -> int:
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--runs", type=int, default=4, help="runs per campaign (4)")
    parser.add_argument("--rounds", type=int, default=1, help="interleaved repetitions (1)")
    parser.add_argument("--controller", default="baseline")
    args = parser.parse_args()
    spec = CampaignSpec("three_ship", (args.controller,), runs=args.runs, seed=21, dispersions={
        "wind_kts": Distribution.uniform(0, 15), "wind_from_deg": Distribution.uniform(0, 360),
        "turbulence_severity": 3})  # fmt: skip
    best: dict[int, float] = {}
    flights = landings = 0
    for r in range(args.rounds):
        for w in (1, 2):
            wall, flights, landings = measure(spec, w)
            best[w] = min(best.get(w, float("inf")), wall)
            print(
                f"round {r + 1}: {w} worker(s): {wall:.1f} s, {landings}/{flights} landed",
                file=sys.stderr,
            )
    per_worker_1 = flights / best[1]
    rate_2 = flights / best[2]
    print(f"machine: {os.cpu_count()} cores, shared with other work (load average "
          f"{os.getloadavg()[0]:.1f}); {args.runs} runs x 3 vehicles, {args.controller}")  # fmt: skip
    print(f"1 worker : {per_worker_1:.3f} vehicle landings/s ({best[1] / args.runs:.2f} s per run)")
    print(f"2 workers: {rate_2:.3f} vehicle landings/s, {rate_2 / 2:.3f} per worker")
    print(
        f"scaling 1 -> 2 workers: {rate_2 / per_worker_1:.2f}x, efficiency {rate_2 / (2 * per_worker_1):.2f} (1.0 = linear)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
