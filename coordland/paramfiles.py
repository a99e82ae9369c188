"""Which controller a parameter or weights file belongs to, and the layout the RMNC needs.

Each controller's own loader checks its file in detail; what it cannot say is that a file is
*another* controller's (a sliding-mode gain file given to ``--controller fuzzy`` used to answer
"missing key 'format'"). :func:`check_controller_file` recognises every file kind coordland
writes by its signature and names the right use; :func:`check_rmnc_layout` checks a loaded
network against the inputs and outputs the RMNC controller feeds and reads (a 2-input network
crashed in a matrix product, a 3-output one flew with exit status 0).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from coordland.errors import InputError

__all__ = [
    "check_controller_file",
    "check_rmnc_layout",
    "check_smc_values",
    "check_tune_bounds",
    "identify",
]


def _smc_keys() -> frozenset[str]:
    """The sliding-mode parameter names, read from the controller (they follow its file)."""
    from dataclasses import fields

    from coordland.controllers.smc.controller import SmcParams

    return frozenset(f.name for f in fields(SmcParams))


#: kind -> (what it is, where it goes)
KINDS: dict[str, tuple[str, str]] = {
    "smc": ("a sliding-mode parameter file", "--controller smc --params"),
    "fuzzy": ("a fuzzy rule base", "--controller fuzzy (or rmnc-mimetic) --params"),
    "rmnc": ("an RMNC weights file", "--controller rmnc (or rmnc-mimetic) --weights"),
    "bounds": ("a tuning bounds file", "coordland tune --bounds"),
    "mcap": ("an MCAP run log", "coordland metrics or coordland train --from"),
    "metrics": ("a metrics file", "nothing: coordland metrics writes it"),
}

#: (controller, flag) -> the kind that file must be.
EXPECTED: dict[tuple[str, str], str] = {
    ("smc", "params"): "smc",
    ("fuzzy", "params"): "fuzzy",
    ("rmnc", "weights"): "rmnc",
    ("rmnc", "params"): "fuzzy",  # its augmentation block: the loop around the network
    ("rmnc-mimetic", "params"): "fuzzy",
    ("rmnc-mimetic", "weights"): "rmnc",
}


def identify(path: Path) -> str | None:
    """The kind of file ``path`` is (a key of :data:`KINDS`), or None if unknown/unreadable."""
    try:
        head = path.read_bytes()
    except OSError:
        return None
    if head.startswith(b"\x89MCAP"):
        return "mcap"
    try:
        doc: Any = json.loads(head)
    except (ValueError, UnicodeDecodeError):
        return None
    if not isinstance(doc, dict):
        return None
    fmt = str(doc.get("format", ""))
    if fmt.startswith("coordland-fuzzy") or {"rule_bases", "inputs", "outputs"} <= set(doc):
        return "fuzzy"
    if fmt.startswith("coordland.rough_net") or {"layout", "arrays"} <= set(doc):
        return "rmnc"
    if fmt.startswith("coordland-bounds") or isinstance(doc.get("bounds"), dict):
        return "bounds"
    if len(_smc_keys() & set(doc)) >= 3:
        return "smc"
    if "vehicles" in doc and "team" in doc:
        return "metrics"
    return None


def check_controller_file(controller: str, flag: str, path: Path | None) -> None:
    """InputError if ``path`` (given as ``--FLAG``) is recognisably another kind of file than
    ``controller`` needs there; unknown files are left to the controller's own loader."""
    if path is None:
        return
    expected = EXPECTED.get((controller, flag))
    if expected is None:
        return  # the factory says this controller takes no such file
    found = identify(Path(path))
    if found is None or found == expected:
        return
    what, use = KINDS[found]
    raise InputError(
        f"--{flag} {path}: this is {what} (for {use}), not {KINDS[expected][0]} for "
        f"--controller {controller}"
    )


def check_tune_bounds(path: Path | None, controller: str | None = None) -> None:
    """InputError if ``tune --bounds`` is given a recognisably different kind of file (the
    tuner itself says when the bounds are another controller's)."""
    if path is None:
        return
    found = identify(Path(path))
    if found is not None and found != "bounds":
        what, use = KINDS[found]
        raise InputError(f"--bounds {path}: this is {what} (for {use}), not a tuning bounds file")


def check_rmnc_layout(net: Any, source: str) -> None:
    """The network takes the RMNC's inputs and gives its outputs, and its scales fit them."""
    # what the RMNC feeds its network and reads from it (the fuzzy teacher's errors and maps)
    from coordland.controllers.rmnc.network import INPUT_NAMES as RMNC_INPUTS
    from coordland.controllers.rmnc.network import OUTPUT_NAMES as RMNC_OUTPUTS

    config = net.config
    need_in, need_out = len(RMNC_INPUTS), len(RMNC_OUTPUTS)
    if config.n_inputs != need_in or config.n_outputs != need_out:
        raise InputError(
            f"weights file {source}: a network with {config.n_inputs} input(s) and "
            f"{config.n_outputs} output(s); the RMNC needs {need_in} inputs "
            f"({', '.join(RMNC_INPUTS)}) and {need_out} outputs ({', '.join(RMNC_OUTPUTS)})"
        )
    for name, scale, n in (("input_scale", net.input_scale, need_in),
                           ("output_scale", net.output_scale, need_out)):  # fmt: skip
        if getattr(scale, "shape", None) != (n,):
            raise InputError(
                f"weights file {source}: {name} has shape {getattr(scale, 'shape', '?')}, "
                f"needs ({n},)"
            )


#: Physical ranges of the sliding-mode parameters (controllers/smc/controller.py SmcParams):
#: the loader asks > 0 of them; these bound them from above too. The gains are matched by their
#: prefix, so the ranges follow the parameter names of the file (lambda_*, delta_*, epsilon_*).
SMC_PREFIX_RANGES: dict[str, tuple[float, float, str]] = {
    "lambda_": (1e-6, 100.0, "a surface bandwidth, 1/s"),
    "delta_": (1e-6, 1000.0, "a boundary-layer width"),
    "epsilon_": (1e-6, 1000.0, "a reaching gain"),
}
SMC_RANGES: dict[str, tuple[float, float, str]] = {
    "alpha_min_deg": (-15.0, 5.0, "the lowest alpha command, inside the envelope (-15 deg)"),
    "alpha_max_deg": (0.0, 25.0, "the highest alpha command, below stall and the envelope"),
    "hddot_max_fps2": (1e-6, 32.2, "a vertical-acceleration bound, at most 1 g"),
    "gamma_max_abs_deg": (1e-6, 30.0, "a flight-path command bound"),
    "speed_delta_kts": (1e-6, 50.0, "the speed surface's boundary layer"),
    "speed_epsilon_fps2": (1e-6, 32.2, "an along-path acceleration, at most 1 g"),
    "drag_tau_s": (1e-3, 600.0, "a filter time constant"),
    "flare_hdot_gain": (1.0, 10.0, "the flare's speed-up of the ḣ surface: 1 (none) to 10"),
    "flare_gamma_gain": (1.0, 10.0, "the flare's speed-up of the γ surface: 1 (none) to 10"),
    "sigma_max_ft": (1e-6, 10000.0, "an anti-windup limit: > 0 (a negative one crashed all three)"),
}


def smc_range(key: str) -> tuple[float, float, str] | None:
    """The physical range of sliding-mode parameter ``key`` (None: no range known)."""
    if key in SMC_RANGES:
        return SMC_RANGES[key]
    return next((r for prefix, r in SMC_PREFIX_RANGES.items() if key.startswith(prefix)), None)


def check_smc_values(params: Any, source: str) -> None:
    """Every sliding-mode parameter inside its physical range (one InputError line)."""
    from dataclasses import fields

    from coordland.ranges import check_range

    for f in fields(params):
        limits = smc_range(f.name)
        if limits is not None:
            check_range(float(getattr(params, f.name)), f.name, {f.name: limits},
                        f"sliding-mode parameters {source}")  # fmt: skip
