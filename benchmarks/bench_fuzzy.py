"""Time the Mamdani teacher against pyfuzzylite on the same data file, in one run.

Prints the time per evaluation of ``MamdaniEngine.evaluate_one`` (the 40 Hz loop's path), of
``MamdaniEngine.evaluate`` per row, each on the compiled kernel and on the numpy reference path
(``evaluate_one_numpy``, ``evaluate_numpy``), the largest difference between the two, and of
pyfuzzylite (one sample per ``process()``, and its
vectorised ``process()`` per row), then the ratios; the target is >= 30x faster than
pyfuzzylite per evaluation. Each figure is the best of ``--repeats`` timed passes (the machine
is shared, the best pass is the least disturbed one).

Usage::

    .venv/bin/python benchmarks/bench_fuzzy.py [--spec FILE] [--rows 100000] [--seed 2]
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH, MamdaniEngine
from coordland.controllers.fuzzy.export import evaluate_fuzzylite, to_fuzzylite
from coordland.controllers.fuzzy.spec import INPUT_NAMES, FuzzySpec
from coordland.errors import InputError

SCALE = np.array([6.0, 6.0, 30.0])  # universe half-widths of the default file's inputs


def _best(fn: Callable[[], object], repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run(spec: FuzzySpec, rows: int, seed: int, repeats: int) -> dict[str, float]:
    """Seconds per evaluation for each path, and the largest difference to pyfuzzylite."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.2, 1.2, (rows, 3)) * SCALE
    eng = MamdaniEngine(spec, backend="compiled")
    ref = MamdaniEngine(spec, backend="numpy")
    fe = to_fuzzylite(spec)
    n_one, n_fl, n_flv = min(rows, 5000), min(rows, 100), min(rows, 5000)
    inputs = [fe.input_variable(n) for n in INPUT_NAMES]
    outputs = fe.output_variables

    def ours_one() -> None:
        for a, g, h in x[:n_one].tolist():
            eng.evaluate_one(a, g, h)

    def ref_one() -> None:
        for a, g, h in x[:n_one].tolist():
            ref.evaluate_one(a, g, h)

    def fl_one() -> None:
        for row in x[:n_fl].tolist():
            for v, xi in zip(inputs, row, strict=True):
                v.value = xi
            fe.process()
            [v.value for v in outputs]

    t = {
        "ours_one_s": _best(ours_one, repeats) / n_one,
        "ours_batch_row_s": _best(lambda: eng.evaluate(x), repeats) / rows,
        "ref_one_s": _best(ref_one, repeats) / n_one,
        "ref_batch_row_s": _best(lambda: ref.evaluate(x), repeats) / rows,
        "fl_one_s": _best(fl_one, repeats) / n_fl,
        "fl_vector_row_s": _best(lambda: evaluate_fuzzylite(fe, spec, x[:n_flv]), repeats) / n_flv,
    }
    diff = np.abs(eng.evaluate(x[:n_flv]) - evaluate_fuzzylite(fe, spec, x[:n_flv]))
    t["max_diff_deg"] = float(diff.max())
    t["max_diff_ref_deg"] = float(np.abs(eng.evaluate(x) - ref.evaluate(x)).max())
    return t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", type=Path, default=DEFAULT_SPEC_PATH, help="fuzzy data file")
    ap.add_argument("--rows", type=int, default=100_000, help="rows for the batched path")
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    try:
        if args.rows < 1 or args.repeats < 1:
            raise InputError("--rows and --repeats must be >= 1")
        spec = FuzzySpec.load(args.spec)
        t = run(spec, args.rows, args.seed, args.repeats)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    us = 1e6
    print(
        f"spec: {args.spec} (resolution {spec.operators.resolution}, AND {spec.operators.and_op})"
    )
    print(
        f"MamdaniEngine.evaluate_one      {t['ours_one_s'] * us:10.2f} us / evaluation (compiled)"
    )
    print(
        f"MamdaniEngine.evaluate ({args.rows} rows) {t['ours_batch_row_s'] * us:8.2f} us / row (compiled)"
    )
    print(f"evaluate_one_numpy              {t['ref_one_s'] * us:10.1f} us / evaluation")
    print(f"evaluate_numpy ({args.rows} rows) {t['ref_batch_row_s'] * us:10.2f} us / row")
    print(f"max |compiled - numpy|          {t['max_diff_ref_deg']:.2e} deg ({args.rows} rows)")
    print(f"compiled speed-up per call      {t['ref_one_s'] / t['ours_one_s']:10.1f}x")
    print(f"pyfuzzylite, one per process()  {t['fl_one_s'] * us:10.1f} us / evaluation")
    print(f"pyfuzzylite, vectorised process() {t['fl_vector_row_s'] * us:8.1f} us / row")
    print(f"max |compiled - pyfuzzylite|    {t['max_diff_deg']:.2e} deg")
    print("ratios (pyfuzzylite one-at-a-time / ours; target >= 30):")
    print(f"  evaluate_one        {t['fl_one_s'] / t['ours_one_s']:8.0f}x")
    print(f"  evaluate, per row   {t['fl_one_s'] / t['ours_batch_row_s']:8.0f}x")
    print("ratio (pyfuzzylite vectorised / ours batched, per row):")
    print(f"  evaluate, per row   {t['fl_vector_row_s'] / t['ours_batch_row_s']:8.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
