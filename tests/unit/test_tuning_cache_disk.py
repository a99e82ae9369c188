"""The evaluation cache on a disk that refuses the write.

The story (issue 12's leftover): `coordland tune` on a full disk left an empty `cache.jsonl`
behind (the append opened, created the file, then failed), and an append that failed half-way
could leave a torn tail. A failed append now leaves the file as it was: a new one not at all,
an old one byte for byte."""

from __future__ import annotations

import errno
import os
from pathlib import Path

import pytest

from coordland.tuning.cache import CacheRecord, EvalCache

pytestmark = pytest.mark.unit


def record(key: str, index: int) -> CacheRecord:
    return CacheRecord(key, (1.0, 2.0), (3.0, 4.0), (-1.0,), True, "", None, 1, index, "landed")


def refuse_fsync(fd: int) -> None:
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_refused_first_append_leaves_no_file(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "cache.jsonl"
    cache = EvalCache(path)
    monkeypatch.setattr(os, "fsync", refuse_fsync)
    with pytest.raises(OSError, match="No space"):
        cache.add([record("a", 0)])
    assert not path.exists()
    assert cache.get("a") is None


def test_a_refused_append_leaves_the_old_records_byte_for_byte(tmp_path: Path, monkeypatch) -> None:
    path = tmp_path / "cache.jsonl"
    EvalCache(path).add([record("a", 0)])
    before = path.read_bytes()
    cache = EvalCache(path)
    monkeypatch.setattr(os, "fsync", refuse_fsync)
    with pytest.raises(OSError, match="No space"):
        cache.add([record("b", 1), record("c", 2)])
    assert path.read_bytes() == before
    monkeypatch.undo()
    again = EvalCache(path)
    assert again.get("a") is not None and again.get("b") is None
