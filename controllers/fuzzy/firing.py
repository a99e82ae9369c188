"""How much of the rule base a flight exercises: per-rule firing strengths from a run log.

The ``fuzzy`` controller (and ``rmnc``, which sees the same inputs) logs the three errors it
saw at every controller step on ``/V/controller``. Re-evaluating the rule strengths of the spec
on those inputs (:meth:`MamdaniEngine.rule_strengths`) gives, for every one of the 2 × 49 rules,
the distribution of its firing strength over the airborne steps of the flight.

``python -m coordland.controllers.fuzzy.firing RUN.mcap [--params FILE]`` prints, per rule base,
the rules that ever reach a strength of 0.1 with their p50 / p95 / max strength and the share
of steps above 0.1, and a count of the rules above 0.1, 0.3 and 0.5 (with the shipped sets a neighbouring set is at 0.06 when an error is zero, so 0.1 is the first telling level) (docs/controllers.md).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH, MamdaniEngine
from coordland.controllers.fuzzy.spec import INPUT_LABELS, INPUT_NAMES, FuzzySpec

THRESHOLDS = (0.1, 0.3, 0.5)


@dataclass(frozen=True, slots=True)
class RuleStat:
    output: str
    when: tuple[str, str]
    source: str  # "paper Table 1 rule n" or ""
    p50: float
    p95: float
    max: float
    above_0_1: float  # share of steps with strength > 0.1


def airborne_inputs(path: Path, vehicles: tuple[str, ...] | None = None) -> np.ndarray:
    """The (n, 3) errors the controller saw in the air, all vehicles (or the ones named)."""
    from coordland.log.reader import read_run, read_topic

    run = read_run(path)
    rows = []
    for v in vehicles or tuple(run.vehicles):
        frame = read_topic(path, f"/{v}/controller")
        frame = frame[~frame["on_ground"].astype(bool)]
        rows.append(frame[list(INPUT_NAMES)].to_numpy(dtype=np.float64))
    return np.concatenate(rows)


def rule_stats(spec: FuzzySpec, x: np.ndarray) -> list[RuleStat]:
    """Per rule (both bases, row-major label order), the distribution of its strength over x."""
    w = MamdaniEngine(spec).rule_strengths(x)  # (n, 2, 49)
    out = []
    for j, rb in enumerate(spec.rule_bases):
        sources = {r.when: r.source for r in rb.rules}
        for k in range(w.shape[2]):
            when = (INPUT_LABELS[k // len(INPUT_LABELS)], INPUT_LABELS[k % len(INPUT_LABELS)])
            s = w[:, j, k]
            out.append(
                RuleStat(
                    rb.output,
                    when,
                    sources.get(when, ""),
                    float(np.median(s)),
                    float(np.quantile(s, 0.95)),
                    float(s.max()),
                    float(np.mean(s > 0.1)),
                )  # fmt: skip
            )
    return out


def format_stats(stats: list[RuleStat], min_max: float = 0.1) -> str:
    lines = []
    for output in dict.fromkeys(s.output for s in stats):
        mine = [s for s in stats if s.output == output]
        counts = ", ".join(f"{sum(s.max > t for s in mine)} rules > {t:g}" for t in THRESHOLDS)
        lines.append(f"{output}: {counts}")
        lines.append("  rule        p50     p95     max   share>0.1  source")
        for s in mine:
            if s.max > min_max:
                lines.append(
                    f"  {s.when[0]:>2} {s.when[1]:>2}   {s.p50:6.3f}  {s.p95:6.3f}  {s.max:6.3f}"
                    f"   {100 * s.above_0_1:6.1f} %   {s.source}"
                )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m coordland.controllers.fuzzy.firing")
    parser.add_argument("logs", nargs="+", type=Path, help="run logs of fuzzy or rmnc")
    parser.add_argument("--params", type=Path, default=DEFAULT_SPEC_PATH, help="fuzzy file")
    args = parser.parse_args(argv)
    from coordland.errors import InputError

    try:
        spec = FuzzySpec.load(args.params)
        x = np.concatenate([airborne_inputs(p) for p in args.logs])
    except InputError as exc:
        sys.stderr.write(f"coordland: error: {exc}\n")
        return 2
    print(f"{len(x)} airborne controller steps in {len(args.logs)} log(s)")
    print(format_stats(rule_stats(spec, x)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
