"""Controller names the command line accepts, and how each is built."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from coordland.controllers.base import Controller
from coordland.controllers.baseline import BaselineController
from coordland.controllers.error_map import Augmentation
from coordland.errors import InputError
from coordland.paramfiles import check_rmnc_layout, check_smc_values
from coordland.paths import REPO_ROOT


@dataclass(frozen=True, slots=True)
class ControllerOptions:
    """What the command line passes to a controller factory."""

    params: Path | None = None  # a parameter file (fuzzy rule base, sliding-mode gains)
    weights: Path | None = None  # a trained network (rmnc)
    #: the helper loops of the fuzzy / rmnc controllers (coordland.controllers.error_map
    #: AUGMENTATIONS); None: what the parameter file's ``augmentation`` block enables
    augmentation: tuple[str, ...] | None = None


AUGMENTED = ("fuzzy", "rmnc", "rmnc-mimetic")

#: The shipped parameters of the map alone: what ``--augmentation none`` flies when no
#: ``--params`` / ``--weights`` is given. The default files' map gains were chosen with the
#: helper loops on (with them removed the default fuzzy gains leave the envelope); these carry
#: gains chosen for the map on its own (docs/controllers.md, the ablation).
BARE_SPEC_PATH = Path(__file__).resolve().parent / "data" / "fuzzy_bare.json"
BARE_WEIGHTS_PATH = Path(__file__).resolve().parent / "data" / "rmnc_bare.json"


def _bare(options: ControllerOptions) -> bool:
    """``--augmentation none`` without a parameter file of the user's."""
    return options.augmentation == () and options.params is None


def _loop(spec_augmentation: Augmentation | None, options: ControllerOptions) -> Augmentation:
    """The augmentation a fuzzy / rmnc controller flies with: the file's, the CLI's choice of parts."""
    base = spec_augmentation if spec_augmentation is not None else Augmentation()
    return base if options.augmentation is None else base.with_enabled(options.augmentation)


Factory = Callable[[ControllerOptions], Callable[[], Controller]]


def _baseline(options: ControllerOptions) -> Callable[[], Controller]:
    if options.params is not None or options.weights is not None:
        raise InputError("controller 'baseline' takes neither --params nor --weights")
    if options.augmentation is not None:
        raise InputError("controller 'baseline' takes no --augmentation")
    return BaselineController


def _smc(options: ControllerOptions) -> Callable[[], Controller]:
    from coordland.controllers.smc.controller import (
        DEFAULT_PARAMS,
        SlidingModeController,
        load_smc_params,
    )

    if options.weights is not None:
        raise InputError("controller 'smc' takes no --weights")
    if options.augmentation is not None:
        raise InputError("controller 'smc' takes no --augmentation (fuzzy, rmnc, rmnc-mimetic do)")
    params = load_smc_params(options.params or DEFAULT_PARAMS)
    check_smc_values(params, str(options.params or DEFAULT_PARAMS))
    return lambda: SlidingModeController(params)


def _fuzzy(options: ControllerOptions) -> Callable[[], Controller]:
    from coordland.controllers.fuzzy.controller import FuzzyController
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH
    from coordland.controllers.fuzzy.spec import FuzzySpec

    if options.weights is not None:
        raise InputError("controller 'fuzzy' takes no --weights")
    spec = FuzzySpec.load(BARE_SPEC_PATH if _bare(options) else options.params or DEFAULT_SPEC_PATH)
    loop = _loop(spec.augmentation, options)
    return lambda: FuzzyController(spec, loop)


def _rmnc(options: ControllerOptions) -> Callable[[], Controller]:
    """The network flies on the loop of its teacher's parameter file: the augmentation block of
    ``--params`` (a fuzzy data file; only that block is read), default the shipped fuzzy file."""
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH
    from coordland.controllers.fuzzy.spec import FuzzySpec
    from coordland.controllers.rmnc.controller import DEFAULT_WEIGHTS, RmncController
    from coordland.controllers.rmnc.network import load_weights

    bare = _bare(options) and options.weights is None
    path = BARE_WEIGHTS_PATH if bare else options.weights or DEFAULT_WEIGHTS
    if not path.exists():
        raise InputError(
            f"weights file {path} not found (coordland train --from RUNS... --out FILE)"
        )
    net = load_weights(path)
    check_rmnc_layout(net, str(path))
    teacher = BARE_SPEC_PATH if _bare(options) else options.params or DEFAULT_SPEC_PATH
    loop = _loop(FuzzySpec.load(teacher).augmentation, options)
    return lambda: RmncController(net, loop, recorded_path(path))


def _mimetic(options: ControllerOptions) -> Callable[[], Controller]:
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH
    from coordland.controllers.fuzzy.spec import FuzzySpec
    from coordland.controllers.rmnc.controller import MimeticController, MimeticSettings
    from coordland.controllers.rmnc.network import load_weights

    spec = FuzzySpec.load(BARE_SPEC_PATH if _bare(options) else options.params or DEFAULT_SPEC_PATH)
    initial = load_weights(options.weights) if options.weights is not None else None
    if initial is not None:
        check_rmnc_layout(initial, str(options.weights))
    loop = _loop(spec.augmentation, options)
    return lambda: MimeticController(spec, MimeticSettings(), initial, loop)


CONTROLLERS: dict[str, Factory] = {
    "baseline": _baseline,
    "fuzzy": _fuzzy,
    "rmnc": _rmnc,
    "rmnc-mimetic": _mimetic,
    "smc": _smc,
}


def controller_factory(name: str, options: ControllerOptions) -> Callable[[], Controller]:
    """A zero-argument constructor of fresh controllers (one per vehicle), options validated once."""
    if name not in CONTROLLERS:
        raise InputError(f"unknown controller {name!r}; valid: {', '.join(sorted(CONTROLLERS))}")
    from coordland.paramfiles import check_controller_file

    check_controller_file(name, "params", options.params)  # another controller's file?
    check_controller_file(name, "weights", options.weights)
    return CONTROLLERS[name](options)


def recorded_path(path: Path) -> str:
    """A file's name as the run metadata records it: relative to the repository for a shipped
    file (``controllers/data/rmnc_default.json``), so the same flight from two checkouts gives
    the same log; any other file as it was given."""
    try:
        return path.resolve().relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return str(path)
