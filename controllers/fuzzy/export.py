"""The same controller as a pyfuzzylite engine: the independent oracle and an FLL export.

pyfuzzylite (``import fuzzylite as fl``, version 8, a dev dependency) implements Mamdani
inference with analytic Gaussians and a midpoint-rule centroid; built from the same
:class:`~coordland.controllers.fuzzy.spec.FuzzySpec` it must give the same numbers as
:class:`~coordland.controllers.fuzzy.engine.MamdaniEngine` (tests/unit/test_fuzzy_oracles.py).

Mapping of the operators: AND min -> ``fl.Minimum``, product -> ``fl.AlgebraicProduct``;
implication likewise; aggregation max -> ``fl.Maximum``; centroid -> ``fl.Centroid(resolution)``.
Inputs get ``lock_range=True`` (pyfuzzylite's default, False, does not clip to the universe);
outputs get ``default_value=0.0`` (our engine's value when no rule fires) and no lock. The output
``sign`` and the ``scaling`` gains have no pyfuzzylite equivalent: :func:`evaluate_fuzzylite`
multiplies the inputs by the input gains before and the outputs by sign and gain afterwards.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from coordland.controllers.fuzzy.spec import INPUT_NAMES, FuzzySpec


def to_fuzzylite(spec: FuzzySpec) -> Any:
    """A ``fuzzylite.Engine`` equivalent to ``spec`` (sign flags excepted; see module notes)."""
    import fuzzylite as fl

    norms = {"min": fl.Minimum, "product": fl.AlgebraicProduct}
    engine = fl.Engine(name="coordland_fuzzy", description="coordland Mamdani teacher")
    for v in spec.inputs:
        engine.input_variables.append(
            fl.InputVariable(
                name=v.name,
                minimum=v.universe[0],
                maximum=v.universe[1],
                lock_range=True,
                terms=[fl.Gaussian(s.label, s.centre, s.width) for s in v.sets],
            )
        )
    for w in spec.outputs:
        engine.output_variables.append(
            fl.OutputVariable(
                name=w.name,
                minimum=w.universe[0],
                maximum=w.universe[1],
                aggregation=fl.Maximum(),
                defuzzifier=fl.Centroid(spec.operators.resolution),
                default_value=0.0,
                terms=[fl.Gaussian(s.label, s.centre, s.width) for s in w.sets],
            )
        )
    for rb in spec.rule_bases:
        a, b = rb.inputs
        engine.rule_blocks.append(
            fl.RuleBlock(
                name=rb.output,
                conjunction=norms[spec.operators.and_op](),
                implication=norms[spec.operators.implication](),
                activation=fl.General(),
                rules=[
                    fl.Rule.create(
                        f"if {a} is {r.when[0]} and {b} is {r.when[1]} then {rb.output} is {r.then}",
                        engine,
                    )
                    for r in rb.rules
                ],
            )
        )
    return engine


def evaluate_fuzzylite(engine: Any, spec: FuzzySpec, x: np.ndarray) -> np.ndarray:
    """Run a :func:`to_fuzzylite` engine on rows of ``x`` (n, 3) -> (n, 2), signs applied.

    pyfuzzylite 8 accepts arrays as input values and evaluates them in one ``process()``.
    """
    arr = np.atleast_2d(np.asarray(x, dtype=np.float64)) * np.array(spec.scaling.input_gain)
    for name, column in zip(INPUT_NAMES, arr.T, strict=True):
        engine.input_variable(name).value = column.copy()
    engine.process()
    out = np.column_stack([np.atleast_1d(v.value) for v in engine.output_variables])
    gains = spec.scaling.output_gain
    return out * np.array([float(o.sign) * g for o, g in zip(spec.outputs, gains, strict=True)])


def to_fll(spec: FuzzySpec, decimals: int = 9) -> str:
    """The controller in the FuzzyLite Language (readable by fuzzylite, QtFuzzyLite).

    Numbers are written with ``decimals`` decimals (pyfuzzylite's default setting is 3); the
    output ``sign`` flags are not representable in FLL and are left out.
    """
    import fuzzylite as fl

    with fl.settings.context(decimals=decimals):
        return str(fl.FllExporter().to_string(to_fuzzylite(spec)))
