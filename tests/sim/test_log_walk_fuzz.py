"""The compiled chunk walk against the Python walk on damaged chunk *contents* (lead review of
issue 11's compiled reader).

The story: the compiled reader (coordland/log/_logread.c) walks the records of each
decompressed chunk in C and hands every record it does not take back to the Python walk. Its
tests damage logs at the file level, where the chunk CRC catches nearly every flip before the C
walk runs, so the C walk had only seen intact records. Here the decompressed records of a real
log's chunks are damaged directly (bytes flipped, cut, inserted, lengths overwritten; channels
left undefined; topics wanted or not) and each is walked twice, with the compiled walk and with
the Python one: the same messages, the same definitions and the same error, every time.
"""

from __future__ import annotations

import random
from collections.abc import Iterator
from typing import Any

import pytest
from mcap.records import Chunk
from mcap.stream_reader import StreamReader

from coordland.cli import main
from coordland.log import reader

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def kernel() -> Any:
    if reader._kernel_module is None:  # test_log_kernel.py fails for a build without it
        pytest.skip(f"no compiled reader in this build: {reader._kernel_problem}")
    return reader._kernel_module


@pytest.fixture(scope="module")
def chunks_and_scan(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[bytes], Any]:
    out = tmp_path_factory.mktemp("walk")
    assert main(["run", "--out", str(out), "--name", "w", "--duration", "12", "--no-progress"]) == 0
    path = out / "w.mcap"
    with path.open("rb") as f:
        records = StreamReader(f, emit_chunks=True).records
        chunks = [reader._chunk_bytes(r) for r in records if isinstance(r, Chunk)]
    return chunks, reader._scan(path.read_bytes(), None)


def damaged(chunks: list[bytes], rng: random.Random) -> Iterator[bytes]:
    for _ in range(250):
        data = bytearray(rng.choice(chunks)[: rng.randint(1, 1 << 19)])
        for _ in range(rng.randint(0, 6)):
            i = rng.randrange(len(data))
            op = rng.random()
            if op < 0.5:
                data[i] = rng.randrange(256)
            elif op < 0.7:
                del data[i : i + rng.randint(1, 40)]
            elif op < 0.9:
                data[i:i] = rng.randbytes(rng.randint(1, 30))
            else:  # a length or a time field, say
                data[i : i + 8] = rng.randrange(2**64).to_bytes(8, "little")
        yield bytes(data)


def walk(data: bytes, full: Any, kernel: Any, seed: int) -> tuple[Any, ...]:
    rng = random.Random(seed)
    scan = reader._Scan()
    drop = set(rng.sample(sorted(full.channels), rng.randint(0, 2)))  # not defined yet
    scan.channels = {k: v for k, v in full.channels.items() if k not in drop}
    scan.schemas = dict(full.schemas)
    wanted_ids = {k for k in scan.channels if rng.random() < 0.7}
    for k in wanted_ids:
        scan.times[k], scan.data[k] = [], []
    wanted_topics = None if rng.random() < 0.5 else {"none of them"}
    saved = reader._kernel_module
    reader._kernel_module = kernel
    try:
        reader._scan_chunk(scan, data, wanted_topics, wanted_ids)
        error = None
    except Exception as exc:  # the same exception type either way
        error = type(exc).__name__
    finally:
        reader._kernel_module = saved
    return error, scan.times, scan.data, sorted(scan.channels), sorted(wanted_ids)


def test_compiled_walk_agrees_with_python_walk_on_damaged_chunks(
    chunks_and_scan: tuple[list[bytes], Any], kernel: Any
) -> None:
    chunks, full = chunks_and_scan
    rng = random.Random(20261216)
    for n, data in enumerate(damaged(chunks, rng)):
        seed = rng.randrange(2**32)
        compiled, python = walk(data, full, kernel, seed), walk(data, full, None, seed)
        assert compiled == python, f"case {n}: {compiled[0]} against {python[0]}"


def test_damage_reaches_the_compiled_walk(
    chunks_and_scan: tuple[list[bytes], Any], kernel: Any
) -> None:
    # the cases above are not all refused before any message: most walks take messages
    chunks, full = chunks_and_scan
    rng = random.Random(20261216)
    took = sum(
        any(walk(data, full, kernel, rng.randrange(2**32))[1].values())
        for data in damaged(chunks, rng)
    )
    assert took > 100
