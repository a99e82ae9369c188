"""The channel schemas: field sets equal to foxglove-sdk's, parsable by Foxglove, payloads valid."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from foxglove.messages import FrameTransforms, LocationFix, Log, SceneUpdate
from mcap.reader import make_reader

from coordland.log import schemas
from coordland.log.fields import COMMAND_FIELDS, FAULT_FIELDS, STATE_FIELDS, TOUCHDOWN_FIELDS
from coordland.log.writer import RunLogWriter, RunwayDrawing

pytestmark = pytest.mark.unit

FOXGLOVE: dict[str, tuple[dict[str, Any], Any]] = {
    "foxglove.LocationFix": (schemas.LOCATION_FIX, LocationFix),
    "foxglove.FrameTransforms": (schemas.FRAME_TRANSFORMS, FrameTransforms),
    "foxglove.SceneUpdate": (schemas.SCENE_UPDATE, SceneUpdate),
    "foxglove.Log": (schemas.LOG, Log),
}


# --- a minimal protobuf reader for the FileDescriptorSet the SDK ships with each message type ----
# (wire format: https://protobuf.dev/programming-guides/encoding/; descriptor.proto field numbers:
# FileDescriptorSet.file = 1; FileDescriptorProto.package = 2, message_type = 4;
# DescriptorProto.name = 1, field = 2, nested_type = 3; FieldDescriptorProto.name = 1)


def _varint(data: bytes, i: int) -> tuple[int, int]:
    result = shift = 0
    while True:
        byte = data[i]
        i += 1
        result |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return result, i


def _fields(data: bytes) -> Iterator[tuple[int, Any]]:
    i = 0
    while i < len(data):
        key, i = _varint(data, i)
        number, wire = key >> 3, key & 7
        value: Any
        if wire == 0:
            value, i = _varint(data, i)
        elif wire == 2:
            n, i = _varint(data, i)
            value, i = data[i : i + n], i + n
        elif wire == 1:
            value, i = data[i : i + 8], i + 8
        elif wire == 5:
            value, i = data[i : i + 4], i + 4
        else:
            raise ValueError(f"wire type {wire}")
        yield number, value


def proto_messages(descriptor_set: bytes) -> dict[str, set[str]]:
    """Full message name -> field names, from a serialized FileDescriptorSet."""
    out: dict[str, set[str]] = {}

    def walk(message: bytes, prefix: str) -> None:
        parts = list(_fields(message))
        name = next(v for n, v in parts if n == 1).decode()
        full = f"{prefix}.{name}"
        out[full] = {dict(_fields(v))[1].decode() for n, v in parts if n == 2}
        for n, v in parts:
            if n == 3:
                walk(v, full)

    for number, file in _fields(descriptor_set):
        if number == 1:
            parts = list(_fields(file))
            package = next((v.decode() for n, v in parts if n == 2), "")
            for n, v in parts:
                if n == 4:
                    walk(v, package)
    return out


def titled_objects(schema: dict[str, Any]) -> Iterator[tuple[str, dict[str, Any]]]:
    """Every (title, object schema) in a schema tree."""
    if schema.get("type") == "object" and "title" in schema:
        yield schema["title"], schema
    for sub in schema.get("properties", {}).values():
        yield from titled_objects(sub)
    if "items" in schema:
        yield from titled_objects(schema["items"])


@pytest.mark.parametrize("title", sorted(FOXGLOVE))
def test_field_sets_equal_the_foxglove_sdk_protobuf(title: str) -> None:
    schema, message_type = FOXGLOVE[title]
    sdk_schema = message_type.get_schema()
    assert sdk_schema.name == title == schema["title"]
    proto = proto_messages(sdk_schema.data)
    seen = set()
    for name, sub in titled_objects(schema):
        if name in ("time", "duration"):  # google.protobuf.Timestamp/Duration; JSON uses sec/nsec
            assert set(sub["properties"]) == {"sec", "nsec"}
            continue
        assert set(sub["properties"]) == proto[name], name
        seen.add(name)
    assert title in seen


def foxglove_parsable(schema: dict[str, Any], where: str = "$") -> list[str]:
    """The rules of Foxglove's JSON-schema parser (foxglove/mcap typescript/support/src/
    parseJsonSchema.ts): objects need properties; each property has a single supported type or
    a oneOf of numeric consts; array items likewise; strings may only be base64-encoded."""
    problems = []
    if schema.get("type") != "object":
        return [f"{where}: not an object"]
    for name, field in schema.get("properties", {}).items():
        path = f"{where}.{name}"
        if isinstance(field.get("oneOf"), list):
            if not all(isinstance(alt.get("const"), int) for alt in field["oneOf"]):
                problems.append(f"{path}: oneOf without numeric consts")
            continue
        kind = field.get("type")
        if kind == "object":
            problems += foxglove_parsable(field, path)
        elif kind == "array":
            item = field.get("items", {})
            if item.get("type") == "object":
                problems += foxglove_parsable(item, path + "[]")
            elif item.get("type") not in ("boolean", "string", "number", "integer"):
                problems.append(f"{path}: array items of type {item.get('type')!r}")
        elif kind == "string":
            if field.get("contentEncoding") not in (None, "base64"):
                problems.append(f"{path}: contentEncoding {field['contentEncoding']!r}")
        elif kind not in ("boolean", "number", "integer"):
            problems.append(f"{path}: type {kind!r}")
    return problems


ALL_SCHEMAS = [schemas.STATE, schemas.COMMAND, schemas.TOUCHDOWN, schemas.FAULT] + [
    s for s, _ in FOXGLOVE.values()
]


@pytest.mark.parametrize("schema", ALL_SCHEMAS, ids=[s["title"] for s in ALL_SCHEMAS])
def test_schemas_are_titled_and_parsable_by_foxglove(schema: dict[str, Any]) -> None:
    assert schema["title"]
    assert foxglove_parsable(schema) == []
    json.dumps(schema, allow_nan=False)


def test_row_schemas_follow_the_field_lists() -> None:
    for schema, fields in (
        (schemas.STATE, STATE_FIELDS),
        (schemas.COMMAND, COMMAND_FIELDS),
        (schemas.TOUCHDOWN, TOUCHDOWN_FIELDS),
        (schemas.FAULT, FAULT_FIELDS),
    ):
        assert list(schema["properties"]) == list(fields)
        assert schema["required"] == list(fields)
        kinds = {float: "number", bool: "boolean", str: "string"}
        assert [p["type"] for p in schema["properties"].values()] == [
            kinds[k] for k in fields.values()
        ]


def test_foxglove_parsable_rejects_union_types() -> None:
    """The reason floats are declared "number" although null can occur (docs/log.md)."""
    bad = {"type": "object", "properties": {"x": {"type": ["number", "null"]}}}
    assert foxglove_parsable(bad) == ["$.x: type ['number', 'null']"]


def test_written_payloads_validate_against_their_schemas(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    with RunLogWriter(path, vehicles=["a1", "a2"], metadata={}) as log:
        log.scene(0.0, [RunwayDrawing("09L", 10.0, -5.0, 90.0, 2500.0, 45.0)])
        log.fix("a1", 0.05, 48.35, 11.78, 453.0)
        log.pose(
            0.05, [("a1", 1.0, 2.0, 3.0, 0.1, 0.05, 1.5), ("a2", 4.0, 5.0, 6.0, 0.0, 0.0, 0.0)]
        )
        log.event(0.1, "WARNING", "gusty", "a2")
        values = [0.1] + [1.5] * (len(STATE_FIELDS) - 1)
        values[list(STATE_FIELDS).index("wow")] = True
        values[list(STATE_FIELDS).index("flare")] = False
        log.state("a1", 0.1, values)
        log.command("a1", 0.1, (0.1, True, 1.0, 2.0, 1.0, 2.0, 0.5, 0.5, "tvc_rate"))
        log.touchdown("a1", 0.2, (0.2, 3.0, 300.0, 0.5, 130.0, 6.0, 1.2))
        fault = {"t_s": 0.3, "kind": "elevator_stuck", "description": "elevator_stuck @ 0.3 s",
                 "property": "fcs/elevator/actuator/malfunction/fail_stuck", "value": 1.0,
                 "position_deg": -1.5}  # fmt: skip
        log.message("/a2/fault", 0.3, fault, "coordland.Fault", schemas.FAULT)
    checked = set()
    with path.open("rb") as f:
        for schema, _, message in make_reader(f).iter_messages():
            assert schema is not None
            payload = json.loads(message.data)
            published = json.loads(schema.data)
            assert schemas.check_payload(payload, published) == [], schema.name
            checked.add(schema.name)
    assert checked == {s["title"] for s in ALL_SCHEMAS}


def test_check_payload_reports_problems() -> None:
    good = {
        "timestamp": {"sec": 1, "nsec": 2},
        "level": 2,
        "message": "m",
        "name": "n",
        "file": "",
        "line": 0,
    }
    assert schemas.check_payload(good, schemas.LOG) == []
    assert schemas.check_payload({**good, "level": 9}, schemas.LOG) == [
        "$.level: 9 is not one of [0, 1, 2, 3, 4, 5]"
    ]
    missing = dict(good)
    del missing["file"]
    assert schemas.check_payload(missing, schemas.LOG) == ["$: missing required 'file'"]
    assert schemas.check_payload({**good, "timestamp": {"sec": 1, "nsec": 10**9}}, schemas.LOG) == [
        "$.timestamp.nsec: 1000000000 > maximum 999999999"
    ]
    assert schemas.check_payload({**good, "line": 0.5}, schemas.LOG) == [
        "$.line: expected integer, got float"
    ]
    fix = {
        "timestamp": {"sec": 0, "nsec": 0},
        "frame_id": "a1",
        "latitude": 1.0,
        "longitude": True,
        "altitude": 0.0,
        "position_covariance": [0.0] * 8,
        "position_covariance_type": 0,
    }
    assert schemas.check_payload(fix, schemas.LOCATION_FIX) == [
        "$.longitude: expected number, got bool",
        "$.position_covariance: 8 items < minItems 9",
    ]
