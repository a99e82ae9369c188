"""The decision variables of each tunable controller and how a vector becomes a parameter file.

* ``smc``: the nine sliding-mode parameters in ``SmcParams.NINE`` order (paper section 3.4:
  lambda, delta, epsilon of the gamma, alpha and h-dot surfaces). Bounds: a bounds file,
  ``tuning/data/smc_bounds.json`` by default. The other entries of the base file (alpha command
  limits, anti-windup) are kept.
* ``fuzzy``: every centre and width of the fuzzy spec's input and output sets, in
  ``FuzzySpec.parameter_names()`` order (paper section 3.4: "the centers of the membership
  functions and ... the standard deviation"). Bounds: ``coordland.controllers.fuzzy.spec.
  default_bounds`` of the base spec unless a bounds file is given; that rule keeps the centres
  ordered for any vector in the box (each centre moves at most 0.45 of the gap to each
  neighbour) and each width in 0.1 to 1.5 times its variable's mean set spacing.

A parameter file written here is exactly what ``coordland run --controller NAME --params FILE``
loads (``load_smc_params`` / ``FuzzySpec.load``).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from coordland.errors import InputError
from coordland.tuning.bounds import SMC_BOUNDS_PATH, check_bounds, load_bounds

FUZZY_BOUNDS_RULE = "fuzzy_spec.default_bounds(spec, centre_fraction=0.45, width_range=(0.1, 1.5))"


@dataclass(frozen=True, eq=False)
class ParameterSpace:
    """Names, box and starting point of one controller's tuned parameters."""

    controller: str
    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    default: np.ndarray  # the base file's values
    base_params: Path  # the file whose untuned entries every candidate keeps
    bounds_source: str  # a file path or the rule that derived the box

    @property
    def n_var(self) -> int:
        return len(self.names)

    def bounds_sha256(self) -> str:
        """Identifies the box: names and the exact float64 bounds."""
        h = hashlib.sha256(self.controller.encode())
        h.update("\0".join(self.names).encode())
        h.update(np.ascontiguousarray(self.lower, dtype="<f8").tobytes())
        h.update(np.ascontiguousarray(self.upper, dtype="<f8").tobytes())
        return h.hexdigest()

    def default_inside(self) -> bool:
        return bool(np.all(self.default >= self.lower) and np.all(self.default <= self.upper))


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes; InputError naming the file if it cannot be read."""
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None


def default_base_params(controller: str) -> Path:
    if controller == "smc":
        from coordland.controllers.smc.controller import DEFAULT_PARAMS

        return Path(DEFAULT_PARAMS)
    if controller == "fuzzy":
        from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH

        return Path(DEFAULT_SPEC_PATH)
    raise InputError(f"controller {controller!r}: cannot be tuned; valid: fuzzy, smc")


def parameter_space(
    controller: str, bounds: Path | None = None, base_params: Path | None = None
) -> ParameterSpace:
    """The space of ``controller``; InputError for a bad base file or bounds file."""
    base = Path(base_params) if base_params is not None else default_base_params(controller)
    if controller == "smc":
        from coordland.controllers.smc.controller import SmcParams, load_smc_params

        names = SmcParams.NINE
        default = np.array(load_smc_params(base).vector(), dtype=np.float64)
        positive = [True] * len(names)
        path = Path(bounds) if bounds is not None else SMC_BOUNDS_PATH
        lower, upper = load_bounds(path, controller, names, positive)
        source = str(path)
    elif controller == "fuzzy":
        from coordland.controllers.fuzzy.spec import FuzzySpec, default_bounds

        spec = FuzzySpec.load(base)
        names = spec.parameter_names()
        default = spec.parameter_vector()
        positive = [n.endswith(".width") for n in names]
        if bounds is None:
            lower, upper = default_bounds(spec)
            check_bounds(lower, upper, names, positive, f"{FUZZY_BOUNDS_RULE} of {base}")
            source = f"{FUZZY_BOUNDS_RULE} of {base}"
        else:
            lower, upper = load_bounds(Path(bounds), controller, names, positive)
            source = str(bounds)
    else:
        raise InputError(f"controller {controller!r}: cannot be tuned; valid: fuzzy, smc")
    return ParameterSpace(controller, tuple(names), lower, upper, default, base, source)


def write_parameter_file(
    controller: str, base_params: Path, x: np.ndarray, path: Path, note: str
) -> None:
    """Write the parameter file of vector ``x`` (InputError if the controller rejects it)."""
    values = np.asarray(x, dtype=np.float64)
    if controller == "smc":
        from coordland.controllers.smc.controller import load_smc_params, save_smc_params

        params = load_smc_params(base_params).with_vector([float(v) for v in values])
        tmp = path.with_name(path.name + ".partial")
        save_smc_params(params, tmp, note)
        tmp.replace(path)
    elif controller == "fuzzy":
        from coordland.controllers.fuzzy.spec import FuzzySpec

        spec = FuzzySpec.load(base_params).with_parameters(values)
        replace(spec, notes=note).save(path)
    else:
        raise InputError(f"controller {controller!r}: cannot be tuned; valid: fuzzy, smc")
