"""The background log's compiled call queue (coordland/log/_calls.c): what ``CallQueue``
serialises, ``Replayer`` gives back to the writer's methods as the same calls with equal values
of the same types, so the writer process makes the calls the pickle path makes (the file's
bytes: tests/unit/test_log_background.py, tests/sim/test_compiled_loop.py)."""

from __future__ import annotations

import math
import pickle
import random
import struct
from typing import Any

import numpy as np
import pytest

from coordland.log import background
from coordland.log.writer import RowEncoder, RunwayDrawing

pytestmark = pytest.mark.unit

calls = background._calls_module
if calls is None:
    pytest.skip("coordland/log/_calls.c is not built", allow_module_level=True)

METHODS = background.METHODS
ARGS = {"state": 3, "command": 3, "touchdown": 3, "fix": 5, "pose": 2, "scene": 2, "event": 4,
        "message": 5, "message_encoded": 5, "message_row": 6}  # fmt: skip


class Recorder:
    """The writer's methods, recording each call's arguments."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[Any, ...]]] = []

    def methods(self) -> tuple[Any, ...]:
        return tuple(self._method(name) for name in METHODS)

    def _method(self, name: str) -> Any:
        def record(*args: Any) -> None:
            self.calls.append((name, args))

        return record


def same(a: Any, b: Any) -> bool:
    """Equal, of the same type, all the way down (floats bit for bit: NaN, -0.0)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float):
        return struct.pack("<d", a) == struct.pack("<d", b)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return list(a) == list(b) and all(
            same(k, j) and same(a[k], b[j]) for k, j in zip(a, b, strict=True)
        )
    if isinstance(a, RowEncoder):
        return a.names == b.names and a._kinds == b._kinds
    return bool(a == b)


def queue(batch_calls: int = 10**9, due: Any = None) -> Any:
    return calls.CallQueue(batch_calls, math.inf, due, RowEncoder, background._dumps)


def replayed(q: Any, rec: Recorder | None = None, replayer: Any = None) -> Recorder:
    rec = rec or Recorder()
    replayer = replayer or calls.Replayer(rec.methods(), pickle.loads)
    replayer.replay(q.take())
    return rec


def random_value(rng: random.Random, depth: int = 0) -> Any:
    kinds = ["float", "special", "bool", "none", "int", "bigint", "str", "bytes", "np", "obj"]
    if depth < 3:
        kinds += ["tuple", "list", "dict"]
    kind = rng.choice(kinds)
    if kind == "float":
        return rng.uniform(-1e6, 1e6) * 10.0 ** rng.randint(-300, 300)
    if kind == "special":
        return rng.choice([math.nan, -math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324])
    if kind == "bool":
        return rng.random() < 0.5
    if kind == "none":
        return None
    if kind == "int":
        return rng.randint(-(2**63), 2**63 - 1)
    if kind == "bigint":
        return rng.choice([2**63, -(2**63) - 1, 3**90])
    if kind == "str":
        return rng.choice(["", "a1", "tvc_rate,elevator_pos", "flare", "é∂ ✈", "x\x00y",
                           "lone \udc80 surrogate", f"s{rng.randint(0, 50)}"])  # fmt: skip
    if kind == "bytes":
        return bytes(rng.randrange(256) for _ in range(rng.randint(0, 40)))
    if kind == "np":
        return np.float64(rng.random())  # a float subclass: pickled, stays np.float64
    if kind == "obj":
        return RunwayDrawing("27", 1.0, 2.0, 270.0, 2000.0, 45.0)
    n = rng.randint(0, 6)
    items = [random_value(rng, depth + 1) for _ in range(n)]
    if kind == "tuple":
        return tuple(items)
    if kind == "list":
        return items
    return {rng.choice(["t_s", "u", "on", f"k{i}", i, 1.5, None]): v for i, v in enumerate(items)}


def test_random_call_streams_come_back_as_equal_values_of_equal_types() -> None:
    rng = random.Random(11)
    q = queue()
    rec = Recorder()
    replayer = calls.Replayer(rec.methods(), pickle.loads)
    encoders = [RowEncoder({"t_s": float, "on": bool}), RowEncoder({"n": int})]
    schemas = [{"type": "object", "properties": {}}, {"type": "object", "title": "x"}]
    expected: list[tuple[str, tuple[Any, ...]]] = []
    for _batch in range(20):
        for _ in range(rng.randint(0, 60)):
            name = rng.choice(METHODS)
            args = [random_value(rng) for _ in range(ARGS[name])]
            args[0 if name in ("pose", "scene", "event") else 1] = rng.uniform(0.0, 300.0)
            if name.startswith("message"):
                args[0] = rng.choice(["/a1/controller", "/a2/coordination", "/a1/fault"])
                args[-1] = rng.choice(schemas + [random_value(rng)])
            if name == "message_row":
                args[2] = rng.choice(encoders)
            getattr(q, name)(*args)
            expected.append((name, tuple(args)))
        replayer.replay(q.take())
    assert len(rec.calls) == len(expected)
    for (name, args), (got_name, got) in zip(expected, rec.calls, strict=True):
        assert got_name == name
        assert all(same(a, b) for a, b in zip(args, got, strict=True)), (name, args, got)


def test_keywords_and_the_default_vehicle_of_an_event() -> None:
    q = queue()
    q.event(1.0, "INFO", "start")
    q.event(t_s=2.0, level="WARNING", text="gust", vehicle="a1")
    q.fix("a1", 0.5, alt_m=3.0, lat_deg=1.0, lon_deg=2.0)
    assert replayed(q).calls == [
        ("event", (1.0, "INFO", "start", None)),
        ("event", (2.0, "WARNING", "gust", "a1")),
        ("fix", ("a1", 0.5, 1.0, 2.0, 3.0)),
    ]
    with pytest.raises(TypeError, match="missing required argument 'values'"):
        q.state("a1", 0.0)
    with pytest.raises(TypeError, match="unexpected keyword argument 'colour'"):
        q.state("a1", 0.0, (), colour=1)
    with pytest.raises(TypeError, match="multiple values"):
        q.state("a1", 0.0, (), t_s=1.0)
    assert q.calls == 0 and q.nbytes == 0


def test_a_topic_keeps_the_schema_object_it_was_first_given() -> None:
    """The writer reads a schema only when it registers a topic: a repeated schema object is
    sent once per topic, and a different one again."""
    first = {"type": "object", "properties": {"t_s": {"type": "number"}}}
    other = {"type": "object", "properties": {}}
    q = queue()
    q.message("/a1/controller", 0.0, {"t_s": 0.0}, "T", first)
    size = q.nbytes
    q.message("/a1/controller", 0.025, {"t_s": 0.025}, "T", first)
    assert q.nbytes - size < len(pickle.dumps(first))  # not sent again
    q.message("/a2/controller", 0.025, {"t_s": 0.025}, "T", first)  # another topic: sent
    q.message("/a1/controller", 0.05, {"t_s": 0.05}, "T", other)  # another object: sent
    got = [args[4] for _, args in replayed(q).calls]
    assert got == [first, first, first, other]
    assert got[0] is got[1] and got[2] is not got[0]


def test_a_call_that_cannot_be_queued_leaves_no_trace() -> None:
    """An unpicklable value fails the call at once; the strings and objects it had added to
    the tables are taken back, so the later calls replay as they were made."""
    q = queue()
    encoder = RowEncoder({"t_s": float})
    q.state("a1", 0.0, (0.0, "first"))
    with pytest.raises((TypeError, AttributeError, pickle.PicklingError)):
        q.message_row("/new/topic", 0.5, encoder, ("new string", lambda: 0), "S", {"x": 1})
    assert q.calls == 1
    q.message_row("/new/topic", 1.0, encoder, ("new string",), "S", {"x": 2})
    rec = replayed(q)
    assert [c[0] for c in rec.calls] == ["state", "message_row"]
    got = rec.calls[1][1]
    assert got[3] == ("new string",) and got[5] == {"x": 2} and got[2].names == ("t_s",)


def test_due_is_called_at_the_send_time_and_when_the_batch_is_full() -> None:
    seen: list[float] = []
    q = calls.CallQueue(3, 5.0, seen.append, RowEncoder, background._dumps)
    q.state("a1", 1.0, ())
    q.state("a1", 5.0, ())  # at the send time
    assert seen == [5.0]
    q.next_send_s = 10.0
    q.command("a1", 6.0, ())  # the third call: the batch is full
    assert seen == [5.0, 6.0] and q.calls == 3
    q.take()
    assert q.calls == 0 and q.take() == b""


def test_a_malformed_batch_is_refused() -> None:
    q = queue()
    q.state("a1", 1.0, (1.0, 2.0))
    data = q.take()
    rec = Recorder()
    with pytest.raises(ValueError, match="malformed"):
        calls.Replayer(rec.methods(), pickle.loads).replay(data[:-3])
    with pytest.raises(ValueError, match="malformed"):
        calls.Replayer(rec.methods(), pickle.loads).replay(b"\x63")
    with pytest.raises(ValueError, match="malformed"):  # a string id never defined
        calls.Replayer(rec.methods(), pickle.loads).replay(b"\x00s\x07\x00\x00\x00")


def test_the_first_refused_call_stops_the_replay() -> None:
    q = queue()
    for k in range(3):
        q.state("a1", float(k), ())
    seen: list[float] = []

    def state(vehicle: str, t_s: float, values: tuple) -> None:
        if t_s == 1.0:
            raise ValueError("refused")
        seen.append(t_s)

    methods = tuple(state if n == "state" else print for n in METHODS)
    with pytest.raises(ValueError, match="refused"):
        calls.Replayer(methods, pickle.loads).replay(q.take())
    assert seen == [0.0]
