"""Who owns a ``NAME.mcap.partial``: a live writer, or a process that died.

The writer holds an exclusive ``flock`` on its open ``.partial`` file for as long as it writes;
the kernel drops the lock when the process ends, however it ends (SIGKILL included). A second
writer that finds the ``.partial`` tries the lock without waiting: taken means a live process
is writing it (refused); free means it was left behind (moved aside to ``NAME.mcap.partial.N``,
nothing deleted, and said so on stderr).
"""

from __future__ import annotations

import fcntl
import os
import sys
from pathlib import Path
from typing import IO

from coordland.errors import InputError

__all__ = ["KEPT_NOTE", "hold", "is_owned", "move_aside_stale"]

#: Start of the note an aborted writer adds to the exception that ended it (the CLI shows it).
KEPT_NOTE = "the run so far is kept in "


def hold(file: IO[bytes]) -> None:
    """Take the writer's lock on an open ``.partial`` (released when the file is closed)."""
    try:
        fcntl.flock(file.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:  # another process opened it in between
        raise InputError(
            f"run log {file.name}: another process holds it ({exc.strerror})"
        ) from None


def is_owned(path: Path) -> bool:
    """True if a live process holds the writer's lock on ``path``."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False  # a file system without locks: nobody can be proven to own it
    finally:
        os.close(fd)  # closing drops the lock we may have taken
    return False


def move_aside_stale(partial: Path, *, quiet: bool = False) -> Path | None:
    """If ``partial`` exists and no live process writes it, rename it to the first free
    ``NAME.mcap.partial.N`` (N = 1, 2, ...) and return the new path; None if it did not exist.

    Raises
    ------
    InputError
        A live process is writing ``partial``, or it cannot be renamed.
    """
    if not partial.exists() and not partial.is_symlink():
        return None
    if partial.is_symlink() or not partial.is_file():
        raise InputError(f"run log {partial} exists and is not a file; refusing to touch it")
    if is_owned(partial):
        raise InputError(
            f"run log {partial} is being written by a running process; wait for it or choose "
            "--name or --out"
        )
    n = 1
    while True:
        target = partial.with_name(f"{partial.name}.{n}")
        if not target.exists() and not target.is_symlink():
            break
        n += 1
    try:
        os.link(partial, target)  # never replaces an existing file
        os.unlink(partial)
    except OSError as exc:
        raise InputError(f"run log {partial}: cannot move it aside: {exc.strerror}") from None
    if not quiet:
        sys.stderr.write(
            f"coordland: note: {partial} was left by a process that is no longer running; "
            f"moved it to {target.name}\n"
        )
    return target
