"""Read and write the fuzzy data file (JSON, format ``coordland-fuzzy/1``).

Reading is strict: duplicate keys, ``NaN``/``Infinity``, unknown keys, booleans where numbers
belong and wrong types are all :class:`~coordland.errors.InputError` with one line naming the
file and the problem. The semantic checks (set counts, labels, widths, centres, rule coverage)
run when the :class:`~coordland.controllers.fuzzy.spec.FuzzySpec` is built.

Layout of the file (see ``controllers/data/fuzzy_default.json``)::

    {"format": "coordland-fuzzy/1", "notes": "...",
     "operators": {"and": "min", "implication": "min", "aggregation": "max",
                   "defuzzification": "centroid", "resolution": 1000},
     "inputs":  [{"name": "e_alpha_deg", "universe": [-6.0, 6.0],
                  "sets": [{"label": "NB", "centre": -6.0, "width": 0.8493}, ...]}, ...],
     "outputs": [{"name": "delta_t_deg", "universe": [-20.0, 20.0], "sign": 1, "sets": [...]}, ...],
     "rule_bases": [{"output": "delta_t_deg", "inputs": ["e_hdot_fps", "e_gamma_deg"],
                     "rules": [{"if": ["PB", "ZE"], "then": "PL", "source": "..."}, ...]}, ...]}

``notes`` is allowed on every object except sets and rules; rules may carry ``source``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, NoReturn

from coordland.controllers.error_map import Augmentation
from coordland.controllers.fuzzy.spec import (
    FuzzySpec,
    GaussianSet,
    InputSpec,
    Operators,
    OutputSpec,
    Rule,
    RuleBase,
    Scaling,
)
from coordland.errors import InputError

FORMAT = "coordland-fuzzy/1"


class _Reader:
    """Typed access to parsed JSON that raises InputError naming the file and the JSON path."""

    def __init__(self, origin: str) -> None:
        self.origin = origin

    def fail(self, where: str, problem: str) -> NoReturn:
        raise InputError(f"{self.origin}: {where}: {problem}")

    def obj(self, x: Any, where: str, required: tuple[str, ...], optional: tuple[str, ...]) -> dict:
        if not isinstance(x, dict):
            self.fail(where, f"expected an object, got {type(x).__name__}")
        missing = [k for k in required if k not in x]
        if missing:
            self.fail(where, f"missing key {missing[0]!r}")
        unknown = sorted(set(x) - set(required) - set(optional))
        if unknown:
            self.fail(where, f"unknown key {unknown[0]!r}; valid: {list(required + optional)}")
        return x

    def list_(self, x: Any, where: str) -> list:
        if not isinstance(x, list):
            self.fail(where, f"expected a list, got {type(x).__name__}")
        return x

    def str_(self, x: Any, where: str) -> str:
        if not isinstance(x, str):
            self.fail(where, f"expected a string, got {x!r}")
        return x

    def num(self, x: Any, where: str) -> float:
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            self.fail(where, f"expected a number, got {x!r}")
        return float(x)

    def int_(self, x: Any, where: str) -> int:
        if isinstance(x, bool) or not isinstance(x, int):
            self.fail(where, f"expected an integer, got {x!r}")
        return x

    def pair(self, x: Any, where: str) -> tuple[float, float]:
        items = self.list_(x, where)
        if len(items) != 2:
            self.fail(where, f"expected [lo, hi], got {items!r}")
        return self.num(items[0], where), self.num(items[1], where)


def _sets(rd: _Reader, x: Any, where: str) -> tuple[GaussianSet, ...]:
    out = []
    for i, item in enumerate(rd.list_(x, where)):
        w = f"{where}[{i}]"
        d = rd.obj(item, w, ("label", "centre", "width"), ())
        out.append(
            GaussianSet(
                label=rd.str_(d["label"], f"{w}.label"),
                centre=rd.num(d["centre"], f"{w}.centre"),
                width=rd.num(d["width"], f"{w}.width"),
            )
        )
    return tuple(out)


def spec_from_dict(data: Any, origin: str = "<dict>") -> FuzzySpec:
    """Build and validate a spec from the parsed JSON form; ``origin`` names it in errors."""
    rd = _Reader(origin)
    top = rd.obj(
        data,
        "top level",
        ("format", "operators", "inputs", "outputs", "rule_bases"),
        ("notes", "scaling", "augmentation"),
    )
    if top["format"] != FORMAT:
        rd.fail("format", f"expected {FORMAT!r}, got {top['format']!r}")
    op = rd.obj(
        top["operators"],
        "operators",
        ("and", "implication", "aggregation", "defuzzification", "resolution"),
        ("notes",),
    )
    operators = Operators(
        and_op=rd.str_(op["and"], "operators.and"),  # type: ignore[arg-type]
        implication=rd.str_(op["implication"], "operators.implication"),  # type: ignore[arg-type]
        aggregation=rd.str_(op["aggregation"], "operators.aggregation"),  # type: ignore[arg-type]
        defuzzification=rd.str_(op["defuzzification"], "operators.defuzzification"),  # type: ignore[arg-type]
        resolution=rd.int_(op["resolution"], "operators.resolution"),
        notes=rd.str_(op.get("notes", ""), "operators.notes"),
    )
    inputs = []
    for i, item in enumerate(rd.list_(top["inputs"], "inputs")):
        w = f"inputs[{i}]"
        d = rd.obj(item, w, ("name", "universe", "sets"), ("notes",))
        inputs.append(
            InputSpec(
                name=rd.str_(d["name"], f"{w}.name"),
                universe=rd.pair(d["universe"], f"{w}.universe"),
                sets=_sets(rd, d["sets"], f"{w}.sets"),
                notes=rd.str_(d.get("notes", ""), f"{w}.notes"),
            )
        )
    outputs = []
    for i, item in enumerate(rd.list_(top["outputs"], "outputs")):
        w = f"outputs[{i}]"
        d = rd.obj(item, w, ("name", "universe", "sign", "sets"), ("notes",))
        outputs.append(
            OutputSpec(
                name=rd.str_(d["name"], f"{w}.name"),
                universe=rd.pair(d["universe"], f"{w}.universe"),
                sets=_sets(rd, d["sets"], f"{w}.sets"),
                sign=rd.int_(d["sign"], f"{w}.sign"),
                notes=rd.str_(d.get("notes", ""), f"{w}.notes"),
            )
        )
    bases = []
    for i, item in enumerate(rd.list_(top["rule_bases"], "rule_bases")):
        w = f"rule_bases[{i}]"
        d = rd.obj(item, w, ("output", "inputs", "rules"), ("notes",))
        names = tuple(rd.str_(n, f"{w}.inputs") for n in rd.list_(d["inputs"], f"{w}.inputs"))
        if len(names) != 2:
            rd.fail(f"{w}.inputs", f"expected 2 input names, got {list(names)}")
        rules = []
        for j, r in enumerate(rd.list_(d["rules"], f"{w}.rules")):
            wr = f"{w}.rules[{j}]"
            rr = rd.obj(r, wr, ("if", "then"), ("source",))
            when = tuple(rd.str_(lab, f"{wr}.if") for lab in rd.list_(rr["if"], f"{wr}.if"))
            if len(when) != 2:
                rd.fail(f"{wr}.if", f"expected 2 labels, got {list(when)}")
            rules.append(
                Rule(
                    when=(when[0], when[1]),
                    then=rd.str_(rr["then"], f"{wr}.then"),
                    source=rd.str_(rr.get("source", ""), f"{wr}.source"),
                )
            )
        bases.append(
            RuleBase(
                output=rd.str_(d["output"], f"{w}.output"),
                inputs=(names[0], names[1]),
                rules=tuple(rules),
                notes=rd.str_(d.get("notes", ""), f"{w}.notes"),
            )
        )
    scaling = Scaling()
    if "scaling" in top:
        sc = rd.obj(top["scaling"], "scaling", ("input_gain", "output_gain"), ("notes",))
        gin = [
            rd.num(g, "scaling.input_gain")
            for g in rd.list_(sc["input_gain"], "scaling.input_gain")
        ]
        gout = [
            rd.num(g, "scaling.output_gain")
            for g in rd.list_(sc["output_gain"], "scaling.output_gain")
        ]
        if len(gin) != 3 or len(gout) != 2:
            rd.fail(
                "scaling",
                f"expected 3 input gains and 2 output gains, got {len(gin)} and {len(gout)}",
            )
        scaling = Scaling(
            (gin[0], gin[1], gin[2]),
            (gout[0], gout[1]),
            rd.str_(sc.get("notes", ""), "scaling.notes"),
        )
    augmentation = None
    if "augmentation" in top:
        augmentation = _augmentation(rd, top["augmentation"])
    return FuzzySpec(
        operators=operators,
        inputs=tuple(inputs),
        outputs=tuple(outputs),
        rule_bases=tuple(bases),
        notes=rd.str_(top.get("notes", ""), "notes"),
        origin=origin,
        scaling=scaling,
        augmentation=augmentation,
    )


_AUGMENTATION_NUMBERS = (
    "kq_deg_per_dps", "damper_limit_deg", "ki_deg_per_ft", "integral_limit_deg", "alpha_tau_s",
    "lift_tau_s", "lift_gain", "lift_limit_deg",
)  # fmt: skip


def _augmentation(rd: _Reader, x: Any) -> Augmentation:
    d = rd.obj(x, "augmentation", ("enabled",), (*_AUGMENTATION_NUMBERS, "notes"))
    names = tuple(
        rd.str_(n, "augmentation.enabled") for n in rd.list_(d["enabled"], "augmentation.enabled")
    )
    values = {k: rd.num(d[k], f"augmentation.{k}") for k in _AUGMENTATION_NUMBERS if k in d}
    try:
        return Augmentation(enabled=names, **values)  # type: ignore[arg-type]
    except InputError as exc:
        rd.fail("augmentation", str(exc).removeprefix("augmentation: "))


def augmentation_to_dict(aug: Augmentation) -> dict[str, object]:
    """The ``augmentation`` block of a fuzzy data file."""
    return {"enabled": list(aug.enabled)} | {k: getattr(aug, k) for k in _AUGMENTATION_NUMBERS}


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    keys = [k for k, _ in pairs]
    for k in keys:
        if keys.count(k) > 1:
            raise ValueError(f"duplicate key {k!r}")
    return dict(pairs)


def _no_constants(name: str) -> NoReturn:
    raise ValueError(f"non-finite number {name}")


def load_spec(path: str | Path) -> FuzzySpec:
    """Read, parse and validate a fuzzy data file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{p}: cannot read fuzzy data file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise InputError(f"{p}: fuzzy data file is not UTF-8 text") from None
    try:
        data = json.loads(text, object_pairs_hook=_no_duplicates, parse_constant=_no_constants)
    except json.JSONDecodeError as exc:
        raise InputError(
            f"{p}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except ValueError as exc:
        raise InputError(f"{p}: malformed fuzzy data file: {exc}") from None
    return spec_from_dict(data, origin=str(p))


def _with_notes(d: dict[str, object], notes: str) -> dict[str, object]:
    if notes:
        d["notes"] = notes
    return d


def _sets_dict(sets: tuple[GaussianSet, ...]) -> list[dict[str, object]]:
    return [{"label": s.label, "centre": s.centre, "width": s.width} for s in sets]


def spec_to_dict(spec: FuzzySpec) -> dict[str, object]:
    """The JSON form of ``spec``; :func:`spec_from_dict` of it equals ``spec``."""
    ops = spec.operators
    rule_bases = []
    for rb in spec.rule_bases:
        rules: list[dict[str, object]] = []
        for r in rb.rules:
            rd: dict[str, object] = {"if": list(r.when), "then": r.then}
            if r.source:
                rd["source"] = r.source
            rules.append(rd)
        d = _with_notes({"output": rb.output, "inputs": list(rb.inputs)}, rb.notes)
        d["rules"] = rules
        rule_bases.append(d)
    extra: dict[str, object] = {}
    sc = spec.scaling
    if sc != Scaling():
        extra["scaling"] = _with_notes(
            {"input_gain": list(sc.input_gain), "output_gain": list(sc.output_gain)}, sc.notes
        )
    if spec.augmentation is not None:
        extra["augmentation"] = augmentation_to_dict(spec.augmentation)
    return (
        _with_notes(
            {"format": FORMAT},
            spec.notes,
        )
        | extra
        | {
            "operators": _with_notes(
                {
                    "and": ops.and_op,
                    "implication": ops.implication,
                    "aggregation": ops.aggregation,
                    "defuzzification": ops.defuzzification,
                    "resolution": ops.resolution,
                },
                ops.notes,
            ),
            "inputs": [
                _with_notes({"name": v.name, "universe": list(v.universe)}, v.notes)
                | {"sets": _sets_dict(v.sets)}
                for v in spec.inputs
            ],
            "outputs": [
                _with_notes({"name": v.name, "universe": list(v.universe), "sign": v.sign}, v.notes)
                | {"sets": _sets_dict(v.sets)}
                for v in spec.outputs
            ],
            "rule_bases": rule_bases,
        }
    )


def _format(x: object, indent: int) -> str:
    """JSON with one set or rule per line and short lists inline (readable 7 x 7 tables)."""
    pad = "  " * indent
    inner = "  " * (indent + 1)
    if isinstance(x, dict):
        if "label" in x or "if" in x:
            return json.dumps(x)
        if "input_gain" in x or "enabled" in x:
            return json.dumps(x)
        items = [f"{inner}{json.dumps(k)}: {_format(v, indent + 1)}" for k, v in x.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(x, list):
        if all(not isinstance(e, (dict, list)) for e in x):
            return json.dumps(x)
        return "[\n" + ",\n".join(inner + _format(e, indent + 1) for e in x) + "\n" + pad + "]"
    if isinstance(x, float) and not math.isfinite(x):
        raise InputError(f"cannot write non-finite number {x} to a fuzzy data file")
    return json.dumps(x)


def save_spec(spec: FuzzySpec, path: str | Path) -> None:
    """Write ``spec`` to ``path`` atomically (a temporary file, then rename)."""
    p = Path(path)
    text = _format(spec_to_dict(spec), 0) + "\n"
    tmp = p.with_name(p.name + ".partial")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, p)
    except OSError as exc:
        raise InputError(f"{p}: cannot write fuzzy data file ({exc.strerror or exc})") from None
