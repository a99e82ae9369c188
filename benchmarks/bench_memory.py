"""Peak memory of one ``coordland run`` and of a 2-worker ``coordland mc`` batch, and whether a
batch's memory grows with its number of runs.

Each command runs as a process of its own; every 50 ms the resident set sizes of it and all its
descendants (the log writer's process, every batch child, the forkserver) are summed (psutil),
and the largest sum is the peak. Shared pages count once per process, so the sum overstates
what the machine needs; the largest single process is printed beside it. A batch of ``--runs``
and one of twice as many are compared: with results streamed to disk the peak should not grow.
``--series 10,40,100`` adds 2-worker campaigns of that many short runs (``--series-duration-s``
simulated seconds each, a campaign file with ``duration_s``), to see whether a long campaign's
memory grows with its number of runs without flying a long one.

    .venv/bin/python benchmarks/bench_memory.py [--runs 2] [--controller baseline]
                                                [--series 10,40,100] [--series-duration-s 10]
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


def peak_rss(cmd: list[str]) -> tuple[float, int, int]:
    """(wall s, peak summed RSS, peak single-process RSS) in bytes; the command must succeed."""
    t0 = time.perf_counter()
    popen = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    root = psutil.Process(popen.pid)
    peaks = [0, 0]
    done = threading.Event()

    def sample() -> None:
        while not done.is_set():
            sizes = []
            try:
                procs = [root, *root.children(recursive=True)]
            except psutil.Error:
                procs = []
            for p in procs:
                try:
                    sizes.append(p.memory_info().rss)
                except psutil.Error:  # ended between the listing and the reading
                    pass
            if sizes:
                peaks[0] = max(peaks[0], sum(sizes))
                peaks[1] = max(peaks[1], max(sizes))
            done.wait(0.05)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    _, err = popen.communicate()
    done.set()
    sampler.join()
    if popen.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({popen.returncode}): {err.decode()[-800:]}")
    return time.perf_counter() - t0, peaks[0], peaks[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2, help="runs of the smaller batch (2)")
    ap.add_argument("--controller", default="baseline")
    ap.add_argument("--series", default="", help="short-run campaign sizes, e.g. 10,40,100")
    ap.add_argument("--series-duration-s", type=float, default=10.0)
    ap.add_argument("--skip-full", action="store_true", help="only the --series campaigns")
    args = ap.parse_args()
    mib = 2**20
    with tempfile.TemporaryDirectory(prefix="bench-memory-") as tmp:
        for runs in [int(n) for n in args.series.split(",") if n]:
            campaign = Path(tmp) / f"series{runs}.toml"
            campaign.write_text(
                f'[campaign]\nscenario = "three_ship"\ncontrollers = ["{args.controller}"]\n'
                f"runs = {runs}\nseed = 4\nduration_s = {args.series_duration_s}\n"
            )
            wall, total, single = peak_rss(
                [*COORDLAND, "mc", "--campaign", str(campaign), "--workers", "2",
                 "--out", f"{tmp}/series{runs}", "--no-progress"]
            )  # fmt: skip
            print(
                f"  `coordland mc` {runs} runs of {args.series_duration_s:g} s, 2 workers: "
                f"{wall:.1f} s, peak RSS {total / mib:.0f} MiB summed (largest process "
                f"{single / mib:.0f} MiB)",
                flush=True,
            )
        if args.skip_full:
            return
        wall, total, single = peak_rss(
            [*COORDLAND, "run", "--controller", args.controller, "--out", f"{tmp}/run",
             "--no-progress"]
        )  # fmt: skip
        print(
            f"bench_memory: one `coordland run` ({args.controller}, default scenario): "
            f"{wall:.1f} s, peak RSS {total / mib:.0f} MiB summed over its processes "
            f"(largest process {single / mib:.0f} MiB)"
        )
        for runs in (args.runs, 2 * args.runs):
            wall, total, single = peak_rss(
                [*COORDLAND, "mc", "--runs", str(runs), "--controller", args.controller,
                 "--workers", "2", "--out", f"{tmp}/mc{runs}", "--no-progress"]
            )  # fmt: skip
            print(
                f"  `coordland mc --runs {runs} --workers 2`: {wall:.1f} s, peak RSS "
                f"{total / mib:.0f} MiB summed (largest process {single / mib:.0f} MiB)"
            )


if __name__ == "__main__":
    main()
