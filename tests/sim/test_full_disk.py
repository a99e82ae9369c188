"""A full disk or an unwritable output: one line, exit status 2, no half-written result file.

The story (issue 12, class 3): on a full disk ``run``, ``metrics --out``, ``mc``, ``tune`` and
``train`` ended in an OSError traceback and could leave an empty or half-written CSV, JSON,
weights file or figure behind. Now results are written to a temporary name and renamed
(coordland/atomic.py: several files all or none), a write error is one line naming the file,
and what was complete is kept: a run log's flushed chunks stay in ``NAME.mcap.partial``
(readable with ``--allow-partial``), files that were there before are untouched.

Each case runs twice where it can: on a real tiny tmpfs (when this process may mount one) and
with ENOSPC injected into every file opened for writing below the output folder once a byte
budget is spent (works everywhere; child processes of ``mc`` and ``tune`` do not inherit it, so
there the parent's writes fail).
"""

from __future__ import annotations

import builtins
import errno
import io
import json
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from coordland.cli import main
from coordland.log.reader import read_run

pytestmark = pytest.mark.sim


@dataclass
class Disk:
    """An output folder with ``budget`` bytes free (tmpfs, or ENOSPC injected past it)."""

    path: Path
    how: str


class _Budget:
    def __init__(self, limit: int) -> None:
        self.left = limit


class _FullAfter(io.FileIO):
    budget: _Budget

    def write(self, data: Any) -> int:  # type: ignore[override]
        n = len(memoryview(data).cast("B"))
        if n > self.budget.left:
            raise OSError(errno.ENOSPC, "No space left on device")
        self.budget.left -= n
        return int(super().write(data))


def _mount_tmpfs(path: Path, size: int, readonly: bool = False) -> bool:
    opts = f"size={size}" + (",ro" if readonly else "")
    try:
        done = subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(path)],
                              capture_output=True, timeout=20)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return False
    return done.returncode == 0


def _inject(monkeypatch: pytest.MonkeyPatch, folder: Path, limit: int, err: int) -> None:
    budget = _Budget(limit)
    real_open = builtins.open

    def fake_open(file: Any, mode: str = "r", *args: Any, **kwargs: Any) -> Any:
        writing = any(c in mode for c in "wxa+")
        inside = isinstance(file, str | Path) and Path(file).resolve().is_relative_to(folder)
        if not (writing and inside):
            return real_open(file, mode, *args, **kwargs)
        if err != errno.ENOSPC:
            raise OSError(err, "Read-only file system", str(file))
        raw_mode = mode.replace("b", "").replace("t", "")
        raw = _FullAfter(str(file), raw_mode)
        raw.budget = budget
        buffered = io.BufferedWriter(raw)
        if "b" in mode:
            return buffered
        return io.TextIOWrapper(buffered, encoding=kwargs.get("encoding") or "utf-8",
                                newline=kwargs.get("newline"))  # fmt: skip

    monkeypatch.setattr(builtins, "open", fake_open)
    monkeypatch.setattr(io, "open", fake_open)
    # the byte budget lives in this process: a log written by a forked writer process
    # (coordland/log/background.py) would spend a copy of it, and the run's other files would
    # then find the whole budget left; keep the log in the run's own process here
    monkeypatch.setenv("COORDLAND_LOG_IN_PROCESS", "1")


def make_disk(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, how: str, size: int, readonly: bool = False
) -> Iterator[Disk]:
    folder = tmp_path / "disk"
    folder.mkdir()
    if how == "tmpfs":
        if not _mount_tmpfs(folder, size, readonly):
            pytest.skip("cannot mount a tmpfs here (the injected variant runs instead)")
        try:
            yield Disk(folder, how)
        finally:
            subprocess.run(["umount", "-l", str(folder)], capture_output=True, timeout=20)
    else:
        _inject(monkeypatch, folder.resolve(), size, errno.EROFS if readonly else errno.ENOSPC)
        yield Disk(folder, how)


def one_line(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    code = main(argv)
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("coordland: note")]
    assert code == 2, err
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def no_temporaries(folder: Path) -> None:
    leftovers = [p.name for p in folder.rglob("*") if ".tmp-" in p.name]
    assert leftovers == [], leftovers


@pytest.fixture(scope="module")
def fuzzy_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("fuzzy")
    argv = ["run", "--controller", "fuzzy", "--out", str(out), "--name", "f", "--duration", "20",
            "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    return out / "f.mcap"


HOWS = ["tmpfs", "injected"]


@pytest.mark.parametrize("how", HOWS)
@pytest.mark.parametrize("size", [1 << 16, 1 << 17])
def test_run_on_a_full_disk_keeps_the_flushed_chunks(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
    how: str, size: int,
) -> None:  # fmt: skip
    for disk in make_disk(tmp_path, monkeypatch, how, size):
        argv = ["run", "--out", str(disk.path), "--name", "r", "--duration", "60", "--no-progress"]
        line = one_line(capsys, argv)
        assert "cannot write it" in line and "No space left on device" in line, line
        assert not (disk.path / "r.mcap").exists()  # never a final log that is not whole
        partial = disk.path / "r.mcap.partial"
        if "kept in" in line:
            assert str(partial) in line
            run = read_run(partial, allow_partial=True)  # what was flushed reads back
            assert not run.complete


@pytest.mark.parametrize("how", HOWS)
def test_run_with_a_disk_too_small_for_anything(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], how: str
) -> None:
    for disk in make_disk(tmp_path, monkeypatch, how, 4096 if how == "tmpfs" else 10):
        line = one_line(
            capsys, ["run", "--out", str(disk.path), "--duration", "5", "--no-progress"]
        )
        assert "No space left on device" in line or "cannot create" in line, line
        assert not list(disk.path.glob("*.mcap"))


@pytest.mark.parametrize("how", HOWS)
def test_plot_that_does_not_fit_leaves_no_figure(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
    fuzzy_log: Path, how: str,
) -> None:  # fmt: skip
    size = fuzzy_log.stat().st_size + (32 << 10)  # the log of the same flight fits, the PNG not
    for disk in make_disk(tmp_path, monkeypatch, how, size):
        argv = ["run", "--controller", "fuzzy", "--out", str(disk.path), "--name", "f",
                "--duration", "20", "--no-progress", "--plot"]  # fmt: skip
        line = one_line(capsys, argv)
        assert "f.png" in line and "nothing was written" in line, line
        assert read_run(disk.path / "f.mcap").complete  # the complete log is kept
        assert not (disk.path / "f.png").exists()
        no_temporaries(disk.path)


@pytest.mark.parametrize("how", HOWS)
@pytest.mark.parametrize("room", [0, 2000])
def test_metrics_out_writes_both_files_or_neither(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
    fuzzy_log: Path, how: str, room: int,
) -> None:  # fmt: skip
    for disk in make_disk(tmp_path, monkeypatch, how, 8192 if how == "tmpfs" else 64 + room):
        before = disk.path / "earlier.txt"
        try:
            before.write_text("x" * 40)
        except OSError:
            pytest.skip("the tiny disk holds not even the marker file")
        line = one_line(capsys, ["metrics", str(fuzzy_log), "--out", str(disk.path)])
        assert "f.metrics" in line and "nothing was written" in line, line
        assert sorted(p.name for p in disk.path.iterdir()) == ["earlier.txt"]
        assert before.read_text() == "x" * 40


@pytest.mark.parametrize("how", HOWS)
def test_train_writes_weights_and_figure_or_neither(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
    fuzzy_log: Path, how: str,
) -> None:  # fmt: skip
    for disk in make_disk(tmp_path, monkeypatch, how, 8192 if how == "tmpfs" else 3000):
        out = disk.path / "w.json"
        # --no-progress: train shows its epochs now (issue 13), as run does; the error is the line
        argv = ["train", "--from", str(fuzzy_log), "--out", str(out), "--hidden", "2",
                "--epochs", "2", "--no-progress"]  # fmt: skip
        line = one_line(capsys, argv)
        assert "No space left on device" in line, line
        assert list(disk.path.iterdir()) == []


@pytest.mark.parametrize("how", HOWS)
def test_unwritable_output_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
    fuzzy_log: Path, how: str,
) -> None:  # fmt: skip
    for disk in make_disk(tmp_path, monkeypatch, how, 1 << 16, readonly=True):
        for argv in (
            ["run", "--out", str(disk.path), "--duration", "2", "--no-progress"],
            ["metrics", str(fuzzy_log), "--out", str(disk.path)],
            ["train", "--from", str(fuzzy_log), "--out", str(disk.path / "w.json"),
             "--hidden", "2", "--epochs", "1", "--no-progress"],
        ):  # fmt: skip
            line = one_line(capsys, argv)
            assert "writ" in line or "read-only" in line.lower(), line
        assert list(disk.path.iterdir()) == []


@pytest.mark.parametrize("how", HOWS)
def test_mc_on_a_full_disk(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], how: str
) -> None:
    # injected: the children write their logs (they do not inherit the patch); the parent's
    # summary does not fit in the 200 bytes left
    for disk in make_disk(tmp_path, monkeypatch, how, 1 << 15 if how == "tmpfs" else 200):
        out = disk.path / "mc"
        # --quiet: the progress display's closing line is not the error line this test counts
        line = one_line(capsys, ["mc", "--runs", "1", "--quiet", "--out", str(out)])
        assert "No space left on device" in line or "cannot" in line, line
        summary = out / "mc_summary.json"
        if summary.exists():  # whole or absent
            json.loads(summary.read_text())
        no_temporaries(disk.path)


@pytest.mark.slow  # four evaluations in child processes
@pytest.mark.parametrize("how", HOWS)
def test_tune_on_a_full_disk(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], how: str
) -> None:
    for disk in make_disk(tmp_path, monkeypatch, how, 1 << 15 if how == "tmpfs" else 3000):
        out = disk.path / "t"
        argv = ["tune", "--controller", "smc", "--pop", "4", "--generations", "1", "--out",
                str(out), "--quiet", "--duration", "5"]  # fmt: skip
        line = one_line(capsys, argv)
        assert "No space left on device" in line or "cannot" in line, line
        for name in ("knee.json", "front.csv", "cache.jsonl"):  # the cache was left empty
            if (out / name).exists():  # whole or absent
                assert (out / name).stat().st_size > 0
        no_temporaries(disk.path)
