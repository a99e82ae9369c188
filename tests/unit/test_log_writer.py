"""The MCAP run log writer, checked through the mcap library's own readers."""

from __future__ import annotations

import json
import math
import shutil
import socket
import struct
from pathlib import Path

import pytest
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader

from coordland.errors import InputError
from coordland.log import schemas
from coordland.log.fields import COMMAND_FIELDS, STATE_FIELDS, TOUCHDOWN_FIELDS
from coordland.log.reader import read_run
from coordland.log.writer import DEFAULT_EPOCH_NS, RowEncoder, RunLogWriter, RunwayDrawing

pytestmark = pytest.mark.unit

EPOCH_NS = DEFAULT_EPOCH_NS
VEHICLES = ("a1", "a2")


def state_values(t_s: float, k: int) -> list[float | bool]:
    """Distinct, full-precision values per field (and the bools the field list asks for)."""
    values: list[float | bool] = []
    for i, (name, kind) in enumerate(STATE_FIELDS.items()):
        if name == "t_s":
            values.append(t_s)
        elif kind is bool:
            values.append((k + i) % 2 == 0)
        else:
            values.append(math.sqrt(2.0 + i) * (k + 1) / 3.0 - 7.0 * i)
    return values


def command_values(t_s: float, k: int, limits: str = "") -> tuple[object, ...]:
    return (t_s, k % 3 == 0, 0.1 * k, -1.0 / 3.0, 2.5, -2.5e-7, 1e300, -0.0, limits)


def write_sample(path: Path, *, fast_append: bool = True, flush_interval_s: float = 5.0) -> Path:
    """A short two-vehicle log with every channel; returns the closed file's path."""
    with RunLogWriter(
        path,
        vehicles=VEHICLES,
        metadata={"scenario": "sample", "seed": "2"},
        attachments={"sample.toml": b"name = 'sample'\n"},
        fast_append=fast_append,
        flush_interval_s=flush_interval_s,
    ) as log:
        log.scene(0.0, [RunwayDrawing("27", 0.0, 0.0, 270.0, 2000.0, 45.0)])
        log.event(0.0, "INFO", "start", "a1")
        for k in range(40):
            t_s = k * 0.025
            for v in VEHICLES:
                log.state(v, t_s, state_values(t_s, k))
                log.command(v, t_s, command_values(t_s, k, 'elevator_max,"q"' if k == 3 else ""))
            if k % 8 == 0:
                log.fix("a1", t_s, 48.0 + k * 1e-7, 11.0, 520.25)
                log.pose(t_s, [(v, 1.0 * k, 2.0, 3.0, 0.1, 0.2, 0.3) for v in VEHICLES])
        log.touchdown("a2", 0.9875, (0.9875, 4.25, 310.0, -1.5, 131.0, 5.5, 1.4))
        log.event(1.0, "WARNING", "end", None)
    return path


def mcap_messages(path: Path) -> list[tuple[str, str, int, int, dict]]:
    """(topic, schema name, log time, publish time, payload) via mcap's seeking reader."""
    out = []
    with path.open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages(log_time_order=False):
            assert channel.message_encoding == "json"
            assert schema is not None and schema.encoding == "jsonschema"
            payload = json.loads(message.data, parse_constant=_reject_constant)
            out.append(
                (channel.topic, schema.name, message.log_time, message.publish_time, payload)
            )
    return out


def _reject_constant(token: str) -> float:
    raise AssertionError(f"{token} is not JSON")


def test_round_trip_through_mcap_reader(tmp_path: Path) -> None:
    path = write_sample(tmp_path / "run.mcap")
    messages = mcap_messages(path)
    states = [m for m in messages if m[0] == "/a1/state"]
    assert len(states) == 40
    for k, (_, schema_name, log_time, publish_time, payload) in enumerate(states):
        t_s = k * 0.025
        assert schema_name == "coordland.State"
        assert log_time == publish_time == EPOCH_NS + round(t_s * 1e9)
        assert list(payload) == list(STATE_FIELDS)
        assert payload == dict(zip(STATE_FIELDS, state_values(t_s, k), strict=True))
        for name, kind in STATE_FIELDS.items():
            if kind is bool:
                assert type(payload[name]) is bool, name
            else:
                assert type(payload[name]) in (int, float), name
    commands = [m[4] for m in messages if m[0] == "/a2/command"]
    assert commands[3]["active_limits"] == 'elevator_max,"q"'
    assert commands[5] == dict(zip(COMMAND_FIELDS, command_values(5 * 0.025, 5), strict=True))
    (touchdown,) = [m[4] for m in messages if m[0] == "/a2/touchdown"]
    assert touchdown == dict(
        zip(TOUCHDOWN_FIELDS, (0.9875, 4.25, 310.0, -1.5, 131.0, 5.5, 1.4), strict=True)
    )
    logs = [m[4] for m in messages if m[0] == "/log"]
    assert [(e["name"], e["level"], e["message"]) for e in logs] == [
        ("a1", 2, "start"),
        ("runner", 3, "end"),
    ]
    with path.open("rb") as f:
        reader = make_reader(f)
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = list(reader.iter_attachments())
        summary = reader.get_summary()
    assert metadata["run"] == {
        "scenario": "sample",
        "seed": "2",
        "vehicles": "a1,a2",
        "epoch_ns": str(EPOCH_NS),
        "log_format": "coordland-log/1",
    }
    assert metadata["run_end"] == {"status": "complete", "reason": ""}
    assert [(a.name, a.media_type, a.data) for a in attachments] == [
        ("sample.toml", "application/toml", b"name = 'sample'\n")
    ]
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_count == len(messages)
    topics = {c.topic for c in summary.channels.values()}
    assert {"/a1/state", "/a2/fix", "/tf", "/scene", "/log"} <= topics


def test_floats_round_trip_bit_exactly(tmp_path: Path) -> None:
    """%.17g keeps every double, including -0.0, subnormals, extremes and integral values."""
    specials = [
        -0.0,
        5e-324,
        2.2250738585072014e-308,
        1.7976931348623157e308,
        -1.7976931348623157e308,
        0.1,
        1.0 / 3.0,
        3.0,
        -150.0,
        1e22,
        123456789.12345679,
    ]
    rows = []
    with RunLogWriter(tmp_path / "exact.mcap", vehicles=["a1"], metadata={}) as log:
        for k, x in enumerate(specials):
            values = [x] * len(STATE_FIELDS)
            values[0] = 0.01 * k
            values[list(STATE_FIELDS).index("wow")] = False
            values[list(STATE_FIELDS).index("flare")] = True
            rows.append(values)
            log.state("a1", 0.01 * k, values)
    run = read_run(tmp_path / "exact.mcap")
    frame = run.state["a1"]
    for k, x in enumerate(specials):
        got = frame["h_agl_ft"].iloc[k]
        assert struct.pack("<d", got) == struct.pack("<d", x), (x, got)


def test_fast_append_gives_the_bytes_of_mcap_add_message(tmp_path: Path) -> None:
    fast = write_sample(tmp_path / "fast.mcap", fast_append=True, flush_interval_s=0.3)
    stock = write_sample(tmp_path / "stock.mcap", fast_append=False, flush_interval_s=0.3)
    assert fast.read_bytes() == stock.read_bytes()


@pytest.mark.parametrize("compression", ["none", "zstd", "lz4"])
def test_chunk_writer_gives_the_records_of_mcap_writer(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, compression: str
) -> None:
    """ChunkWriter (zstd level 1, message indexes packed at once) against mcap's own Writer:
    byte for byte without compression; otherwise the same messages, in the same chunks, read
    back by mcap's seeking and streaming readers."""
    from mcap.writer import CompressionType, Writer

    from coordland.log import writer as writer_module
    from coordland.log.mcap_append import ChunkWriter, chunk_writer_supported

    assert chunk_writer_supported() and writer_module._WRITER is ChunkWriter
    monkeypatch.setattr(writer_module, "COMPRESSION", CompressionType[compression.upper()])
    ours = write_sample(tmp_path / "ours.mcap", flush_interval_s=0.3)
    monkeypatch.setattr(writer_module, "_WRITER", Writer)
    stock = write_sample(tmp_path / "stock.mcap", flush_interval_s=0.3)
    if compression == "none":
        assert ours.read_bytes() == stock.read_bytes()
    assert mcap_messages(ours) == mcap_messages(stock)
    for path in (ours, stock):
        with path.open("rb") as f:
            streamed = [m for _, _, m in NonSeekingReader(f, validate_crcs=True).iter_messages()]
        assert len(streamed) == len(mcap_messages(path))
    with ours.open("rb") as f, stock.open("rb") as g:
        a, b = make_reader(f).get_summary(), make_reader(g).get_summary()
    assert a is not None and b is not None
    assert a.statistics == b.statistics
    assert [(c.message_start_time, c.message_end_time, c.compression, c.uncompressed_size)
            for c in a.chunk_indexes] == [
        (c.message_start_time, c.message_end_time, c.compression, c.uncompressed_size)
        for c in b.chunk_indexes
    ]  # fmt: skip
    assert len(a.chunk_indexes) > 2  # several chunks, each with its message indexes


def test_fast_append_handles_out_of_order_times(tmp_path: Path) -> None:
    """The statistics and chunk times take the minimum, as Writer.add_message does."""
    paths = []
    for fast in (True, False):
        path = tmp_path / f"{fast}.mcap"
        with RunLogWriter(path, vehicles=["a1"], metadata={}, fast_append=fast) as log:
            for t_s in (0.5, 0.2, 0.9, 0.1):
                log.state("a1", t_s, state_values(t_s, 1))
        paths.append(path)
    assert paths[0].read_bytes() == paths[1].read_bytes()
    with paths[0].open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.statistics is not None
    assert summary.statistics.message_start_time == EPOCH_NS + 100_000_000
    assert summary.statistics.message_end_time == EPOCH_NS + 900_000_000


def test_identical_inputs_give_identical_files(tmp_path: Path) -> None:
    a = write_sample(tmp_path / "a.mcap").read_bytes()
    b = write_sample(tmp_path / "b.mcap").read_bytes()
    assert a == b
    # nothing of the machine in the file: checked on the decoded content, not the raw bytes (a
    # short hostname such as "vm" turns up by chance inside zstd-compressed chunks)
    host = socket.gethostname()
    with (tmp_path / "a.mcap").open("rb") as f:
        reader = make_reader(f)
        texts = [m.data.decode() for _, _, m in reader.iter_messages()]
        texts += [json.dumps(md.metadata) for md in reader.iter_metadata()]
    assert all(host not in t for t in texts)


def test_written_as_partial_then_renamed(tmp_path: Path) -> None:
    final = tmp_path / "run.mcap"
    partial = tmp_path / "run.mcap.partial"
    log = RunLogWriter(final, vehicles=["a1"], metadata={})
    log.state("a1", 0.0, state_values(0.0, 0))
    assert partial.exists() and not final.exists()
    assert log.close() == final
    assert final.exists() and not partial.exists()
    assert log.close() == final  # idempotent
    with pytest.raises(ValueError, match="complete"):
        log.state("a1", 0.1, state_values(0.1, 1))


def test_flush_interval_closes_chunks_in_simulated_time(tmp_path: Path) -> None:
    path = tmp_path / "flush.mcap"
    with RunLogWriter(path, vehicles=["a1"], metadata={}, flush_interval_s=0.25) as log:
        for k in range(40):  # 0 .. 0.975 s
            log.state("a1", k * 0.025, state_values(k * 0.025, k))
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    starts = sorted((c.message_start_time - EPOCH_NS) / 1e9 for c in summary.chunk_indexes)
    assert starts == pytest.approx([0.0, 0.25, 0.5, 0.75])


def _write_and_copy_midway(tmp_path: Path) -> tuple[Path, int]:
    """Write 3.5 s at 40 Hz with a 1 s flush, copy the .partial bytes as if killed: (copy, n)."""
    log = RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={}, flush_interval_s=1.0)
    for k in range(141):  # t = 0 .. 3.5 s; the flushes at 1, 2 and 3 s are on disk
        log.state("a1", k * 0.025, state_values(k * 0.025, k))
    killed = tmp_path / "killed.mcap.partial"
    shutil.copyfile(tmp_path / "run.mcap.partial", killed)
    log.close()
    written_before_last_flush = 120  # t < 3.0 s
    return killed, written_before_last_flush


def test_killed_writer_is_refused_without_allow_partial(tmp_path: Path) -> None:
    killed, _ = _write_and_copy_midway(tmp_path)
    with pytest.raises(InputError, match="incomplete.*allow_partial") as info:
        read_run(killed)
    assert "\n" not in str(info.value)


def test_killed_writer_is_readable_with_allow_partial(tmp_path: Path) -> None:
    killed, n = _write_and_copy_midway(tmp_path)
    run = read_run(killed, allow_partial=True)
    assert not run.complete
    assert len(run.state["a1"]) == n
    assert run.state["a1"]["t_s"].iloc[-1] == pytest.approx(2.975)
    independent = []
    with killed.open("rb") as f:  # mcap's own non-seeking reader sees the same messages ...
        with pytest.raises(EndOfFile):  # ... and then hits the end of the truncated file
            for item in NonSeekingReader(f).iter_messages(log_time_order=False):
                independent.append(item)
    assert len(independent) == n


def test_partial_cut_inside_a_chunk_keeps_the_complete_chunks(tmp_path: Path) -> None:
    killed, n = _write_and_copy_midway(tmp_path)
    blob = killed.read_bytes()
    chunks = []  # (start, end) of the top-level chunk records (MCAP spec: opcode 0x06)
    offset = 8
    while offset + 9 <= len(blob):
        opcode, length = struct.unpack_from("<BQ", blob, offset)
        if opcode == 0x06:
            chunks.append((offset, offset + 9 + length))
        offset += 9 + length
    assert len(chunks) == 3
    start, end = chunks[-1]
    cut = tmp_path / "cut.mcap.partial"
    cut.write_bytes(blob[: (start + end) // 2])  # half of the last chunk
    run = read_run(cut, allow_partial=True)
    assert len(run.state["a1"]) == n - 40  # the two whole chunks before it


def test_exception_in_block_aborts_and_keeps_partial(tmp_path: Path) -> None:
    final = tmp_path / "run.mcap"
    with pytest.raises(RuntimeError, match="boom"):
        with RunLogWriter(final, vehicles=["a1"], metadata={}) as log:
            log.state("a1", 0.5, state_values(0.5, 0))
            raise RuntimeError("boom")
    partial = tmp_path / "run.mcap.partial"
    assert partial.exists() and not final.exists()
    with pytest.raises(InputError, match="aborted.*RuntimeError: boom"):
        read_run(partial)
    run = read_run(partial, allow_partial=True)
    assert not run.complete
    assert run.events["text"].tolist() == ["run aborted: RuntimeError: boom"]
    assert run.events["level"].tolist() == ["ERROR"]
    assert run.events["t_s"].tolist() == [0.5]
    with partial.open("rb") as f:  # a finished file: mcap's seeking reader reads it
        assert len(list(make_reader(f).iter_messages())) == 2


def test_abort_returns_the_partial_path(tmp_path: Path) -> None:
    log = RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={})
    assert log.abort("operator stop") == tmp_path / "run.mcap.partial"
    assert log.close() == tmp_path / "run.mcap.partial"


def test_existing_output_is_not_overwritten(tmp_path: Path) -> None:
    (tmp_path / "run.mcap").write_bytes(b"precious")
    with pytest.raises(InputError, match="exists; refusing to overwrite"):
        RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={})
    assert (tmp_path / "run.mcap").read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap"]


def test_a_partial_nobody_writes_is_moved_aside_not_overwritten(tmp_path: Path) -> None:
    """Issue 12: a .partial whose writer is gone (no lock held) no longer blocks the run; it is
    kept, byte for byte, as run.mcap.partial.1 (tests/unit/test_stale_partial.py has the rest)."""
    (tmp_path / "run.mcap.partial").write_bytes(b"precious")
    RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={}).close()
    assert (tmp_path / "run.mcap.partial.1").read_bytes() == b"precious"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.mcap", "run.mcap.partial.1"]


def test_unusable_output_folder(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="does not exist"):
        RunLogWriter(tmp_path / "missing" / "run.mcap", vehicles=["a1"], metadata={})
    (tmp_path / "file").write_text("x")
    with pytest.raises(InputError, match="does not exist"):
        RunLogWriter(tmp_path / "file" / "run.mcap", vehicles=["a1"], metadata={})
    with pytest.raises(InputError, match=r"end in \.mcap"):
        RunLogWriter(tmp_path / "run.json", vehicles=["a1"], metadata={})


@pytest.mark.parametrize(
    ("vehicles", "metadata", "match"),
    [
        ([], {}, "no vehicles"),
        (["a 1"], {}, "vehicle name"),
        (["a1", "a1"], {}, "repeat"),
        (["a1"], {"seed": 2}, "must be strings"),
        (["a1"], {"vehicles": "a1,a2"}, "'vehicles' is 'a1,a2'"),
    ],
)
def test_bad_writer_arguments(tmp_path: Path, vehicles: list, metadata: dict, match: str) -> None:
    with pytest.raises(InputError, match=match):
        RunLogWriter(tmp_path / "run.mcap", vehicles=vehicles, metadata=metadata)
    assert list(tmp_path.iterdir()) == []


def test_metadata_entries_the_writer_sets_may_be_given_if_they_agree(tmp_path: Path) -> None:
    meta = {"vehicles": "a1", "epoch_ns": str(EPOCH_NS)}
    with RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata=meta) as log:
        log.state("a1", 0.0, state_values(0.0, 0))
    assert read_run(tmp_path / "run.mcap").metadata["vehicles"] == "a1"


def test_bad_calls_raise_value_error(tmp_path: Path) -> None:
    with RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={}) as log:
        with pytest.raises(ValueError, match="not one of a1"):
            log.state("zz", 0.0, state_values(0.0, 0))
        with pytest.raises(ValueError, match="expected 30 values"):
            log.state("a1", 0.0, [0.0] * 3)
        for bad_t in (-0.1, math.nan, math.inf):
            with pytest.raises(ValueError, match="finite and >= 0"):
                log.state("a1", bad_t, state_values(0.0, 0))
        with pytest.raises(ValueError, match="log level"):
            log.event(0.0, "LOUD", "x")
        with pytest.raises(ValueError, match="not one of a1"):
            log.pose(0.0, [("zz", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)])
        with pytest.raises(TypeError):
            log.command("a1", 0.0, (0.0, False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, None))


def test_non_finite_floats_are_written_as_null(tmp_path: Path) -> None:
    path = tmp_path / "nan.mcap"
    values = state_values(0.0, 0)
    names = list(STATE_FIELDS)
    values[names.index("alpha_deg")] = math.nan
    values[names.index("q_dps")] = -math.inf
    with RunLogWriter(path, vehicles=["a1"], metadata={}) as log:
        log.state("a1", 0.0, values)
        log.fix("a1", 0.0, math.nan, 11.0, 500.0)
        log.pose(0.0, [("a1", math.inf, 0.0, 0.0, math.nan, 0.0, 0.0)])
        log.message("/a1/extra", 0.0, {"x": [1.0, math.nan], "y": {"z": math.inf}}, "t.Extra",
                    {"type": "object", "properties": {"x": {"type": "array", "items": {"type": "number"}}}})  # fmt: skip
    by_topic = {m[0]: m[4] for m in mcap_messages(path)}  # strict JSON: NaN would fail here
    state = by_topic["/a1/state"]
    assert state["alpha_deg"] is None and state["q_dps"] is None
    assert state["beta_deg"] == values[names.index("beta_deg")]
    assert by_topic["/a1/fix"]["latitude"] is None
    assert by_topic["/a1/fix"]["longitude"] == 11.0
    transform = by_topic["/tf"]["transforms"][0]
    assert transform["translation"]["x"] is None
    assert transform["rotation"]["w"] is None
    assert by_topic["/a1/extra"] == {"x": [1.0, None], "y": {"z": None}}
    row = read_run(path).state["a1"].iloc[0]
    assert math.isnan(row["alpha_deg"]) and math.isnan(row["q_dps"])


def test_row_encoder_strings_and_non_finite_floats() -> None:
    """A string with the letters 'inf' stays a string; NaN and infinity become null (JSON has
    neither), every finite double reads back bit-identically."""
    encoder = RowEncoder(COMMAND_FIELDS)
    info = json.loads(encoder.encode(command_values(0.25, 3, "info")))
    assert info["active_limits"] == "info"
    values = list(command_values(0.25, 3, "rate_limit"))
    values[6], values[7] = math.nan, math.inf
    row = json.loads(encoder.encode(values))
    assert row["v_demand"] is None and row["v_achieved"] is None
    tricky = [0.1 + 0.2, -0.0, 5e-324, 1.7976931348623157e308, 3.0]
    for x in tricky:
        values[2] = x
        back = json.loads(encoder.encode(values))["elevator_req_deg"]
        assert back == x and math.copysign(1.0, back) == math.copysign(1.0, x)


def test_generic_channel_registered_on_first_use(tmp_path: Path) -> None:
    schema = {
        "type": "object",
        "properties": {"t_s": {"type": "number"}, "elevator_deg": {"type": "number"}},
    }
    path = tmp_path / "generic.mcap"
    with RunLogWriter(path, vehicles=["a1"], metadata={}) as log:
        for k in range(3):
            log.message("/a1/surfaces", 0.1 * k, {"t_s": 0.1 * k, "elevator_deg": -k}, "coordland.Surfaces", schema)  # fmt: skip
        with pytest.raises(ValueError, match="has schema"):
            log.message("/a1/surfaces", 0.3, {}, "other.Name", schema)
        with pytest.raises(ValueError, match="own method"):
            log.message("/a1/state", 0.3, {}, "coordland.State", schemas.STATE)
        with pytest.raises(ValueError, match="different content"):
            log.message("/a1/other", 0.3, {}, "coordland.State", schema)
        with pytest.raises(ValueError, match="must start with /"):
            log.message("no_slash", 0.3, {}, "x.Y", schema)
    messages = [m for m in mcap_messages(path) if m[0] == "/a1/surfaces"]
    assert [m[4]["elevator_deg"] for m in messages] == [0, -1, -2]
    assert {m[1] for m in messages} == {"coordland.Surfaces"}
    with path.open("rb") as f:
        reader = make_reader(f)
        (schema_record,) = [s for s in reader.get_summary().schemas.values() if s.name == "coordland.Surfaces"]  # type: ignore[union-attr]  # fmt: skip
    assert json.loads(schema_record.data)["title"] == "coordland.Surfaces"


def test_numpy_scalars_encode_like_python_values() -> None:
    import numpy as np

    encoder = RowEncoder(STATE_FIELDS)
    values = state_values(0.5, 4)
    as_numpy = [np.bool_(v) if isinstance(v, bool) else np.float64(v) for v in values]
    assert encoder.encode(as_numpy) == encoder.encode(values)
    assert encoder.encode(np.array([float(v) for v in values], dtype=object)) == encoder.encode(
        [float(v) for v in values]
    )


def test_final_name_taken_during_the_run_keeps_the_partial(tmp_path: Path) -> None:
    log = RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={})
    log.state("a1", 0.0, state_values(0.0, 0))
    (tmp_path / "run.mcap").write_bytes(b"someone else's")
    with pytest.raises(InputError, match="appeared while writing"):
        log.close()
    assert (tmp_path / "run.mcap").read_bytes() == b"someone else's"
    run = read_run(tmp_path / "run.mcap.partial", allow_partial=True)
    assert len(run.state["a1"]) == 1 and not run.complete


def test_every_call_is_refused_after_close(tmp_path: Path) -> None:
    log = RunLogWriter(tmp_path / "run.mcap", vehicles=["a1"], metadata={})
    log.close()
    calls = [
        lambda: log.command("a1", 0.0, command_values(0.0, 0)),
        lambda: log.fix("a1", 0.0, 1.0, 2.0, 3.0),
        lambda: log.pose(0.0, [("a1", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)]),
        lambda: log.scene(0.0, []),
        lambda: log.event(0.0, "INFO", "late"),
        lambda: log.message("/x", 0.0, {}, "x.X", {"type": "object", "properties": {}}),
    ]
    for call in calls:
        with pytest.raises(ValueError, match="is complete"):
            call()
