"""coordland/_coordination.c's Core against the Python lines it mirrors (Coordinator.step after
the touchdown predictions, runner._coordination_values): the same Guidance, the same state and
the same row values, bit for bit, over random teams, graphs, delays, drops, in-trail offsets,
flares and odd inputs. A change to the Python (issue 8's flare law lives in that file) that the
kernel does not follow fails here."""

from __future__ import annotations

import math
import random
import struct
from dataclasses import replace

import pytest

from coordland import coordination
from coordland.coordination import GRAPHS, CoordinationConfig, Coordinator, Guidance, Shared
from coordland.runner import _coordination_values

pytestmark = [
    pytest.mark.unit,
    pytest.mark.skipif(
        coordination._core_module is None,
        reason=f"coordland._coordination {coordination._core_problem}",
    ),
]


def _bits(x: object) -> object:
    """A value with its floats as their bits (every NaN alike: which operand's payload a sum
    propagates is the compiler's choice, and a NaN is null in the log either way), recursively
    through the records the coordinator keeps."""
    if type(x) is float:
        return "nan" if math.isnan(x) else struct.pack("<d", x)
    if isinstance(x, Shared | Guidance) or type(x).__name__ == "FlareTarget":
        return (type(x).__name__,) + tuple(_bits(getattr(x, k)) for k in x.__slots__)
    if isinstance(x, dict):
        return tuple((k, _bits(v)) for k, v in x.items())
    if isinstance(x, list | tuple):
        return (type(x).__name__,) + tuple(_bits(v) for v in x)
    if x is None or isinstance(x, bool | int | str):
        return (type(x).__name__, x)
    return (type(x).__name__, tuple(_bits(v) for v in x))  # deques


def _state(c: Coordinator) -> object:
    return _bits(
        [c.xi_ft, c._hdot_cmd, c.lost, c._latest, [list(q) for q in c._sent], c.flare_targets]
    )


def _pair(rng: random.Random) -> tuple[Coordinator, Coordinator, tuple[str, ...]]:
    n = rng.randint(1, 5)
    names = tuple(f"v{i}" for i in range(n))
    dt = rng.choice([0.1, 0.025, 0.05])
    config = CoordinationConfig(
        graph=rng.choice(GRAPHS),
        leader=rng.choice(("",) + names),
        delay_s=dt * rng.choice([0, 0, 1, 3]),
        drop_probability=rng.choice([0.0, 0.0, 0.2, 0.7]),
        time_offsets_s={nm: rng.uniform(-20.0, 20.0) for nm in names if rng.random() < 0.4},
        flare=rng.choice(["coordinated", "coordinated", "own"]),
        kappa_per_s=rng.choice([0.0, 0.03, 2.0]),
        max_hdot_accel_fps2=rng.choice([0.5, 1.5, 50.0]),
        freeze_below_ft=rng.choice([0.0, 200.0, 5000.0]),
        flare_accept_s=rng.choice([0.0, 3.0, 100.0]),
    )
    seed = rng.randint(0, 10**6)
    compiled, python = (Coordinator(config, names, seed, dt, 30.0) for _ in range(2))
    assert compiled.core is not None
    python.core = None
    return compiled, python, names


def _inputs(rng: random.Random, n: int, t_s: float, odd: bool) -> tuple:
    def x(lo: float, hi: float) -> float:
        if odd and rng.random() < 0.05:
            return rng.choice([0.0, -0.0, math.nan, math.inf, -math.inf, 1e300])
        return rng.uniform(lo, hi)

    h = [x(-5.0, 3000.0) for _ in range(n)]
    vc = [x(60.0, 160.0) for _ in range(n)]
    xm = [x(-15000.0, 2000.0) for _ in range(n)]
    vt = [x(80.0, 280.0) for _ in range(n)]
    # the flare law's inputs in its range (a finished vehicle's gear height is NaN)
    gear = [math.nan if rng.random() < 0.05 else rng.uniform(-2.0, 300.0) for _ in range(n)]
    along = [rng.uniform(100.0, 250.0) for _ in range(n)]
    flaring = [rng.random() < 0.3 for _ in range(n)]
    if rng.random() < 0.2:
        return t_s, h, vc, xm, vt  # no coordinated flare
    return t_s, h, vc, xm, vt, gear, along, flaring


@pytest.mark.parametrize("seed", range(60))
def test_update_matches_python(seed: int) -> None:
    rng = random.Random(seed)
    compiled, python, names = _pair(rng)
    odd = seed % 3 == 0
    for k in range(40):
        args = _inputs(rng, len(names), 0.1 * k, odd)
        got = compiled.step(*args)
        want = python.step(*args)
        assert _bits(got) == _bits(want), k
        assert _state(compiled) == _state(python), k
        for i, g in enumerate(got):
            index = {nb: names.index(nb) for nb in g.received}
            xi = compiled.xi_ft[i] if compiled.xi_ft is not None else math.nan
            row = compiled.core.row(args[0], xi, g, compiled.lost[i], index, math.nan)
            assert _bits(row) == _bits(
                _coordination_values(args[0], xi, g, compiled.lost[i], names)
            )


def test_the_kernel_takes_the_usual_update_and_declines_the_rest() -> None:
    """Lists of exact floats go through the kernel; anything else (here tuples, an int) returns
    NotImplemented with nothing changed, and the Python lines give the same result."""
    names = ("a", "b", "c")
    c = Coordinator(CoordinationConfig(), names, 3, 0.1)
    c.xi_ft = [1000.0, 1100.0, 1200.0]
    args = (0.0, [1000.0, 1100.0, 1200.0], [115.0] * 3, [-9000.0, -9100.0, -9050.0], [200.0] * 3)
    td = [math.nan] * 3
    out = c.core.update(*args, td, False, None, None, None)
    assert isinstance(out, list) and all(isinstance(g, Guidance) for g in out)
    before = _state(c)
    odd = (0.0, (1000.0, 1100.0, 1200.0), *args[2:])
    assert c.core.update(*odd, td, False, None, None, None) is NotImplemented
    assert c.core.update(0, *args[1:], td, False, None, None, None) is NotImplemented
    assert _state(c) == before
    ref = Coordinator(CoordinationConfig(), names, 3, 0.1)
    ref.core = None
    ref.step(*args)
    assert _bits(c.step(*odd)) == _bits(ref.step(*odd))


def test_a_subclass_flies_the_python() -> None:
    class Mine(Coordinator):
        pass

    assert Mine(CoordinationConfig(), ("a", "b"), 1, 0.1).core is None
    assert Coordinator(replace(CoordinationConfig(), graph="ring"), ("a", "b"), 1, 0.1).core


@pytest.mark.parametrize("seed", range(10))
def test_inputs_match_the_runners_lists(seed: int) -> None:
    """coordland/_coordination.c inputs against runner._coordination_inputs: the same lists of
    the same objects (a finished flight's gear height NaN, the flare flag's comparison)."""
    from types import SimpleNamespace

    from coordland import runner
    from coordland import vehicle as V

    rng = random.Random(seed)
    odd = [0.0, -0.0, 0.5, math.nan, math.inf, -math.inf, 0.5000000000000001]
    flights = [
        SimpleNamespace(
            raw=[
                rng.choice(odd) if rng.random() < 0.2 else rng.uniform(-1e3, 1e3)
                for _ in V.STATE_PROPS
            ],
            status=rng.choice([runner.STATUS_FLYING, "landed", "crash"]),
        )  # fmt: skip
        for _ in range(rng.randint(0, 5))
    ]
    got = runner._coordination_inputs_c(
        flights, runner._INPUT_INDICES, runner.STATUS_FLYING, math.nan, 0.5
    )
    want = runner._coordination_inputs(flights)  # type: ignore[arg-type]
    assert _bits(list(got)) == _bits(list(want))
    assert all(a is b for g, w in zip(got, want, strict=True) for a, b in zip(g, w, strict=True)
               if type(a) is float and not math.isnan(a))  # fmt: skip


def test_a_coordinator_with_its_kernel_is_collected() -> None:
    """The coordinator holds its Core and the Core its coordinator: the garbage collector must
    free the pair, or every run in a process would keep its coordinator."""
    import gc
    import weakref

    c = Coordinator(CoordinationConfig(), ("a", "b", "c"), 1, 0.1)
    assert c.core is not None
    ref = weakref.ref(c)
    del c
    gc.collect()
    assert ref() is None
