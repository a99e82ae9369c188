"""coordland/_loop.c's Appender against its reference, MessageAppender's Python path (and
mcap's own add_message): the same file, byte for byte, whatever the order of the calls."""

from __future__ import annotations

import io
import math
import random
from pathlib import Path

import orjson
import pytest
from mcap.reader import NonSeekingReader, make_reader
from mcap.records import MessageIndex
from mcap.writer import CompressionType

from coordland.log import mcap_append
from coordland.log import writer as writer_module
from coordland.log.fields import STATE_FIELDS
from coordland.log.mcap_append import ChunkWriter, MessageAppender
from coordland.log.writer import RowEncoder, RunLogWriter, RunwayDrawing

pytestmark = pytest.mark.unit

needs_kernel = pytest.mark.skipif(
    mcap_append._loop_module is None, reason=f"coordland._loop {mcap_append._loop_problem}"
)


def _writer(stream: io.BytesIO, chunk_size: int) -> ChunkWriter:
    w = ChunkWriter(stream, chunk_size=chunk_size, compression=CompressionType.NONE)
    w.start(profile="", library="test")
    return w


def _script(seed: int, n: int) -> list[tuple]:
    """Random calls: messages on a few channels (times out of order now and then, sizes 0 to
    3000 bytes), new channels mid-stream, flushes, metadata."""
    rng = random.Random(seed)
    calls: list[tuple] = [("channel", f"/c{i}") for i in range(3)]
    t = 1_000_000_000
    for _ in range(n):
        r = rng.random()
        if r < 0.01:
            calls.append(("channel", f"/c{len([c for c in calls if c[0] == 'channel'])}"))
        elif r < 0.02:
            calls.append(("flush",))
        elif r < 0.025:
            calls.append(("metadata",))
        else:
            t += rng.choice((0, 1, 25_000_000, -7))
            size = rng.choice((0, 1, 30, 300, 3000))
            channels = len([c for c in calls if c[0] == "channel"])
            calls.append(("message", rng.randrange(channels), max(t, 0), rng.randbytes(size)))
    return calls


def _play(calls: list[tuple], chunk_size: int, compiled_path: bool) -> bytes:
    stream = io.BytesIO()
    w = _writer(stream, chunk_size)
    appender = MessageAppender(w, compiled_path=compiled_path)
    assert (appender.compiled is not None) == (
        compiled_path and mcap_append._loop_module is not None
    )
    schema = w.register_schema(name="s", encoding="jsonschema", data=b"{}")
    ids: list[int] = []
    for call in calls:
        if call[0] == "channel":
            appender.sync()
            ids.append(w.register_channel(topic=call[1], message_encoding="json", schema_id=schema))
        elif call[0] == "flush":
            w.flush()
        elif call[0] == "metadata":
            w.add_metadata("m", {"k": "v"})
        else:
            appender.append(ids[call[1]], call[2], call[3])
    last = appender.max_log_time_ns
    w.finish()
    assert last == max((c[2] for c in calls if c[0] == "message"), default=-1)
    return stream.getvalue()


@needs_kernel
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("chunk_size", [1, 2000, 64_000, 1 << 20])
def test_the_compiled_appender_writes_the_python_bytes(seed: int, chunk_size: int) -> None:
    calls = _script(seed, 1500)
    ours = _play(calls, chunk_size, True)
    assert ours == _play(calls, chunk_size, False)
    streamed = list(NonSeekingReader(io.BytesIO(ours), validate_crcs=True).iter_messages())
    assert len(streamed) == sum(c[0] == "message" for c in calls)
    summary = make_reader(io.BytesIO(ours)).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(streamed)


@needs_kernel
def test_append_row_is_append_of_the_encoding() -> None:
    enc = RowEncoder(STATE_FIELDS)
    rng = random.Random(3)
    rows = []
    for k in range(200):
        row: list[object] = [rng.uniform(-1e6, 1e6) for _ in STATE_FIELDS]
        for i, kind in enumerate(STATE_FIELDS.values()):
            if kind is bool:
                row[i] = k % 3 == 0 if i % 2 else 1  # an int where a bool goes: bool() of it
        if k % 17 == 0:
            row[3] = math.nan
        rows.append(row)
    out = []
    for compiled_path in (True, False):
        stream = io.BytesIO()
        w = _writer(stream, 4096)
        appender = MessageAppender(w, compiled_path=compiled_path)
        schema = w.register_schema(name="s", encoding="jsonschema", data=b"{}")
        ch = w.register_channel(topic="/a", message_encoding="json", schema_id=schema)
        for k, row in enumerate(rows):
            appender.append_row(ch, 10 * k, enc, row)
        w.finish()
        out.append(stream.getvalue())
    assert out[0] == out[1]


@needs_kernel
def test_append_row_refuses_what_the_encoder_refuses() -> None:
    w = _writer(io.BytesIO(), 1 << 20)
    appender = MessageAppender(w)
    assert appender.compiled is not None
    enc = RowEncoder({"t_s": float, "name": str})
    with pytest.raises(ValueError, match=r"expected 2 values \(t_s, name\), got 1"):
        appender.append_row(1, 0, enc, [1.0])
    with pytest.raises(TypeError, match="field 'name' expects a str"):
        appender.append_row(1, 0, enc, [1.0, 2])
    with pytest.raises(TypeError):
        appender.append_row(1, 0, enc, [None, "x"])
    with pytest.raises(OverflowError):
        appender.append(1, -1, b"x")
    with pytest.raises(OverflowError):
        appender.append(70_000, 0, b"x")
    assert appender.compiled.pending == 0  # nothing half-written
    assert appender.max_log_time_ns == -1


@needs_kernel
def test_the_compiled_appender_needs_a_chunk_writer() -> None:
    from mcap.writer import Writer

    w = Writer(io.BytesIO(), compression=CompressionType.NONE)
    w.start()
    assert MessageAppender(w).compiled is None  # its chunk finalisation would not sync
    assert MessageAppender(_writer(io.BytesIO(), 1 << 20)).compiled is not None
    assert MessageIndex is mcap_append.MessageIndex


def _sample(path: Path, listener: bool = False) -> bytes:
    with RunLogWriter(path, vehicles=("a1", "a2"), metadata={}, flush_interval_s=0.5) as log:
        if listener:

            class Sink:
                def channel(self, *args: object) -> None: ...
                def message(self, *args: object) -> None: ...

            log.add_listener(Sink())
        log.scene(0.0, [RunwayDrawing("27", 0.0, 0.0, 270.0, 2000.0, 45.0)])
        for k in range(300):
            t_s = k * 0.025
            for v in ("a1", "a2"):
                log.state(
                    v,
                    t_s,
                    [t_s]
                    + [
                        k * 0.1 + i if STATE_FIELDS[f] is float else k % 2 == 0
                        for i, f in enumerate(list(STATE_FIELDS)[1:])
                    ],
                )
                log.command(v, t_s, (t_s, False, 1.0, 2.0, 1.0, 2.0, 0.5, 0.25, ""))
                log.message(
                    f"/{v}/controller",
                    t_s,
                    {"t_s": t_s, "u": k * 0.5},
                    "T",
                    {"type": "object", "properties": {}},
                )
            if k == 150:
                log.touchdown("a1", t_s, (t_s, 4.0, 300.0, 1.0, 130.0, 5.0, 1.2))
                log.message("/late", t_s, {"t_s": t_s}, "L", {"type": "object", "properties": {}})
            if k % 8 == 0:
                log.pose(t_s, [(v, 1.0 * k, 2.0, 3.0, 0.1, 0.2, 0.3) for v in ("a1", "a2")])
                log.fix("a1", t_s, 48.0, 11.0, 520.0)
    return path.read_bytes()


@pytest.mark.parametrize("listener", [False, True])
def test_a_run_log_is_the_same_file_either_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, listener: bool
) -> None:
    ours = _sample(tmp_path / "ours.mcap", listener)
    monkeypatch.setattr(mcap_append, "_loop_module", None)
    assert _sample(tmp_path / "python.mcap", listener) == ours
    monkeypatch.setattr(writer_module, "_WRITER", writer_module.Writer)  # mcap's own writer
    stock = tmp_path / "stock.mcap"
    _sample(stock, listener)
    assert [m.data for _, _, m in make_reader(stock.open("rb")).iter_messages()] == [
        m.data for _, _, m in make_reader(io.BytesIO(ours)).iter_messages()
    ]


def test_the_row_bytes_are_orjson_of_the_row_dict() -> None:
    enc = RowEncoder({"t_s": float, "ok": bool, "n": int, "s": str})
    assert enc.encode([1.5, 0, 3.0, "x"]) == orjson.dumps(
        {"t_s": 1.5, "ok": False, "n": 3, "s": "x"}
    )


@needs_kernel
def test_pack_index_is_the_struct_form() -> None:
    rng = random.Random(5)
    for n in (0, 1, 2, 7, 1000):
        pairs = [(rng.randrange(2**64), rng.randrange(2**64)) for _ in range(n)]
        assert mcap_append._pack_index(pairs) == mcap_append._pack_index_python(pairs)
    assert mcap_append._pack_index([(0, 2**64 - 1)]) == b"\0" * 8 + b"\xff" * 8
    for bad in ([(-1, 0)], [(0, 2**64)]):
        with pytest.raises(OverflowError):
            mcap_append._pack_index(bad)
    with pytest.raises(TypeError):
        mcap_append._pack_index([(1.0, 2)])
    with pytest.raises(ValueError):
        mcap_append._pack_index([(1, 2, 3)])
