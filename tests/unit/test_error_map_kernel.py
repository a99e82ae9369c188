"""coordland/_loop.c's ErrorMap against ErrorMapController's Python step: the same commands,
state and telemetry, bit for bit, over random and odd inputs and every augmentation."""

from __future__ import annotations

import itertools
import math
import random
import struct
from dataclasses import replace
from typing import Any

import pytest

from coordland.controllers import error_map
from coordland.controllers.base import Observation, PitchCommand, References
from coordland.controllers.error_map import AUGMENTATIONS, Augmentation, ErrorMapController

pytestmark = [
    pytest.mark.unit,
    pytest.mark.skipif(
        error_map._loop_module is None, reason=f"coordland._loop {error_map._loop_problem}"
    ),
]


class _Map(ErrorMapController):
    """A pure map with odd corners (a signed zero, large values)."""

    name = "test-map"

    def _map(self, a: float, g: float, h: float) -> tuple[float, float]:
        return (math.tanh(a) * 3.0 - g * 0.5, -0.0 if h == 0.0 else h * 1e-3 + a * g)

    def _pure_map(self) -> Any:
        return self._map


def _bits(x: object) -> object:
    """A float's bits; every NaN alike (the compiler may swap the operands of a sum, which
    changes only which NaN's payload and sign propagate; a NaN is null in the log either way)."""
    if type(x) is float:
        return "nan" if math.isnan(x) else struct.pack("<d", x)
    return x


def _obs(rng: random.Random, t_s: float, odd: bool) -> Observation:
    def x(scale: float) -> float:
        if odd and rng.random() < 0.08:
            return rng.choice([0.0, -0.0, math.nan, math.inf, -math.inf, 1e300, -5e-324])
        return rng.uniform(-scale, scale)

    refs = References(x(15.0), x(5.0), x(8.0), 120.0, False)
    return Observation(
        t_s, 0.025, 300.0, x(20.0), x(10.0), x(6.0), 1.0, x(30.0), 118.0, 200.0, 199.7, 1.0,
        50.0 + x(45.0),
        3000.0, x(10.0), 0.5, False, 100.0, 2.0, refs,
    )  # fmt: skip


class _Model:
    """The two numbers the lift loop reads (the ce500tvc's CL0 and CL_alpha)."""

    def coeff(self, name: str) -> float:
        return {"CL0": 0.55, "CL_alpha": 5.16}[name]


def _pair(aug: Augmentation) -> tuple[ErrorMapController, ErrorMapController]:
    fast, slow = _Map(aug), _Map(aug)
    fast.reset(_Model(), 1)  # type: ignore[arg-type]
    slow.reset(_Model(), 1)  # type: ignore[arg-type]
    slow._kernel = None
    assert fast._kernel is not None
    return fast, slow


def _same(a: PitchCommand, b: PitchCommand) -> None:
    assert type(a) is type(b) is PitchCommand
    for name in ("elevator_deg", "tvc_deg", "dcm", "thrust_lbs"):
        assert _bits(getattr(a, name)) == _bits(getattr(b, name)), name


ENABLED = [
    c for n in range(len(AUGMENTATIONS) + 1) for c in itertools.combinations(AUGMENTATIONS, n)
]


@pytest.mark.parametrize("enabled", ENABLED)
@pytest.mark.parametrize("odd", [False, True])
def test_the_compiled_step_is_the_python_step(enabled: tuple[str, ...], odd: bool) -> None:
    rng = random.Random(hash((enabled, odd)) & 0xFFFF)
    aug = Augmentation(enabled, kq_deg_per_dps=0.7, damper_limit_deg=5.0, ki_deg_per_ft=0.05,
                       integral_limit_deg=3.0, alpha_tau_s=2.0, lift_gain=0.8,
                       lift_tau_s=1.5)  # fmt: skip
    fast, slow = _pair(aug)
    for k in range(400):
        obs = _obs(rng, 0.025 * k, odd)
        if k in (50, 51):  # on the wheels for two steps, then off again
            obs = replace(obs, wow=True)
        _same(fast.step(obs), slow.step(obs))
        for name in ("trim_elevator_deg", "integral_deg", "alpha_ref_deg", "qbar_ref_psf"):
            assert _bits(getattr(fast, name)) == _bits(getattr(slow, name)), (k, name)
        ta, tb = fast.telemetry(), slow.telemetry()
        assert ta is not None and tb is not None
        assert list(ta) == list(tb)
        assert [_bits(v) for v in ta.values()] == [_bits(v) for v in tb.values()], k


@pytest.mark.parametrize("limit", [0.0, 1e-300, 5.0])
def test_the_bounds_take_pythons_max_and_min(limit: float) -> None:
    aug = Augmentation(("damper", "integral"), kq_deg_per_dps=1.0, damper_limit_deg=limit,
                       ki_deg_per_ft=1.0, integral_limit_deg=limit)  # fmt: skip
    fast, slow = _pair(aug)
    rng = random.Random(7)
    for k in range(200):
        obs = replace(_obs(rng, 0.025 * k, True), q_dps=rng.choice([limit, -limit, 0.0, -0.0, 9.0]))
        _same(fast.step(obs), slow.step(obs))
        assert [_bits(v) for v in fast.telemetry().values()] == [  # type: ignore[union-attr]
            _bits(v)
            for v in slow.telemetry().values()  # type: ignore[union-attr]
        ]


def test_what_the_kernel_does_not_take_goes_to_the_python_step() -> None:
    fast, slow = _pair(Augmentation(AUGMENTATIONS))
    rng = random.Random(3)
    obs = _obs(rng, 0.0, False)
    _same(fast.step(obs), slow.step(obs))
    kernel = fast._kernel
    odd = replace(obs, alpha_deg=3)  # an int: not an exact float
    assert kernel.step(fast, odd) is NotImplemented
    _same(fast.step(odd), slow.step(odd))
    numpy_map = _Map(Augmentation())
    numpy_map._pure_map = lambda: lambda a, g, h: [1.0, 2.0]  # type: ignore[method-assign]
    numpy_map.reset(None, 1)  # type: ignore[arg-type]
    numpy_map.step(obs)
    assert numpy_map._kernel.step(numpy_map, obs) is NotImplemented  # not a pair of floats
    assert numpy_map.integral_deg == 0.0 and numpy_map.alpha_ref_deg is None  # nothing written
    lifted = _Map(Augmentation(("alpha_filter", "lift")))
    lifted._pure_map = lambda: lambda a, g, h: [1.0, 2.0]  # type: ignore[method-assign]
    lifted.reset(_Model(), 1)  # type: ignore[arg-type]
    lifted.step(obs)
    before = (lifted.qbar_ref_psf, lifted.alpha_ref_deg, dict(lifted._tel))
    assert lifted._kernel.step(lifted, replace(obs, qbar_psf=80.0)) is NotImplemented
    assert (lifted.qbar_ref_psf, lifted.alpha_ref_deg, dict(lifted._tel)) == before


def test_the_kernel_is_made_only_where_it_is_the_same_step() -> None:
    class Blends(_Map):
        def _extra(self, obs: Observation, e: Any, u: Any) -> tuple[float, float]:
            return u  # type: ignore[no-any-return]

    class Impure(_Map):
        def _pure_map(self) -> Any:
            return None

    for cls, aug in ((Blends, Augmentation()), (Impure, Augmentation()),
                     (_Map, Augmentation(kq_deg_per_dps=1))):  # fmt: skip
        c = cls(aug)
        c.reset(None, 1)  # type: ignore[arg-type]
        assert c._kernel is None, cls
