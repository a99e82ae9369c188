"""The compiled per-vehicle loop work (coordland/_loop.c) against the runner's Python functions.

The runner flies the kernel where it is built: ``read()`` for Vehicle.raw_state and the usual
case of _check_state, ``observe()`` for references + observation, ``state_row()`` for
state_values. They must give the same objects (a value read is the same float object in the
observation, the state row and the raw list, as in Python) and the same bits, so that a run's
log is byte-identical whichever path flies. Checked here on random states (airborne, on the
wheels, outside the envelope, non-finite, structural contact), with and without the
coordination layer's guidance and the coordinated flare.
"""

from __future__ import annotations

import dataclasses
import math
import struct
from types import SimpleNamespace

import numpy as np
import pytest

from coordland import runner
from coordland import vehicle as V
from coordland.controllers.base import Observation, References
from coordland.coordination import Guidance

pytestmark = pytest.mark.unit

ENV = {
    "max_bank_deg": 60.0, "min_alpha_deg": -10.0, "max_alpha_deg": 25.0,
    "min_vc_kts_airborne": 60.0, "max_cross_track_m": 300.0, "max_h_agl_ft": 5000.0,
    "max_sink_rate_fps": 10.0,
}  # fmt: skip
DT_S = 0.025
N_RAW = len(V.STATE_PROPS) + 1


def _state(rng: np.random.Generator) -> list[float]:
    """A plausible airborne state, then now and then one thing far off."""
    raw = [float(x) for x in rng.normal(0.0, 1.0, N_RAW)]
    raw[V.I_PHI] = rng.normal(0.0, 5.0)
    raw[V.I_ALPHA] = rng.uniform(-2.0, 12.0)
    raw[V.I_VC] = rng.uniform(90.0, 140.0)
    raw[V.I_VT] = float(rng.choice([0.5, rng.uniform(150.0, 250.0)]))
    # the ground speed γ_d is made from (atan2): zero, a flying speed, or nearly zero (a
    # headwind as strong as the airspeed); never negative (JSBSim's is a sqrt)
    raw[V.I_VG] = float(rng.choice([0.0, rng.uniform(120.0, 260.0), rng.uniform(0.0, 5.0)]))
    raw[V.I_Y] = rng.normal(0.0, 10.0)
    raw[V.I_H_AGL] = rng.uniform(0.0, 2500.0)
    raw[V.I_WOW] = 0.0
    raw[V.I_FLARE] = float(rng.random() < 0.3)
    raw[V.I_HDOT_CMD] = float(rng.choice([rng.normal(-10.0, 5.0), -400.0, 400.0]))
    kind = rng.integers(0, 12)
    if kind == 0:
        raw[V.I_WOW] = 1.0
    elif kind == 1:
        raw[V.I_PHI] = 75.0
    elif kind == 2:
        raw[V.I_ALPHA] = 30.0
    elif kind == 3:
        raw[V.I_VC] = 40.0
    elif kind == 4:
        raw[V.I_H_AGL] = 6000.0
    elif kind == 5:
        raw[int(rng.integers(0, N_RAW - 1))] = float(rng.choice([math.nan, math.inf]))
    elif kind == 6:
        raw[V.I_Y] = -400.0
    return raw


def _kernel(values: list[float], contact: list[float]):
    getters = tuple((lambda v=v: v) for v in values[:-1])
    thrust = (lambda: values[-1] * 0.25, lambda: values[-1] * 0.75)
    structure = tuple((lambda c=c: c) for c in contact)
    vehicle = SimpleNamespace(readers=lambda: (getters, thrust, structure), alpha_trim_deg=3.25)
    return runner.loop_step(vehicle, ENV, DT_S), getters, thrust


def _same(a: object, b: object) -> bool:
    """The same object, or floats of the same bits (bools: the same singleton)."""
    if type(a) is float and type(b) is float:
        return struct.pack("<d", a) == struct.pack("<d", b)
    return a is b


def test_this_build_has_the_compiled_kernel() -> None:
    assert runner._loop_module is not None, runner._loop_problem


def test_this_build_has_the_compiled_coordination_update() -> None:
    """make setup builds coordland/_coordination.c; a missing build would fly the (slower)
    Python silently but for a warning. Here, not in tests/unit/test_coordination_kernel.py,
    which skips itself where the kernel is missing (so a test there could never fail)."""
    from coordland import coordination

    assert coordination._core_module is not None, coordination._core_problem


class _Log:
    def __init__(self) -> None:
        self.events: list[tuple] = []

    def event(self, *args: object) -> None:
        self.events.append(args)


def test_read_is_the_state_read_and_ok_only_where_the_checks_do_nothing() -> None:
    rng = np.random.default_rng(3)
    n_ok = 0
    for _ in range(3000):
        values = _state(rng)
        contact = [float(rng.random() < 0.05), 0.0]
        kernel, getters, thrust = _kernel(values, contact)
        raw, ok = kernel.read()
        want = [g() for g in getters]
        want.append(sum([g() for g in thrust]))
        assert len(raw) == len(want) and all(map(_same, raw[:-1], want[:-1]))
        assert struct.pack("<d", raw[-1]) == struct.pack("<d", want[-1])
        # what the Python check does with this state
        f = SimpleNamespace(
            vehicle=SimpleNamespace(
                structure_contact=lambda c=contact: any(x > 0.5 for x in c),
                lane=None,
            ),
            status="flying", reason="", ground_since_s=7.0, off_runway="",
        )  # fmt: skip
        log = _Log()
        try:
            runner._check_state(f, raw, ENV, log, 10.0)  # type: ignore[arg-type]
        except (AttributeError, TypeError):  # the ground branch wants a real lane: not "ok"
            assert not ok
            continue
        quiet = f.status == "flying" and not log.events and f.ground_since_s is None
        if ok:
            assert quiet, (values, contact)
        n_ok += ok
        assert ok == (quiet and all(math.isfinite(x) for x in raw))
    assert 800 < n_ok < 2200  # both answers were met often (5 in 12 states are nominal)


def _guidance(rng: np.random.Generator) -> Guidance | None:
    if rng.random() < 0.3:
        return None
    return Guidance(
        h_cmd_ft=rng.uniform(0, 2000), hdot_cmd_fps=float(rng.normal(-10, 3)),
        speed_cmd_kts=float(rng.uniform(100, 130)), on_glideslope=True, received={},
        dropped=(), flare=None,
    )  # fmt: skip


def test_observe_and_state_row_are_the_python_functions() -> None:
    rng = np.random.default_rng(4)
    fields = [f.name for f in dataclasses.fields(Observation)]
    ref_fields = [f.name for f in dataclasses.fields(References)]
    for _ in range(2000):
        values = [x if math.isfinite(x) else 1.0 for x in _state(rng)]
        kernel, _, _ = _kernel(values, [0.0])
        raw, _ = kernel.read()
        g = _guidance(rng)
        flare_hdot = float(rng.normal(-3, 1)) if rng.random() < 0.5 else None
        refs, obs = kernel.observe(raw, g, flare_hdot)
        want_refs = runner.references(raw, 3.25, g, flare_hdot)
        want_obs = runner.observation(raw, DT_S, want_refs)
        assert type(refs) is References and type(obs) is Observation
        for name in ref_fields:
            assert _same(getattr(refs, name), getattr(want_refs, name)) or (
                name == "alpha_d_deg" and getattr(refs, name) == 3.25
            ), name
        for name in fields:
            got, want = getattr(obs, name), getattr(want_obs, name)
            if name == "refs":
                assert got is refs
            elif name == "dt_s":
                assert got == DT_S
            else:
                assert _same(got, want), name
        assert obs == want_obs and refs == want_refs  # the dataclasses' own comparison
        h_ref = float(rng.normal(100, 10))
        row = kernel.state_row(raw, refs, h_ref, raw[V.I_T])
        want_row = runner.state_values(raw, refs, h_ref, raw[V.I_T])
        assert len(row) == len(want_row) and all(map(_same, row, want_row))


def test_the_kernel_refuses_what_is_not_its_raw_list() -> None:
    kernel, _, _ = _kernel([1.0] * N_RAW, [])
    raw, _ = kernel.read()
    with pytest.raises(TypeError):
        kernel.observe(raw[:-1], None, None)
    with pytest.raises(TypeError):
        kernel.observe([*raw[:-1], "x"], None, None)
    refs, _ = kernel.observe(raw, None, None)
    with pytest.raises(TypeError):
        kernel.state_row(raw, object(), 0.0, 0.0)
    assert refs.alpha_d_deg == 3.25


def test_step_fdms_is_the_python_stepping() -> None:
    """The same calls, in the same order, and the same stop at a script's end or a touchdown."""
    rng = np.random.default_rng(8)
    for _ in range(300):
        n = int(rng.integers(1, 4))
        ends = [int(rng.integers(0, 40)) for _ in range(n)]
        downs = [int(rng.integers(0, 40)) for _ in range(n)]
        watch0 = rng.integers(0, 2, n).tolist()
        alive0 = [1] * n
        alive0[int(rng.integers(0, n))] = int(rng.integers(0, 2))
        start = int(rng.integers(0, 3)) * n
        results = []
        for step in (runner._loop_module.step_fdms, runner._step_fdms_python):
            calls: list[tuple[str, int]] = []
            counts = [0] * n

            def make_run(i: int, calls: list = calls, counts: list = counts, ends=ends):
                def run() -> bool:
                    calls.append(("run", i))
                    counts[i] += 1
                    return counts[i] < ends[i]

                return run

            def make_wow(i: int, calls: list = calls, counts: list = counts, downs=downs):
                def wow() -> float:
                    calls.append(("wow", i))
                    return 1.0 if counts[i] >= downs[i] else 0.0

                return wow

            runs = tuple(make_run(i) for i in range(n))
            wows = tuple(make_wow(i) for i in range(n))
            watch, alive = bytearray(watch0), bytearray(alive0)
            events, pos = [], start
            while True:
                event = step(runs, wows, watch, alive, pos, 15 * n)
                if event is None:
                    break
                events.append(event)
                p, kind = event
                (alive if kind == 0 else watch)[p % n] = 0
                pos = p + 1
            results.append((calls, events))
        assert results[0] == results[1]


@pytest.mark.parametrize("trim_lbs", [1500.0, 0.25])
def test_the_compiled_throttle_is_command_thrust(trim_lbs: float) -> None:
    rng = np.random.default_rng(9)
    written: list[tuple[str, object]] = []
    mode = lambda x: written.append(("mode", x))  # noqa: E731
    throttle = lambda x: written.append(("throttle", x))  # noqa: E731
    vehicle = SimpleNamespace(
        throttle_trim_norm=0.62, thrust_trim_lbs=trim_lbs,
        _throttle_mode=SimpleNamespace(set_double_value=mode),
        _ext_throttle=SimpleNamespace(set_double_value=throttle),
    )  # fmt: skip
    compiled = runner._loop_module.Throttle(0.62, trim_lbs, mode, throttle)
    for _ in range(500):
        f = rng.choice([None, -10.0, 0.0, -0.0, math.nan, math.inf, 5000, rng.uniform(0, 9000)])
        f = None if f is None else (int(f) if type(f) is int else float(f))
        written.clear()
        V.Vehicle.command_thrust(vehicle, f)  # type: ignore[arg-type]
        want = [(k, struct.pack("<d", x)) for k, x in written]
        written.clear()
        compiled(f)
        assert [(k, struct.pack("<d", x)) for k, x in written] == want, f


def test_new_command_is_a_pitch_command() -> None:
    from coordland.controllers.base import PitchCommand, new_command

    assert new_command is not PitchCommand  # the compiled maker flies in this build
    for args in [(1.5, -2.0, None, None), (0.0, 0.0, 0.01, 1500.0), (None, None, None, None)]:
        got, want = new_command(*args), PitchCommand(*args)
        assert type(got) is PitchCommand
        assert got == want and hash(got) == hash(want) and repr(got) == repr(want)
        assert dataclasses.astuple(got) == args
        with pytest.raises(dataclasses.FrozenInstanceError):
            got.dcm = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        new_command(1.0, 2.0)  # type: ignore[call-arg]


def test_the_tail_does_the_usual_command_and_nothing_else() -> None:
    """coordland/_loop.c's Tail: for the usual command (finite deflections, a finite or no
    thrust, an allocation step that takes it) the allocation, the throttle, the telemetry,
    state and command messages in _control_step's order; for anything else nothing at all
    (False), so the Python lines run from the start."""
    from coordland.controllers.base import PitchCommand

    rng = np.random.default_rng(5)
    raw = _state(rng)
    raw[V.I_WOW] = 0.0
    step, _, _ = _kernel(raw, [0.0])
    refs, _ = step.observe(raw, None, None)
    calls: list[tuple] = []
    row = (1.0, False, 2.0, 3.0, 2.0, 3.0, 0.0, 0.0, "")

    class Alloc:
        declines = False

        def apply(self, *args: object) -> tuple | None:
            calls.append(("apply", args))
            return None if self.declines else row

    alloc = Alloc()
    flight = SimpleNamespace(allocation_step=alloc, thrust_commanded=False, command=())
    tel = {"u": 1.0, "on": True}

    def log(kind: str):
        return lambda *args: calls.append((kind, args))

    tail = runner._loop_module.Tail(
        flight, step, log("throttle"), lambda: tel, log("message"), log("state"),
        log("command"), "/a1/controller", "T", {"s": 1}, "a1", DT_S,
        V.I_QBAR, V.I_THRUST, V.I_TVC,
    )  # fmt: skip
    t_s = 1.0
    unusual = [
        PitchCommand(None, None), PitchCommand(1.0, math.nan), PitchCommand(1.0, 2.0, math.inf),
        PitchCommand(1, 2.0), PitchCommand(1.0, 2.0, None, math.nan),
    ]  # fmt: skip
    for cmd in unusual:
        assert tail.run(cmd, t_s, raw, refs, 12.5) is False
    assert calls == []
    alloc.declines = True
    assert tail.run(PitchCommand(1.0, 2.0), t_s, raw, refs, 12.5) is False
    assert [c[0] for c in calls] == ["apply"] and flight.command == ()
    calls.clear()
    alloc.declines = False
    assert tail.run(PitchCommand(1.0, 2.0, 0.01, 900.0), t_s, raw, refs, 12.5) is True
    assert [c[0] for c in calls] == ["apply", "throttle", "message", "state", "command"]
    assert calls[0][1] == (t_s, raw[V.I_QBAR], raw[V.I_THRUST], raw[V.I_TVC], 1.0, 2.0, 0.01,
                           DT_S)  # fmt: skip
    assert calls[1][1] == (900.0,) and flight.thrust_commanded is True
    assert calls[2][1] == ("/a1/controller", t_s, {"t_s": t_s, **tel}, "T", {"s": 1})
    assert list(calls[2][1][2]) == ["t_s", "u", "on"]
    assert calls[3][1] == ("a1", t_s, step.state_row(raw, refs, 12.5, t_s))
    assert calls[4][1] == ("a1", t_s, row) and flight.command is row
    calls.clear()  # thrust commanded at the last step, none now: back to the autothrottle
    assert tail.run(PitchCommand(1.0, 2.0), t_s, raw, refs, 12.5) is True
    assert calls[1] == ("throttle", (None,)) and flight.thrust_commanded is False
    calls.clear()  # and then the throttles are left alone
    assert tail.run(PitchCommand(1.0, 2.0), t_s, raw, refs, 12.5) is True
    assert [c[0] for c in calls] == ["apply", "message", "state", "command"]


def test_pose_is_the_python_pose() -> None:
    """coordland/_loop.c's pose against runner._pose (geo.north_east_m, math.radians) on
    random states around two reference points, bit for bit."""
    from coordland import geo

    rng = np.random.default_rng(9)
    for ref_lat, ref_lon, elevation in ((48.35, 11.78, 1487), (-33.9, 151.2, 21.0)):
        consts = (float(ref_lat), float(ref_lon), float(elevation), geo.EARTH_RADIUS_M,
                  geo.FT_TO_M, V.I_LAT, V.I_LON, V.I_H_SL, V.I_PHI, V.I_THETA, V.I_PSI)  # fmt: skip
        for _ in range(200):
            raw = _state(rng)
            raw[V.I_LAT] = ref_lat + float(rng.normal(0.0, 0.05))
            raw[V.I_LON] = ref_lon + float(rng.normal(0.0, 0.05))
            raw[V.I_H_SL] = elevation + float(rng.uniform(-5.0, 3000.0))
            f = SimpleNamespace(raw=raw, vehicle=SimpleNamespace(name="a1"))
            want = runner._pose(f, ref_lat, ref_lon, elevation)  # type: ignore[arg-type]
            got = runner._loop_module.pose("a1", raw, consts)
            assert len(got) == 7 and got[0] == "a1"
            assert all(_same(a, b) for a, b in zip(want[1:], got[1:], strict=True)), (want, got)


def test_a_tail_never_initialised_declines() -> None:
    """A Tail the collector cleared (its fields released to break the flight <-> Tail cycle),
    or one never initialised, hands the step back to the Python lines instead of reading NULL."""
    loop = runner._loop_module
    if loop is None:
        pytest.skip("coordland/_loop.c is not built")
    tail = loop.Tail.__new__(loop.Tail)
    assert tail.run(None, 0.0, [], None, 0.0) is False
