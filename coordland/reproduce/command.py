"""``coordland reproduce``: argparse glue for :mod:`coordland.reproduce.pipeline`.

For coordland/cli.py::

    from coordland.reproduce.command import add_reproduce_arguments, reproduce_from_args
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from coordland.argtypes import positive_int
from coordland.reproduce.budget import BUDGETS, budget


def add_reproduce_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", default=Path("runs/reproduce"), type=Path, metavar="DIR",
        help="directory the command writes into, created if missing; nothing in it is "
        "overwritten (default: runs/reproduce)",
    )  # fmt: skip
    parser.add_argument("--budget", default="default", choices=tuple(BUDGETS), metavar="NAME",
                        help="smoke (about 7 min here), default (under an hour on 2 cores) or "
                        "paper (Table 3: 70 x 1000; for a Dask cluster); default: default")  # fmt: skip
    parser.add_argument(
        "--workers", type=positive_int, default=1, help="local processes at once (default: 1)"
    )
    parser.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT",
        help="run on this Dask cluster (default: local processes)",
    )  # fmt: skip
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue the reproduction in DIR (default: a new one)",
    )
    # --no-progress / --quiet: coordland.cli.add_progress_flag


def reproduce_from_args(args: argparse.Namespace) -> int:
    from coordland.paths import jsbsim_root
    from coordland.reproduce.pipeline import Pipeline, Settings
    from coordland.scenario import resolve_scenario_path

    scenario = resolve_scenario_path(None, jsbsim_root() / "scripts")
    settings = Settings(args.out.resolve(), budget(args.budget), scenario, args.workers,
                        args.scheduler, args.resume, args.no_progress)  # fmt: skip

    def say(line: str) -> None:
        if not args.no_progress:
            print(f"reproduce: {line}", file=sys.stderr, flush=True)

    report = Pipeline(settings, say).run()
    print(f"wrote {report}")
    return 0
