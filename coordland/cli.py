"""The ``coordland`` command line."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from coordland import __version__
from coordland.argtypes import (
    duration_s,
    file_stem,
    int_in,
    nonnegative_float,
    positive_float,
    positive_int,
    seed,
)
from coordland.errors import InputError
from coordland.log.lock import KEPT_NOTE, move_aside_stale

if TYPE_CHECKING:
    from coordland.live.options import LiveOptions
    from coordland.metrics import RunMetrics


#: How every error line starts (argparse usage errors and InputError alike).
ERROR_PREFIX = "coordland: error: "


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        # the prefix of every coordland error, usage errors and bad input alike
        sys.stderr.write(f"{ERROR_PREFIX}{message} (see {self.prog} --help)\n")
        raise SystemExit(2)


def _out_dir(text: str) -> Path:
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise InputError(f"--out {text}: exists and is not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"--out {text}: cannot create directory: {exc.strerror}") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(f"--out {text}: directory is not writable")
    return path


def _augmentation(text: str) -> tuple[str, ...]:
    from coordland.controllers.error_map import parse_augmentation

    try:
        return parse_augmentation(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_progress_flag(parser: argparse.ArgumentParser) -> None:
    """``--no-progress`` (alias ``--quiet``): no progress display on stderr. Every subcommand
    has it; without it a terminal gets a live bar and a pipe a plain line every ~10 s."""
    parser.add_argument(
        "--no-progress", "--quiet", dest="no_progress", action="store_true",
        help="no progress bar or progress lines on stderr (default: shown)",
    )  # fmt: skip


OUT_HELP = "directory the command writes into, created if missing; nothing in it is overwritten"


def add_check_argument(parser: argparse.ArgumentParser) -> None:
    from coordland.summary import CHECKS

    parser.add_argument(
        "--check", nargs="?", const="all", default=None, choices=CHECKS, metavar="WHAT",
        help="exit status 1 unless the run passes: touchdown (every vehicle inside the touchdown "
        "criteria), table2 (every Table 2 constraint met by every vehicle) or all (both; what a "
        "bare --check means) (default: no check, status 0)",
    )  # fmt: skip


def _note(text: str) -> None:
    """A "wrote ..." line: stderr, so stdout carries only the result (one JSON document with
    --json)."""
    sys.stderr.write(text + "\n")


def report_run(metrics: RunMetrics, as_json: bool, check: str | None, table: str) -> int:
    """Print the metrics (``table``, or JSON), the Table 2 failures and the verdict; return the
    exit status of ``--check``."""
    from coordland.metrics import CONSTRAINT_NAMES
    from coordland.summary import table2_failures, table2_report, verdict

    failures = table2_failures(metrics)
    result = verdict(metrics, failures, check or "all")
    if as_json:
        doc = metrics.to_dict()
        doc["table2_failures"] = [f.to_dict() for f in failures]
        doc["verdict"] = result.to_dict()
        print(json.dumps(doc, indent=2, allow_nan=False, default=str))
    else:
        print(table)
        print(table2_report(failures, len(CONSTRAINT_NAMES)))
        print(result.line)
    return 0 if check is None or result.passed else 1


def add_live_arguments(parser: argparse.ArgumentParser, what: str = "the run") -> None:
    """``--live``, ``--live-host``, ``--live-port``, ``--realtime-factor`` (coordland.live)."""
    from coordland.live.options import DEFAULT_HOST, DEFAULT_PORT, DEFAULT_REALTIME_FACTOR

    parser.add_argument(
        "--live", action="store_true",
        help=f"serve {what} over the Foxglove WebSocket protocol while it flies (subprotocols "
        "foxglove.sdk.v1 and foxglove.websocket.v1; default: off)",
    )  # fmt: skip
    parser.add_argument(
        "--live-host", default=DEFAULT_HOST, metavar="ADDR",
        help=f"address the live view listens on (default: {DEFAULT_HOST})",
    )  # fmt: skip
    parser.add_argument(
        "--live-port", type=int, default=DEFAULT_PORT, metavar="PORT",
        help=f"port of the live view (default: {DEFAULT_PORT})",
    )  # fmt: skip
    parser.add_argument(
        "--realtime-factor", type=positive_float, default=DEFAULT_REALTIME_FACTOR, metavar="X",
        help="pace the live run at X times real time (default: 1; only with --live)",
    )  # fmt: skip


def live_from_args(args: argparse.Namespace) -> LiveOptions | None:
    """The LiveOptions of ``--live`` (None without it); bad values raise InputError."""
    from coordland.live.options import LiveOptions

    if not args.live:
        return None
    return LiveOptions(args.live_host, args.live_port, args.realtime_factor)


def parameters_record(params: Path | None, weights: Path | None) -> str:
    """The ``parameters`` entry of a log's ``run`` metadata: which files the controller was
    given, their SHA-256, and a parameter file's content, so a log says what it flew."""
    import hashlib

    record: dict[str, object] = {}
    for key, path in (("params", params), ("weights", weights)):
        if path is None:
            record[key] = None
            continue
        data = path.read_bytes() if path.is_file() else b""
        record[key] = str(path)
        record[f"{key}_sha256"] = hashlib.sha256(data).hexdigest()
        if key == "params":
            try:
                record["params_content"] = json.loads(data)
            except ValueError:
                record["params_content"] = None  # the loader reports a bad file
    return json.dumps(record, sort_keys=True)


def build_parser() -> argparse.ArgumentParser:
    from coordland.controllers.registry import CONTROLLERS

    parser = _Parser(
        prog="coordland",
        description="Coordinated automatic landing of several JSBSim aircraft: fly scenarios, "
        "write MCAP logs (open them in Foxglove), score them.",
    )
    parser.add_argument("--version", action="version", version=f"coordland {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    run = sub.add_parser(
        "run",
        help="fly a scenario and write its MCAP log",
        description="Fly a scenario (default: scripts/three_ship.toml) with one controller on every "
        "vehicle, write the run to DIR/NAME.mcap (NAME.mcap.partial until it is complete) and print "
        "a per-vehicle summary read back from that file.",
    )
    run.add_argument(
        "scenario", nargs="?", default=None,
        help="scenario TOML file, or its name in scripts/ (default: three_ship)",
    )  # fmt: skip
    run.add_argument(
        "--controller", default=None, choices=sorted(CONTROLLERS), metavar="NAME",
        help=f"longitudinal controller: {', '.join(sorted(CONTROLLERS))} (default: the "
        "scenario's [scenario] controller, baseline if it names none)",
    )  # fmt: skip
    run.add_argument("--out", default="runs", metavar="DIR", help=f"{OUT_HELP} (default: runs)")
    run.add_argument("--seed", type=seed, default=2, help="random seed (default: 2)")
    run.add_argument(
        "--name", type=file_stem, default=None,
        help="log file stem (default: SCENARIO_CONTROLLER_sSEED)",
    )  # fmt: skip
    run.add_argument(
        "--params", type=Path, default=None, metavar="FILE",
        help="controller parameter file (default: the controller's shipped parameters)",
    )  # fmt: skip
    run.add_argument(
        "--weights", type=Path, default=None, metavar="FILE",
        help="trained network for rmnc (default: the shipped controllers/data/rmnc_default.json)",
    )  # fmt: skip
    run.add_argument(
        "--augmentation", type=_augmentation, default=None, metavar="none|NAME[,NAME...]",
        help="helper loops of fuzzy/rmnc around the map: none, all, or damper, integral, "
        "alpha_filter, lift (default: the parameter file's augmentation block; none without "
        "--params flies the map's own shipped gains, controllers/data/fuzzy_bare.json and "
        "rmnc_bare.json)",
    )  # fmt: skip
    run.add_argument(
        "--duration", type=duration_s, default=None, metavar="S",
        help="simulated time limit in s (default: the scenario's duration_s)",
    )  # fmt: skip
    add_progress_flag(run)
    add_check_argument(run)
    run.add_argument(
        "--json", action="store_true",
        help="print the metrics, Table 2 failures and verdict as one JSON document on stdout "
        "(default: a table)",
    )  # fmt: skip
    run.add_argument(
        "--no-coordination", action="store_true",
        help="fly without the coordination layer, each vehicle its own approach (default: "
        "the scenario's [coordination] enabled)",
    )  # fmt: skip
    run.add_argument(
        "--plot", action="store_true",
        help="also write DIR/NAME.png: altitudes, speeds, ... (default: no plot)",
    )  # fmt: skip
    add_live_arguments(run)
    run.set_defaults(func=cmd_run)

    met = sub.add_parser(
        "metrics", help="landing metrics of a run log",
        description="Read a run's MCAP log and print its landing metrics (touchdown, J1/J2, Table 2 "
        "deviations, overshoot, rise time, consensus); optionally write them as CSV and JSON.",
    )  # fmt: skip
    met.add_argument(
        "log", type=Path, help="RUN.mcap, or RUN.mcap.partial with --allow-partial (required)"
    )
    met.add_argument(
        "--out", default=None, metavar="DIR",
        help=f"also write RUN.metrics.csv and RUN.metrics.json: {OUT_HELP} (default: none "
        "written; metrics only reads)",
    )  # fmt: skip
    met.add_argument(
        "--json", action="store_true",
        help="print one JSON document on stdout instead of a table (default: a table)",
    )  # fmt: skip
    met.add_argument(
        "--allow-partial", action="store_true",
        help="read an incomplete (.partial) log (default: refuse it)",
    )  # fmt: skip
    add_check_argument(met)
    add_progress_flag(met)
    met.set_defaults(func=cmd_metrics)

    tr = sub.add_parser(
        "train", help="train the Rough Mimetic Neural Controller on fuzzy-teacher logs",
        description="Fit the rough neural network (paper Eq. 8-10, Levenberg-Marquardt) to what the "
        "fuzzy controller did in the given run logs; write the weights file and a PNG of the fit.",
    )  # fmt: skip
    tr.add_argument("--from", dest="runs", nargs="+", type=Path, required=True, metavar="RUN",
                    help="MCAP logs flown by --controller fuzzy (required)")  # fmt: skip
    tr.add_argument(
        "--out", default="runs/train", metavar="DIR",
        help=f"writes DIR/NAME.json (the weights) and DIR/NAME.png: {OUT_HELP}; the older "
        "form --out FILE.json still names the weights file (default: runs/train)",
    )  # fmt: skip
    tr.add_argument(
        "--name", default="rmnc_weights", metavar="NAME",
        help="file stem of the weights and the PNG (default: rmnc_weights)",
    )  # fmt: skip
    tr.add_argument(
        "--hidden", type=int_in(1, 1000, "rough neurons"), default=12,
        help="rough neurons in the hidden layer (default: 12)",
    )  # fmt: skip
    tr.add_argument("--combination", choices=("average", "weighted"), default="average",
                    help="combine upper/lower neurons by averaging (the paper) or a trained "
                    "weight (default: average)")  # fmt: skip
    tr.add_argument(
        "--epochs",
        type=int_in(1, 100_000, "LM epochs"),
        default=300,
        help="maximum LM epochs (default: 300)",
    )
    tr.add_argument(
        "--seed", type=seed, default=2, help="seed of the initial weights and split (default: 2)"
    )
    tr.add_argument("--holdout", nargs="+", default=(), metavar="VEHICLE",
                    help="hold out these vehicles' whole flights (early stopping, in-distribution "
                    "error); default: a random 20 %% of the samples")  # fmt: skip
    tr.add_argument("--test", nargs="+", type=Path, default=(), metavar="RUN",
                    help="fuzzy logs never trained on: their error is reported (out of "
                    "distribution) (default: none)")  # fmt: skip
    tr.add_argument("--teacher-params", type=Path, default=None, metavar="FILE",
                    help="the teacher's fuzzy file the logs were flown with (default: the shipped one)")  # fmt: skip
    add_progress_flag(tr)
    tr.set_defaults(func=cmd_train)

    cmp = sub.add_parser(
        "compare", help="fly several controllers on one scenario and compare them",
        description="Fly the scenario once per controller and print J1, J2, peak |nz-1|, chattering "
        "index, touchdown sink rate and spread for each (logs kept in DIR).",
    )  # fmt: skip
    cmp.add_argument(
        "scenario", nargs="?", default=None,
        help="scenario TOML file, or its name in scripts/ (default: three_ship)",
    )  # fmt: skip
    cmp.add_argument("--controllers", default="baseline,fuzzy,rmnc,smc",
                     help="comma-separated (default: baseline,fuzzy,rmnc,smc)")  # fmt: skip
    cmp.add_argument(
        "--out", default="runs/compare", metavar="DIR", help=f"{OUT_HELP} (default: runs/compare)"
    )
    cmp.add_argument("--seed", type=seed, default=2, help="random seed (default: 2)")
    add_progress_flag(cmp)
    cmp.set_defaults(func=cmd_compare)

    mc = sub.add_parser(
        "mc", help="Monte Carlo campaigns: dispersions, faults, paired controllers, resume",
        description="Fly a campaign (--campaign FILE: controllers, runs, seed, [dispersions], "
        "[[faults]]; docs/montecarlo.md), every controller on the same draws, each run isolated in "
        "its own process, on a local pool or a Dask cluster. Without --campaign the flags below "
        "make a one-controller campaign with a uniform wind up to --wind-max-kts. Writes "
        "DIR/runs/CONTROLLER/mc_KKKK.mcap, DIR/mc_runs.csv and .parquet, DIR/mc_summary.json and "
        "PNG figures. Exit 0: every run flown; 1: some run could not be flown; 2: bad input.",
    )  # fmt: skip
    mc.add_argument(
        "scenario", nargs="?", default=None,
        help="scenario TOML file, or its name in scripts/ (default: three_ship)",
    )  # fmt: skip
    mc.add_argument(
        "--campaign", default=None, metavar="FILE",
        help="campaign TOML, scripts/campaigns/*.toml (default: a one-controller campaign from "
        "the flags below)",
    )  # fmt: skip
    mc.add_argument(
        "--runs", type=positive_int, default=None,
        help="number of runs (required without --campaign; default: the campaign's)",
    )  # fmt: skip
    mc.add_argument("--controller", default=None, choices=sorted(CONTROLLERS), metavar="NAME",
                    help=f"{', '.join(sorted(CONTROLLERS))} (default: the scenario's [scenario] "
                    "controller)")  # fmt: skip
    mc.add_argument(
        "--params", default=None, metavar="FILE",
        help="controller parameter file (default: the controller's shipped parameters)",
    )  # fmt: skip
    mc.add_argument(
        "--weights", default=None, metavar="FILE",
        help="trained network for rmnc (default: the shipped weights)",
    )  # fmt: skip
    mc.add_argument(
        "--out", default="runs/mc", metavar="DIR", help=f"{OUT_HELP} (default: runs/mc)"
    )
    mc.add_argument("--seed", type=seed, default=2, help="root seed of the batch (default: 2)")
    mc.add_argument(
        "--wind-max-kts", type=nonnegative_float, default=10.0, metavar="KTS",
        help="steady wind drawn uniformly up to this, kt (default: 10)",
    )  # fmt: skip
    mc.add_argument("--turbulence", type=int_in(0, 7, "Milspec severity"), default=0, metavar="SEVERITY",
                    help="Milspec turbulence severity 0 (off) .. 7 (default: 0)")  # fmt: skip
    mc.add_argument("--turbulence-wind-kts", type=nonnegative_float, default=15.0, metavar="KTS",
                    help="wind at 20 ft that scales the turbulence, kt (default: 15)")  # fmt: skip
    mc.add_argument(
        "--workers", type=positive_int, default=1, help="local processes at once (default: 1)"
    )
    mc.add_argument(
        "--scheduler", default=None, metavar="tcp://HOST:PORT",
        help="run on this Dask cluster (default: local processes)",
    )  # fmt: skip
    mc.add_argument("--resume", action="store_true",
                    help="continue the campaign in DIR after a kill, done runs kept (default: "
                    "a new campaign)")  # fmt: skip
    add_progress_flag(mc)
    from coordland.montecarlo.watch import add_watch_arguments

    add_watch_arguments(mc)
    mc.set_defaults(func=cmd_mc)

    from coordland.tuning.command import add_tune_arguments, tune_from_args

    tune = sub.add_parser(
        "tune", help="NSGA-II tuning of the fuzzy or sliding-mode controller",
        description="Tune the fuzzy controller's centres and widths or the sliding-mode λ, δ, ε "
        "with NSGA-II (paper section 3.4, Table 3 defaults): every evaluation flies the scenario, "
        "writes its MCAP log and is scored from it (J1, J2; Table 2 constraints). Writes front.csv, "
        "front.png, knee.json (flies with `run --params`) and the front's logs into DIR.",
    )  # fmt: skip
    add_tune_arguments(tune)
    tune.set_defaults(func=tune_from_args)

    from coordland.reproduce.command import add_reproduce_arguments, reproduce_from_args

    rep = sub.add_parser(
        "reproduce", help="the paper's pipeline end to end: tune, train, tune, campaign, report",
        description="Tune the fuzzy teacher (NSGA-II), train the R-MNC on its flights (Levenberg-"
        "Marquardt), tune the SMC, fly a paired Monte Carlo campaign (calm, moderate turbulence, "
        "a stuck TVC nozzle) and write DIR/report.md with the claims table, the Table 2 table and "
        "the figures. Stages are checkpointed: --resume continues an interrupted run.",
    )  # fmt: skip
    add_reproduce_arguments(rep)
    add_progress_flag(rep)
    rep.set_defaults(func=reproduce_from_args)
    return parser


def cmd_mc(args: argparse.Namespace) -> int:
    from coordland.montecarlo.command import mc_main

    return mc_main(args)


def cmd_metrics(args: argparse.Namespace) -> int:
    from coordland.metrics import metrics_from_file, write_metrics

    out_dir = _out_dir(args.out) if args.out else None
    stem = args.log.name.removesuffix(".partial").removesuffix(".mcap") + ".metrics"
    if out_dir is not None:
        for ext in (".csv", ".json"):
            if (out_dir / f"{stem}{ext}").exists():
                raise InputError(f"{out_dir / (stem + ext)} exists; refusing to overwrite it")
    metrics = metrics_from_file(args.log, allow_incomplete=args.allow_partial)
    status = report_run(metrics, args.json, args.check, metrics.format_table())
    if out_dir is not None:
        for p in write_metrics(metrics, out_dir, stem):
            _note(f"wrote {p}")
    return status


def cmd_train(args: argparse.Namespace) -> int:
    from coordland.train import TrainOptions, train

    if args.hidden < 1 or args.epochs < 1:
        raise InputError("--hidden and --epochs must be >= 1")
    if not args.name or "/" in args.name or args.name.startswith("."):
        raise InputError(f"--name {args.name!r}: must be a plain file stem")
    if args.out.endswith(".json"):  # the older form, --out WEIGHTS.json, still accepted
        weights = Path(args.out)
    else:
        weights = _out_dir(args.out) / f"{args.name}.json"
    result = train(
        TrainOptions(
            tuple(args.runs),
            weights,
            args.hidden,
            args.combination,
            args.epochs,
            args.seed,
            tuple(args.holdout),
            tuple(args.test),
            args.teacher_params,
            progress=not args.no_progress,
        )  # fmt: skip
    )
    print(f"trained {weights}: {len(result.history)} epochs, stop: {result.stop_reason}")
    from coordland.controllers.rmnc.network import load_weights

    evaluation = load_weights(weights).metadata.get("evaluation", {})
    assert isinstance(evaluation, dict)
    for name, ev in evaluation.items():
        rms = ", ".join(f"{r:.4f}" for r in ev["rms_deg"])
        frac = ", ".join(f"{100 * f:.2f} %" for f in ev["rms_frac_of_range"])
        print(f"  {name}: {len(ev['flights'])} flights, {ev['n_samples']} samples, RMS (δT, δe) = "
              f"{rms} deg ({frac} of range)")  # fmt: skip
    _note(f"wrote {weights} and {weights.with_suffix('.png')}")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from coordland.controllers.registry import CONTROLLERS, ControllerOptions, controller_factory
    from coordland.log.reader import read_run
    from coordland.metrics import compute_metrics
    from coordland.paths import jsbsim_root
    from coordland.runner import RunOptions, run_scenario
    from coordland.scenario import load_scenario, resolve_scenario_path
    from coordland.summary import compare_row, format_compare

    names = [n.strip() for n in args.controllers.split(",") if n.strip()]
    unknown = [n for n in names if n not in CONTROLLERS]
    if unknown or not names:
        raise InputError(
            f"--controllers: unknown {', '.join(unknown) or '(none given)'}; valid: {', '.join(sorted(CONTROLLERS))}"
        )
    root = jsbsim_root()
    scenario = load_scenario(
        resolve_scenario_path(args.scenario, root / "scripts"), root / "scripts"
    )
    out_dir = _out_dir(args.out)
    makers = {n: controller_factory(n, ControllerOptions()) for n in names}
    paths = {n: out_dir / f"{scenario.name}_{n}_s{args.seed}.mcap" for n in names}
    for p in paths.values():  # a .partial of a dead process is moved aside (and said so)
        if not p.exists():
            move_aside_stale(p.with_name(p.name + ".partial"))
    for p in paths.values():
        if p.exists() or p.with_name(p.name + ".partial").exists():
            raise InputError(f"{p} exists; refusing to overwrite it (choose another --out)")
    rows = []
    for n in names:
        progress = not args.no_progress
        run_scenario(
            scenario, makers[n], n, RunOptions(paths[n], seed=args.seed, progress=progress)
        )
        rows.append(compare_row(n, compute_metrics(read_run(paths[n]))))
    print(format_compare(rows))
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.log.reader import read_run
    from coordland.metrics import compute_metrics
    from coordland.paths import jsbsim_root
    from coordland.runner import RunOptions, run_scenario
    from coordland.scenario import load_scenario, resolve_scenario_path
    from coordland.summary import run_summary

    root = jsbsim_root()
    scenario = load_scenario(
        resolve_scenario_path(args.scenario, root / "scripts"), root / "scripts"
    )
    args.controller = args.controller or scenario.controller
    make = controller_factory(
        args.controller, ControllerOptions(args.params, args.weights, args.augmentation)
    )
    out_dir = _out_dir(args.out)
    stem = args.name if args.name is not None else f"{scenario.name}_{args.controller}_s{args.seed}"
    if not stem or "/" in stem or stem.startswith("."):
        raise InputError(f"--name {stem!r}: must be a plain file stem")
    out_path = out_dir / f"{stem}.mcap"
    if not out_path.exists():  # a .partial of a dead process is moved aside (and said so)
        move_aside_stale(out_path.with_name(out_path.name + ".partial"))
    for existing in (out_path, out_path.with_name(out_path.name + ".partial")):
        if existing.exists():
            raise InputError(
                f"{existing} exists; refusing to overwrite it (choose --name or --out)"
            )
    params = parameters_record(args.params, args.weights)
    options = RunOptions(
        out_path=out_path, seed=args.seed, parameters=params,
        progress=not args.no_progress, duration_s=args.duration, live=live_from_args(args),
    )  # fmt: skip
    if args.no_coordination:
        scenario = dataclasses.replace(
            scenario, coordination=dataclasses.replace(scenario.coordination, enabled=False)
        )
    png = out_path.with_suffix(".png")
    if args.plot and png.exists():
        raise InputError(f"{png} exists; refusing to overwrite it")
    result = _fly(run_scenario, scenario, make, args.controller, options)
    run = read_run(result.path)
    metrics = compute_metrics(run)
    head = f"run: {result.path}  end: {result.end_reason}  simulated {result.sim_time_s:.1f} s"
    status = report_run(metrics, args.json, args.check, f"{head}\n{run_summary(metrics)}")
    if args.plot:
        from coordland.atomic import atomic_paths
        from coordland.plots import plot_run

        with atomic_paths([png]) as (png_tmp,):  # never a half-written figure
            plot_run(run, png_tmp)
        _note(f"wrote {png}")
    return status


def _fly(run_scenario: Any, scenario: Any, make: Any, controller: str, options: Any) -> Any:
    """``run_scenario``, with a write error (full disk, file system gone read-only) as one line
    saying what is kept: the chunks flushed before it, in NAME.mcap.partial."""
    from coordland.atomic import WRITE_ERRNOS, describe_write_error

    partial = options.out_path.with_name(options.out_path.name + ".partial")
    try:
        return run_scenario(scenario, make, controller, options)
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        kept = (
            f"; what was written before is kept in {partial} (read it with --allow-partial)"
            if partial.exists() and partial.stat().st_size > 0
            else ""
        )
        raise InputError(describe_write_error(exc, partial) + kept) from None


def main(argv: Sequence[str] | None = None) -> int:
    from coordland.signals import sigterm_as_interrupt

    with sigterm_as_interrupt():
        return _main(argv)


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    args = None
    try:
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # --help, --version, or a one-line usage error (status 2)
            return int(exc.code or 0)
        return int(args.func(args))
    except InputError as exc:
        sys.stderr.write(f"{ERROR_PREFIX}{exc}\n")
        return 2
    except BrokenPipeError:  # e.g. `coordland metrics RUN.mcap | head`
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # a write the disk refused (full, read-only, ...): one line, exit 2
        from coordland.atomic import WRITE_ERRNOS, describe_write_error

        if exc.errno not in WRITE_ERRNOS:
            raise
        out = getattr(args, "out", None)  # a write error without a file name: say which output
        where = exc.filename or (f"a file in --out {out}" if out is not None else None)
        sys.stderr.write(f"coordland: error: {describe_write_error(exc, where)}\n")
        return 2
    except KeyboardInterrupt as exc:
        from coordland.signals import EXIT_SIGINT, EXIT_SIGTERM, Terminated

        kept = [n for n in getattr(exc, "__notes__", []) if n.startswith(KEPT_NOTE)]
        what = "terminated (SIGTERM)" if isinstance(exc, Terminated) else "interrupted"
        sys.stderr.write(f"coordland: {'; '.join([what, *kept[:1]])}\n")
        return EXIT_SIGTERM if isinstance(exc, Terminated) else EXIT_SIGINT


if __name__ == "__main__":
    raise SystemExit(main())
