"""Writing and printing metrics: JSON with NaN as null, CSV, a terminal table."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from coordland.atomic import atomic_paths
from coordland.errors import InputError


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, +/-inf) replaced by None, recursively;
    numpy scalars become Python numbers."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if hasattr(value, "item") and not isinstance(value, (str, bytes)):
        value = value.item()  # numpy scalar
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def to_json_text(data: Mapping[str, Any]) -> str:
    """Strict JSON (no NaN tokens): non-finite numbers are written as null."""
    return json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n"


def write_outputs(
    frame: pd.DataFrame, data: Mapping[str, Any], out_dir: Path, stem: str
) -> tuple[Path, Path]:
    """Write ``<stem>.csv`` and ``<stem>.json`` into ``out_dir`` (created if missing).

    Raises InputError if either file exists (nothing is written then), if ``stem`` is not a
    plain file name, or if ``out_dir`` is not a directory.
    """
    if not stem or Path(stem).name != stem or stem in (".", ".."):
        raise InputError(f"metrics stem {stem!r}: must be a plain file name")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"metrics output directory {out_dir}: exists and is not a directory")
    csv_path, json_path = out_dir / f"{stem}.csv", out_dir / f"{stem}.json"
    for path in (csv_path, json_path):
        if path.exists():
            raise InputError(f"metrics output {path}: already exists, refusing to overwrite")
    json_text = to_json_text(data)
    out_dir.mkdir(parents=True, exist_ok=True)
    # both files or neither, never half-written: a full disk is one line (coordland/atomic.py)
    with atomic_paths([csv_path, json_path]) as (csv_tmp, json_tmp):
        with open(csv_tmp, "x", encoding="utf-8", newline="") as f:
            frame.to_csv(f, index=False)
        with open(json_tmp, "x", encoding="utf-8") as f:
            f.write(json_text)
    return csv_path, json_path


_ABSENT = object()


def _cell(value: Any) -> str:
    if value is _ABSENT:
        return ""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4g}"
    return str(value)


def format_rows(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    """A transposed text table: one line per metric, one column per row (vehicle, team).

    Cells: blank where a row lacks the metric, "-" for None, "nan" for an undefined number.
    """
    header = ["metric"] + [_cell(r.get("vehicle", "")) for r in rows]
    body = [
        [name] + [_cell(r.get(name, _ABSENT)) for r in rows]
        for name in columns
        if name != "vehicle"
    ]
    table = [header] + body
    widths = [max(len(line[i]) for line in table) for i in range(len(header))]
    lines = [
        "  ".join(
            cell.ljust(w) if i == 0 else cell.rjust(w)
            for i, (cell, w) in enumerate(zip(line, widths, strict=True))
        ).rstrip()
        for line in table
    ]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
