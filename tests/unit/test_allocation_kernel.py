"""The compiled allocation step (controllers/allocation/_wls.c) against the Python reference.

The runner flies the kernel where it is built. It is the reference's formulas operation for
operation (pitch_effectiveness_pair of the runner's arguments, then PitchAllocator.honour or
PitchAllocator.allocate of control_moment(B, last) + dcm), so it must give the same bits, not
merely close numbers: the logs of a run stay byte-identical whichever path flies. Checked here
on random sequences of steps (free, position- and rate-saturated, zero dt, zero thrust), for
both kinds of request, on random allocator configurations; test_allocator.py checks its solver
against scipy's lsq_linear as it does the Python one's.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from coordland.controllers.allocation import allocator as allocator_module
from coordland.controllers.allocation.allocator import (
    AllocatorConfig,
    PitchAllocator,
    compiled_step,
    control_moment,
)
from coordland.controllers.allocation.effectiveness import pitch_effectiveness_pair

pytestmark = pytest.mark.unit

CM_DE, AREA, CHORD, ARM, Z_E = -1.553, 260.5, 6.634, 20.0, 0.4


def _bits(row: tuple) -> tuple:
    """A /V/command row with every float as its 8 bytes (so -0.0 and 0.0 differ)."""
    return tuple(struct.pack("<d", x) if type(x) is float else x for x in row)


def _reference(alloc: PitchAllocator, t_s, qbar, thrust, tvc, req_e, req_t, dcm, dt) -> tuple:
    """coordland.runner._apply's Python path, as it was before the kernel."""
    b = pitch_effectiveness_pair(
        CM_DE, max(qbar, 1.0), AREA, CHORD, max(thrust, 0.0), ARM, Z_E, math.radians(tvc)
    )
    if dcm is None:
        a = alloc.honour((req_e, req_t), b, dt)
    else:
        a = alloc.allocate(b, control_moment(b, *alloc.last_deg) + dcm, (req_e, req_t), dt)
    return (t_s, False, req_e, req_t, a.elevator_deg, a.tvc_deg, a.v_demand, a.v_achieved,
            ",".join(a.active_limits))  # fmt: skip


def _config(rng: np.random.Generator) -> AllocatorConfig:
    if rng.random() < 0.3:
        return AllocatorConfig()  # the shipped one (Table 2, 40 and 30 deg/s)
    elo, tlo = -rng.uniform(5.0, 30.0), -rng.uniform(5.0, 30.0)
    return AllocatorConfig(
        elevator_limits_deg=(elo, elo + rng.uniform(5.0, 60.0)),
        tvc_limits_deg=(tlo, tlo + rng.uniform(5.0, 60.0)),
        elevator_rate_dps=rng.uniform(10.0, 80.0),
        tvc_rate_dps=rng.uniform(10.0, 80.0),
        weight_elevator=float(10.0 ** rng.uniform(-1, 1)),
        weight_tvc=float(10.0 ** rng.uniform(-1, 1)),
        gamma=float(10.0 ** rng.choice([3, 6, 8])),
    )


def test_this_build_has_the_compiled_kernel() -> None:
    assert allocator_module._kernel_module is not None, allocator_module._kernel_problem


@pytest.mark.parametrize("increment", [False, True], ids=["honour", "increment"])
def test_kernel_steps_are_the_reference_bit_for_bit(increment: bool) -> None:
    rng = np.random.default_rng(11 + increment)
    n_saturated = n_rate = 0
    for _ in range(60):
        cfg = _config(rng)
        ref = PitchAllocator(cfg)
        start = (rng.uniform(*cfg.elevator_limits_deg), rng.uniform(*cfg.tvc_limits_deg))
        ref.reset(*start)
        kernel_ref = PitchAllocator(cfg)
        kernel_ref.reset(*start)
        kernel = compiled_step(kernel_ref, CM_DE, AREA, CHORD, ARM, Z_E)
        assert kernel.last == start
        for k in range(80):
            t_s = k * 0.025
            qbar = float(rng.choice([0.0, 0.5, rng.uniform(1.0, 400.0)]))
            thrust = float(rng.choice([0.0, -5.0, rng.uniform(0.0, 9000.0)]))
            tvc = rng.uniform(-25.0, 25.0)
            scale = 10.0 ** rng.uniform(-2.0, 1.6)  # up to 40 deg: often saturated
            req = (rng.uniform(-1.0, 1.0) * scale, rng.uniform(-1.0, 1.0) * scale)
            dcm = rng.uniform(-1.0, 1.0) * 10.0 ** rng.uniform(-5.0, 0.0) if increment else None
            dt = float(rng.choice([0.025, 0.025, 0.0, 0.1, 1.0]))
            want = _reference(ref, t_s, qbar, thrust, tvc, *req, dcm, dt)
            got = kernel.apply(t_s, qbar, thrust, tvc, *req, dcm, dt)
            assert _bits(got) == _bits(want), (cfg, start, k, got, want)
            assert kernel.last == ref.last_deg
            n_saturated += "_m" in want[8]  # elevator_min/max, tvc_min/max
            n_rate += "rate" in want[8]
    assert n_saturated > 500 and n_rate > 500  # both kinds of bound were exercised


def test_kernel_writes_the_commands_as_command_pitch_does() -> None:
    written: list[tuple[str, float]] = []
    setters = tuple(lambda x, n=n: written.append((n, x)) for n in ("mode", "elev", "tvc"))
    alloc = PitchAllocator(AllocatorConfig())
    kernel = compiled_step(alloc, CM_DE, AREA, CHORD, ARM, Z_E, setters)  # type: ignore[arg-type]
    row = kernel.apply(0.5, 80.0, 2000.0, 0.0, 30.0, 1.0, None, 0.025)
    assert written == [("mode", 1.0), ("elev", row[4]), ("tvc", row[5])]
    assert row[4] == 1.0 and row[8].startswith("elevator_rate")  # 40 deg/s for 0.025 s from 0


@pytest.mark.parametrize(
    "bad",
    [
        (math.nan, 80.0, 2000.0, 0.0, 1.0, 1.0, None, 0.025),
        (0.5, math.inf, 2000.0, 0.0, 1.0, 1.0, None, 0.025),
        (0.5, 80.0, math.nan, 0.0, 1.0, 1.0, None, 0.025),
        (0.5, 80.0, 2000.0, 0.0, math.nan, 1.0, None, 0.025),
        (0.5, 80.0, 2000.0, 0.0, 1.0, 1.0, math.inf, 0.025),
        (0.5, 80.0, 2000.0, 0.0, 1.0, 1.0, None, -0.025),
        (0.5, 80.0, 2000.0, 0.0, "1.0", 1.0, None, 0.025),
    ],
)
def test_kernel_leaves_what_it_does_not_take_to_the_checked_path(bad: tuple) -> None:
    alloc = PitchAllocator(AllocatorConfig())
    alloc.reset(2.0, -3.0)
    kernel = compiled_step(alloc, CM_DE, AREA, CHORD, ARM, Z_E)
    assert kernel.apply(*bad) is None
    assert kernel.last == (2.0, -3.0)  # nothing changed


def test_kernel_takes_ints_and_float_subclasses_as_the_reference_does() -> None:
    ref = PitchAllocator(AllocatorConfig())
    kernel = compiled_step(PitchAllocator(AllocatorConfig()), CM_DE, AREA, CHORD, ARM, Z_E)
    want = _reference(ref, 0.0, 80.0, 2000.0, 0.0, 1, np.float64(-0.5), None, 0.025)
    got = kernel.apply(0.0, 80, 2000.0, 0, 1, np.float64(-0.5), None, 0.025)
    assert _bits(got) == _bits(want)
