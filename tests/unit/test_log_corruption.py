"""Damaged run logs are reported as corrupt, never read as complete with a wrong value.

The story (issue 12, class 1): the reader did not check MCAP CRCs. A single flipped bit in a
finished log was read as complete with a wrong value (a3's x_m 1026.652152924065 instead of
...465); most flips that were caught were called "incomplete (no MCAP footer)" although the file
was complete, and ``--allow-partial`` then dropped everything after the flip. Now every chunk
CRC, the data-section CRC and the summary CRC are checked; a damaged file says "corrupt (...)"
with the offset of the bad chunk, a cut-short one still says "incomplete", and ``allow_partial``
keeps every chunk that reads back intact, before and after the damage.
"""

from __future__ import annotations

import random
import struct
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType

import coordland.log.writer as writer_module
from coordland.errors import InputError
from coordland.log.fields import STATE_FIELDS
from coordland.log.reader import read_run, read_topic
from coordland.log.writer import RunLogWriter

pytestmark = pytest.mark.unit

N_STEPS = 200  # 5 s at 40 Hz, flushed every second: five chunks


def _state(t_s: float, k: int) -> list[float | bool]:
    return [t_s if n == "t_s" else (k % 2 == 0 if kind is bool else 1000.0 + k / 7.0 + i)
            for i, (n, kind) in enumerate(STATE_FIELDS.items())]  # fmt: skip


def write_log(path: Path) -> Path:
    with RunLogWriter(path, vehicles=["a1", "a2"], metadata={"controller": "t"},
                      flush_interval_s=1.0) as log:  # fmt: skip
        for k in range(N_STEPS):
            t_s = k * 0.025
            for v in ("a1", "a2"):
                log.state(v, t_s, _state(t_s, k))
        log.touchdown("a2", 4.9, (4.9, 2.0, 400.0, 0.5, 120.0, 3.0, 1.1))
    return path


def chunks(path: Path) -> list[tuple[int, int]]:
    """(offset, length) of each chunk record, from mcap's own summary (chunk indexes)."""
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return sorted((c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes)


def flipped(path: Path, offset: int, bit: int = 0, name: str = "bad.mcap") -> Path:
    blob = bytearray(path.read_bytes())
    blob[offset] ^= 1 << bit
    out = path.with_name(name)
    out.write_bytes(bytes(blob))
    return out


def refused(path: Path) -> str:
    with pytest.raises(InputError) as info:
        read_run(path)
    text = str(info.value)
    assert "\n" not in text
    return text


@pytest.fixture()
def log(tmp_path: Path) -> Path:
    return write_log(tmp_path / "run.mcap")


def test_the_log_has_several_chunks_and_reads_back(log: Path) -> None:
    assert len(chunks(log)) == 5
    assert read_run(log).complete


@pytest.mark.parametrize("which", range(5))
def test_flip_in_each_chunk_names_that_chunk(log: Path, which: int) -> None:
    offset, length = chunks(log)[which]
    bad = flipped(log, offset + length - 20, bit=3)  # inside the compressed records
    text = refused(bad)
    assert f"corrupt (CRC mismatch in the chunk at offset {offset})" in text or (
        f"corrupt (the chunk at offset {offset} does not decompress" in text
    )
    assert "incomplete" not in text
    # every other chunk is recovered: only the 40 rows (1 s) of the damaged chunk are missing
    run = read_run(bad, allow_partial=True)
    assert not run.complete
    original = read_run(log)
    for v in ("a1", "a2"):
        got = run.state[v]
        assert len(got) == N_STEPS - 40
        lost = original.state[v]["t_s"].between(which, which + 0.99)
        assert got.values.tolist() == original.state[v][~lost].values.tolist()
    assert ("a2" in run.touchdown) == (which != 4)


@pytest.mark.parametrize(
    ("compression", "words"),
    [(CompressionType.NONE, "CRC mismatch"), (CompressionType.LZ4, ""), (CompressionType.ZSTD, "")],
)
def test_every_compression_is_checked(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, compression: CompressionType, words: str
) -> None:
    monkeypatch.setattr(writer_module, "COMPRESSION", compression)
    log = write_log(tmp_path / "run.mcap")
    offset, length = chunks(log)[2]
    text = refused(flipped(log, offset + length // 2, bit=5))
    assert f"chunk at offset {offset}" in text and words in text


def test_damaged_chunk_length_skips_to_the_next_good_chunk(log: Path) -> None:
    """A flipped bit in a chunk's length field throws the walk off its records: the reader finds
    the next chunk whose CRC holds and reads on from there."""
    offset, _ = chunks(log)[1]
    bad = flipped(log, offset + 1 + 5, bit=1)  # a high byte of the record length
    assert "corrupt (damaged record at offset" in refused(bad)
    run = read_run(bad, allow_partial=True)
    assert len(run.state["a1"]) == N_STEPS - 40
    assert "a2" in run.touchdown  # in the last chunk, after the damage


@pytest.mark.parametrize(
    "where", ["metadata", "summary", "footer_crc", "magic", "opcode", "opening_magic", "header"]
)
def test_flips_outside_the_chunks(log: Path, where: str) -> None:
    blob = log.read_bytes()
    first_chunk = chunks(log)[0][0]
    if where == "metadata":
        offset = blob.index(b"controller")  # the run metadata record, before the chunks
        expected = "CRC mismatch in the data section"
    elif where == "summary":
        offset = blob.rindex(b"coordland.State")  # a schema repeated in the summary
        expected = "CRC mismatch in the summary section"
    elif where == "footer_crc":
        offset = len(blob) - 8 - 2
        expected = "CRC mismatch in the summary section"
    elif where == "magic":
        offset = len(blob) - 3
        expected = "damaged closing magic"
    elif where == "opening_magic":
        offset = 3
        expected = "damaged opening magic at offset 0"
    elif where == "header":
        offset = blob.index(b"coordland")  # the library string of the MCAP header record
        expected = "CRC mismatch in the data section"
    else:
        offset = first_chunk  # the chunk's opcode: no longer a chunk record
        expected = "corrupt ("
    text = refused(flipped(log, offset, bit=2))
    assert expected in text and "incomplete" not in text


def test_cut_short_is_incomplete_not_corrupt(log: Path) -> None:
    blob = log.read_bytes()
    offset, length = chunks(log)[3]
    for cut_at in (offset + length // 2, offset, offset + length + 3, len(blob) - 20):
        cut = log.with_name("cut.mcap.partial")
        cut.write_bytes(blob[:cut_at])
        text = refused(cut)
        assert "incomplete" in text and "corrupt" not in text, cut_at


def test_damage_in_a_cut_short_file_is_still_corrupt(log: Path) -> None:
    blob = bytearray(log.read_bytes())
    offset, length = chunks(log)[1]
    blob[offset + length - 30] ^= 0x10
    cut = log.with_name("cut.mcap.partial")
    cut.write_bytes(bytes(blob[: chunks(log)[3][0] + 50]))
    assert f"chunk at offset {offset}" in refused(cut)
    run = read_run(cut, allow_partial=True)
    assert len(run.state["a1"]) == 2 * 40  # chunks 0 and 2


def test_read_topic_checks_crcs_too(log: Path) -> None:
    offset, length = chunks(log)[0]
    bad = flipped(log, offset + length - 10)
    with pytest.raises(InputError, match=rf"corrupt .*offset {offset}"):
        read_topic(bad, "/a1/state")
    assert len(read_topic(bad, "/a1/state", allow_partial=True)) == N_STEPS - 40


def test_random_bit_flips_never_read_as_complete(log: Path) -> None:
    """Every byte of the file is covered by a CRC or by the structure: a flip anywhere is
    refused as corrupt, and what ``allow_partial`` returns is only ever original values."""
    blob = log.read_bytes()
    original = read_run(log)
    rng = random.Random(20261216)
    for _ in range(150):
        offset, bit = rng.randrange(len(blob)), rng.randrange(8)
        bad = flipped(log, offset, bit)
        text = refused(bad)
        assert "corrupt" in text, (offset, bit, text)
        try:
            run = read_run(bad, allow_partial=True)
        except InputError:
            continue  # e.g. the run metadata itself is unreadable: refused, fine
        assert not run.complete
        for v in run.vehicles:
            got = run.state[v].values.tolist()
            want = original.state[v].values.tolist()
            assert all(row in want for row in got), (offset, bit)


def test_chunk_header_flip_is_caught_by_the_data_crc(log: Path) -> None:
    """The chunk's message time range is outside its own CRC; the data-section CRC covers it."""
    offset, _ = chunks(log)[2]
    text = refused(flipped(log, offset + 9 + 2))  # message_start_time
    assert "CRC mismatch in the data section" in text


def test_struct_layout_of_the_footer(log: Path) -> None:
    """The reader's footer check assumes the spec layout: opcode 0x02, length 20, then magic."""
    blob = log.read_bytes()
    opcode, length = struct.unpack_from("<BQ", blob, len(blob) - 8 - 29)
    assert (opcode, length) == (0x02, 20)
