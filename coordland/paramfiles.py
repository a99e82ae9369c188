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

#: The nine sliding-mode gains (controllers/smc/controller.py SmcParams.NINE).
_SMC_KEYS = frozenset({
    "lambda_gamma_per_s", "lambda_alpha_per_s", "lambda_hdot_per_s", "delta_gamma_dps",
    "delta_alpha_dps", "delta_hdot_fps", "epsilon_gamma_dps2", "epsilon_alpha_dps2",
    "epsilon_hdot_fps",
})  # fmt: skip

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
    if len(_SMC_KEYS & set(doc)) >= 3:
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
    """InputError if ``tune --bounds`` is given a recognisably different kind of file, or the
    bounds of another controller."""
    if path is None:
        return
    found = identify(Path(path))
    if found is not None and found != "bounds":
        what, use = KINDS[found]
        raise InputError(f"--bounds {path}: this is {what} (for {use}), not a tuning bounds file")
    if found == "bounds" and controller is not None:
        try:
            owner = json.loads(Path(path).read_text(encoding="utf-8")).get("controller")
        except (OSError, ValueError, AttributeError):
            return  # the tuner's own loader reports an unreadable file
        if isinstance(owner, str) and owner and owner != controller:
            raise InputError(
                f"--bounds {path}: these are the bounds of --controller {owner}, not {controller}"
            )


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
#: the loader asks > 0 of the nine gains; these bound them from above too, and the limits.
SMC_RANGES: dict[str, tuple[float, float, str]] = {
    **{k: (1e-6, 100.0, "a surface bandwidth, 1/s") for k in _SMC_KEYS if k.startswith("lambda")},
    **{k: (1e-6, 1000.0, "a boundary-layer width") for k in _SMC_KEYS if k.startswith("delta")},
    **{k: (1e-6, 1000.0, "a reaching gain") for k in _SMC_KEYS if k.startswith("epsilon")},
    "alpha_min_deg": (-15.0, 5.0, "the lowest alpha command, inside the envelope (-15 deg)"),
    "alpha_max_deg": (0.0, 25.0, "the highest alpha command, below stall and the envelope"),
    "sigma_max_ft": (1e-6, 10000.0, "an anti-windup limit: > 0 (a negative one crashed all three)"),
}


def check_smc_values(params: Any, source: str) -> None:
    """Every sliding-mode parameter inside its physical range (one InputError line)."""
    from coordland.ranges import check_range

    for key in SMC_RANGES:
        if hasattr(params, key):
            check_range(
                float(getattr(params, key)), key, SMC_RANGES, f"sliding-mode parameters {source}"
            )
