"""The run log reader: tables, errors on foreign or broken files, generic topics."""

from __future__ import annotations

import json
import math
import random
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer

from coordland.errors import InputError
from coordland.log.fields import COMMAND_FIELDS, STATE_FIELDS, TOUCHDOWN_FIELDS
from coordland.log.reader import EVENT_COLUMNS, read_run, read_topic
from coordland.log.writer import DEFAULT_EPOCH_NS, RunLogWriter

pytestmark = pytest.mark.unit


def state_row(t_s: float, rng: random.Random) -> list[float | bool]:
    return [
        t_s if name == "t_s" else (rng.random() < 0.5 if kind is bool else rng.uniform(-1e3, 1e3))
        for name, kind in STATE_FIELDS.items()
    ]


def write_run(path: Path, *, vehicles: tuple[str, ...] = ("a1", "a2", "a3")) -> dict:
    """A small run; returns what was written, per vehicle, for comparison."""
    rng = random.Random(7)
    written: dict = {"state": {v: [] for v in vehicles}, "command": {v: [] for v in vehicles}}
    with RunLogWriter(path, vehicles=vehicles, metadata={"controller": "test"}) as log:
        log.event(0.0, "INFO", "start", None)
        for k in range(25):
            t_s = k / 40.0
            for v in vehicles:
                row = state_row(t_s, rng)
                log.state(v, t_s, row)
                written["state"][v].append(row)
                cmd = (t_s, k % 2 == 0, rng.random(), rng.random(), 0.0, 1.0, 0.5, 0.25, "")
                log.command(v, t_s, cmd)
                written["command"][v].append(cmd)
        log.touchdown(vehicles[-1], 0.6, (0.6, 3.5, 250.0, 1.25, 130.0, 6.0, 1.3))
        log.event(0.6, "WARNING", "touchdown hard-ish", vehicles[-1])
        log.event(0.61, "ERROR", "end: crash", vehicles[0])
    return written


def test_tables_have_the_field_columns_and_values(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    written = write_run(path)
    run = read_run(path)
    assert run.complete
    assert run.path == path
    assert run.vehicles == ("a1", "a2", "a3")
    assert run.metadata["controller"] == "test"
    for v in run.vehicles:
        state = run.state[v]
        assert list(state.columns) == list(STATE_FIELDS)
        for name, kind in STATE_FIELDS.items():
            assert state[name].dtype == (np.dtype(bool) if kind is bool else np.dtype("float64"))
        assert state.values.tolist() == written["state"][v]
        command = run.command[v]
        assert list(command.columns) == list(COMMAND_FIELDS)
        assert command["baseline"].dtype == np.dtype(bool)
        assert [tuple(r) for r in command.itertuples(index=False)] == written["command"][v]
    assert run.touchdown == {
        "a3": dict(zip(TOUCHDOWN_FIELDS, (0.6, 3.5, 250.0, 1.25, 130.0, 6.0, 1.3), strict=True))
    }
    assert list(run.events.columns) == list(EVENT_COLUMNS)
    assert run.events.to_dict("records") == [
        {"t_s": 0.0, "vehicle": None, "level": "INFO", "text": "start"},
        {"t_s": 0.6, "vehicle": "a3", "level": "WARNING", "text": "touchdown hard-ish"},
        {"t_s": 0.61, "vehicle": "a1", "level": "ERROR", "text": "end: crash"},
    ]


def test_state_table_with_nulls_reads_nan(tmp_path: Path) -> None:
    """A non-finite float is written as null: the table has NaN there (the reader's fast
    conversion refuses a null and falls back to the row-by-row one) and every other value."""
    rng = random.Random(3)
    rows = [state_row(k / 40.0, rng) for k in range(30)]
    floats = [i for i, kind in enumerate(STATE_FIELDS.values()) if kind is float]
    rows[7][floats[5]] = math.nan
    rows[12][floats[-1]] = math.inf
    path = tmp_path / "run.mcap"
    with RunLogWriter(path, vehicles=("a1",), metadata={}) as log:
        for row in rows:
            log.state("a1", float(row[0]), row)
    state = read_run(path).state["a1"]
    for i, (name, kind) in enumerate(STATE_FIELDS.items()):
        got = state[name].tolist()
        expected = [row[i] for row in rows]
        if kind is float:
            expected = [x if math.isfinite(x) else math.nan for x in expected]
            assert np.array_equal(np.array(got), np.array(expected), equal_nan=True), name
        else:
            assert got == expected, name
    assert math.isnan(state.iloc[7, floats[5]]) and math.isnan(state.iloc[12, floats[-1]])


def test_rows_are_sorted_by_log_time(tmp_path: Path) -> None:
    path = tmp_path / "unsorted.mcap"
    rng = random.Random(1)
    with RunLogWriter(path, vehicles=["a1"], metadata={}) as log:
        for t_s in (0.3, 0.1, 0.2):
            log.state("a1", t_s, state_row(t_s, rng))
    assert read_run(path).state["a1"]["t_s"].tolist() == [0.1, 0.2, 0.3]


def test_vehicle_without_messages_gets_empty_typed_tables(tmp_path: Path) -> None:
    path = tmp_path / "empty.mcap"
    with RunLogWriter(path, vehicles=["a1", "b2"], metadata={}) as log:
        log.state("a1", 0.0, state_row(0.0, random.Random(0)))
    run = read_run(path)
    assert len(run.state["b2"]) == 0 and list(run.state["b2"].columns) == list(STATE_FIELDS)
    assert run.state["b2"]["wow"].dtype == np.dtype(bool)
    assert run.touchdown == {}
    assert len(run.events) == 0 and list(run.events.columns) == list(EVENT_COLUMNS)


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        read_run(tmp_path / "nope.mcap")
    with pytest.raises(InputError, match="is a folder"):
        read_run(tmp_path)


@pytest.mark.parametrize(
    "content",
    [
        bytes(random.Random(3).getrandbits(8) for _ in range(4096)),
        json.dumps({"t_s": [0.0, 0.1], "h_agl_ft": [10.0, 9.0]}).encode(),
        b"",
    ],
    ids=["random-bytes", "json", "empty"],
)
def test_foreign_file_is_refused(tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "foreign.mcap"
    path.write_bytes(content)
    with pytest.raises(InputError, match="not an MCAP file"):
        read_run(path)
    with pytest.raises(InputError, match="not an MCAP file"):
        read_topic(path, "/a1/state")


def _plain_mcap(path: Path, metadata: dict[str, dict[str, str]], topic: str, encoding: str) -> None:
    """An MCAP written with mcap's Writer directly (not coordland's)."""
    with path.open("wb") as f:
        writer = Writer(f, compression=CompressionType.NONE)
        writer.start()
        for name, entries in metadata.items():
            writer.add_metadata(name, entries)
        schema_id = writer.register_schema("x.Row", "jsonschema" if encoding == "json" else "", b"{}" if encoding == "json" else b"")  # fmt: skip
        channel = writer.register_channel(topic, encoding, schema_id)
        for k in range(3):
            row = dict(zip(STATE_FIELDS, state_row(k * 0.1, random.Random(k)), strict=True))
            data = json.dumps(row).encode() if encoding == "json" else b"\x00\x01"
            writer.add_message(channel, DEFAULT_EPOCH_NS + k * 100_000_000, data, 0)
        writer.finish()


def test_mcap_without_run_metadata_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "other.mcap"
    _plain_mcap(path, {"something": {"a": "b"}}, "/a1/state", "json")
    with pytest.raises(InputError, match="without the coordland 'run' metadata"):
        read_run(path)
    assert len(read_topic(path, "/a1/state")) == 3  # still readable as a plain JSON channel


def test_vehicles_from_topics_when_metadata_has_none(tmp_path: Path) -> None:
    path = tmp_path / "plain.mcap"
    _plain_mcap(path, {"run": {"epoch_ns": str(DEFAULT_EPOCH_NS)}}, "/x7/state", "json")
    run = read_run(path)
    assert run.vehicles == ("x7",)
    assert run.state["x7"]["t_s"].tolist() == pytest.approx([0.0, 0.1, 0.2])


def test_read_topic_generic_channel(tmp_path: Path) -> None:
    path = tmp_path / "generic.mcap"
    schema = {"type": "object", "properties": {"v": {"type": "number"}}}
    with RunLogWriter(path, vehicles=["a1"], metadata={}) as log:
        for k in range(4):
            payload = {"v": math.nan if k == 2 else float(k), "tag": f"k{k}"}
            log.message("/a1/received", 0.5 * k, payload, "coordland.Received", schema)
    frame = read_topic(path, "/a1/received")
    assert list(frame.columns) == ["log_time_ns", "t_s", "v", "tag"]
    assert frame["t_s"].tolist() == [0.0, 0.5, 1.0, 1.5]
    assert frame["log_time_ns"].iloc[1] == DEFAULT_EPOCH_NS + 500_000_000
    assert frame["tag"].tolist() == ["k0", "k1", "k2", "k3"]
    assert math.isnan(frame["v"].iloc[2]) and frame["v"].iloc[3] == 3.0
    fix = read_topic(path, "/log")
    assert len(fix) == 0


def test_read_topic_errors(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_run(path, vehicles=("a1",))
    with pytest.raises(InputError, match=r"no topic /a9/state \(topics: .*/a1/state"):
        read_topic(path, "/a9/state")
    binary = tmp_path / "binary.mcap"
    _plain_mcap(binary, {}, "/cam", "protobuf")
    with pytest.raises(InputError, match="is protobuf, not json"):
        read_topic(binary, "/cam")


def test_messages_not_matching_the_fields_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "odd.mcap"
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata("run", {"vehicles": "a1"})
        schema_id = writer.register_schema("coordland.State", "jsonschema", b"{}")
        channel = writer.register_channel("/a1/state", "json", schema_id)
        writer.add_message(channel, 1, json.dumps({"t_s": 0.0}).encode(), 1)
        writer.finish()
    with pytest.raises(InputError, match="does not match the field list"):
        read_run(path)


def test_old_17g_logs_read_exactly_with_the_fast_json(tmp_path: Path) -> None:
    """Logs written before the orjson encoder used %.17g, which writes integral floats without
    a point ("3", "-0"). The reader moved from json.loads(parse_int=float) to orjson, which
    returns ints for them: 3 must still read as 3.0 and -0 as -0.0 (sign kept), and the float
    columns of every other row must be untouched."""
    path = tmp_path / "old.mcap"
    names = list(STATE_FIELDS)
    with path.open("wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata("run", {"vehicles": "a1", "epoch_ns": "0"})
        schema_id = writer.register_schema("coordland.State", "jsonschema", b"{}")
        channel = writer.register_channel("/a1/state", "json", schema_id)
        for k, special in enumerate(("3", "-0", "0.1")):
            parts = []
            for i, (name, kind) in enumerate(STATE_FIELDS.items()):
                if kind is bool:
                    parts.append(f'"{name}":false')
                elif name == "t_s":
                    parts.append(f'"{name}":{k}')
                else:
                    parts.append(f'"{name}":{special if i == 4 else "%.17g" % (i / 7.0)}')
            writer.add_message(channel, k, ("{" + ",".join(parts) + "}").encode(), k)
        writer.finish()
    state = read_run(path).state["a1"]
    alpha = state[names[4]].to_numpy()
    assert alpha.tolist() == [3.0, 0.0, 0.1]
    assert math.copysign(1.0, alpha[1]) == -1.0
    assert state["t_s"].tolist() == [0.0, 1.0, 2.0]
    assert state[names[5]].tolist() == [float("%.17g" % (5 / 7.0))] * 3


def test_read_run_skips_what_it_does_not_decode_and_commands_false_leaves_them_out(
    tmp_path: Path,
) -> None:
    """Issue 11: the metrics read of a tuning evaluation cost 13 % of its flight, most of it
    spent keeping the bytes of channels read_run never decodes (poses, fixes, controller
    telemetry). read_run now keeps /log and the per-vehicle state, touchdown and command
    channels only; commands=False (the metrics) drops the command tables too. The tables it
    returns must be the same either way, and a generic channel stays readable by read_topic."""
    path = tmp_path / "run.mcap"
    rng = random.Random(3)
    with RunLogWriter(path, vehicles=("a1", "a2"), metadata={"controller": "test"}) as log:
        log.event(0.0, "INFO", "start", None)
        for k in range(10):
            t_s = k / 40.0
            for v in ("a1", "a2"):
                log.state(v, t_s, state_row(t_s, rng))
                log.command(v, t_s, (t_s, False, 1.0, 2.0, 1.0, 2.0, 0.1, 0.1, ""))
                log.message(f"/{v}/controller", t_s, {"t_s": t_s, "u_deg": rng.random()},
                            "test.Telemetry", {"type": "object", "properties": {}})  # fmt: skip
                log.fix(v, t_s, 37.0 + k * 1e-5, -122.0, 100.0)
        log.touchdown("a2", 0.2, (0.2, 3.5, 250.0, 1.25, 130.0, 6.0, 1.3))
        log.event(0.25, "INFO", "end: landed", "a2")
    full = read_run(path)
    lean = read_run(path, commands=False)
    for v in ("a1", "a2"):
        assert lean.state[v].equals(full.state[v]) and len(full.state[v]) == 10
        assert len(full.command[v]) == 10
        assert len(lean.command[v]) == 0 and list(lean.command[v].columns) == list(COMMAND_FIELDS)
    assert lean.touchdown == full.touchdown and set(full.touchdown) == {"a2"}
    assert lean.events.equals(full.events) and len(full.events) == 2
    assert len(read_topic(path, "/a1/controller")) == 10
