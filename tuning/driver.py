"""``tune()``: NSGA-II over a controller's parameters, checkpointed every generation.

Loop (pitfalls.md, "Exact resume")::

    algorithm.setup(problem, termination=MaximumGenerationTermination(n_gen), seed=seed)
    while algorithm.has_next():
        algorithm.next()          # ask -> Dispatcher (cache, isolated batch) -> tell
        checkpoint(algorithm)     # DIR/checkpoint.pkl, atomic
        prune logs; progress line

``--resume`` loads the checkpoint (after checking that its header names the same problem),
attaches a fresh Dispatcher and continues; the random state travels inside the pickled
algorithm (pymoo 0.6.2 keeps a ``numpy.random.Generator`` there), and a generation that was
being evaluated when the run was killed is asked again identically and answered from the
cache, so a resumed run ends with exactly the front of an uninterrupted one.

Files in DIR: ``run.json`` (what this run is), ``checkpoint.pkl``, ``cache.jsonl``,
``history.csv`` (one row per generation), ``logs/`` (the logs and parameter files of the
current population; the others are deleted after each generation), and at the end
``front.csv``, ``front.png`` and ``knee.json``.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import sys
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from coordland.batch import BatchRunner
from coordland.errors import InputError
from coordland.live.options import LiveOptions
from coordland.tuning.cache import EvalCache, context_digest, vector_key
from coordland.tuning.checkpoint import (
    CHECKPOINT_FORMAT,
    header_mismatch,
    load_checkpoint,
    save_checkpoint,
)
from coordland.tuning.config import TuneConfig
from coordland.tuning.evaluate import ClosedLoopEvaluator, Evaluator
from coordland.tuning.front import (
    FrontMember,
    front_csv_text,
    hypervolume,
    knee_index,
    reference_rule,
    write_front_csv,
    write_front_png,
)
from coordland.tuning.problem import (
    LOG_DIR,
    Dispatcher,
    TuningProblem,
    build_algorithm,
    set_generations,
    setup_algorithm,
)
from coordland.tuning.space import (
    ParameterSpace,
    file_sha256,
    parameter_space,
    write_parameter_file,
)

RUN_FILE = "run.json"
CHECKPOINT_FILE = "checkpoint.pkl"
CACHE_FILE = "cache.jsonl"
HISTORY_FILE = "history.csv"
FRONT_CSV = "front.csv"
FRONT_PNG = "front.png"
KNEE_JSON = "knee.json"
#: Names whose presence marks a directory as holding a tuning run.
RUN_MARKERS = (
    RUN_FILE,
    CHECKPOINT_FILE,
    CACHE_FILE,
    HISTORY_FILE,
    FRONT_CSV,
    FRONT_PNG,
    KNEE_JSON,
    LOG_DIR,
)


@dataclass(frozen=True, slots=True)
class GenerationStats:
    """One generation, as printed in the progress line and written to history.csv."""

    generation: int
    n_gen: int
    evaluated: int  # new evaluations this generation
    cached: int  # answered from the cache
    failed: int  # crashed, raised or timed out (scored infeasible)
    total_evaluated: int
    elapsed_s: float
    feasible: int
    population: int
    best_j1: float  # NaN when nothing is feasible
    best_j2: float
    hv: float
    hv_ref_j1: float  # NaN until a reference point is set
    hv_ref_j2: float

    @property
    def evals_per_s(self) -> float:
        return self.evaluated / self.elapsed_s if self.elapsed_s > 0 else 0.0

    def line(self) -> str:
        """``gen 3/50 | 14 new + 2 cached, 0 failed | 3.21 eval/s | feasible 12/16 | best J1
        1.2346e+03 J2 5.6789e+01 | HV 1.2345e+04 ref (3.2e+03, 6.1e+01)``"""
        best = (
            f"best J1 {self.best_j1:.4e} J2 {self.best_j2:.4e}"
            if self.feasible
            else "best: none feasible yet"
        )
        ref = (
            f"ref ({self.hv_ref_j1:.3e}, {self.hv_ref_j2:.3e})"
            if math.isfinite(self.hv_ref_j1)
            else "ref unset"
        )
        return (
            f"gen {self.generation}/{self.n_gen} | {self.evaluated} new + {self.cached} cached, "
            f"{self.failed} failed | {self.evals_per_s:.2f} eval/s | feasible "
            f"{self.feasible}/{self.population} | {best} | HV {self.hv:.4e} {ref}"
        )


@dataclass(frozen=True, slots=True)
class TuneResult:
    out_dir: Path
    generations: int
    evaluations: int  # distinct vectors evaluated over the whole run (cache size)
    front_csv: Path
    front_png: Path
    knee_json: Path
    knee: dict[str, float]  # parameter name -> value
    knee_objectives: tuple[float, float]
    front_size: int
    feasible: bool  # the front is feasible (else it is the least-violating member)
    history: tuple[GenerationStats, ...]


def _stderr_line(stats: GenerationStats) -> None:
    print(stats.line(), file=sys.stderr, flush=True)


def _atomic_json(path: Path, data: dict[str, Any]) -> None:
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, path)


def _jsonable(data: dict[str, Any]) -> dict[str, Any]:
    """The dict as JSON would give it back (tuples become lists), so that headers compare."""
    loaded: dict[str, Any] = json.loads(json.dumps(data))
    return loaded


def problem_header(
    config: TuneConfig, space: ParameterSpace, evaluator: Evaluator
) -> dict[str, Any]:
    """What identifies a tuning problem and search; stored in run.json and checkpoint.pkl."""
    return _jsonable(
        {
            "format": CHECKPOINT_FORMAT,
            "controller": config.controller,
            "parameters": list(space.names),
            "bounds_sha256": space.bounds_sha256(),
            "scenario_sha256": file_sha256(config.scenario),
            "base_params_sha256": file_sha256(space.base_params),
            "evaluator": evaluator.tag,
            "constraints": list(evaluator.constraint_names),
            "settings": config.identity(),
        }
    )


def _preflight_closed_loop(config: TuneConfig, space: ParameterSpace) -> None:
    """Fail on a bad scenario or controller before anything is written."""
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.paths import jsbsim_root
    from coordland.scenario import load_scenario

    root = jsbsim_root()
    load_scenario(config.scenario, root / "scripts")
    controller_factory(config.controller, ControllerOptions(params=space.base_params))


def _check_dir(out_dir: Path, resume: bool, header: dict[str, Any]) -> dict[str, Any] | None:
    """Refuse unsafe directories; on resume return the checkpoint payload (None: none yet)."""
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir}: exists and is not a directory")
    present = [m for m in RUN_MARKERS if (out_dir / m).exists()]
    if not resume:
        if present:
            raise InputError(
                f"--out {out_dir}: already holds a tuning run ({present[0]}); "
                "add --resume to continue it or choose another directory"
            )
        return None
    run_file = out_dir / RUN_FILE
    if not run_file.exists():
        raise InputError(f"--resume: {out_dir} holds no tuning run ({RUN_FILE} missing)")
    try:
        stored = json.loads(run_file.read_text(encoding="utf-8"))["header"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError):
        raise InputError(f"--resume: {run_file} is unreadable or malformed") from None
    diff = header_mismatch(stored, header)
    if diff is not None:
        raise InputError(f"--resume: {out_dir} holds a run of another problem ({diff})")
    checkpoint = out_dir / CHECKPOINT_FILE
    return load_checkpoint(checkpoint, header) if checkpoint.exists() else None


def _prune_logs(out_dir: Path, keep_stems: set[str]) -> None:
    logs = out_dir / LOG_DIR
    if not logs.is_dir():
        return
    for p in logs.iterdir():
        if p.name.split(".")[0] not in keep_stems:
            p.unlink()


def _history_text(history: list[GenerationStats]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    names = [*GenerationStats.__slots__, "evals_per_s"]  # type: ignore[attr-defined]
    w.writerow(names)
    for s in history:
        w.writerow([*(getattr(s, n) for n in GenerationStats.__slots__), s.evals_per_s])  # type: ignore[attr-defined]
    return buf.getvalue()


def tune(
    config: TuneConfig,
    out_dir: Path,
    *,
    evaluate: Evaluator | None = None,
    resume: bool = False,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[GenerationStats], None] | None = _stderr_line,
    live: tuple[LiveOptions, int] | None = None,
) -> TuneResult:
    """Run (or resume) NSGA-II on ``config`` and write its outputs into ``out_dir``.

    Parameters
    ----------
    config
        The problem and search settings.
    out_dir
        The run directory (created if missing); it must not hold another run unless ``resume``.
    evaluate
        The evaluation function (default :class:`ClosedLoopEvaluator`: fly and score).
    resume
        Continue the run in ``out_dir`` from its checkpoint (its header must match ``config``).
    workers, scheduler
        Parallelism: ``workers`` local processes, or a Dask scheduler address. Neither changes
        the result.
    progress
        Called after every generation (default: print ``GenerationStats.line()`` to stderr).
        An exception raised here stops the run after that generation's checkpoint.
    live
        ``(options, k)``: serve the k-th evaluation this call flies (from 0) live over the
        Foxglove WebSocket protocol; it changes nothing in the result.

    Raises
    ------
    InputError
        Bad controller, bounds, base parameters or scenario; ``out_dir`` holding another run (or
        nothing to resume); a checkpoint of another problem; an unreachable scheduler. Raised
        before anything in ``out_dir`` is written or overwritten.
    """
    out_dir = Path(out_dir)
    if not config.scenario.is_file():
        raise InputError(f"scenario {config.scenario}: no such file")
    space = parameter_space(config.controller, config.bounds, config.base_params)
    evaluator: Evaluator = evaluate if evaluate is not None else ClosedLoopEvaluator()
    if isinstance(evaluator, ClosedLoopEvaluator):
        _preflight_closed_loop(config, space)
    header = problem_header(config, space, evaluator)
    payload = _check_dir(out_dir, resume, header)
    # Children start as forks of a server holding these (coordland.batch, _forkserver_context).
    preload = (
        "coordland.tuning.driver",
        type(evaluator).__module__,
        *getattr(evaluator, "preload", ()),
    )
    with BatchRunner(workers, scheduler, config.eval_timeout_s, preload) as runner:
        return _run(config, out_dir, space, evaluator, header, payload, runner, progress, live)


def _run(
    config: TuneConfig,
    out_dir: Path,
    space: ParameterSpace,
    evaluator: Evaluator,
    header: dict[str, Any],
    payload: dict[str, Any] | None,
    runner: BatchRunner,
    progress: Callable[[GenerationStats], None] | None,
    live: tuple[LiveOptions, int] | None = None,
) -> TuneResult:
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / LOG_DIR).mkdir(exist_ok=True)
    run_file = out_dir / RUN_FILE
    if not run_file.exists():
        _atomic_json(run_file, {
            "header": header,
            "config": {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items()},
            "bounds_source": space.bounds_source,
            "bounds": {n: [float(a), float(b)] for n, a, b in zip(space.names, space.lower, space.upper, strict=True)},
            "seeded_with_base_vector": bool(config.seed_default and space.default_inside()),
        })  # fmt: skip
    cache = EvalCache(out_dir / CACHE_FILE)
    context = context_digest({
        "controller": config.controller, "scenario": header["scenario_sha256"],
        "base": header["base_params_sha256"], "evaluator": evaluator.tag,
        "sim_seed": config.sim_seed, "duration_s": config.duration_s,
        "timeout_s": config.eval_timeout_s,
    })  # fmt: skip
    dispatcher = Dispatcher(evaluator, config, space, out_dir, cache, runner, context)
    dispatcher.live = live
    history: list[GenerationStats] = []
    hv_ref: tuple[float, float] | None = config.hv_reference
    if payload is None:
        problem = TuningProblem(space, tuple(evaluator.constraint_names))
        algorithm = setup_algorithm(build_algorithm(config, space), problem, config)
    else:
        algorithm = payload["algorithm"]
        problem = algorithm.problem
        hv_ref = payload.get("hv_reference", hv_ref)
        history = list(payload.get("history", []))
    problem.attach(dispatcher)
    set_generations(algorithm, config.n_gen)
    checkpoint = out_dir / CHECKPOINT_FILE
    while algorithm.has_next():
        algorithm.next()
        pop = algorithm.pop
        F, feas = pop.get("F"), pop.get("feas").astype(bool)
        if hv_ref is None and feas.any():
            hv_ref = reference_rule(F[feas])
        nd_F = algorithm.opt.get("F") if feas.any() else np.empty((0, 2))
        b = dispatcher.last
        stats = GenerationStats(
            generation=int(algorithm.n_gen) - 1, n_gen=config.n_gen, evaluated=b.evaluated,
            cached=b.cached, failed=b.failed, total_evaluated=len(cache.records),
            elapsed_s=b.elapsed_s, feasible=int(feas.sum()), population=len(pop),
            best_j1=float(F[feas, 0].min()) if feas.any() else math.nan,
            best_j2=float(F[feas, 1].min()) if feas.any() else math.nan,
            hv=hypervolume(nd_F, hv_ref),
            hv_ref_j1=hv_ref[0] if hv_ref else math.nan, hv_ref_j2=hv_ref[1] if hv_ref else math.nan,
        )  # fmt: skip
        history.append(stats)
        save_checkpoint(
            checkpoint, header, {"algorithm": algorithm, "hv_reference": hv_ref, "history": history}
        )
        keep = {
            Path(rec.log).name.split(".")[0]
            for x in pop.get("X")
            if (rec := cache.records[vector_key(context, x)]).log
        }
        _prune_logs(out_dir, keep)
        write_front_csv(out_dir / HISTORY_FILE, _history_text(history))
        if progress is not None:
            progress(stats)
    return _finish(config, out_dir, space, evaluator, algorithm, cache, context, history)


def _finish(
    config: TuneConfig,
    out_dir: Path,
    space: ParameterSpace,
    evaluator: Evaluator,
    algorithm: Any,
    cache: EvalCache,
    context: bytes,
    history: list[GenerationStats],
) -> TuneResult:
    opt = algorithm.opt
    members = [
        FrontMember(cache.records[vector_key(context, x)], bool(f), float(cv))
        for x, f, cv in zip(opt.get("X"), opt.get("feas"), opt.get("CV")[:, 0], strict=True)
    ]
    members.sort(key=lambda m: (m.record.objectives[0], m.record.objectives[1]))
    front_F = np.array([m.record.objectives for m in members])
    knee = knee_index(front_F)
    names = list(space.names)
    text = front_csv_text(members, names, evaluator.constraint_names, knee)
    write_front_csv(out_dir / FRONT_CSV, text)
    pop = algorithm.pop
    feasible = bool(members[knee].feasible)
    write_front_png(
        out_dir / FRONT_PNG, pop.get("F"), pop.get("feas").astype(bool), front_F, knee,
        f"{config.controller}: generation {len(history)}, {len(members)} on the front"
        + ("" if feasible else " (none feasible)"),
    )  # fmt: skip
    knee_rec = members[knee].record
    knee_path = out_dir / KNEE_JSON
    note = (
        f"coordland tune knee ({'feasible' if feasible else 'INFEASIBLE: least violation'}): "
        f"J1 {knee_rec.objectives[0]:.6g}, J2 {knee_rec.objectives[1]:.6g} deg^2 s; "
        f"generation {knee_rec.generation}, candidate {knee_rec.index}; run {out_dir}"
    )
    tmp = knee_path.with_name("knee.partial.json")
    write_parameter_file(config.controller, space.base_params, np.array(knee_rec.x), tmp, note)
    os.replace(tmp, knee_path)
    return TuneResult(
        out_dir=out_dir, generations=len(history), evaluations=len(cache.records),
        front_csv=out_dir / FRONT_CSV, front_png=out_dir / FRONT_PNG, knee_json=knee_path,
        knee=dict(zip(names, knee_rec.x, strict=True)), knee_objectives=knee_rec.objectives,
        front_size=len(members), feasible=feasible, history=tuple(history),
    )  # fmt: skip
