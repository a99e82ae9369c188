"""The evaluation cache: one JSON line per evaluated vector in ``DIR/cache.jsonl``.

Key: SHA-256 of the problem context (controller, scenario file hash, base parameter file hash,
evaluator tag, simulation seed, flight duration) followed by the exact bytes of the float64
parameter vector (little-endian). A vector seen before (a duplicate offspring, or a generation
re-asked after ``--resume``) costs nothing. JSON floats are written with ``repr`` and read back
bit-exact. A torn last line (the process was killed while appending) is dropped on load.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from coordland.errors import InputError


@dataclass(frozen=True, slots=True)
class CacheRecord:
    key: str
    x: tuple[float, ...]
    objectives: tuple[float, float]
    constraints: tuple[float, ...]  # in the evaluator's constraint_names order
    ok: bool
    error: str
    log: str | None  # relative to the run directory
    generation: int
    index: int
    end_reason: str = ""  # the run's end ("landed", "crash", ...) as the evaluator reported it


def context_digest(context: dict[str, object]) -> bytes:
    return hashlib.sha256(json.dumps(context, sort_keys=True).encode()).digest()


def vector_key(context: bytes, x: np.ndarray) -> str:
    h = hashlib.sha256(context)
    h.update(np.ascontiguousarray(x, dtype="<f8").tobytes())
    return h.hexdigest()


class EvalCache:
    """Append-only store of evaluations, loaded whole into memory."""

    def __init__(self, path: Path):
        self.path = path
        self.records: dict[str, CacheRecord] = {}
        if path.exists():
            self._load()

    def _load(self) -> None:
        text = self.path.read_text(encoding="utf-8")
        if text and not text.endswith("\n"):  # torn last line of a killed run: drop it
            text = text[: text.rfind("\n") + 1]
            tmp = self.path.with_name(self.path.name + ".partial")
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, self.path)
        for number, line in enumerate(text.split("\n"), start=1):
            if not line.strip():
                continue
            try:
                d = json.loads(line)
                rec = CacheRecord(
                    key=d["key"], x=tuple(d["x"]), objectives=(d["F"][0], d["F"][1]),
                    constraints=tuple(d["G"]), ok=d["ok"], error=d["error"], log=d["log"],
                    generation=d["generation"], index=d["index"],
                    end_reason=d.get("end_reason", ""),
                )  # fmt: skip
            except (json.JSONDecodeError, KeyError, IndexError, TypeError):
                raise InputError(
                    f"evaluation cache {self.path}: line {number} is malformed"
                ) from None
            self.records[rec.key] = rec

    def get(self, key: str) -> CacheRecord | None:
        return self.records.get(key)

    def add(self, records: list[CacheRecord]) -> None:
        """Append records and fsync (one write per generation)."""
        if not records:
            return
        text = "".join(
            json.dumps(
                {**{k: v for k, v in asdict(r).items() if k not in ("objectives", "constraints")},
                 "F": list(r.objectives), "G": list(r.constraints)},
                allow_nan=False,
            ) + "\n"
            for r in records
        )  # fmt: skip
        existed = self.path.exists()
        size = self.path.stat().st_size if existed else 0
        try:
            with self.path.open("a", encoding="utf-8") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
        except OSError:
            # a full or failing disk: leave the file as it was (a new one not at all, an old
            # one without a torn tail), so nothing half-written stays behind, then report it
            try:
                if existed:
                    os.truncate(self.path, size)
                else:
                    self.path.unlink(missing_ok=True)
            except OSError:
                pass
            raise
        for r in records:
            self.records[r.key] = r
