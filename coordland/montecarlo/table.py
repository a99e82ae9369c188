"""The results table: one row per run x controller x vehicle, streamed to CSV and Parquet.

Each finished run leaves ``runs/<controller>/mc_KKKK.rows.json`` (written atomically after its
log got its final name); the table is assembled from those files in (controller, run) order,
a few hundred rows at a time, so memory does not grow with the number of runs and an
interrupted-then-resumed campaign writes the same bytes as an uninterrupted one. Floats are
written exactly (``repr``) in the CSV, NaN as an empty field.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from coordland.montecarlo.draws import RUN_KEYS, VEHICLE_KEYS

#: Column -> type ("int", "str", "bool", "float"), in table order.
COLUMNS: dict[str, str] = {
    "run": "int", "controller": "str", "seed": "int", "wind_kts": "float", "wind_from_deg": "float",
    "vehicle": "str", "process_ok": "bool", "landed": "bool", "end_reason": "str", "fault": "str",
    "touched_down": "bool", "sink_rate_fps": "float", "touchdown_x_m": "float", "touchdown_y_m": "float",
    "touchdown_t_s": "float", "touchdown_spread_s": "float", "nz_peak_g": "float",
    "nz_peak_airborne_g": "float", "nz_peak_touchdown_g": "float", "j1_deg2s": "float", "j2_deg2s": "float",
    "elevator_max_abs_deg": "float", "tvc_max_abs_deg": "float",
    **{k: "float" for k in RUN_KEYS if k not in ("wind_kts", "wind_from_deg")},
    **dict.fromkeys(VEHICLE_KEYS, "float"),
    "log": "str",
}  # fmt: skip
BATCH_ROWS = 512


def _cell(value: Any, kind: str) -> Any:
    if kind == "float":
        return math.nan if value is None else float(value)
    if kind == "int":
        return int(value)
    if kind == "bool":
        return bool(value)
    return "" if value is None else str(value)


def normalise(row: dict[str, Any]) -> dict[str, Any]:
    """Every column present, with its type (missing floats NaN, strings empty)."""
    return {k: _cell(row.get(k), kind) for k, kind in COLUMNS.items()}


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``path`` through ``path.partial``: fsync, rename; a failure leaves ``path`` as it was."""
    tmp = path.with_name(path.name + ".partial")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_rows(path: Path, rows: list[dict[str, Any]]) -> None:
    atomic_write_text(path, json.dumps([normalise(r) for r in rows]) + "\n")


def read_rows(path: Path) -> list[dict[str, Any]]:
    return [normalise(r) for r in json.loads(path.read_text(encoding="utf-8"))]


def _csv_text(value: Any, kind: str) -> str:
    if kind == "float":
        return "" if math.isnan(value) else repr(value)
    return str(value)


def _batches(rows: Iterable[dict[str, Any]]) -> Iterator[list[dict[str, Any]]]:
    batch: list[dict[str, Any]] = []
    for row in rows:
        batch.append(row)
        if len(batch) >= BATCH_ROWS:
            yield batch
            batch = []
    if batch:
        yield batch


def arrow_schema() -> Any:
    import pyarrow as pa

    types = {"int": pa.int64(), "str": pa.string(), "bool": pa.bool_(), "float": pa.float64()}
    return pa.schema([(k, types[kind]) for k, kind in COLUMNS.items()])


def write_table(rows: Iterable[dict[str, Any]], csv_path: Path, parquet_path: Path) -> int:
    """Stream ``rows`` into both files (each through ``.partial``, renamed at the end)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    schema = arrow_schema()
    csv_tmp = csv_path.with_name(csv_path.name + ".partial")
    pq_tmp = parquet_path.with_name(parquet_path.name + ".partial")
    n = 0
    try:
        with open(csv_tmp, "w", encoding="utf-8", newline="") as f:
            out = csv.writer(f, lineterminator="\n")
            out.writerow(COLUMNS)
            with pq.ParquetWriter(pq_tmp, schema, compression="zstd") as pw:
                for batch in _batches(rows):
                    for r in batch:
                        out.writerow([_csv_text(r[k], kind) for k, kind in COLUMNS.items()])
                    cols = {k: [r[k] for r in batch] for k in COLUMNS}
                    pw.write_table(pa.table(cols, schema=schema))
                    n += len(batch)
            f.flush()
            os.fsync(f.fileno())
        os.replace(csv_tmp, csv_path)
        os.replace(pq_tmp, parquet_path)
    except BaseException:
        csv_tmp.unlink(missing_ok=True)
        pq_tmp.unlink(missing_ok=True)
        raise
    return n
