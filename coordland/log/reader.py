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
import zlib
from collections.abc import Container, Iterable
from dataclasses import dataclass, field
from io import BytesIO
from itertools import chain
from operator import itemgetter
from pathlib import Path
from typing import Any

import numpy as np
import orjson
import pandas as pd
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Metadata, Schema

from coordland.controllers import compiled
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
#: The function layout of coordland/log/_logread.c this module speaks (its KERNEL_VERSION).
KERNEL_VERSION = 2
_kernel_module, _kernel_problem = compiled.load("coordland.log._logread", KERNEL_VERSION)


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
    damage: list[str] = field(default_factory=list)

    def topics(self) -> dict[str, Channel]:
        return {c.topic: c for c in self.channels.values()}


def _crc32(data: bytes | memoryview) -> int:
    """zlib.crc32, folded with carry-less multiplication by the kernel where the CPU can
    (``_logread.c``: about 3x faster on a 1 MiB chunk here; the same value, tested)."""
    kernel = _kernel_module
    if kernel is not None and kernel.CRC32_FOLDED:
        return int(kernel.crc32(data))
    return zlib.crc32(data)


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
    if not blob.startswith(MCAP_MAGIC) and not (
        _near_magic(blob[: len(MCAP_MAGIC)]) and _ends_with_footer(blob)
    ):  # a bit flipped in the opening magic of a finished file is damage, not a foreign file
        raise InputError(f"{where}: not an MCAP file (no MCAP magic at the start)")
    return blob


def _near_magic(data: bytes) -> bool:
    """``data`` is the MCAP magic with at most one byte damaged."""
    if len(data) != len(MCAP_MAGIC):
        return False
    return sum(a != b for a, b in zip(data, MCAP_MAGIC, strict=True)) <= 1


def _record(cls: Any, body: bytes | memoryview) -> Any:
    return cls.read(ReadDataStream(BytesIO(body)))


class RunTopics:
    """The topics :func:`read_run` decodes, as a container: ``/log`` and each vehicle's
    ``/V/state``, ``/V/touchdown`` and (with ``commands``) ``/V/command``. The walk keeps the
    bytes of these only; the 3D poses, map fixes, controller telemetry and coordination
    messages, most of a log, are skipped (issue 11: the metrics read of a tuning evaluation)."""

    def __init__(self, commands: bool = True) -> None:
        self.suffixes = ("state", "touchdown", "command") if commands else ("state", "touchdown")

    def __contains__(self, topic: object) -> bool:
        if topic == "/log":
            return True
        if not isinstance(topic, str):
            return False
        parts = topic.split("/")
        return len(parts) == 3 and parts[0] == "" and parts[2] in self.suffixes


def _scan(blob: bytes, wanted: Iterable[str] | RunTopics | None) -> _Scan:
    """Walk the records; collect metadata, channels, and the messages of the wanted topics.

    Every chunk's CRC is checked (a chunk that does not decompress counts as damaged too), then
    the data-section and summary CRCs. A damaged chunk is skipped and the walk goes on; a record
    whose length field is damaged is skipped by searching for the next chunk whose CRC holds, so
    ``allow_partial`` keeps every readable chunk before and after the damage. ``scan.damage`` says
    what was found (the first entry is the one reported).
    """
    if _kernel_module is None:
        _warn_no_kernel()
    scan = _Scan()
    wanted_topics: Container[str] | None = (
        None if wanted is None else wanted if isinstance(wanted, RunTopics) else set(wanted)
    )
    wanted_ids: set[int] = set()
    view = memoryview(blob)
    offset = len(MCAP_MAGIC)
    end = len(blob)
    finished = _ends_with_footer(blob)  # the writer got to the end: damage is corruption
    if not blob.startswith(MCAP_MAGIC):
        scan.damage.append("damaged opening magic at offset 0")
    in_summary = False
    summary_defs: list[tuple[int, memoryview]] = []
    zstd = zstandard.ZstdDecompressor()  # one per scan (not thread-safe; a scan is one thread)
    while True:
        if offset + 9 > end:
            scan.truncated = True
            break
        start = offset
        opcode, length = _RECORD_HEADER.unpack_from(blob, offset)
        body = offset + 9
        offset = body + length
        if offset > end or not _KNOWN_OPCODE_MIN <= opcode <= _KNOWN_OPCODE_MAX:
            if not finished and offset > end and _KNOWN_OPCODE_MIN <= opcode <= _KNOWN_OPCODE_MAX:
                scan.truncated = True  # the writer died inside this record
                break
            scan.damage.append(f"damaged record at offset {start}")
            resume = _next_good_chunk(blob, start + 1)
            if resume is None:
                scan.truncated = not finished
                break
            offset = resume
            continue
        try:
            if opcode == Opcode.CHUNK:
                if in_summary:
                    continue
                chunk = _record(Chunk, view[body:offset])
                data = _checked_chunk_bytes(chunk, start, zstd)
                _scan_chunk(scan, data, wanted_topics, wanted_ids)
            elif opcode == Opcode.MESSAGE:
                if not in_summary:
                    _add_message(scan, blob, body, offset, wanted_ids)
            elif opcode in (Opcode.CHANNEL, Opcode.SCHEMA):
                if in_summary:  # repeated there; used if the data section's copy is damaged
                    summary_defs.append((opcode, view[body:offset]))
                else:
                    _add_definition(scan, opcode, view[body:offset], wanted_topics, wanted_ids)
            elif opcode == Opcode.METADATA:
                if not in_summary:
                    record = _record(Metadata, view[body:offset])
                    scan.metadata.setdefault(record.name, dict(record.metadata))
            elif opcode == Opcode.DATA_END:
                in_summary = True
                (crc,) = struct.unpack_from("<I", blob, body) if length >= 4 else (0,)
                if crc and not scan.damage and _crc32(view[:start]) != crc:
                    scan.damage.append("CRC mismatch in the data section")  # outside the chunks
            elif opcode == Opcode.FOOTER:
                if _check_footer(scan, blob, start, body, offset, end):
                    _add_missing_definitions(scan, summary_defs, wanted_topics, wanted_ids)
                break
        except _DamagedChunk as exc:
            scan.damage.append(str(exc))
        except (struct.error, ValueError, UnicodeDecodeError, KeyError, EndOfFile):
            scan.damage.append(f"damaged record at offset {start}")
    return scan


class _DamagedChunk(ValueError):
    """A chunk whose CRC does not match, or that does not decompress."""


#: Opcodes of the MCAP specification (0x01 Header .. 0x0F Data End); coordland writes no others.
_KNOWN_OPCODE_MIN, _KNOWN_OPCODE_MAX = 0x01, 0x0F
#: Footer record: opcode, length 20, summary start, summary offset start, summary CRC.
_FOOTER = struct.Struct("<BQQQI")
#: Chunk body up to the compression string: start time, end time, uncompressed size, CRC.
_CHUNK_HEAD = struct.Struct("<QQQII")


def _ends_with_footer(blob: bytes) -> bool:
    """The file ends in a footer record and the closing magic (at most one byte of it damaged):
    its writer finished, so anything wrong inside is corruption, not a cut-short file."""
    tail = len(blob) - len(MCAP_MAGIC) - _FOOTER.size
    if tail < len(MCAP_MAGIC):
        return False
    opcode, length = _RECORD_HEADER.unpack_from(blob, tail)
    magic_ok = _near_magic(blob[-len(MCAP_MAGIC) :])
    return magic_ok and (opcode == Opcode.FOOTER or length == _FOOTER.size - 9)


def _check_footer(
    scan: _Scan, blob: bytes, start: int, body: int, end_of_record: int, end: int
) -> bool:
    """Check the footer and the summary CRC; True if the summary section can be trusted."""
    if end_of_record - body != _FOOTER.size - 9:
        scan.damage.append(f"damaged footer at offset {start}")
        return False
    _, _, summary_start, summary_offset_start, crc = _FOOTER.unpack_from(blob, start)
    if blob[end_of_record : end_of_record + len(MCAP_MAGIC)] != MCAP_MAGIC:
        if end - end_of_record >= len(MCAP_MAGIC):
            scan.damage.append("damaged closing magic")
        else:
            scan.truncated = True
            return False
    scan.footer = True
    if not crc:
        return True
    first = summary_start if summary_start else start
    if not len(MCAP_MAGIC) <= first <= start:
        scan.damage.append(f"damaged footer at offset {start}")
        return False
    # MCAP spec: the summary section and the footer up to (without) its CRC field
    if _crc32(memoryview(blob)[first : start + _FOOTER.size - 4]) != crc:
        scan.damage.append("CRC mismatch in the summary section")
        return False
    return True


def _add_missing_definitions(
    scan: _Scan,
    records: list[tuple[int, memoryview]],
    wanted_topics: Container[str] | None,
    wanted_ids: set[int],
) -> None:
    """Schemas and channels of the (CRC-checked) summary that the data section did not yield,
    because the chunk defining them was damaged; their messages were kept by channel id."""
    for opcode, body in records:
        record = _record(Schema if opcode == Opcode.SCHEMA else Channel, body)
        if opcode == Opcode.SCHEMA and record.id not in scan.schemas:
            scan.schemas[record.id] = record
        elif opcode == Opcode.CHANNEL and record.id not in scan.channels:
            scan.channels[record.id] = record
            if wanted_topics is None or record.topic in wanted_topics:
                wanted_ids.add(record.id)
                scan.times.setdefault(record.id, [])
                scan.data.setdefault(record.id, [])


def _next_good_chunk(blob: bytes, offset: int) -> int | None:
    """The offset of the next chunk record at or after ``offset`` that parses and whose CRC holds
    (used to step over a record whose length field is damaged)."""
    end = len(blob)
    chunk_op = bytes([Opcode.CHUNK])
    while True:
        pos = blob.find(chunk_op, offset)
        if pos < 0 or pos + 9 + _CHUNK_HEAD.size > end:
            return None
        offset = pos + 1
        (length,) = struct.unpack_from("<Q", blob, pos + 1)
        if length > end - pos - 9:
            continue
        *_, crc, name_len = _CHUNK_HEAD.unpack_from(blob, pos + 9)
        if crc == 0 or name_len not in (0, 3, 4):
            continue
        records_at = pos + 9 + _CHUNK_HEAD.size + name_len
        if records_at + 8 > end or bytes(blob[pos + 9 + _CHUNK_HEAD.size : records_at]) not in (
            b"",
            b"lz4",
            b"zstd",
        ):
            continue
        (records_len,) = struct.unpack_from("<Q", blob, records_at)
        if records_at + 8 + records_len != pos + 9 + length:
            continue
        try:
            _checked_chunk_bytes(_record(Chunk, memoryview(blob)[pos + 9 : pos + 9 + length]), pos)
        except (_DamagedChunk, struct.error, ValueError, UnicodeDecodeError, EndOfFile):
            continue
        return pos


def _checked_chunk_bytes(
    chunk: Chunk, offset: int, zstd: zstandard.ZstdDecompressor | None = None
) -> bytes:
    """The chunk's records, decompressed (by ``zstd`` if given: one per scan, not per chunk);
    :class:`_DamagedChunk` unless its CRC matches."""
    try:
        data = _chunk_bytes(chunk, zstd)
    except (ValueError, zstandard.ZstdError, RuntimeError) as exc:
        raise _DamagedChunk(f"the chunk at offset {offset} does not decompress ({exc})") from None
    if chunk.uncompressed_crc and _crc32(data) != chunk.uncompressed_crc:
        raise _DamagedChunk(f"CRC mismatch in the chunk at offset {offset}")
    return data


def _chunk_bytes(chunk: Chunk, zstd: zstandard.ZstdDecompressor | None = None) -> bytes:
    if chunk.compression == "zstd":
        data = (zstd or zstandard.ZstdDecompressor()).decompress(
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
    wanted_topics: Container[str] | None,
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
    scan: _Scan, data: bytes, wanted_topics: Container[str] | None, wanted_ids: set[int]
) -> None:
    """The records of one decompressed chunk: the compiled walk takes the messages of known
    channels, and hands every other record (definitions, damage, a channel not defined yet) to
    :func:`_walk_py`, one at a time; without the kernel :func:`_walk_py` walks it all."""
    if _kernel_module is None:
        _walk_py(scan, data, 0, wanted_topics, wanted_ids)
        return
    walk, end, offset = _kernel_module.walk, len(data), 0
    while offset < end:
        offset = walk(data, offset, wanted_ids, scan.channels, scan.times, scan.data)
        if offset < end:
            offset = _walk_py(scan, data, offset, wanted_topics, wanted_ids, one=True)


def _walk_py(
    scan: _Scan,
    data: bytes,
    offset: int,
    wanted_topics: Container[str] | None,
    wanted_ids: set[int],
    one: bool = False,
) -> int:
    """Walk the records of a chunk from ``offset`` (``one``: that record only); the offset after."""
    view = memoryview(data)
    end = len(data)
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
            elif (
                channel_id not in scan.channels
            ):  # defined in a damaged chunk: the summary may tell
                times.setdefault(channel_id, []).append(log_time)
                blobs.setdefault(channel_id, []).append(data[body + _MESSAGE_FIXED : offset])
        elif opcode in (Opcode.CHANNEL, Opcode.SCHEMA):
            _add_definition(scan, opcode, view[body:offset], wanted_topics, wanted_ids)
        if one:
            break
    return offset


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
            matrix = None
            if all(kind in (float, bool) for kind in fields.values()):
                # every value of every row through one iterator (about 4x faster than a
                # tuple per row); a null (None) makes it refuse, then the rows as below
                try:
                    flat = np.fromiter(
                        chain.from_iterable(map(dict.values, rows)), dtype=np.float64,
                        count=len(rows) * len(names),
                    )  # fmt: skip
                    matrix = flat.reshape(len(rows), len(names))[:, floats]
                except TypeError:
                    matrix = None
            if matrix is None:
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


def _layout(fields: dict[str, type]) -> tuple[tuple[bytes, ...], str] | None:
    """The writer's text before each value (``{"t_s":``, ``,"h_agl_ft":``, ...) and the kinds
    ('f' float, 'b' bool, 's' str) for the compiled table parser; None for another field type."""
    kinds = {float: "f", bool: "b", str: "s"}
    if any(kind not in kinds for kind in fields.values()):
        return None
    keys = tuple(
        (b"{" if i == 0 else b",") + orjson.dumps(name) + b":" for i, name in enumerate(fields)
    )
    return keys, "".join(kinds[kind] for kind in fields.values())


def _compiled_table(scan: _Scan, channel: Channel, fields: dict[str, type]) -> pd.DataFrame | None:
    """The table of one channel from the compiled parser, or None: no kernel, no messages, not
    JSON, or a payload not exactly of the writer's shape (``_logread.c``, ``parse_table``). The
    same table :func:`_table` makes of :func:`_decode`'s rows, bit for bit
    (tests/unit/test_log_kernel.py)."""
    if _kernel_module is None:
        return None
    blobs = scan.data.get(channel.id, [])
    if not blobs or channel.message_encoding != "json":
        return None
    layout = _layout(fields)
    if layout is None:
        return None
    parsed = _kernel_module.parse_table(blobs, *layout)
    if parsed is None:
        return None
    buffer, strings = parsed
    n = len(blobs)
    matrix = np.frombuffer(buffer, dtype=np.float64).reshape(-1, n)
    times = np.asarray(scan.times.get(channel.id, []), dtype=np.int64)
    order = np.argsort(times, kind="stable")
    if np.any(order != np.arange(n)):  # as _decode: rows sorted by log time
        matrix = matrix[:, order]
        strings = [[column[i] for i in order] for column in strings]
    columns: dict[str, Any] = {}
    numbers, texts = iter(matrix), iter(strings)
    for name, kind in fields.items():
        if kind is float:
            columns[name] = next(numbers)
        elif kind is bool:
            columns[name] = next(numbers) != 0.0
        else:
            columns[name] = pd.Series(next(texts), dtype=str)
    return pd.DataFrame(columns, columns=list(fields))


def _warn_no_kernel() -> None:
    compiled.warn_fallback(
        "run-log reader",
        _kernel_problem,
        "about 2x slower a read",
        instead="the Python reader runs instead (the same tables, bit for bit",
    )


def _check_complete(scan: _Scan, where: str, allow_partial: bool) -> bool:
    end = scan.metadata.get("run_end", {})
    if scan.damage:
        if not allow_partial:
            more = f", {len(scan.damage) - 1} more damaged place(s)" if len(scan.damage) > 1 else ""
            raise InputError(f"{where}: corrupt ({scan.damage[0]}){more}; {PARTIAL_HINT} of it")
        return False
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


def read_run(path: Path, *, allow_partial: bool = False, commands: bool = True) -> RunLog:
    """Read a coordland run log (``commands=False``: ``RunLog.command`` holds empty tables,
    for readers that do not use them, such as the metrics; the rest is the same).

    Raises
    ------
    InputError
        Missing file, not an MCAP file, an MCAP file without the ``run`` metadata record, a
        truncated or aborted file (unless ``allow_partial``), or messages that do not match
        coordland/log/fields.py.
    """
    path = Path(path)
    where = f"run log {path}"
    scan = _scan(_open_bytes(path), RunTopics(commands))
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
            channel = topics.get(f"/{v}/{suffix}") if suffix != "command" or commands else None
            frame = _compiled_table(scan, channel, fields) if channel else None
            if frame is None:  # no kernel, or not exactly the writer's shape: orjson decodes
                rows = _decode(scan, channel, where, True)[1] if channel else []
                frame = _table(rows, fields, where, f"/{v}/{suffix}")
            table[v] = frame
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
