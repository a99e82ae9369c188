"""The MCAP run log writer: one file per run, JSON messages with JSON schemas, readable in Foxglove.

Channels (docs/log.md): ``/V/state``, ``/V/command``, ``/V/touchdown``, ``/V/fix`` per vehicle
``V``; ``/tf``, ``/scene``, ``/log``; generic JSON channels registered on first use. Log time is
``epoch_ns + round(t_s * 1e9)`` of simulated time (publish time equal), so the same calls give a
byte-identical file. The file is written as ``NAME.mcap.partial``, its current chunk flushed to
the operating system every ``flush_interval_s`` of simulated time, and renamed to ``NAME.mcap``
only by ``close``.

Floats are written with ``%.17g`` (17 significant digits: every IEEE-754 double reads back
exactly; about a third faster than ``repr`` here); a non-finite float is written as ``null``.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from json.encoder import encode_basestring_ascii
from pathlib import Path
from types import TracebackType
from typing import Any, Protocol

import orjson
from mcap.writer import LIBRARY_IDENTIFIER, CompressionType, Writer

from coordland import __version__
from coordland.controllers import compiled
from coordland.errors import InputError
from coordland.log import lock, schemas
from coordland.log.fields import COMMAND_FIELDS, STATE_FIELDS, TOUCHDOWN_FIELDS
from coordland.log.mcap_append import ChunkWriter, MessageAppender, chunk_writer_supported
from coordland.log.scene import (
    RunwayDrawing,
    aircraft_entity,
    colour_rgba,
    flu_in_enu_xyzw,
    runway_entities,
    stamp,
)

__all__ = [
    "DEFAULT_EPOCH_NS",
    "LOG_FORMAT",
    "PARTIAL_SUFFIX",
    "LogListener",
    "RunLogWriter",
    "RunwayDrawing",
]

#: 2026-01-01T00:00:00Z in ns since the Unix epoch: the log time of t = 0 unless told otherwise.
DEFAULT_EPOCH_NS = 1_767_225_600 * 1_000_000_000
#: The ``log_format`` entry of the ``run`` metadata record.
LOG_FORMAT = "coordland-log/1"
PARTIAL_SUFFIX = ".partial"
RUN_METADATA = "run"
RUN_END_METADATA = "run_end"
#: zstd, at level 1 (coordland.log.mcap_append.ZSTD_LEVEL; mcap's own Writer uses level 3, the
#: fallback where the installed mcap lacks what ChunkWriter needs)
COMPRESSION = CompressionType.ZSTD
_WRITER = ChunkWriter if chunk_writer_supported() else Writer
CHUNK_SIZE_BYTES = 1024 * 1024  # mcap's default; a 5 s flush interval makes ~0.6 MB chunks

_VEHICLE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_TOPIC_NAME = re.compile(r"^/[A-Za-z0-9_/]+$")
_SEPARATORS = (",", ":")
_MEDIA_TYPES = {
    ".toml": "application/toml",
    ".json": "application/json",
    ".yaml": "application/yaml",
    ".yml": "application/yaml",
    ".xml": "application/xml",
    ".txt": "text/plain",
    ".md": "text/markdown",
    ".csv": "text/csv",
}


def _json_key(name: str) -> str:
    return encode_basestring_ascii(name).replace("%", "%%")


def dumps_json(obj: object) -> bytes:
    """Compact JSON of ``obj``: shortest exact floats, non-finite floats as ``null`` (orjson)."""
    try:
        return orjson.dumps(obj)
    except TypeError:  # a type orjson does not know (a numpy array, a custom object): the stdlib
        return json.dumps(
            _finite_or_none(obj), allow_nan=False, separators=_SEPARATORS, default=str
        ).encode()


def _finite_or_none(obj: Any) -> Any:
    """``obj`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, Mapping):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite_or_none(v) for v in obj]
    return obj


_loop_module, _loop_problem = compiled.load_loop()


class RowEncoder:
    """JSON encoding of a flat message from values in a fixed field order.

    orjson writes floats in their shortest exact form (every double reads back bit-identically),
    bools as ``true``/``false``, strings JSON-escaped, and non-finite floats as ``null``. It is
    about four times faster than formatting the same row with ``%.17g`` in Python (measured:
    4.8 against 20 µs for the 30 fields of ``/V/state``), which matters at the controller rate.
    """

    def __init__(self, fields: Mapping[str, type]) -> None:
        self.names = tuple(fields)
        kinds = tuple(fields.values())
        for name, kind in fields.items():
            if kind not in (float, bool, str, int):
                raise ValueError(f"field {name!r}: type {kind!r} is not float, bool, str or int")
        self._n = len(self.names)
        self._float_index = tuple(i for i, kind in enumerate(kinds) if kind is float)
        self._bool_index = tuple(i for i, kind in enumerate(kinds) if kind is bool)
        self._str_index = tuple(i for i, kind in enumerate(kinds) if kind is str)
        self._int_index = tuple(i for i, kind in enumerate(kinds) if kind is int)
        self._kinds = bytes(
            ord({float: "f", bool: "b", str: "s", int: "i"}[kind]) for kind in kinds
        )
        #: coordland/_loop.c's row_dict: the conversions and the dict below, in C (the same
        #: dict, tests/unit/test_log_writer.py), where it is built
        self._row_dict = None if _loop_module is None else _loop_module.row_dict

    def encode(self, values: Sequence[Any]) -> bytes:
        """The JSON bytes of one message; ``values`` in field order."""
        if len(values) != self._n:
            raise ValueError(
                f"expected {self._n} values ({', '.join(self.names)}), got {len(values)}"
            )
        if self._row_dict is not None:
            return orjson.dumps(self._row_dict(self.names, self._kinds, values))
        parts = list(values)
        for i in self._float_index:
            parts[i] = float(parts[i])  # numpy scalars, ints; refuses None and str
        for i in self._bool_index:
            parts[i] = bool(parts[i])
        for i in self._str_index:
            if not isinstance(parts[i], str):
                raise TypeError(
                    f"field {self.names[i]!r} expects a str, got {type(parts[i]).__name__}"
                )
        for i in self._int_index:
            parts[i] = int(parts[i])
        return orjson.dumps(dict(zip(self.names, parts, strict=True)))


class LogListener(Protocol):
    """What :meth:`RunLogWriter.add_listener` mirrors the log to."""

    def channel(self, channel_id: int, topic: str, schema_name: str, schema: bytes) -> None:
        """A channel of the log: its id, topic, JSON schema name and schema (JSON bytes)."""

    def message(self, channel_id: int, log_time_ns: int, data: bytes) -> None:
        """One message, exactly the bytes written to the file."""


class _Channel:
    __slots__ = ("id", "topic", "schema_name")

    def __init__(self, channel_id: int, topic: str, schema_name: str) -> None:
        self.id = channel_id
        self.topic = topic
        self.schema_name = schema_name


class RunLogWriter:
    """Write one run's MCAP log.

    Parameters
    ----------
    path
        The final file name, ``NAME.mcap``; written as ``NAME.mcap.partial`` until ``close``.
        Neither may exist.
    vehicles
        Vehicle names (letters, digits, ``_``; starting with a letter), in order; they name the
        topics ``/V/...`` and the body frames.
    metadata
        String entries of the ``run`` metadata record (scenario, controller, seed, parameters,
        package versions, ...). The writer adds ``vehicles`` (comma-separated), ``epoch_ns`` and
        ``log_format``; if given, they must agree.
    epoch_ns
        Log time of simulated time 0, ns since the Unix epoch.
    flush_interval_s
        Simulated time between flushes of the current chunk to the file.
    attachments
        Files to embed (name -> bytes), e.g. the scenario file.
    fast_append
        Append messages through ``coordland.log.mcap_append`` (same bytes, ~3x cheaper than
        ``Writer.add_message``); False uses mcap's public ``add_message``.

    Raises
    ------
    InputError
        The output exists, its directory does not exist or is not writable, or an argument is
        unusable.

    Notes
    -----
    Programming errors in the per-message calls (unknown vehicle, wrong number of values,
    negative or non-finite time) raise ValueError. Use as a context manager: leaving the block
    with an exception calls ``abort`` (the file stays ``.partial``), otherwise ``close``.
    """

    def __init__(
        self,
        path: Path,
        *,
        vehicles: Sequence[str],
        metadata: Mapping[str, str],
        epoch_ns: int = DEFAULT_EPOCH_NS,
        flush_interval_s: float = 5.0,
        attachments: Mapping[str, bytes] | None = None,
        fast_append: bool = True,
    ) -> None:
        self.path = Path(path)
        self.partial_path = self.path.with_name(self.path.name + PARTIAL_SUFFIX)
        vehicles = tuple(vehicles)
        run_metadata = self._check_arguments(vehicles, metadata, epoch_ns, flush_interval_s)
        attachments = dict(attachments or {})
        for name, data in attachments.items():
            if not isinstance(name, str) or not name or not isinstance(data, bytes | bytearray):
                raise InputError(f"attachment {name!r}: needs a non-empty name and bytes")
        self._check_output()
        try:
            self._file = open(self.partial_path, "xb")  # closed by close/abort
        except OSError as exc:
            raise InputError(
                f"run log {self.partial_path}: cannot create it: {exc.strerror}"
            ) from None
        lock.hold(self._file)  # tells a later writer that a live process owns the .partial
        self.vehicles = vehicles
        self._epoch_ns = int(epoch_ns)
        self._flush_interval_s = float(flush_interval_s)
        self._next_flush_s = self._flush_interval_s
        self._status = "open"
        self._mcap = _WRITER(
            self._file, chunk_size=CHUNK_SIZE_BYTES, compression=COMPRESSION, enable_data_crcs=True
        )  # data-section CRC: the reader tells a damaged file from a cut-short one
        self._mcap.start(profile="", library=f"coordland {__version__}; {LIBRARY_IDENTIFIER}")
        self._mcap.add_metadata(RUN_METADATA, run_metadata)
        for name, data in attachments.items():
            media_type = _MEDIA_TYPES.get(Path(name).suffix.lower(), "application/octet-stream")
            self._mcap.add_attachment(self._epoch_ns, self._epoch_ns, name, media_type, bytes(data))
        self._appender = MessageAppender(self._mcap, fast=fast_append)
        self._append = self._appender.append
        #: append of a RowEncoder's encoding (one compiled call where coordland/_loop.c is built)
        self._append_row = self._appender.append_row
        self._schema_ids: dict[str, tuple[int, bytes]] = {}
        self._channels: dict[str, _Channel] = {}
        self._listeners: list[LogListener] = []
        self._state_row = RowEncoder(STATE_FIELDS)
        self._command_row = RowEncoder(COMMAND_FIELDS)
        self._touchdown_row = RowEncoder(TOUCHDOWN_FIELDS)
        self._state_ch: dict[str, int] = {}
        self._command_ch: dict[str, int] = {}
        self._touchdown_ch: dict[str, int] = {}
        self._fix_ch: dict[str, int] = {}
        self._fix_template: dict[str, str] = {}
        self._tf_template: dict[str, str] = {}
        for index, v in enumerate(vehicles):
            self._state_ch[v] = self._register(f"/{v}/state", schemas.STATE)
            self._command_ch[v] = self._register(f"/{v}/command", schemas.COMMAND)
            self._touchdown_ch[v] = self._register(f"/{v}/touchdown", schemas.TOUCHDOWN)
            self._fix_ch[v] = self._register(f"/{v}/fix", schemas.LOCATION_FIX)
            self._fix_template[v] = self._make_fix_template(v, index)
            self._tf_template[v] = self._make_tf_template(v)
        self._tf_ch = self._register("/tf", schemas.FRAME_TRANSFORMS)
        self._scene_ch = self._register("/scene", schemas.SCENE_UPDATE)
        self._log_ch = self._register("/log", schemas.LOG)
        self._builtin_topics = frozenset(self._channels)

    # --- construction helpers ------------------------------------------------------------------

    def _check_arguments(
        self,
        vehicles: tuple[str, ...],
        metadata: Mapping[str, str],
        epoch_ns: int,
        flush_interval_s: float,
    ) -> dict[str, str]:
        where = f"run log {self.path}"
        if self.path.suffix != ".mcap":
            raise InputError(f"{where}: the file name must end in .mcap")
        if not vehicles:
            raise InputError(f"{where}: no vehicles")
        for v in vehicles:
            if not isinstance(v, str) or not _VEHICLE_NAME.match(v):
                raise InputError(
                    f"{where}: vehicle name {v!r} must be letters, digits and _, starting with a letter"
                )
        if len(set(vehicles)) != len(vehicles):
            raise InputError(f"{where}: vehicle names repeat: {', '.join(vehicles)}")
        if isinstance(epoch_ns, bool) or not isinstance(epoch_ns, int) or epoch_ns < 0:
            raise InputError(f"{where}: epoch_ns {epoch_ns!r} must be an int >= 0")
        if not (math.isfinite(flush_interval_s) and flush_interval_s > 0.0):
            raise InputError(f"{where}: flush_interval_s {flush_interval_s!r} must be > 0")
        entries: dict[str, str] = {}
        for key, value in metadata.items():
            if not isinstance(key, str) or not isinstance(value, str):
                raise InputError(f"{where}: metadata {key!r}: keys and values must be strings")
            entries[key] = value
        own = {"vehicles": ",".join(vehicles), "epoch_ns": str(epoch_ns), "log_format": LOG_FORMAT}
        for key, value in own.items():
            if key in entries and entries[key] != value:
                raise InputError(
                    f"{where}: metadata {key!r} is {entries[key]!r} but the writer has {value!r}"
                )
            entries.setdefault(key, value)
        return entries

    def _check_output(self) -> None:
        lock.move_aside_stale(self.partial_path)  # left by a dead process: NAME.mcap.partial.N
        for existing in (self.path, self.partial_path):
            if existing.exists() or existing.is_symlink():
                raise InputError(f"run log {existing} exists; refusing to overwrite it")
        folder = self.path.parent
        if not folder.is_dir():
            raise InputError(f"run log {self.path}: folder {folder} does not exist")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise InputError(f"run log {self.path}: folder {folder} is not writable")

    def _register(self, topic: str, schema: Mapping[str, Any]) -> int:
        self._appender.sync()  # the channel (and schema) record follows the messages so far
        name = str(schema["title"])
        data = json.dumps(schema, separators=_SEPARATORS).encode()
        known = self._schema_ids.get(name)
        if known is None:
            schema_id = self._mcap.register_schema(name=name, encoding="jsonschema", data=data)
            self._schema_ids[name] = (schema_id, data)
        elif known[1] != data:
            raise ValueError(f"schema {name!r} is already registered with different content")
        else:
            schema_id = known[0]
        channel_id = self._mcap.register_channel(
            topic=topic, message_encoding="json", schema_id=schema_id
        )
        self._channels[topic] = _Channel(channel_id, topic, name)
        for listener in self._listeners:
            listener.channel(channel_id, topic, name, self._schema_ids[name][1])
        return channel_id

    def add_listener(self, listener: LogListener) -> None:
        """Mirror every channel (those registered so far and later ones) and every message
        from now on to ``listener``, e.g. the live view. The file's bytes do not change."""
        self._listeners.append(listener)
        for ch in self._channels.values():
            listener.channel(ch.id, ch.topic, ch.schema_name, self._schema_ids[ch.schema_name][1])
        append = self._append

        def tee(channel_id: int, log_time_ns: int, data: bytes) -> None:
            append(channel_id, log_time_ns, data)
            listener.message(channel_id, log_time_ns, data)

        self._append = tee

        def tee_row(channel_id: int, log_time_ns: int, encoder: RowEncoder, values: Any) -> None:
            tee(channel_id, log_time_ns, encoder.encode(values))

        self._append_row = tee_row

    @staticmethod
    def _make_fix_template(vehicle: str, index: int) -> str:
        colour = json.dumps(colour_rgba(index), separators=_SEPARATORS).replace("%", "%%")
        return (
            '{"timestamp":{"sec":%d,"nsec":%d},"frame_id":' + _json_key(vehicle) + ","
            '"latitude":%.17g,"longitude":%.17g,"altitude":%.17g,'
            '"position_covariance":[0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0,0.0],'
            '"position_covariance_type":0,"color":' + colour + "}"
        )

    @staticmethod
    def _make_tf_template(vehicle: str) -> str:
        return (
            '{"timestamp":{"sec":%d,"nsec":%d},"parent_frame_id":"world","child_frame_id":'
            + _json_key(vehicle)
            + ',"translation":{"x":%.17g,"y":%.17g,"z":%.17g},'
            '"rotation":{"x":%.17g,"y":%.17g,"z":%.17g,"w":%.17g}}'
        )

    # --- per-message calls ----------------------------------------------------------------------

    def _time_slow(self, t_s: float) -> None:
        """Called when t_s is not in [0, next flush): check it, and flush if it is time to."""
        self._check_open()
        if not (math.isfinite(t_s) and t_s >= 0.0):
            raise ValueError(f"run log time t_s={t_s!r} must be finite and >= 0")
        if t_s >= self._next_flush_s:
            self._mcap.flush()
            interval = self._flush_interval_s
            self._next_flush_s = (math.floor(t_s / interval) + 1.0) * interval

    def _check_open(self) -> None:
        if self._status != "open":
            raise ValueError(f"run log {self.partial_path} is {self._status}")

    def _unknown(self, vehicle: str) -> ValueError:
        if self._status != "open":
            return ValueError(f"run log {self.partial_path} is {self._status}")
        return ValueError(f"vehicle {vehicle!r} is not one of {', '.join(self.vehicles)}")

    def state(self, vehicle: str, t_s: float, values: Sequence[float | bool]) -> None:
        """One ``/V/state`` message; ``values`` in ``STATE_FIELDS`` order (``t_s`` first)."""
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        try:
            channel = self._state_ch[vehicle]
        except KeyError:
            raise self._unknown(vehicle) from None
        self._append_row(channel, self._epoch_ns + round(t_s * 1e9), self._state_row, values)

    def command(self, vehicle: str, t_s: float, values: Sequence[Any]) -> None:
        """One ``/V/command`` message; ``values`` in ``COMMAND_FIELDS`` order."""
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        try:
            channel = self._command_ch[vehicle]
        except KeyError:
            raise self._unknown(vehicle) from None
        self._append_row(channel, self._epoch_ns + round(t_s * 1e9), self._command_row, values)

    def touchdown(self, vehicle: str, t_s: float, values: Sequence[Any]) -> None:
        """The ``/V/touchdown`` message; ``values`` in ``TOUCHDOWN_FIELDS`` order."""
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        try:
            channel = self._touchdown_ch[vehicle]
        except KeyError:
            raise self._unknown(vehicle) from None
        self._append_row(channel, self._epoch_ns + round(t_s * 1e9), self._touchdown_row, values)

    def fix(self, vehicle: str, t_s: float, lat_deg: float, lon_deg: float, alt_m: float) -> None:
        """One ``/V/fix`` (foxglove.LocationFix) message; altitude in metres above sea level."""
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        try:
            channel = self._fix_ch[vehicle]
        except KeyError:
            raise self._unknown(vehicle) from None
        ns = self._epoch_ns + round(t_s * 1e9)
        sec, nsec = divmod(ns, 1_000_000_000)
        lat, lon, alt = float(lat_deg), float(lon_deg), float(alt_m)
        text = self._fix_template[vehicle] % (sec, nsec, lat, lon, alt)
        if "nan" in text or "inf" in text:
            payload = json.loads(self._fix_template[vehicle] % (sec, nsec, 0.0, 0.0, 0.0))
            payload.update(latitude=lat, longitude=lon, altitude=alt)
            self._append(channel, ns, dumps_json(payload))
        else:
            self._append(channel, ns, text.encode())

    def pose(
        self, t_s: float, poses: Sequence[tuple[str, float, float, float, float, float, float]]
    ) -> None:
        """One ``/tf`` (foxglove.FrameTransforms) message: each vehicle's body frame in ``world``.

        Each pose is (vehicle, east_m, north_m, up_m, phi_rad, theta_rad, psi_rad), JSBSim Euler
        angles (NED/FRD), converted to a FLU frame in the ENU ``world`` frame.
        """
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        ns = self._epoch_ns + round(t_s * 1e9)
        sec, nsec = divmod(ns, 1_000_000_000)
        transforms = []
        for vehicle, east_m, north_m, up_m, phi_rad, theta_rad, psi_rad in poses:
            if vehicle not in self._tf_template:
                raise self._unknown(vehicle)
            x, y, z, w = flu_in_enu_xyzw(phi_rad, theta_rad, psi_rad)
            transforms.append({
                "timestamp": {"sec": sec, "nsec": nsec}, "parent_frame_id": "world",
                "child_frame_id": vehicle,
                "translation": {"x": float(east_m), "y": float(north_m), "z": float(up_m)},
                "rotation": {"x": x, "y": y, "z": z, "w": w},
            })  # fmt: skip
        self._append(self._tf_ch, ns, orjson.dumps({"transforms": transforms}))  # NaN -> null

    def scene(self, t_s: float, runways: Sequence[RunwayDrawing]) -> None:
        """One ``/scene`` (foxglove.SceneUpdate): the runways, and one aircraft per vehicle."""
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        self._check_open()
        ns = self._epoch_ns + round(t_s * 1e9)
        entities = [e for r in runways for e in runway_entities(r, ns)]
        entities += [aircraft_entity(v, i, ns) for i, v in enumerate(self.vehicles)]
        self._append(self._scene_ch, ns, dumps_json({"deletions": [], "entities": entities}))

    def event(self, t_s: float, level: str, text: str, vehicle: str | None = None) -> None:
        """One ``/log`` (foxglove.Log) message; ``name`` is the vehicle, or "runner"."""
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        self._check_open()
        code = schemas.LOG_LEVELS.get(level.upper() if isinstance(level, str) else "")
        if code is None:
            raise ValueError(f"log level {level!r} is not one of {', '.join(schemas.LOG_LEVELS)}")
        if vehicle is not None and vehicle not in self._state_ch:
            raise self._unknown(vehicle)
        ns = self._epoch_ns + round(t_s * 1e9)
        payload = {
            "timestamp": stamp(ns),
            "level": code,
            "message": str(text),
            "name": vehicle if vehicle is not None else "runner",
            "file": "",
            "line": 0,
        }
        self._append(self._log_ch, ns, dumps_json(payload))

    def message(
        self,
        topic: str,
        t_s: float,
        payload: Mapping[str, object],
        schema_name: str,
        schema: Mapping[str, Any],
    ) -> None:
        """One message on a generic JSON channel, registered (with its schema) on first use.

        ``schema`` is a JSON schema of an object; its ``title`` is set to ``schema_name`` if
        missing, and must equal it otherwise. A topic keeps the schema it was registered with.
        """
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        self._check_open()
        if topic in self._builtin_topics:
            raise ValueError(f"topic {topic} is written by its own method, not message()")
        channel = self._channels.get(topic)
        if channel is None:
            channel_id = self._register_generic(topic, schema_name, schema)
        elif channel.schema_name != schema_name:
            raise ValueError(
                f"topic {topic} has schema {channel.schema_name!r}, not {schema_name!r}"
            )
        else:
            channel_id = channel.id
        self._append(channel_id, self._epoch_ns + round(t_s * 1e9), dumps_json(dict(payload)))

    def message_encoded(
        self, topic: str, t_s: float, data: bytes, schema_name: str, schema: Mapping[str, Any]
    ) -> None:
        """:meth:`message` for a payload the caller already encoded as JSON (e.g. with a
        :class:`RowEncoder` of fixed fields, for a channel written at the controller rate)."""
        if not 0.0 <= t_s < self._next_flush_s:
            self._time_slow(t_s)
        channel = self._channels.get(topic)
        if channel is None or channel.schema_name != schema_name:
            self._check_open()
            if topic in self._builtin_topics:
                raise ValueError(f"topic {topic} is written by its own method, not message()")
            if channel is not None:
                raise ValueError(
                    f"topic {topic} has schema {channel.schema_name!r}, not {schema_name!r}"
                )
            channel_id = self._register_generic(topic, schema_name, schema)
        else:
            channel_id = channel.id
        self._append(channel_id, self._epoch_ns + round(t_s * 1e9), data)

    def message_row(
        self,
        topic: str,
        t_s: float,
        encoder: RowEncoder,
        values: Sequence[Any],
        schema_name: str,
        schema: Mapping[str, Any],
    ) -> None:
        """:meth:`message_encoded` of ``encoder.encode(values)``: the encoding is left to the
        writer (a background writer does it in its own process)."""
        self.message_encoded(topic, t_s, encoder.encode(values), schema_name, schema)

    def _register_generic(self, topic: str, schema_name: str, schema: Mapping[str, Any]) -> int:
        if not _TOPIC_NAME.match(topic):
            raise ValueError(f"topic {topic!r} must start with / and use letters, digits, _ and /")
        if schema.get("type") != "object" or not isinstance(schema.get("properties"), Mapping):
            raise ValueError(f"schema {schema_name!r}: needs type 'object' and 'properties'")
        title = schema.get("title", schema_name)
        if title != schema_name:
            raise ValueError(f"schema title {title!r} differs from schema_name {schema_name!r}")
        return self._register(topic, {"title": schema_name, **schema})

    # --- the end of the file ----------------------------------------------------------------------

    def _finish(self, status: str, reason: str) -> None:
        self._mcap.add_metadata(RUN_END_METADATA, {"status": status, "reason": reason})
        self._mcap.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        self._status = status
        for table in (self._state_ch, self._command_ch, self._touchdown_ch, self._fix_ch):
            table.clear()
        self._tf_template.clear()
        self._channels.clear()

    def close(self) -> Path:
        """Finish the file, fsync it and rename ``NAME.mcap.partial`` to ``NAME.mcap``."""
        if self._status == "complete":
            return self.path
        if self._status == "aborted":
            return self.partial_path
        if self.path.exists() or self.path.is_symlink():
            self.abort(f"{self.path} appeared while the run was written")
            raise InputError(
                f"run log {self.path} appeared while writing; the run is kept as {self.partial_path}"
            )
        self._finish("complete", "")
        os.replace(self.partial_path, self.path)
        _fsync_folder(self.path.parent)
        return self.path

    def abort(self, reason: str) -> Path:
        """Log ``reason`` as an ERROR event, finish the file, and leave it as ``.partial``."""
        if self._status == "aborted":
            return self.partial_path
        if self._status == "complete":
            return self.path
        last_ns = max(self._appender.max_log_time_ns, self._epoch_ns)
        t_s = (last_ns - self._epoch_ns) / 1e9
        self._next_flush_s = math.inf  # the aborting event must not trigger a flush
        self.event(t_s, "ERROR", f"run aborted: {reason}")
        self._finish("aborted", reason)
        return self.partial_path

    def __enter__(self) -> RunLogWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        close_or_abort(self, exc_type, exc)


class _Closable(Protocol):
    def close(self) -> Path: ...
    def abort(self, reason: str) -> Path: ...


def close_or_abort(
    writer: _Closable, exc_type: type[BaseException] | None, exc: BaseException | None
) -> None:
    """The ``__exit__`` of both run-log writers: close on success; on an exception abort (the
    flushed chunks kept, said in a note on the exception) and keep the original exception,
    noting if the abort failed too."""
    if exc_type is None:
        writer.close()
        return
    try:
        kept = writer.abort(f"{exc_type.__name__}: {exc}")
        if exc is not None and hasattr(exc, "add_note"):
            exc.add_note(f"{lock.KEPT_NOTE}{kept}")
    except Exception as err:  # keep the original exception; say that the log also failed
        if exc is not None and hasattr(exc, "add_note"):
            exc.add_note(f"writing the aborted run log also failed: {err}")


def _fsync_folder(folder: Path) -> None:
    """Make a rename durable (POSIX); a no-op where folders cannot be opened."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
