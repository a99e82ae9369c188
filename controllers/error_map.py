"""Controllers that map the paper's three errors to the two deflections (fuzzy, rough neural).

The paper's fuzzy and neural controllers take e_α = α - α_d, e_γ = γ - γ_d and e_ḣ = ḣ - ḣ_d
and output the TVC and elevator angles (section 3.1). Here the map's outputs are *increments*
on the trim point (the paper calls them "angle changes"):

    δT = δT_map(e)                 δe = δe_trim + δe_map(e) [+ the augmentations below]

with δe_trim the trimmed elevator read at the first step. The map carries its own input
normalisation and output gains (they are fuzzy parameters: ``FuzzySpec.scaling``, tuned by
NSGA-II); nothing outside the map scales it. The request goes, unclipped, to the allocator,
which enforces the position and rate limits (``check_controller`` sees the raw request). On
the runway the JSBSim rollout law takes over.

**Augmentation** — helper loops that are *not* the paper's, each explicit, named and off unless
selected (``coordland run --augmentation none|NAME[,NAME...]`` or the ``augmentation`` block of
the fuzzy parameter file):

``damper``
    pitch-rate damper, δe += k_q·q, its share bounded by ``damper_limit_deg``;
``integral``
    slow integral of e_ḣ, δe += k_i ∫e_ḣ dt, bounded by ``integral_limit_deg``;
``alpha_filter``
    reference filter: α_d is α low-passed with ``alpha_tau_s`` instead of the trim α, so the
    α input acts on fast α excursions only;
``lift``
    lift hold through a change of dynamic pressure (a horizontal gust): α_d is offset by
    ``lift_gain`` (α_ref - α_0)(q̄_ref / q̄ - 1), with α_ref the reference α the guidance gives
    (trim), α_0 the aircraft XML's zero-lift α (-CL0 / CL_alpha) and q̄_ref the dynamic
    pressure low-passed with ``lift_tau_s``; the offset is bounded by ``lift_limit_deg``. A gust that raises q̄ by 10 % asks for about
    0.8 deg less α at once, so the lift, and with it ḣ, does not follow the gust while the path
    loops catch up.

Each step's telemetry logs every part's share (``damper_deg``, ``integral_deg``,
``alpha_d_deg``, ``lift_alpha_deg``), zero when the part is off, so an ablation reads each share
from the log.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, ClassVar

from coordland.controllers import compiled
from coordland.controllers.base import Observation, PitchCommand, new_command
from coordland.errors import InputError
from coordland.model import VehicleModel

_loop_module, _loop_problem = compiled.load_loop()

LIMIT_DEG = 20.0  # paper Table 2
#: The named augmentations, in the order they are applied and logged.
AUGMENTATIONS: tuple[str, ...] = ("damper", "integral", "alpha_filter", "lift")


def parse_augmentation(text: str) -> tuple[str, ...]:
    """``"none"`` -> (), ``"all"`` -> every part, ``"damper,integral"`` -> those (any order,
    returned in :data:`AUGMENTATIONS` order); InputError naming the valid values otherwise."""
    words = [w.strip() for w in text.split(",") if w.strip()]
    if words == ["none"]:
        return ()
    if words == ["all"]:
        return AUGMENTATIONS
    bad = [w for w in words if w not in AUGMENTATIONS]
    if bad or not words:
        raise InputError(
            f"augmentation {text!r}: valid: none, all, or a comma-separated list of "
            f"{', '.join(AUGMENTATIONS)}"
        )
    return tuple(a for a in AUGMENTATIONS if a in words)


@dataclass(frozen=True, slots=True)
class Augmentation:
    """Which helper loops fly around the map, and their gains (defaults: docs/controllers.md)."""

    enabled: tuple[str, ...] = ()
    kq_deg_per_dps: float = 0.3  # damper: elevator deg per deg/s of q (nose-up q: TE down)
    damper_limit_deg: float = 5.0  # bound of the damper's elevator share
    ki_deg_per_ft: float = 0.05  # integral: elevator deg per ft of accumulated ḣ error
    integral_limit_deg: float = 5.0  # bound of the integral's elevator share
    alpha_tau_s: float = 2.0  # alpha_filter: α_d = α low-passed with this time constant
    lift_tau_s: float = 3.0  # lift: q̄_ref = q̄ low-passed with this time constant
    lift_gain: float = 1.0  # lift: share of the lift change the α offset cancels (1: all)
    lift_limit_deg: float = 5.0  # bound of the lift's α offset (reached at q̄ 36 % below q̄_ref)

    def __post_init__(self) -> None:
        bad = [a for a in self.enabled if a not in AUGMENTATIONS]
        if bad or len(set(self.enabled)) != len(self.enabled):
            raise InputError(
                f"augmentation: enabled must list distinct names of {', '.join(AUGMENTATIONS)},"
                f" got {list(self.enabled)}"
            )
        nonnegative = ("kq_deg_per_dps", "damper_limit_deg", "ki_deg_per_ft",
                       "integral_limit_deg", "lift_gain", "lift_limit_deg")  # fmt: skip
        for name in (*nonnegative, "alpha_tau_s", "lift_tau_s"):
            v, zero_ok = getattr(self, name), name in nonnegative
            if (
                isinstance(v, bool)
                or not isinstance(v, int | float)
                or not math.isfinite(v)
                or v < 0
                or (v == 0 and not zero_ok)
            ):
                bound = ">= 0" if zero_ok else "> 0"
                raise InputError(f"augmentation: {name} must be a finite number {bound}, got {v!r}")

    def with_enabled(self, enabled: tuple[str, ...]) -> Augmentation:
        return replace(self, enabled=tuple(a for a in AUGMENTATIONS if a in enabled))

    def on(self, name: str) -> bool:
        return name in self.enabled


class ErrorMapController(ABC):
    """Base: subclasses implement ``_map(e_alpha_deg, e_gamma_deg, e_hdot_fps) -> (δT, δe)``."""

    name: ClassVar[str] = "error-map"

    def __init__(self, augmentation: Augmentation | None = None):
        self.augmentation = augmentation if augmentation is not None else Augmentation()
        self._tel: dict[str, float | bool] = {}

    @abstractmethod
    def _map(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        """(δT, δe) in degrees for the three errors."""

    def _extra(
        self, obs: Observation, e: tuple[float, float, float], u: tuple[float, float]
    ) -> tuple[float, float]:
        """Hook for subclasses that blend another output in (the mimetic mode)."""
        return u

    def _pure_map(self) -> Callable[[float, float, float], tuple[float, float]] | None:
        """``_map`` as a callable without side effects that the compiled step may call (and
        call again, should the Python step have to run after it), or None: then the Python
        step always runs. Subclasses whose map is pure say so."""
        return None

    def identity(self) -> dict[str, object]:
        """What flew, for the run metadata (subclasses add their parameters' hashes)."""
        return {"augmentation": list(self.augmentation.enabled)}

    def reset(self, model: VehicleModel, seed: int) -> None:
        self.model = model
        self.trim_elevator_deg: float | None = None
        self.integral_deg = 0.0
        self.alpha_ref_deg: float | None = None
        self._tel = {}
        k = self.augmentation  # which loops fly, decided once per run (Augmentation is frozen)
        self._alpha_filter, self._damper, self._integral = (
            k.on("alpha_filter"), k.on("damper"), k.on("integral")
        )  # fmt: skip
        self._lift = k.on("lift")
        self.qbar_ref_psf: float | None = None
        #: the zero-lift α of the aircraft XML (CL = CL0 + CL_alpha α), read where lift flies
        self._alpha0_deg = (
            -math.degrees(model.coeff("CL0") / model.coeff("CL_alpha")) if self._lift else 0.0
        )
        self._kernel = self._make_kernel()

    def _make_kernel(self) -> Any:
        """coordland/_loop.c's ErrorMap for this run: :meth:`step` after the first step and off
        the wheels, in C with the same operations (tests/unit/test_error_map_kernel.py), where
        it is built, the map is pure and nothing is blended in (``_extra`` is this class's) and
        the gains are floats; else None (the Python step; the runner warns once where the loop
        kernel is not built)."""
        fn = self._pure_map()
        k = self.augmentation
        gains = (k.kq_deg_per_dps, k.damper_limit_deg, k.ki_deg_per_ft, k.integral_limit_deg,
                 k.alpha_tau_s)  # fmt: skip
        lift = (self._alpha0_deg, k.lift_gain, k.lift_tau_s, k.lift_limit_deg)
        if (
            _loop_module is None
            or fn is None
            or type(self)._extra is not ErrorMapController._extra
            or not all(type(g) is float for g in gains + lift)
        ):
            return None
        return _loop_module.ErrorMap(
            fn, new_command, self._alpha_filter, self._damper, self._integral, *gains,
            self._lift, *lift,
        )  # fmt: skip

    def step(self, obs: Observation) -> PitchCommand:
        kernel = self._kernel
        if kernel is not None and self.trim_elevator_deg is not None and not obs.wow:
            cmd = kernel.step(self, obs)
            if cmd is not NotImplemented:
                return cmd  # type: ignore[no-any-return]
        return self._step_python(obs)

    def _step_python(self, obs: Observation) -> PitchCommand:
        """The step (the compiled one's reference)."""
        if self.trim_elevator_deg is None:
            self.trim_elevator_deg = obs.elevator_deg
        if obs.wow:
            self._tel = {**self._tel, "on_ground": True}
            return PitchCommand(None, None)
        refs, k, dt = obs.refs, self.augmentation, obs.dt_s
        alpha_d = refs.alpha_d_deg
        if self._alpha_filter:  # reference filter: the α input damps fast α excursions only
            a = self.alpha_ref_deg if self.alpha_ref_deg is not None else refs.alpha_d_deg
            alpha_d = self.alpha_ref_deg = a + (obs.alpha_deg - a) * dt / (k.alpha_tau_s + dt)
        lift = 0.0
        if self._lift:  # hold the lift through a change of dynamic pressure (a horizontal gust)
            qb = max(obs.qbar_psf, 1.0)
            r = self.qbar_ref_psf if self.qbar_ref_psf is not None else qb
            r = self.qbar_ref_psf = r + (qb - r) * dt / (k.lift_tau_s + dt)
            lift = k.lift_gain * (refs.alpha_d_deg - self._alpha0_deg) * (r / qb - 1.0)
            lift = max(-k.lift_limit_deg, min(k.lift_limit_deg, lift))
            alpha_d += lift
        e = (
            obs.alpha_deg - alpha_d,
            obs.gamma_deg - refs.gamma_d_deg,
            obs.hdot_fps - refs.hdot_d_fps,
        )
        u = self._extra(obs, e, self._map(*e))
        damper = 0.0
        if self._damper:
            lim = k.damper_limit_deg
            damper = max(-lim, min(lim, k.kq_deg_per_dps * obs.q_dps))
        if self._integral:
            lim = k.integral_limit_deg
            self.integral_deg = max(-lim, min(lim, self.integral_deg + k.ki_deg_per_ft * e[2] * dt))
        tvc = u[0]
        elevator = self.trim_elevator_deg + u[1] + damper + self.integral_deg
        # in place: the keys keep their order, new ones come after, as {**tel, ...} would give
        # (telemetry() hands out copies)
        tel = self._tel
        tel["on_ground"] = False
        tel["e_alpha_deg"], tel["e_gamma_deg"], tel["e_hdot_fps"] = e
        tel["u_tvc_deg"], tel["u_elevator_deg"] = u[0], u[1]
        tel["integral_deg"] = self.integral_deg
        tel["damper_deg"], tel["alpha_d_deg"] = damper, alpha_d
        tel["lift_alpha_deg"] = lift
        tel["trim_elevator_deg"] = self.trim_elevator_deg
        return new_command(elevator, tvc, None, None)

    def telemetry(self) -> dict[str, float | bool] | None:
        return dict(self._tel) if self._tel else None
