"""Read a run log (coordland/log/writer.py) into pandas tables.

The file is scanned front to back (it is read whole anyway): the records outside chunks are
decoded with the ``mcap`` library's record classes, the messages inside each chunk with one
``struct.unpack_from`` each, and the JSON of one channel with one ``orjson.loads`` of all its
messages. A file whose writer died has no footer; it is read only with ``allow_partial=True``,
and then yields every chunk that was completely written (as ``mcap``'s ``NonSeekingReader`` does).
"""

from __future__ import annotations

import json
import re
import struct
from collections.abc import Iterable
from dataclasses import dataclass, field
from io import BytesIO
from operator import itemgetter
from pathlib import Path
from typing import Any

import numpy as np
import orjson
import pandas as pd
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Metadata, Schema

from coordland.errors import InputError
from coordland.log.fields import COMMAND_FIELDS, STATE_FIELDS, TOUCHDOWN_FIELDS
from coordland.log.schemas import LOG_LEVELS

__all__ = ["RunLog", "read_run", "read_topic"]

MCAP_MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEADER = struct.Struct("<BQ")  # opcode, length
_MESSAGE_HEADER = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_MESSAGE_FIXED = _MESSAGE_HEADER.size
_LEVEL_NAMES = {code: name for name, code in LOG_LEVELS.items()}
EVENT_COLUMNS = ("t_s", "vehicle", "level", "text")
_BARE_MINUS_ZERO = re.compile(rb"-0[,}\]]")  # one regex pass: 5x faster than three `in`
PARTIAL_HINT = "allow_partial=True (on the command line: --allow-partial) reads what is complete"


@dataclass(frozen=True)
class RunLog:
    """One run log, as tables.

    ``state`` and ``command`` hold one DataFrame per vehicle with exactly the columns of
    ``STATE_FIELDS`` / ``COMMAND_FIELDS`` (floats as float64, NaN where the log has null; bools
    as bool), sorted by log time. ``touchdown`` has an entry for each vehicle that touched down.
    ``events`` has the columns t_s, vehicle (None for the runner), level (name) and text.
    ``complete`` is False for a file without footer or an aborted run.
    """

    path: Path
    metadata: dict[str, str]
    vehicles: tuple[str, ...]
    state: dict[str, pd.DataFrame]
    command: dict[str, pd.DataFrame]
    touchdown: dict[str, dict[str, float]]
    events: pd.DataFrame
    complete: bool


@dataclass
class _Scan:
    """What one pass over the file found."""

    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    schemas: dict[int, Schema] = field(default_factory=dict)
    times: dict[int, list[int]] = field(default_factory=dict)
    data: dict[int, list[bytes]] = field(default_factory=dict)
    footer: bool = False
    truncated: bool = False

    def topics(self) -> dict[str, Channel]:
        return {c.topic: c for c in self.channels.values()}


def _open_bytes(path: Path) -> bytes:
    where = f"run log {path}"
    if not path.exists():
        raise InputError(f"{where}: no such file")
    if path.is_dir():
        raise InputError(f"{where}: is a folder, not a file")
    try:
        blob = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{where}: cannot read it: {exc.strerror}") from None
    if not blob.startswith(MCAP_MAGIC):
        raise InputError(f"{where}: not an MCAP file (no MCAP magic at the start)")
    return blob


def _record(cls: Any, body: bytes | memoryview) -> Any:
    return cls.read(ReadDataStream(BytesIO(body)))


def _scan(blob: bytes, wanted: Iterable[str] | None) -> _Scan:
    """Walk the records; collect metadata, channels, and the messages of the wanted topics."""
    scan = _Scan()
    wanted_topics = None if wanted is None else set(wanted)
    wanted_ids: set[int] = set()
    view = memoryview(blob)
    offset = len(MCAP_MAGIC)
    end = len(blob)
    try:
        while True:
            if offset + 9 > end:
                scan.truncated = True
                break
            opcode, length = _RECORD_HEADER.unpack_from(blob, offset)
            body = offset + 9
            offset = body + length
            if offset > end:
                scan.truncated = True
                break
            if opcode == Opcode.CHUNK:
                chunk = _record(Chunk, view[body:offset])
                _scan_chunk(scan, _chunk_bytes(chunk), wanted_topics, wanted_ids)
            elif opcode == Opcode.MESSAGE:
                _add_message(scan, blob, body, offset, wanted_ids)
            elif opcode in (Opcode.CHANNEL, Opcode.SCHEMA):
                _add_definition(scan, opcode, view[body:offset], wanted_topics, wanted_ids)
            elif opcode == Opcode.METADATA:
                record = _record(Metadata, view[body:offset])
                scan.metadata.setdefault(record.name, dict(record.metadata))
            elif opcode == Opcode.FOOTER:
                scan.footer = blob[offset : offset + len(MCAP_MAGIC)] == MCAP_MAGIC
                scan.truncated = not scan.footer
                break
    except (struct.error, ValueError, UnicodeDecodeError, zstandard.ZstdError):
        scan.truncated = True  # a record cut short: keep what came before it
    return scan


def _chunk_bytes(chunk: Chunk) -> bytes:
    if chunk.compression == "zstd":
        data = zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size
        )
    elif chunk.compression == "lz4":
        import lz4.frame  # mcap's optional dependency, installed here

        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        raise ValueError(f"unsupported chunk compression {chunk.compression!r}")
    if len(data) != chunk.uncompressed_size:
        raise ValueError("chunk shorter than its declared size")
    return data


def _add_definition(
    scan: _Scan,
    opcode: int,
    body: bytes | memoryview,
    wanted_topics: set[str] | None,
    wanted_ids: set[int],
) -> None:
    if opcode == Opcode.SCHEMA:
        schema = _record(Schema, body)
        scan.schemas[schema.id] = schema
        return
    channel = _record(Channel, body)
    scan.channels[channel.id] = channel
    if wanted_topics is None or channel.topic in wanted_topics:
        wanted_ids.add(channel.id)
        scan.times.setdefault(channel.id, [])
        scan.data.setdefault(channel.id, [])


def _add_message(scan: _Scan, blob: bytes, body: int, end: int, wanted_ids: set[int]) -> None:
    channel_id, _, log_time, _ = _MESSAGE_HEADER.unpack_from(blob, body)
    if channel_id in wanted_ids:
        scan.times[channel_id].append(log_time)
        scan.data[channel_id].append(blob[body + _MESSAGE_FIXED : end])


def _scan_chunk(
    scan: _Scan, data: bytes, wanted_topics: set[str] | None, wanted_ids: set[int]
) -> None:
    view = memoryview(data)
    offset, end = 0, len(data)
    unpack_record, unpack_message = _RECORD_HEADER.unpack_from, _MESSAGE_HEADER.unpack_from
    times, blobs = scan.times, scan.data
    message = Opcode.MESSAGE
    while offset < end:
        opcode, length = unpack_record(data, offset)
        body = offset + 9
        offset = body + length
        if offset > end:
            raise ValueError("record runs past the end of its chunk")
        if opcode == message:
            channel_id, _, log_time, _ = unpack_message(data, body)
            if channel_id in wanted_ids:
                times[channel_id].append(log_time)
                blobs[channel_id].append(data[body + _MESSAGE_FIXED : offset])
        elif opcode in (Opcode.CHANNEL, Opcode.SCHEMA):
            _add_definition(scan, opcode, view[body:offset], wanted_topics, wanted_ids)


def _decode(scan: _Scan, channel: Channel, where: str, exact_floats: bool) -> tuple[Any, Any]:
    """(log times as int64 array, decoded payloads), sorted by log time (stable)."""
    if channel.message_encoding != "json":
        raise InputError(f"{where}: topic {channel.topic} is {channel.message_encoding}, not json")
    times = np.asarray(scan.times.get(channel.id, []), dtype=np.int64)
    blobs = scan.data.get(channel.id, [])
    try:
        # orjson (about 4x faster than json here): an integral number without a point ("3",
        # written by the %.17g logs of before) comes back as int, which the float tables
        # convert exactly as parse_int=float did; only a bare -0 would lose its sign
        text = b"[" + b",".join(blobs) + b"]"
        if exact_floats and _BARE_MINUS_ZERO.search(text):
            rows = json.loads(text, parse_int=float)  # a bare -0 (old logs): keep its sign
        else:
            rows = orjson.loads(text)
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"{where}: topic {channel.topic} holds invalid JSON: {exc}") from None
    order = np.argsort(times, kind="stable")
    if len(order) and np.any(order != np.arange(len(order))):
        times = times[order]
        rows = [rows[i] for i in order]
    return times, rows


def _table(
    rows: list[dict[str, Any]], fields: dict[str, type], where: str, topic: str
) -> pd.DataFrame:
    names = list(fields)
    columns: dict[str, Any] = {}
    key_order = tuple(names)
    floats = [i for i, kind in enumerate(fields.values()) if kind is float]
    try:
        if len(floats) > 1 and rows and all(map(key_order.__eq__, map(tuple, rows))):
            # every row has exactly the fields, in order (what the writer writes): the float
            # columns in one conversion; null -> NaN, as below
            pick = itemgetter(*floats)
            matrix = np.array([pick(tuple(row.values())) for row in rows], dtype=np.float64)
            for j, i in enumerate(floats):
                columns[names[i]] = matrix[:, j]
        for name, kind in fields.items():
            if name in columns:
                continue
            values = [row[name] for row in rows]
            if kind is float:
                columns[name] = np.array(values, dtype=np.float64)  # null -> NaN
            elif kind is bool:
                if any(not isinstance(v, bool) for v in values):
                    raise TypeError(f"field {name} is not a JSON boolean everywhere")
                columns[name] = np.array(values, dtype=bool)
            else:
                columns[name] = pd.Series(values, dtype=str if kind is str else object)
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{where}: topic {topic} does not match the field list: {exc}") from None
    return pd.DataFrame(columns, columns=names)


def _check_complete(scan: _Scan, where: str, allow_partial: bool) -> bool:
    end = scan.metadata.get("run_end", {})
    if not scan.footer:
        if not allow_partial:
            raise InputError(
                f"{where}: incomplete (no MCAP footer: the writer did not finish); {PARTIAL_HINT}"
            )
        return False
    if end.get("status", "complete") != "complete":
        if not allow_partial:
            raise InputError(
                f"{where}: the run was aborted ({end.get('reason', 'no reason given')}); "
                f"{PARTIAL_HINT}"
            )
        return False
    return True


def read_run(path: Path, *, allow_partial: bool = False) -> RunLog:
    """Read a coordland run log.

    Raises
    ------
    InputError
        Missing file, not an MCAP file, an MCAP file without the ``run`` metadata record, a
        truncated or aborted file (unless ``allow_partial``), or messages that do not match
        coordland/log/fields.py.
    """
    path = Path(path)
    where = f"run log {path}"
    scan = _scan(_open_bytes(path), None)
    complete = _check_complete(scan, where, allow_partial)
    if "run" not in scan.metadata:
        raise InputError(f"{where}: an MCAP file without the coordland 'run' metadata record")
    metadata = dict(scan.metadata["run"])
    topics = scan.topics()
    listed = [v for v in metadata.get("vehicles", "").split(",") if v]
    vehicles = tuple(listed) or tuple(
        t[1:-6] for t in topics if t.startswith("/") and t.endswith("/state") and t.count("/") == 2
    )
    epoch_ns = _epoch_ns(metadata, where)
    state: dict[str, pd.DataFrame] = {}
    command: dict[str, pd.DataFrame] = {}
    touchdown: dict[str, dict[str, float]] = {}
    for v in vehicles:
        for table, suffix, fields in (
            (state, "state", STATE_FIELDS),
            (command, "command", COMMAND_FIELDS),
        ):
            channel = topics.get(f"/{v}/{suffix}")
            rows = _decode(scan, channel, where, True)[1] if channel else []
            table[v] = _table(rows, fields, where, f"/{v}/{suffix}")
        channel = topics.get(f"/{v}/touchdown")
        if channel is not None:
            rows = _decode(scan, channel, where, True)[1]
            if rows:
                first = _table(rows[:1], TOUCHDOWN_FIELDS, where, f"/{v}/touchdown")
                touchdown[v] = {name: float(first[name].iloc[0]) for name in TOUCHDOWN_FIELDS}
    return RunLog(
        path=path,
        metadata=metadata,
        vehicles=vehicles,
        state=state,
        command=command,
        touchdown=touchdown,
        events=_events(scan, topics.get("/log"), set(vehicles), epoch_ns, where),
        complete=complete,
    )


def _epoch_ns(metadata: dict[str, str], where: str) -> int:
    try:
        return int(metadata.get("epoch_ns", "0"))
    except ValueError:
        raise InputError(
            f"{where}: metadata epoch_ns {metadata['epoch_ns']!r} is not an integer"
        ) from None


def _events(
    scan: _Scan, channel: Channel | None, vehicles: set[str], epoch_ns: int, where: str
) -> pd.DataFrame:
    if channel is None:
        return pd.DataFrame(
            {c: pd.Series([], dtype=float if c == "t_s" else object) for c in EVENT_COLUMNS}
        )
    times, rows = _decode(scan, channel, where, False)
    try:
        names = [row.get("name", "") for row in rows]
        return pd.DataFrame(
            {
                "t_s": (times - epoch_ns) / 1e9,
                "vehicle": pd.Series([n if n in vehicles else None for n in names], dtype=object),
                "level": [_LEVEL_NAMES.get(row["level"], str(row["level"])) for row in rows],
                "text": [str(row["message"]) for row in rows],
            },
            columns=list(EVENT_COLUMNS),
        )
    except (KeyError, TypeError, AttributeError) as exc:
        raise InputError(f"{where}: topic /log is not foxglove.Log: {exc}") from None


def read_topic(path: Path, topic: str, *, allow_partial: bool = False) -> pd.DataFrame:
    """All messages of one JSON channel of any MCAP file, one row per message.

    Columns: ``log_time_ns``, then the payload's top-level keys (nested objects and arrays stay
    Python objects; null becomes NaN in numeric columns), and ``t_s`` (log time minus the ``run``
    metadata's ``epoch_ns``, in seconds) if the payload has no ``t_s`` of its own.
    """
    path = Path(path)
    where = f"run log {path}"
    scan = _scan(_open_bytes(path), [topic])
    _check_complete(scan, where, allow_partial)
    topics = scan.topics()
    channel = topics.get(topic)
    if channel is None:
        known = ", ".join(sorted(topics)) or "none"
        raise InputError(f"{where}: no topic {topic} (topics: {known})")
    times, rows = _decode(scan, channel, where, False)
    if any(not isinstance(row, dict) for row in rows):
        raise InputError(f"{where}: topic {topic} has messages that are not JSON objects")
    frame = pd.DataFrame.from_records(rows) if rows else pd.DataFrame()
    frame.insert(0, "log_time_ns", times)
    if "t_s" not in frame.columns and "run" in scan.metadata:
        epoch_ns = _epoch_ns(scan.metadata["run"], where)
        frame.insert(1, "t_s", (times - epoch_ns) / 1e9)
    return frame
