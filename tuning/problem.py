"""The tuning problem as a pymoo ``Problem``, and the NSGA-II that solves it.

:class:`TuningProblem` is vectorised: pymoo hands it a generation's candidates at once and its
``_evaluate`` passes them to an attached :class:`Dispatcher`, which skips vectors already in
the evaluation cache, runs the rest as one isolated batch (:mod:`coordland.batch`, local
processes or Dask) and returns F (J1, J2) and G (every constraint, feasible where <= 0). The
dispatcher holds processes, a Dask client and open files, so it is excluded from pickling
(``exclude_from_serialization``) and attached again after a checkpoint is loaded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.problem import Problem
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.sampling.rnd import FloatRandomSampling
from pymoo.termination.max_gen import MaximumGenerationTermination

from coordland.batch import BatchRunner, Outcome
from coordland.live.options import LiveOptions
from coordland.tuning.cache import CacheRecord, EvalCache, vector_key
from coordland.tuning.config import TuneConfig
from coordland.tuning.evaluate import FAIL_G, EvalJob, EvalResult, Evaluator, failed_result
from coordland.tuning.space import ParameterSpace

LOG_DIR = "logs"


def log_stem(generation: int, index: int) -> str:
    """``gGGGG_iIIII``: generation (1 = initial population) and position in its batch."""
    return f"g{generation:04d}_i{index:04d}"


@dataclass(slots=True)
class BatchStats:
    """What the last generation's evaluation cost."""

    requested: int = 0
    evaluated: int = 0
    cached: int = 0
    failed: int = 0
    elapsed_s: float = 0.0
    errors: list[str] = field(default_factory=list)


class Dispatcher:
    """Evaluates a generation: cache first, then one batch for the new vectors."""

    def __init__(
        self,
        evaluator: Evaluator,
        config: TuneConfig,
        space: ParameterSpace,
        out_dir: Path,
        cache: EvalCache,
        runner: BatchRunner,
        context: bytes,
    ):
        self.evaluator = evaluator
        self.config = config
        self.space = space
        self.out_dir = out_dir
        self.cache = cache
        self.runner = runner
        self.context = context
        self.constraint_names = tuple(evaluator.constraint_names)
        self.last = BatchStats()
        #: (options, k): serve the k-th evaluation flown by this process live (coordland.live)
        self.live: tuple[LiveOptions, int] | None = None
        self.flown = 0

    def _job(self, x: np.ndarray, generation: int, index: int) -> EvalJob:
        logs = self.out_dir / LOG_DIR
        stem = log_stem(generation, index)
        for stale in logs.glob(f"{stem}.*"):  # left by a run killed mid-generation
            stale.unlink()
        return EvalJob(
            controller=self.config.controller,
            x=tuple(float(v) for v in x),
            scenario_path=str(self.config.scenario),
            seed=self.config.sim_seed,
            out_path=str(logs / f"{stem}.mcap"),
            base_params=str(self.space.base_params),
            duration_s=self.config.duration_s,
            note=f"coordland tune: generation {generation}, candidate {index}",
            live=self._live_for_next(),
        )

    def _live_for_next(self) -> LiveOptions | None:
        k, self.flown = self.flown, self.flown + 1
        return self.live[0] if self.live is not None and self.live[1] == k else None

    def _relative(self, path: str | None) -> str | None:
        if path is None:
            return None
        p = Path(path)
        try:
            return str(p.resolve().relative_to(self.out_dir.resolve()))
        except ValueError:
            return str(p)

    def _record(self, key: str, x: np.ndarray, gen: int, i: int, res: EvalResult) -> CacheRecord:
        g = tuple(float(res.constraints.get(n, FAIL_G)) for n in self.constraint_names)
        return CacheRecord(
            key, tuple(float(v) for v in x), (float(res.objectives[0]), float(res.objectives[1])),
            g, res.ok, res.error, self._relative(res.log_path), gen, i, res.end_reason,
        )  # fmt: skip

    def evaluate(self, X: np.ndarray, generation: int) -> tuple[np.ndarray, np.ndarray]:
        t0 = time.monotonic()
        keys = [vector_key(self.context, x) for x in X]
        todo: dict[str, int] = {}
        for i, key in enumerate(keys):
            if self.cache.get(key) is None and key not in todo:
                todo[key] = i
        (self.out_dir / LOG_DIR).mkdir(exist_ok=True)
        jobs = [self._job(X[i], generation, i) for i in todo.values()]
        pending = list(todo.items())
        errors: list[str] = []

        def store(outcome: Outcome[EvalResult]) -> None:
            # each evaluation is cached (fsynced) as soon as it ends, so a run killed in the
            # middle of a generation keeps what finished before the kill
            key, i = pending[outcome.index]
            if outcome.ok and outcome.result is not None:
                res = outcome.result
            else:
                res = failed_result(self.constraint_names, outcome.error)
            if not res.ok:
                errors.append(f"candidate {i}: {res.error}")
            self.cache.add([self._record(key, X[i], generation, i, res)])

        self.runner.run(self.evaluator, jobs, store)
        F = np.empty((len(X), 2))
        G = np.empty((len(X), len(self.constraint_names)))
        for row, key in enumerate(keys):
            rec = self.cache.records[key]
            F[row] = rec.objectives
            G[row] = rec.constraints
        self.last = BatchStats(
            len(X), len(jobs), len(X) - len(jobs), len(errors), time.monotonic() - t0, errors
        )
        return F, G


class TuningProblem(Problem):
    """Minimise (J1, J2) subject to G <= 0 over the box of a :class:`ParameterSpace`."""

    def __init__(self, space: ParameterSpace, constraint_names: tuple[str, ...]):
        super().__init__(
            n_var=space.n_var,
            n_obj=2,
            n_ieq_constr=len(constraint_names),
            xl=space.lower.copy(),
            xu=space.upper.copy(),
            requires_kwargs=True,
            exclude_from_serialization=["dispatcher"],
        )
        self.var_names = space.names
        self.constraint_names = constraint_names
        self.dispatcher: Dispatcher | None = None

    def attach(self, dispatcher: Dispatcher) -> None:
        self.dispatcher = dispatcher

    def _evaluate(self, X: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        if self.dispatcher is None:
            raise RuntimeError("TuningProblem: attach a Dispatcher before evaluating")
        algorithm = kwargs.get("algorithm")
        generation = int(algorithm.n_gen) if algorithm is not None else 0
        out["F"], out["G"] = self.dispatcher.evaluate(np.asarray(X, dtype=np.float64), generation)


class SeededSampling(FloatRandomSampling):
    """Uniform random sampling in the box, with the base vector as the first member."""

    def __init__(self, first: np.ndarray | None):
        super().__init__()
        self.first = None if first is None else np.array(first, dtype=np.float64)

    def _do(self, problem: Problem, n_samples: int, *args: Any, **kwargs: Any) -> np.ndarray:
        X = super()._do(problem, n_samples, *args, **kwargs)
        if self.first is not None and n_samples > 0:
            X[0] = self.first
        return X


def build_algorithm(config: TuneConfig, space: ParameterSpace) -> NSGA2:
    """NSGA-II with the Table 3 operators of ``config`` (mapping: coordland.tuning.config)."""
    first = space.default if (config.seed_default and space.default_inside()) else None
    return NSGA2(
        pop_size=config.pop_size,
        sampling=SeededSampling(first),
        crossover=SBX(prob=config.crossover_prob, eta=config.crossover_eta),
        mutation=PM(
            prob=config.mutation_prob, prob_var=config.mutation_prob_var, eta=config.mutation_eta
        ),
        eliminate_duplicates=True,
    )


def setup_algorithm(algorithm: NSGA2, problem: TuningProblem, config: TuneConfig) -> NSGA2:
    algorithm.setup(
        problem, termination=MaximumGenerationTermination(config.n_gen), seed=config.seed
    )
    return algorithm


def set_generations(algorithm: NSGA2, n_gen: int) -> None:
    """Replace the termination after a resume (``n_gen`` may have been raised).

    pymoo updates the termination after a generation and only then increments ``n_gen``, so a
    loaded algorithm that completed k generations has ``n_gen == k + 1`` and progress k / n_gen.
    """
    termination = MaximumGenerationTermination(n_gen)
    if algorithm.is_initialized:
        termination.perc = (algorithm.n_gen - 1) / n_gen
    algorithm.termination = termination
