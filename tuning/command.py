"""The ``coordland tune`` command: :func:`tune_main` (explicit arguments) and argparse glue.

For ``coordland/cli.py``::

    from coordland.tuning.command import add_tune_arguments, tune_from_args
    tune = sub.add_parser("tune", help="NSGA-II tuning of a controller's parameters")
    add_tune_arguments(tune)
    tune.set_defaults(func=tune_from_args)

Bad input raises ``InputError`` (one line; the CLI makes it exit status 2) before anything in
the output directory is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from coordland.argtypes import duration_s, positive_float, positive_int
from coordland.errors import InputError
from coordland.live.options import LiveOptions
from coordland.tuning.config import PAPER_N_GEN, PAPER_POP_SIZE, TUNABLE_CONTROLLERS, TuneConfig
from coordland.tuning.driver import GenerationStats, TuneResult, tune


def tune_main(
    controller: str,
    out_dir: Path,
    *,
    scenario: str | None = None,
    seed: int = 1,
    sim_seed: int = 2,
    pop_size: int = PAPER_POP_SIZE,
    n_gen: int = PAPER_N_GEN,
    bounds: Path | None = None,
    params: Path | None = None,
    duration_s: float | None = None,
    eval_timeout_s: float | None = 1800.0,
    resume: bool = False,
    workers: int = 1,
    scheduler: str | None = None,
    quiet: bool = False,
    live: tuple[LiveOptions, int] | None = None,
) -> int:
    """Tune ``controller`` (``smc`` or ``fuzzy``) into ``out_dir``; print a summary; return 0.

    ``scenario`` is a TOML path or a name in scripts/ (default three_ship); ``params`` the base
    parameter file (default: the controller's shipped one); ``bounds`` a bounds file (default:
    tuning/data/smc_bounds.json, or the fuzzy spec's rule). Progress lines go to stderr unless
    ``quiet``. See :func:`coordland.tuning.driver.tune` for the rest.
    """
    from coordland.paths import jsbsim_root
    from coordland.scenario import resolve_scenario_path

    if scheduler is not None:  # before anything in out_dir is written
        from coordland.scheduler import check_scheduler

        scheduler = check_scheduler(scheduler)
    from coordland.paramfiles import check_controller_file, check_tune_bounds

    check_controller_file(controller, "params", params)  # another controller's file?
    check_tune_bounds(bounds, controller)
    root = jsbsim_root()
    scenario_path = resolve_scenario_path(scenario, root / "scripts")
    from coordland.preflight import check_jsbsim_files
    from coordland.scenario import load_scenario

    check_jsbsim_files(load_scenario(scenario_path, root / "scripts"), root)
    config = TuneConfig(
        controller=controller, scenario=scenario_path, seed=seed, sim_seed=sim_seed,
        pop_size=pop_size, n_gen=n_gen, bounds=bounds, base_params=params,
        duration_s=duration_s, eval_timeout_s=eval_timeout_s,
    )  # fmt: skip

    from coordland.progress import Progress

    with Progress(
        total=n_gen, description=f"tune {controller}", unit="gen", enabled=not quiet
    ) as bar:

        def show(stats: GenerationStats) -> None:  # the generation line, less its "gen k/n"
            bar.update(completed=stats.generation, status=stats.line().partition(" | ")[2])

        result = tune(
            config, Path(out_dir), resume=resume, workers=workers, scheduler=scheduler,
            progress=show, live=live,
        )  # fmt: skip
    print(summary(result))
    return 0


def summary(result: TuneResult) -> str:
    j1, j2 = result.knee_objectives
    state = "feasible" if result.feasible else "NO FEASIBLE MEMBER (least violation shown)"
    return "\n".join(
        [
            f"tuning run {result.out_dir}: {result.generations} generations, "
            f"{result.evaluations} distinct evaluations",
            f"front: {result.front_size} member(s), {state}: {result.front_csv}, {result.front_png}",
            f"knee: J1 {j1:.6g} J2 {j2:.6g} deg^2 s -> {result.knee_json}",
        ]
    )


def add_tune_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``coordland tune`` (names match :func:`tune_main`'s parameters)."""
    parser.add_argument("scenario", nargs="?", default=None, help="scenario (default: three_ship)")
    parser.add_argument(
        "--controller", required=True, choices=TUNABLE_CONTROLLERS, metavar="NAME",
        help=f"controller to tune: {', '.join(TUNABLE_CONTROLLERS)} (required)",
    )  # fmt: skip
    parser.add_argument(
        "--out", default=Path("runs/tune"), type=Path, metavar="DIR",
        help="directory the command writes into, created if missing; nothing in it is "
        "overwritten, and one holding another run is refused unless --resume (default: runs/tune)",
    )  # fmt: skip
    parser.add_argument(
        "--resume", action="store_true", help="continue the run in DIR (default: a new run)"
    )
    parser.add_argument(
        "--pop", type=positive_int, default=PAPER_POP_SIZE,
        help=f"population size (default: {PAPER_POP_SIZE}, the paper's Table 3)",
    )  # fmt: skip
    parser.add_argument(
        "--generations", type=positive_int, default=PAPER_N_GEN,
        help=f"generations (default: {PAPER_N_GEN}, the paper's Table 3)",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=1, help="NSGA-II seed (default: 1)")
    parser.add_argument("--sim-seed", type=int, default=2, help="flight seed (default: 2)")
    parser.add_argument(
        "--bounds", type=Path, default=None, metavar="FILE",
        help="bounds file (default: tuning/data/smc_bounds.json for smc, the fuzzy spec's rule "
        "for fuzzy)",
    )  # fmt: skip
    parser.add_argument(
        "--params", type=Path, default=None, metavar="FILE",
        help="base parameter file (default: the controller's shipped parameters)",
    )  # fmt: skip
    parser.add_argument(
        "--duration", type=duration_s, default=None, metavar="S",
        help="simulated time limit of each flight, s (default: the scenario's duration_s)",
    )  # fmt: skip
    parser.add_argument(
        "--eval-timeout",
        type=positive_float,
        default=1800.0,
        metavar="S",
        help="wall-clock limit of one evaluation, s (default: 1800)",
    )
    parser.add_argument(
        "--workers", type=positive_int, default=1, help="local processes at once (default: 1)"
    )
    parser.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT",
        help="run on this Dask cluster (default: local processes)",
    )  # fmt: skip
    parser.add_argument(
        "--no-progress", "--quiet", dest="quiet", action="store_true",
        help="no progress bar or progress lines on stderr (default: shown)",
    )  # fmt: skip
    from coordland.cli import add_live_arguments

    add_live_arguments(parser, "one evaluation (--live-eval)")
    parser.add_argument(
        "--live-eval", type=int, default=0, metavar="K",
        help="with --live: the evaluation served live, the K-th this command flies, from 0 "
        "(default: 0)",
    )  # fmt: skip


def _check_live_pace(args: argparse.Namespace, options: LiveOptions) -> None:
    """The watched evaluation, paced, must fit inside --eval-timeout (else it is killed)."""
    from coordland.paths import jsbsim_root
    from coordland.scenario import load_scenario, resolve_scenario_path

    duration = args.duration
    if duration is None:
        root = jsbsim_root()
        path = resolve_scenario_path(args.scenario, root / "scripts")
        duration = load_scenario(path, root / "scripts").duration_s
    paced_s = duration / options.realtime_factor
    if paced_s >= args.eval_timeout:
        raise InputError(
            f"--realtime-factor {options.realtime_factor:g}: the watched evaluation would take "
            f"about {paced_s:.0f} s, beyond --eval-timeout {args.eval_timeout:g}"
        )


def tune_from_args(args: argparse.Namespace) -> int:
    """``tune_main`` from the namespace that :func:`add_tune_arguments` defines."""
    from coordland.cli import live_from_args

    if args.seed < 0:
        raise InputError(f"--seed: must be >= 0, got {args.seed}")
    if args.live_eval < 0:
        raise InputError(f"--live-eval: must be >= 0, got {args.live_eval}")
    options = live_from_args(args)
    if options is not None:  # the child serves it: check the address here, port 0 made concrete
        from coordland.live.options import checked_in_parent

        if args.scheduler is not None:
            raise InputError(
                "--live with --scheduler: the watched evaluation would fly, and listen, on a "
                "Dask worker; watch a local tuning run"
            )
        _check_live_pace(args, options)
        options = checked_in_parent(options)
    live = None if options is None else (options, args.live_eval)
    if options is not None:  # the child that flies it serves it; say where, here
        sys.stderr.write(
            f"live view: evaluation {args.live_eval} at {options.url} once it starts (Foxglove: "
            f"Open connection -> Foxglove WebSocket), {options.realtime_factor:g}x real time\n"
        )
    return tune_main(
        args.controller, args.out, scenario=args.scenario, seed=args.seed,
        sim_seed=args.sim_seed, pop_size=args.pop, n_gen=args.generations, bounds=args.bounds,
        params=args.params, duration_s=args.duration, eval_timeout_s=args.eval_timeout,
        resume=args.resume, workers=args.workers, scheduler=args.scheduler, quiet=args.quiet,
        live=live,
    )  # fmt: skip
