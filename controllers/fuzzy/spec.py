"""The Mamdani teacher's definition: sets, universes, rule bases and operators, validated.

Everything numeric about the fuzzy controller of the paper (section 3.1: Gaussian sets, Eq. 7,
seven per input; Table 1 rule base) lives in a JSON data file
(``controllers/data/fuzzy_default.json``), read by :mod:`coordland.controllers.fuzzy.rulefile`. This
module holds the typed, frozen form of that file, checks it whenever one is built (so a tuned
parameter vector is checked exactly like a file), and gives the tuner a flat view of the
centres and widths (paper section 3.4: NSGA-II tunes the centres and standard deviations of
the inputs' and outputs' sets).

The engine that evaluates a spec is :class:`coordland.controllers.fuzzy.engine.MamdaniEngine`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Literal

import numpy as np

from coordland.controllers.error_map import Augmentation
from coordland.errors import InputError

#: Input columns, in the order of :meth:`MamdaniEngine.evaluate`'s columns. Each is
#: measured minus desired (``e = x - x_d``, :class:`coordland.controllers.base.References`).
INPUT_NAMES: tuple[str, ...] = ("e_alpha_deg", "e_gamma_deg", "e_hdot_fps")
#: Output columns: TVC nozzle angle and elevator angle (degrees).
OUTPUT_NAMES: tuple[str, ...] = ("delta_t_deg", "delta_e_deg")
#: The seven input sets of paper section 3.1, in order of their centres.
INPUT_LABELS: tuple[str, ...] = ("NB", "NM", "NS", "ZE", "PS", "PM", "PB")

AndOperator = Literal["min", "product"]
ImplicationOperator = Literal["min", "product"]
AND_OPERATORS: tuple[str, ...] = ("min", "product")
IMPLICATION_OPERATORS: tuple[str, ...] = ("min", "product")
#: Bounds on the centroid resolution (number of equal cells of the output universe).
RESOLUTION_RANGE: tuple[int, int] = (10, 100_000)
#: Names of the scaling gains in the parameter vector (after every centre and width).
SCALING_NAMES: tuple[str, ...] = (
    *(f"scaling.input_gain.{n}" for n in INPUT_NAMES),
    *(f"scaling.output_gain.{n}" for n in OUTPUT_NAMES),
)


@dataclass(frozen=True, slots=True)
class GaussianSet:
    """One Gaussian fuzzy set, ``mu(x) = exp(-(x - centre)**2 / (2 * width**2))`` (paper Eq. 7)."""

    label: str
    centre: float  # c, in the variable's unit
    width: float  # sigma (standard deviation), in the variable's unit


@dataclass(frozen=True, slots=True)
class InputSpec:
    """An input variable: its universe (inputs are clipped to it) and its seven sets."""

    name: str
    universe: tuple[float, float]
    sets: tuple[GaussianSet, ...]
    notes: str = ""


@dataclass(frozen=True, slots=True)
class OutputSpec:
    """An output variable: universe (the centroid's domain), sets, and the sign flag.

    The engine returns ``sign * centroid``. ``sign`` is the one place to flip an actuator's
    convention (for the TVC nozzle it records the assumption that a positive angle pitches the
    nose down; docs/fuzzy.md).
    """

    name: str
    universe: tuple[float, float]
    sets: tuple[GaussianSet, ...]
    sign: int = 1
    notes: str = ""


@dataclass(frozen=True, slots=True)
class Rule:
    """``if inputs[0] is when[0] and inputs[1] is when[1] then output is then``."""

    when: tuple[str, str]
    then: str
    source: str = ""  # e.g. "paper Table 1 rule 8"; empty for rules of the design rule


@dataclass(frozen=True, slots=True)
class RuleBase:
    """The 7 x 7 rules of one output over two of the inputs."""

    output: str
    inputs: tuple[str, str]
    rules: tuple[Rule, ...]
    notes: str = ""

    def table(self) -> dict[tuple[str, str], str]:
        """The consequent of each ``(label of inputs[0], label of inputs[1])`` pair."""
        return {r.when: r.then for r in self.rules}


@dataclass(frozen=True, slots=True)
class Operators:
    """Mamdani operators. Aggregation is max and defuzzification the centroid, always.

    The centroid is taken at the midpoints of ``resolution`` equal cells of the output universe
    (the rule of pyfuzzylite's ``Centroid``, whose default resolution is 1000).
    """

    and_op: AndOperator = "min"
    implication: ImplicationOperator = "min"
    aggregation: Literal["max"] = "max"
    defuzzification: Literal["centroid"] = "centroid"
    resolution: int = 1000
    notes: str = ""


@dataclass(frozen=True, slots=True)
class Scaling:
    """Input normalisation and output gains of the map (fuzzy parameters, tuned by NSGA-II).

    The engine evaluates the rule base on ``input_gain[i] * e_i`` (then clipped to the input's
    universe) and returns ``output_gain[j] * sign_j * centroid_j``. So the physical error that
    reaches an input set's centre is ``centre / input_gain``: the gains decide which part of the
    rule base flight exercises, the universes and sets stay the paper's seven-set partition.
    """

    input_gain: tuple[float, float, float] = (1.0, 1.0, 1.0)  # per INPUT_NAMES entry
    output_gain: tuple[float, float] = (1.0, 1.0)  # per OUTPUT_NAMES entry
    notes: str = ""


@dataclass(frozen=True, slots=True)
class FuzzySpec:
    """A complete, validated Mamdani controller definition.

    Building one (from a file, a dict or :meth:`with_parameters`) validates it and raises
    :class:`~coordland.errors.InputError` naming ``origin`` and the first problem found.
    """

    operators: Operators
    inputs: tuple[InputSpec, ...]
    outputs: tuple[OutputSpec, ...]
    rule_bases: tuple[RuleBase, ...]
    notes: str = ""
    origin: str = field(default="<fuzzy spec>", compare=False)
    scaling: Scaling = Scaling()
    #: the helper loops around the map (``coordland.controllers.error_map.Augmentation``); None:
    #: the file has no ``augmentation`` block (the controller's defaults apply)
    augmentation: Augmentation | None = None

    def __post_init__(self) -> None:
        _validate(self)

    # -- files ---------------------------------------------------------------------------
    @classmethod
    def load(cls, path: str | Path) -> FuzzySpec:
        """Read and validate a fuzzy data file (JSON, ``coordland-fuzzy/1``)."""
        from coordland.controllers.fuzzy.rulefile import load_spec

        return load_spec(path)

    def to_dict(self) -> dict[str, object]:
        """The JSON-ready form, the exact inverse of the file reader."""
        from coordland.controllers.fuzzy.rulefile import spec_to_dict

        return spec_to_dict(self)

    def save(self, path: str | Path) -> None:
        """Write the spec as a data file that :meth:`load` reads back equal."""
        from coordland.controllers.fuzzy.rulefile import save_spec

        save_spec(self, path)

    # -- look-ups ------------------------------------------------------------------------
    def input(self, name: str) -> InputSpec:
        """The input variable called ``name``."""
        return self.inputs[INPUT_NAMES.index(name)]

    def rule_base(self, output: str) -> RuleBase:
        """The rule base whose consequents are sets of ``output``."""
        return self.rule_bases[OUTPUT_NAMES.index(output)]

    # -- the tuner's view ----------------------------------------------------------------
    def _variables(self) -> tuple[InputSpec | OutputSpec, ...]:
        return (*self.inputs, *self.outputs)

    def parameter_names(self) -> tuple[str, ...]:
        """Names of :meth:`parameter_vector`'s entries: ``"<variable>.<label>.centre|width"``.

        Order: inputs then outputs, each variable's sets in order, centre before width; then
        the scaling gains, ``"scaling.input_gain.<input>"`` and ``"scaling.output_gain.<output>"``.
        """
        return (
            tuple(
                f"{v.name}.{s.label}.{part}"
                for v in self._variables()
                for s in v.sets
                for part in ("centre", "width")
            )
            + SCALING_NAMES
        )

    def parameter_vector(self) -> np.ndarray:
        """Every centre and width as one float64 vector, in :meth:`parameter_names` order."""
        return np.array(
            [x for v in self._variables() for s in v.sets for x in (s.centre, s.width)]
            + [*self.scaling.input_gain, *self.scaling.output_gain],
            dtype=np.float64,
        )

    def with_parameters(self, x: Sequence[float] | np.ndarray) -> FuzzySpec:
        """A copy with the centres and widths taken from ``x`` (validated like a file).

        ``spec.with_parameters(spec.parameter_vector()) == spec`` exactly.
        """
        vec = np.asarray(x, dtype=np.float64)
        prefix = "parameter vector for "
        where = self.origin if self.origin.startswith(prefix) else prefix + self.origin
        n = len(self.parameter_names())
        if vec.shape != (n,):
            raise InputError(f"{where}: expected shape ({n},), got {vec.shape}")
        bad = np.flatnonzero(~np.isfinite(vec))
        if bad.size:
            name = self.parameter_names()[int(bad[0])]
            raise InputError(f"{where}: {name} is not finite ({vec[bad[0]]})")
        values = iter(vec.tolist())
        new_vars: list[InputSpec | OutputSpec] = []
        for v in self._variables():
            sets = tuple(replace(s, centre=next(values), width=next(values)) for s in v.sets)
            new_vars.append(replace(v, sets=sets))
        gains = [next(values) for _ in SCALING_NAMES]
        scaling = replace(
            self.scaling,
            input_gain=(gains[0], gains[1], gains[2]),
            output_gain=(gains[3], gains[4]),
        )
        k = len(self.inputs)
        return FuzzySpec(
            operators=self.operators,
            inputs=tuple(v for v in new_vars[:k] if isinstance(v, InputSpec)),
            outputs=tuple(v for v in new_vars[k:] if isinstance(v, OutputSpec)),
            rule_bases=self.rule_bases,
            notes=self.notes,
            origin=where,
            scaling=scaling,
            augmentation=self.augmentation,
        )


def default_bounds(
    spec: FuzzySpec,
    centre_fraction: float = 0.45,
    width_range: tuple[float, float] = (0.1, 1.5),
    gain_factor: float = 3.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Box bounds ``(lo, hi)`` on :meth:`FuzzySpec.parameter_vector` for the tuner.

    Each centre may move ``centre_fraction`` (< 0.5) of the gap to each neighbour (the edge
    sets use their one gap on both sides), clipped to the universe, so any vector inside the
    box keeps the centres strictly increasing and :meth:`FuzzySpec.with_parameters` accepts it.
    Each width lies in ``width_range`` times the mean spacing ``(hi - lo) / (n_sets - 1)`` of
    its variable's universe (the default files' widths are 0.4247 of it: neighbours cross at 0.5).
    Each scaling gain lies in ``[g / gain_factor, g * gain_factor]`` around the spec's own ``g``.
    """
    if not 0.0 < centre_fraction < 0.5:
        raise InputError(
            f"default_bounds: centre_fraction must be in (0, 0.5), got {centre_fraction}"
        )
    w_lo_frac, w_hi_frac = width_range
    if not 0.0 < w_lo_frac < w_hi_frac:
        raise InputError(f"default_bounds: width_range must be 0 < lo < hi, got {width_range}")
    lo: list[float] = []
    hi: list[float] = []
    for v in spec._variables():
        u_lo, u_hi = v.universe
        centres = [s.centre for s in v.sets]
        spacing = (u_hi - u_lo) / (len(centres) - 1)
        for i, c in enumerate(centres):
            gap_left = c - centres[i - 1] if i > 0 else centres[1] - c
            gap_right = centres[i + 1] - c if i + 1 < len(centres) else c - centres[i - 1]
            lo += [max(u_lo, c - centre_fraction * gap_left), w_lo_frac * spacing]
            hi += [min(u_hi, c + centre_fraction * gap_right), w_hi_frac * spacing]
    if not (math.isfinite(gain_factor) and gain_factor > 1.0):
        raise InputError(f"default_bounds: gain_factor must be > 1, got {gain_factor}")
    for g in (*spec.scaling.input_gain, *spec.scaling.output_gain):
        lo.append(g / gain_factor)
        hi.append(g * gain_factor)
    return np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)


# -- validation ----------------------------------------------------------------------------
def _finite(x: float) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _check_sets(where: str, universe: tuple[float, float], sets: tuple[GaussianSet, ...]) -> None:
    u_lo, u_hi = universe
    if not (_finite(u_lo) and _finite(u_hi) and u_lo < u_hi):
        raise InputError(f"{where}: universe must be two finite numbers lo < hi, got {universe}")
    labels = [s.label for s in sets]
    dup = sorted({lab for lab in labels if labels.count(lab) > 1})
    if dup:
        raise InputError(f"{where}: set labels must be unique, repeated: {', '.join(dup)}")
    for s in sets:
        if not (_finite(s.centre) and _finite(s.width)):
            raise InputError(f"{where}: set {s.label} centre and width must be finite numbers")
        if s.width <= 0.0:
            raise InputError(f"{where}: set {s.label} width must be > 0, got {s.width}")
        if not u_lo <= s.centre <= u_hi:
            raise InputError(
                f"{where}: set {s.label} centre {s.centre} is outside the universe [{u_lo}, {u_hi}]"
            )
    for a, b in zip(sets, sets[1:], strict=False):
        if not a.centre < b.centre:
            raise InputError(
                f"{where}: centres must increase in label order, but {a.label} = {a.centre} "
                f">= {b.label} = {b.centre}"
            )


def _validate(spec: FuzzySpec) -> None:
    o = spec.origin
    ops = spec.operators
    if ops.and_op not in AND_OPERATORS:
        raise InputError(f"{o}: operators.and must be one of {AND_OPERATORS}, got {ops.and_op!r}")
    if ops.implication not in IMPLICATION_OPERATORS:
        raise InputError(
            f"{o}: operators.implication must be one of {IMPLICATION_OPERATORS}, "
            f"got {ops.implication!r}"
        )
    if ops.aggregation != "max":
        raise InputError(f"{o}: operators.aggregation must be 'max', got {ops.aggregation!r}")
    if ops.defuzzification != "centroid":
        raise InputError(
            f"{o}: operators.defuzzification must be 'centroid', got {ops.defuzzification!r}"
        )
    r_lo, r_hi = RESOLUTION_RANGE
    if isinstance(ops.resolution, bool) or not isinstance(ops.resolution, int):
        raise InputError(f"{o}: operators.resolution must be an integer, got {ops.resolution!r}")
    if not r_lo <= ops.resolution <= r_hi:
        raise InputError(
            f"{o}: operators.resolution must be in [{r_lo}, {r_hi}], got {ops.resolution}"
        )

    names = tuple(v.name for v in spec.inputs)
    if names != INPUT_NAMES:
        raise InputError(
            f"{o}: inputs must be {list(INPUT_NAMES)} in that order, got {list(names)}"
        )
    for v in spec.inputs:
        where = f"{o}: input {v.name}"
        if len(v.sets) != len(INPUT_LABELS):
            raise InputError(f"{where}: expected {len(INPUT_LABELS)} sets, got {len(v.sets)}")
        _check_sets(where, v.universe, v.sets)
        labels = tuple(s.label for s in v.sets)
        if labels != INPUT_LABELS:
            raise InputError(f"{where}: labels must be {list(INPUT_LABELS)}, got {list(labels)}")

    names = tuple(v.name for v in spec.outputs)
    if names != OUTPUT_NAMES:
        raise InputError(
            f"{o}: outputs must be {list(OUTPUT_NAMES)} in that order, got {list(names)}"
        )
    for w in spec.outputs:
        where = f"{o}: output {w.name}"
        if len(w.sets) < 2:
            raise InputError(f"{where}: expected at least 2 sets, got {len(w.sets)}")
        _check_sets(where, w.universe, w.sets)
        if isinstance(w.sign, bool) or w.sign not in (1, -1):
            raise InputError(f"{where}: sign must be 1 or -1, got {w.sign!r}")

    sc = spec.scaling
    for label, gains, names in (
        ("input_gain", sc.input_gain, INPUT_NAMES),
        ("output_gain", sc.output_gain, OUTPUT_NAMES),
    ):
        if len(gains) != len(names):
            raise InputError(
                f"{o}: scaling.{label} must have {len(names)} entries, got {len(gains)}"
            )
        for name, g in zip(names, gains, strict=True):
            if not _finite(g) or g <= 0.0:
                raise InputError(
                    f"{o}: scaling.{label} for {name} must be a finite number > 0, got {g!r}"
                )

    bases = tuple(rb.output for rb in spec.rule_bases)
    if bases != OUTPUT_NAMES:
        raise InputError(
            f"{o}: rule_bases must be one per output, for {list(OUTPUT_NAMES)} in that order, "
            f"got {list(bases)}"
        )
    for rb in spec.rule_bases:
        _check_rule_base(o, rb, spec.outputs[OUTPUT_NAMES.index(rb.output)])


def _check_rule_base(o: str, rb: RuleBase, out: OutputSpec) -> None:
    where = f"{o}: rule base for {rb.output}"
    if len(rb.inputs) != 2 or rb.inputs[0] == rb.inputs[1]:
        raise InputError(
            f"{where}: inputs must be two different input names, got {list(rb.inputs)}"
        )
    for name in rb.inputs:
        if name not in INPUT_NAMES:
            raise InputError(f"{where}: unknown input {name!r}; valid: {list(INPUT_NAMES)}")
    out_labels = {s.label for s in out.sets}
    seen: set[tuple[str, str]] = set()
    for r in rb.rules:
        if len(r.when) != 2:
            raise InputError(f"{where}: rule {list(r.when)} must name exactly 2 labels")
        for name, lab in zip(rb.inputs, r.when, strict=True):
            if lab not in INPUT_LABELS:
                raise InputError(
                    f"{where}: rule {list(r.when)} uses unknown label {lab!r} for {name}; "
                    f"valid: {list(INPUT_LABELS)}"
                )
        if r.then not in out_labels:
            raise InputError(
                f"{where}: rule {list(r.when)} -> unknown output label {r.then!r}; "
                f"valid: {[s.label for s in out.sets]}"
            )
        if r.when in seen:
            raise InputError(f"{where}: more than one rule for {list(r.when)}")
        seen.add(r.when)
    n = len(INPUT_LABELS) ** 2
    if len(rb.rules) != n:
        missing = [(a, b) for a in INPUT_LABELS for b in INPUT_LABELS if (a, b) not in seen]
        raise InputError(
            f"{where}: expected {n} rules (one per label pair), got {len(rb.rules)}; "
            f"first missing pair: {list(missing[0])}"
        )
