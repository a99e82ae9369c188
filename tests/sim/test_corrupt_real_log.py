"""Bit flips in a real run log, through the command line (issue 12, class 1).

The story: one flipped bit in a finished three-ship log was read as complete with a wrong value
(a3's x_m 1026.652152924065 instead of ...465), and caught flips were called "incomplete", after
which ``--allow-partial`` dropped everything past the flip. Here a real log is flown once and
damaged in many places: ``metrics`` and ``train`` answer one line and exit 2 naming the damaged
chunk's offset; ``metrics --allow-partial`` reads every other chunk; no flip is ever read as
complete, and what is read is only ever the original values.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

from coordland.cli import main
from coordland.errors import InputError
from coordland.log.reader import read_run

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def real_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("real")
    code = main(["run", "--out", str(out), "--name", "real", "--duration", "22", "--no-progress"])
    assert code == 0
    return out / "real.mcap"


def chunk_offsets(path: Path) -> list[tuple[int, int]]:
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return sorted((c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes)


def flip(src: Path, dst: Path, offset: int, bit: int) -> Path:
    blob = bytearray(src.read_bytes())
    blob[offset] ^= 1 << bit
    dst.write_bytes(bytes(blob))
    return dst


def cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, list[str]]:
    code = main(list(argv))
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, [ln for ln in err.splitlines() if ln.strip()]


def test_each_chunk_flip_is_corrupt_with_its_offset(
    real_log: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    chunks = chunk_offsets(real_log)
    assert len(chunks) >= 4
    original = read_run(real_log)
    for i, (offset, length) in enumerate(chunks):
        bad = flip(real_log, tmp_path / f"bad{i}.mcap", offset + length // 2, i % 8)
        code, err = cli(capsys, "metrics", str(bad))
        assert code == 2 and len(err) == 1, err
        assert "corrupt (" in err[0] and f"chunk at offset {offset}" in err[0], err
        assert "incomplete" not in err[0]
        code, err = cli(capsys, "train", "--from", str(bad), "--out", str(tmp_path / "w.json"))
        assert code == 2 and len(err) == 1 and f"offset {offset}" in err[0], err
        assert not (tmp_path / "w.json").exists()
        code, err = cli(capsys, "metrics", str(bad), "--allow-partial", "--json")
        assert code == 0, err
        partial = read_run(bad, allow_partial=True)
        for v in original.vehicles:  # all but one chunk's rows, and only original rows
            got, want = partial.state[v], original.state[v]
            assert 0 < len(want) - len(got) < len(want) // 2
            assert got.values.tolist() == want[want["t_s"].isin(got["t_s"])].values.tolist()


def test_random_flips_in_a_real_log(real_log: Path, tmp_path: Path) -> None:
    blob_len = real_log.stat().st_size
    original = read_run(real_log)
    rng = random.Random(12)
    for n in range(60):
        offset, bit = rng.randrange(blob_len), rng.randrange(8)
        bad = flip(real_log, tmp_path / "flip.mcap", offset, bit)
        with pytest.raises(InputError, match="corrupt") as info:
            read_run(bad)
        assert "\n" not in str(info.value)
        try:
            partial = read_run(bad, allow_partial=True)
        except InputError:
            continue
        assert not partial.complete, (n, offset, bit)
        for v in partial.vehicles:
            want = original.state[v]
            got = partial.state[v]
            assert got.values.tolist() == want[want["t_s"].isin(got["t_s"])].values.tolist()


def test_cut_short_real_log_reads_as_the_python_reader(
    real_log: Path, tmp_path: Path, readers_agree: Callable[..., Any]
) -> None:
    """A real log cut short where a killed writer may have left it (inside and between chunks):
    the compiled reader (issue 11) reads what the Python reader reads, the same error or the
    same tables bit for bit."""
    blob = real_log.read_bytes()
    cut = tmp_path / "cut.mcap.partial"
    starts = [offset for offset, _ in chunk_offsets(real_log)]
    for end in (*starts[1:3], starts[2] + 1000, len(blob) // 2, len(blob) - 30):
        cut.write_bytes(blob[:end])
        assert "incomplete" in readers_agree(cut)
        run = readers_agree(cut, allow_partial=True)
        assert not isinstance(run, str) and not run.complete and len(run.state["a1"]) > 0
