"""Loading a JSBSim script with JSBSim's own complaints turned into one line naming the file.

JSBSim raises ``LogExceptionError`` (a ``RuntimeError``) for many bad inputs that get past
``coordland.jsbsim_inputs`` (an unknown function operation, a component with a missing input),
but its message does not say where: the file and line go to stdout as "In file F: line N". This
captures that stdout while the script loads and puts the file and line into the InputError.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import os
import re
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import jsbsim

from coordland.errors import InputError
from coordland.jsbsim_inputs import ScriptFiles

__all__ = ["load_script"]

_IN_FILE = re.compile(r"In file (\S+?):? line (\d+)")


@contextlib.contextmanager
def _captured_stdout() -> Iterator[list[str]]:
    """What the C and C++ code prints on file descriptor 1 inside the block (the list gets it
    at the end); the descriptor is restored whatever happens."""
    out: list[str] = []
    sys.stdout.flush()
    libc = ctypes.CDLL(None)
    saved = os.dup(1)
    python_side = io.StringIO()  # jsbsim's binding writes to sys.stdout when it is replaced
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            with contextlib.redirect_stdout(python_side):
                yield out
        finally:
            libc.fflush(None)  # std::cout shares C stdio's buffer (synced by default)
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))
            out.append(python_side.getvalue())


def load_script(fdm: jsbsim.FGFDMExec, vehicle: str, files: ScriptFiles) -> None:
    """``fdm.load_script(files.script)``; InputError (one line, naming the file) if JSBSim
    raises or refuses."""
    with _captured_stdout() as printed:
        try:
            loaded = fdm.load_script(str(files.script))
            error: BaseException | None = None
        except (jsbsim.BaseError, RuntimeError, ValueError) as exc:
            loaded, error = False, exc
    if loaded:
        return
    text = "".join(printed)
    place = _IN_FILE.search(text)
    where = f"{place.group(1)} line {place.group(2)}" if place else str(files.aircraft)
    if error is not None:
        lines = [ln.strip() for ln in str(error).splitlines() if ln.strip()]
        reason = lines[0] if lines else type(error).__name__
    else:
        said = [ln.strip() for ln in text.splitlines() if ln.strip() and "In file" not in ln]
        reason = said[-1] if said else "load_script returned False (aircraft or IC file missing?)"
    raise InputError(
        f"vehicle {vehicle}: JSBSim could not load {Path(files.script).name}: {where}: {reason}"
    )
