"""Monte Carlo throughput and memory: landings per second per worker with 1 and 2 workers, the
scaling between them, and the peak memory of one run and of a 2-worker batch.

Everything goes through the command line a user types (``coordland run`` and ``coordland mc``,
each a process of its own), so the figures include process start-up, isolation, scoring and the
outputs. The two worker counts are interleaved (``--repeats`` rounds of 1 then 2 workers) and
the best round of each is kept; the machine may be shared, so read the scaling with that in
mind (with other work on the cores, 2 workers cannot scale as on an idle machine). Peak memory
is the largest sum of the resident set sizes of the process and all its descendants, sampled
every 50 ms (psutil), so the log writer's process and every batch child count.

    .venv/bin/python benchmarks/bench_mc.py [--runs 4] [--repeats 2] [--controller baseline]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil

COORDLAND = [sys.executable, "-m", "coordland.cli"]


def tree_rss_bytes(proc: psutil.Process) -> int:
    total = 0
    for p in [proc, *proc.children(recursive=True)]:
        try:
            total += p.memory_info().rss
        except psutil.Error:  # ended between the listing and the reading
            pass
    return total


def timed(cmd: list[str]) -> tuple[float, int]:
    """(wall seconds, peak tree RSS in bytes) of one command; it must succeed."""
    t0 = time.perf_counter()
    popen = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    proc = psutil.Process(popen.pid)
    peak = [0]
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            try:
                peak[0] = max(peak[0], tree_rss_bytes(proc))
            except psutil.Error:
                pass
            done.wait(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    _, err = popen.communicate()
    done.set()
    sampler.join()
    wall = time.perf_counter() - t0
    if popen.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({popen.returncode}): {err.decode()[-800:]}")
    return wall, peak[0]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=4, help="landings per batch (4)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--controller", default="baseline")
    args = ap.parse_args()
    best: dict[int, float] = {}
    peak_batch: dict[int, int] = {}
    with tempfile.TemporaryDirectory(prefix="bench-mc-") as tmp:
        run_s, run_rss = timed(
            [*COORDLAND, "run", "--controller", args.controller, "--out", f"{tmp}/one",
             "--no-progress"]
        )  # fmt: skip
        for r in range(args.repeats):
            for workers in (1, 2):
                wall, rss = timed(
                    [*COORDLAND, "mc", "--runs", str(args.runs), "--controller", args.controller,
                     "--workers", str(workers), "--out", f"{tmp}/mc_{r}_{workers}",
                     "--no-progress"]
                )  # fmt: skip
                best[workers] = min(wall, best.get(workers, wall))
                peak_batch[workers] = max(rss, peak_batch.get(workers, 0))
                print(f"  round {r + 1}: {workers} worker(s) {wall:6.1f} s", flush=True)
        csv = Path(tmp) / "mc_0_1" / "mc_runs.csv"
        rows = csv.read_text().count("\n") - 1 if csv.exists() else -1
    print(
        f"bench_mc: {args.runs} landings of the default scenario per batch, controller "
        f"{args.controller}, best of {args.repeats} interleaved rounds"
    )
    for workers in (1, 2):
        rate = args.runs / best[workers]
        print(
            f"  {workers} worker(s): {best[workers]:6.1f} s -> {rate:.3f} landings/s, "
            f"{rate / workers:.3f} per worker; peak RSS of the batch "
            f"{peak_batch[workers] / 2**20:.0f} MiB"
        )
    scaling = (best[1] / best[2]) / 2.0
    print(f"  scaling 1 -> 2 workers: {scaling:.2f} of linear (target >= 0.9)")
    print(f"  one `coordland run`: {run_s:.1f} s, peak RSS {run_rss / 2**20:.0f} MiB")
    print(f"  (mc_runs.csv of the first 1-worker batch: {rows} rows)")


if __name__ == "__main__":
    main()
