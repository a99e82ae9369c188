"""Result files written whole or not at all: to a temporary name in the same folder, fsynced,
then renamed (``os.replace`` is atomic on POSIX), several files together all or none.

A full disk, a quota, a read-only or unwritable folder, or an I/O error while writing becomes one
:class:`~coordland.errors.InputError` line naming the file; the temporary files are removed, the
final names are never created half-written or empty, and nothing that existed is touched (an
existing final name is refused before anything is written).
"""

from __future__ import annotations

import contextlib
import errno
import os
import secrets
from collections.abc import Iterator, Sequence
from pathlib import Path

from coordland.errors import InputError

__all__ = [
    "WRITE_ERRNOS",
    "atomic_paths",
    "describe_write_error",
    "write_bytes_atomic",
    "write_text_atomic",
]

#: The errors of a write that are the output's fault, not the program's: one line, exit 2.
WRITE_ERRNOS = frozenset({
    errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.EIO, errno.EFBIG,
    errno.ENAMETOOLONG, errno.ENOTDIR, errno.EISDIR, errno.ENOENT,
})  # fmt: skip
_HINT = {
    errno.ENOSPC: "the disk is full",
    errno.EDQUOT: "the disk quota is used up",
    errno.EROFS: "the file system is read-only",
    errno.EACCES: "no permission to write there",
    errno.EPERM: "no permission to write there",
}


def describe_write_error(exc: OSError, path: Path | str | None = None) -> str:
    """``FILE: cannot write it: REASON (what it means)`` for an OSError of a write."""
    name = path if path is not None else (exc.filename or "output")
    hint = _HINT.get(exc.errno or 0)
    reason = exc.strerror or str(exc)
    return f"{name}: cannot write it: {reason}" + (f" ({hint})" if hint else "")


def _temporary(path: Path) -> Path:
    """A hidden name beside ``path`` keeping its suffix (matplotlib picks the format by it)."""
    return path.with_name(f".{path.stem}.tmp-{secrets.token_hex(4)}{path.suffix}")


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


@contextlib.contextmanager
def atomic_paths(paths: Sequence[Path]) -> Iterator[list[Path]]:
    """Temporary paths to write ``paths`` through; renamed onto them together when the block
    ends normally, removed (nothing renamed) if it raises.

    Raises
    ------
    InputError
        One of ``paths`` exists already (before anything is written), or a write, fsync or
        rename fails with one of :data:`WRITE_ERRNOS` (after removing the temporaries).
    """
    finals = [Path(p) for p in paths]
    for final in finals:
        if final.exists() or final.is_symlink():
            raise InputError(f"{final} exists; refusing to overwrite it")
    temps = [_temporary(p) for p in finals]
    current: Path | None = None
    try:
        yield temps
        for temp, final in zip(temps, finals, strict=True):
            current = final
            if not temp.exists():
                raise InputError(f"{final}: nothing was written")
            _fsync(temp)
        for temp, final in zip(temps, finals, strict=True):
            current = final
            if final.exists():
                raise InputError(f"{final} appeared while it was written; refusing to overwrite it")
            os.replace(temp, final)
        for folder in {f.parent for f in finals}:
            _fsync_folder(folder)
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        named = {str(t): f for t, f in zip(temps, finals, strict=True)}.get(str(exc.filename))
        where = current or named or " and ".join(str(f) for f in finals)
        raise InputError(describe_write_error(exc, where) + "; nothing was written") from None
    finally:
        for temp in temps:  # and a writer's own temporary of it (save_weights: NAME.partial)
            for leftover in (temp, temp.with_name(temp.name + ".partial")):
                with contextlib.suppress(OSError):
                    leftover.unlink()


def write_bytes_atomic(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` whole or not at all (see :func:`atomic_paths`)."""
    path = Path(path)
    with atomic_paths([path]) as (temp,):
        try:
            with open(temp, "xb") as f:
                f.write(data)
        except OSError as exc:
            if exc.errno in WRITE_ERRNOS:
                raise InputError(
                    describe_write_error(exc, path) + "; nothing was written"
                ) from None
            raise
    return path


def write_text_atomic(path: Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` whole or not at all."""
    return write_bytes_atomic(path, text.encode("utf-8"))
