"""The metrics read of one tuning evaluation's log against its flight (issue 11, target 3: the
read costs <= 10 % of the flight).

    .venv/bin/python benchmarks/bench_read.py                     # fuzzy, full mission
    .venv/bin/python benchmarks/bench_read.py --controller smc --repeats 9
    .venv/bin/python benchmarks/bench_read.py --log runs/x.mcap  # an existing log, no flight

Flies the default scenario's full mission once as a tuning evaluation flies it (the log written
in this process, ``RunOptions.log_in_process``), then reads the log back ``--repeats`` times
with the compiled reader (coordland/log/_logread.c) and with the Python reader beside it,
interleaved: ``read_run(commands=False)`` (what the metrics read) and ``metrics_from_file``
(read plus metrics, what an evaluation pays). Prints the best CPU time of each (this process's
user + system; the file is in the page cache after the first read), the ratio of the two
readers, and each as a share of the flight's CPU time and wall time, with the load average.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.log import reader
from coordland.metrics import metrics_from_file
from coordland.paths import jsbsim_root
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import load_scenario


def _cpu_s() -> float:
    return time.process_time()  # this process, user + system (os.times() ticks only 10 ms)


def fly(controller: str, out: Path) -> tuple[float, float]:
    """(wall s, CPU s) of one full mission of the default scenario, logged in this process."""
    scripts = jsbsim_root() / "scripts"
    scenario = load_scenario(scripts / "three_ship.toml", scripts)
    make = controller_factory(controller, ControllerOptions())
    w0, c0 = time.perf_counter(), _cpu_s()
    run_scenario(scenario, make, controller, RunOptions(out, log_in_process=True))
    return time.perf_counter() - w0, _cpu_s() - c0


def best_cpu(work: Callable[[], object], kernel: object, best: float) -> float:
    reader._kernel_module = kernel
    c0 = _cpu_s()
    work()
    return min(best, _cpu_s() - c0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="fuzzy")
    parser.add_argument("--repeats", type=int, default=7, help="reads per reader (7)")
    parser.add_argument("--log", type=Path, default=None, help="read this log; no flight")
    args = parser.parse_args()
    compiled_kernel = reader._kernel_module
    if compiled_kernel is None:
        print(f"bench_read: the compiled reader is {reader._kernel_problem}; nothing to compare")
        return 1
    warnings.filterwarnings("ignore", "coordland: the compiled run-log reader")  # on purpose
    load0 = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench-read-") as tmp:
        path = args.log or Path(tmp) / "one.mcap"
        flight = None if args.log else fly(args.controller, path)
        size_mb = path.stat().st_size / 1e6
        read = {"compiled": 9e9, "python": 9e9}
        scored = dict(read)
        for _ in range(args.repeats):
            for name, kernel in (("python", None), ("compiled", compiled_kernel)):
                read[name] = best_cpu(
                    lambda: reader.read_run(path, commands=False), kernel, read[name]
                )
                scored[name] = best_cpu(lambda: metrics_from_file(path), kernel, scored[name])
        reader._kernel_module = compiled_kernel
    load1 = os.getloadavg()
    what = f"{path.name}" if args.log else f"a full {args.controller} mission of three_ship"
    print(f"bench_read: {what}, {size_mb:.1f} MB; best of {args.repeats} (CPU s)")
    if flight is not None:
        print(f"  flight: {flight[0]:.2f} s wall, {flight[1]:.2f} s CPU (log in process)")
    for label, table in (("read_run(commands=False)", read), ("metrics_from_file", scored)):
        line = f"  {label:25s} python {table['python']:.3f}  compiled {table['compiled']:.3f}"
        line += f"  ({table['python'] / table['compiled']:.2f}x)"
        if flight is not None:
            line += f"  = {100 * table['compiled'] / flight[1]:.1f} % of the flight's CPU"
            line += f", {100 * table['compiled'] / flight[0]:.1f} % of its wall time"
        print(line)
    print(f"  load average {load0[0]:.2f} at the start, {load1[0]:.2f} at the end")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
