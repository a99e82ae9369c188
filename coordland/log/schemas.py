"""JSON schemas of the run log's channels, and a small checker for payloads against them.

The Foxglove schemas (``foxglove.LocationFix``, ``foxglove.FrameTransforms``,
``foxglove.SceneUpdate``, ``foxglove.Log``) follow the shape of the JSON schemas that Foxglove
publishes in https://github.com/foxglove/foxglove-sdk, folder ``schemas/jsonschema/``. The
foxglove-sdk Python wheel (0.30.3) ships only the protobuf form of these schemas (in its compiled
extension), so they are written out here; their field sets are those of that wheel's protobuf
descriptors (``tests/unit/test_log_schemas.py`` compares them). The ``message_id`` and ``lineage``
fields of newer schema versions are left out: 0.30.3 does not have them.

Foxglove decodes a JSON channel with the schema's ``properties``: every property needs a single
``type`` (``"number"``, ``"boolean"``, ...) or a ``oneOf`` of numeric ``const`` values; a union
such as ``["number", "null"]`` is rejected by its parser (foxglove/mcap,
``typescript/support/src/parseJsonSchema.ts``). The coordland schemas therefore declare floats as
``"number"`` even though the writer writes a non-finite float as ``null`` (docs/log.md).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from coordland.log.fields import COMMAND_FIELDS, FAULT_FIELDS, STATE_FIELDS, TOUCHDOWN_FIELDS

JsonSchema = dict[str, Any]

#: Foxglove log levels (foxglove.Log.level), by name.
LOG_LEVELS: dict[str, int] = {
    "UNKNOWN": 0,
    "DEBUG": 1,
    "INFO": 2,
    "WARNING": 3,
    "ERROR": 4,
    "FATAL": 5,
}


# --- building blocks of the Foxglove schemas ---------------------------------------------------


def _time(description: str) -> JsonSchema:
    return {
        "type": "object",
        "title": "time",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
        },
        "description": description,
    }


def _duration(description: str) -> JsonSchema:
    return {
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
        },
        "description": description,
    }


def _numbers(title: str, description: str, names: Sequence[str]) -> JsonSchema:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": {name: {"type": "number"} for name in names},
        "required": list(names),
    }


def _vector3(description: str) -> JsonSchema:
    return _numbers("foxglove.Vector3", description, ("x", "y", "z"))


def _point3(description: str) -> JsonSchema:
    return _numbers("foxglove.Point3", description, ("x", "y", "z"))


def _quaternion(description: str) -> JsonSchema:
    return _numbers("foxglove.Quaternion", description, ("x", "y", "z", "w"))


def _color(description: str) -> JsonSchema:
    return _numbers("foxglove.Color", description, ("r", "g", "b", "a"))


def _pose(description: str) -> JsonSchema:
    return {
        "title": "foxglove.Pose",
        "description": description,
        "type": "object",
        "properties": {
            "position": _vector3("Point denoting position in 3D space"),
            "orientation": _quaternion("Quaternion denoting orientation in 3D space"),
        },
        "required": ["position", "orientation"],
    }


def _enum(title: str, description: str, names: Sequence[str]) -> JsonSchema:
    return {
        "title": title,
        "description": description,
        "oneOf": [{"title": name, "const": i} for i, name in enumerate(names)],
    }


def _key_values(description: str) -> JsonSchema:
    return {
        "type": "array",
        "items": {
            "title": "foxglove.KeyValuePair",
            "description": "A key with its associated value",
            "type": "object",
            "properties": {"key": {"type": "string"}, "value": {"type": "string"}},
            "required": ["key", "value"],
        },
        "description": description,
    }


def _array_of(item: JsonSchema, description: str) -> JsonSchema:
    return {"type": "array", "items": item, "description": description}


def _object(
    title: str, description: str, properties: dict[str, JsonSchema], required: Sequence[str]
) -> JsonSchema:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": list(required),
    }


def _root(schema: JsonSchema) -> JsonSchema:
    return {"$comment": "Shape of foxglove-sdk schemas/jsonschema, fields of 0.30.3", **schema}


# --- the four Foxglove schemas -----------------------------------------------------------------

LOCATION_FIX: JsonSchema = _root(
    _object(
        "foxglove.LocationFix",
        "A navigation satellite fix for any Global Navigation Satellite System",
        {
            "timestamp": _time("Timestamp of the message"),
            "frame_id": {"type": "string", "description": "Frame for the sensor"},
            "latitude": {"type": "number", "description": "Latitude in degrees"},
            "longitude": {"type": "number", "description": "Longitude in degrees"},
            "altitude": {"type": "number", "description": "Altitude in meters"},
            "position_covariance": {
                "type": "array",
                "items": {"type": "number"},
                "minItems": 9,
                "maxItems": 9,
                "description": "Position covariance (m^2), ENU, row-major",
            },
            "position_covariance_type": _enum(
                "foxglove.PositionCovarianceType",
                "Type of the position covariance",
                ("UNKNOWN", "APPROXIMATED", "DIAGONAL_KNOWN", "KNOWN"),
            ),
            "heading": {"type": "number", "description": "Heading (rad), clockwise from north"},
            "velocity": _vector3("Velocity in local East-North-Up (ENU) frame in m/s"),
            "color": _color("Color used to visualize the location"),
            "metadata": _key_values("Additional user-provided metadata"),
        },
        (
            "timestamp",
            "frame_id",
            "latitude",
            "longitude",
            "altitude",
            "position_covariance",
            "position_covariance_type",
        ),
    )
)

_FRAME_TRANSFORM: JsonSchema = _object(
    "foxglove.FrameTransform",
    "A transform between two reference frames in 3D space",
    {
        "timestamp": _time("Timestamp of transform"),
        "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
        "child_frame_id": {"type": "string", "description": "Name of the child frame"},
        "translation": _vector3("Position of the child frame's origin in the parent frame"),
        "rotation": _quaternion("Orientation of the child frame in the parent frame"),
    },
    ("timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"),
)

FRAME_TRANSFORMS: JsonSchema = _root(
    _object(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        {"transforms": _array_of(_FRAME_TRANSFORM, "Array of transforms")},
        ("transforms",),
    )
)

_COLOR_ITEM = _color("A color in RGBA format")


def _primitive(
    title: str, description: str, fields: dict[str, JsonSchema], required: Sequence[str]
) -> JsonSchema:
    return _object(title, description, fields, required)


_ARROW = _primitive(
    "foxglove.ArrowPrimitive",
    "A primitive representing an arrow",
    {
        "pose": _pose("Position of the arrow's tail and orientation of the arrow"),
        "shaft_length": {"type": "number"},
        "shaft_diameter": {"type": "number"},
        "head_length": {"type": "number"},
        "head_diameter": {"type": "number"},
        "color": _color("Color of the arrow"),
    },
    ("pose", "shaft_length", "shaft_diameter", "head_length", "head_diameter", "color"),
)
_CUBE = _primitive(
    "foxglove.CubePrimitive",
    "A primitive representing a cube or rectangular prism",
    {
        "pose": _pose("Position of the center of the cube and orientation of the cube"),
        "size": _vector3("Size of the cube along each axis"),
        "color": _color("Color of the cube"),
    },
    ("pose", "size", "color"),
)
_SPHERE = _primitive(
    "foxglove.SpherePrimitive",
    "A primitive representing a sphere or ellipsoid",
    {
        "pose": _pose("Position of the center of the sphere and orientation of the sphere"),
        "size": _vector3("Size (diameter) of the sphere along each axis"),
        "color": _color("Color of the sphere"),
    },
    ("pose", "size", "color"),
)
_CYLINDER = _primitive(
    "foxglove.CylinderPrimitive",
    "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
    {
        "pose": _pose("Position of the center of the cylinder and orientation of the cylinder"),
        "size": _vector3("Size of the cylinder's bounding box"),
        "bottom_scale": {"type": "number"},
        "top_scale": {"type": "number"},
        "color": _color("Color of the cylinder"),
    },
    ("pose", "size", "bottom_scale", "top_scale", "color"),
)
_LINE = _primitive(
    "foxglove.LinePrimitive",
    "A primitive representing a series of points connected by lines",
    {
        "type": _enum(
            "foxglove.LineType",
            "Drawing primitive to use for lines",
            ("LINE_STRIP", "LINE_LOOP", "LINE_LIST"),
        ),
        "pose": _pose("Origin of lines relative to reference frame"),
        "thickness": {"type": "number"},
        "scale_invariant": {"type": "boolean"},
        "points": _array_of(_point3("A point"), "Points along the line"),
        "color": _color("Solid color to use for the whole line"),
        "colors": _array_of(_COLOR_ITEM, "Per-point colors"),
        "indices": _array_of({"type": "integer", "minimum": 0}, "Indices into points"),
    },
    ("type", "pose", "thickness", "scale_invariant", "points", "color", "colors", "indices"),
)
_TRIANGLES = _primitive(
    "foxglove.TriangleListPrimitive",
    "A primitive representing a set of triangles or a surface tiled by triangles",
    {
        "pose": _pose("Origin of triangles relative to reference frame"),
        "points": _array_of(_point3("A point"), "Vertices, as a list of triples"),
        "color": _color("Solid color to use for the whole shape"),
        "colors": _array_of(_COLOR_ITEM, "Per-vertex colors"),
        "indices": _array_of({"type": "integer", "minimum": 0}, "Indices into points"),
    },
    ("pose", "points", "color", "colors", "indices"),
)
_TEXT = _primitive(
    "foxglove.TextPrimitive",
    "A primitive representing a text label",
    {
        "pose": _pose("Position of the center of the text box and orientation of the text"),
        "billboard": {"type": "boolean"},
        "font_size": {"type": "number"},
        "scale_invariant": {"type": "boolean"},
        "color": _color("Color of the text"),
        "text": {"type": "string"},
    },
    ("pose", "billboard", "font_size", "scale_invariant", "color", "text"),
)
_MODEL = _primitive(
    "foxglove.ModelPrimitive",
    "A primitive representing a 3D model file loaded from an external URL or embedded data",
    {
        "pose": _pose("Origin of model relative to reference frame"),
        "scale": _vector3("Scale factor to apply to the model along each axis"),
        "color": _color("Solid color to use for the whole model if override_color is true"),
        "override_color": {"type": "boolean"},
        "url": {"type": "string"},
        "media_type": {"type": "string"},
        "data": {"type": "string", "contentEncoding": "base64"},
    },
    ("pose", "scale", "color", "override_color", "url", "media_type", "data"),
)

_SCENE_ENTITY = _object(
    "foxglove.SceneEntity",
    "A visual element in a 3D scene",
    {
        "timestamp": _time("Timestamp of the entity"),
        "frame_id": {"type": "string", "description": "Frame of reference"},
        "id": {"type": "string", "description": "Identifier for the entity"},
        "lifetime": _duration("Time after which the entity is removed; zero: never"),
        "frame_locked": {"type": "boolean"},
        "metadata": _key_values("Additional user-provided metadata"),
        "arrows": _array_of(_ARROW, "Arrow primitives"),
        "cubes": _array_of(_CUBE, "Cube primitives"),
        "spheres": _array_of(_SPHERE, "Sphere primitives"),
        "cylinders": _array_of(_CYLINDER, "Cylinder primitives"),
        "lines": _array_of(_LINE, "Line primitives"),
        "triangles": _array_of(_TRIANGLES, "Triangle list primitives"),
        "texts": _array_of(_TEXT, "Text primitives"),
        "models": _array_of(_MODEL, "Model primitives"),
    },
    (
        "timestamp",
        "frame_id",
        "id",
        "lifetime",
        "frame_locked",
        "metadata",
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ),
)

_SCENE_ENTITY_DELETION = _object(
    "foxglove.SceneEntityDeletion",
    "Command to remove previously published entities",
    {
        "timestamp": _time("Only matching entities earlier than this timestamp are deleted"),
        "type": _enum(
            "foxglove.SceneEntityDeletionType", "Type of deletion action", ("MATCHING_ID", "ALL")
        ),
        "id": {"type": "string"},
    },
    ("timestamp", "type", "id"),
)

SCENE_UPDATE: JsonSchema = _root(
    _object(
        "foxglove.SceneUpdate",
        "An update to the entities displayed in a 3D scene",
        {
            "deletions": _array_of(_SCENE_ENTITY_DELETION, "Scene entities to delete"),
            "entities": _array_of(_SCENE_ENTITY, "Scene entities to add or replace"),
        },
        ("deletions", "entities"),
    )
)

LOG: JsonSchema = _root(
    _object(
        "foxglove.Log",
        "A log message",
        {
            "timestamp": _time("Timestamp of log message"),
            "level": _enum("foxglove.LogLevel", "Log level", tuple(LOG_LEVELS)),
            "message": {"type": "string", "description": "Log message"},
            "name": {"type": "string", "description": "Process or node name"},
            "file": {"type": "string", "description": "Filename"},
            "line": {"type": "integer", "minimum": 0, "description": "Line number in the file"},
        },
        ("timestamp", "level", "message", "name", "file", "line"),
    )
)


# --- coordland's own row schemas ---------------------------------------------------------------

_JSON_TYPES: dict[type, str] = {float: "number", bool: "boolean", str: "string", int: "integer"}


def row_schema(title: str, description: str, fields: Mapping[str, type]) -> JsonSchema:
    """The JSON schema of a flat message with the given field names and Python types."""
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": {name: {"type": _JSON_TYPES[kind]} for name, kind in fields.items()},
        "required": list(fields),
    }


STATE: JsonSchema = row_schema(
    "coordland.State",
    "Vehicle state at the controller rate; fields and units in coordland/log/fields.py. "
    "A non-finite number is written as null.",
    STATE_FIELDS,
)
COMMAND: JsonSchema = row_schema(
    "coordland.Command",
    "Controller request and applied pitch commands; coordland/log/fields.py. "
    "A non-finite number is written as null.",
    COMMAND_FIELDS,
)
TOUCHDOWN: JsonSchema = row_schema(
    "coordland.Touchdown",
    "The first FDM step with weight on wheels; coordland/log/fields.py. "
    "A non-finite number is written as null.",
    TOUCHDOWN_FIELDS,
)

FAULT: JsonSchema = row_schema(
    "coordland.Fault",
    "A fault injected in JSBSim (or, for sensor_bias, in the controller's observation) by a "
    "Monte Carlo campaign; coordland/log/fields.py. A non-finite number is written as null.",
    FAULT_FIELDS,
)


# --- a minimal checker (the jsonschema package is not installed) -------------------------------


def check_payload(payload: object, schema: Mapping[str, Any], where: str = "$") -> list[str]:
    """The problems of ``payload`` against ``schema``; an empty list when it conforms.

    Covers the keywords the schemas in this module use: ``type`` (a single name), ``properties``,
    ``required``, ``items``, ``minItems``, ``maxItems``, ``minimum``, ``maximum`` and ``oneOf``
    of ``const`` values. Unknown properties are allowed, as in JSON Schema without
    ``additionalProperties``.
    """
    problems: list[str] = []
    if "oneOf" in schema:
        consts = [alt["const"] for alt in schema["oneOf"]]
        if not any(type(payload) is type(c) and payload == c for c in consts):
            problems.append(f"{where}: {payload!r} is not one of {consts}")
        return problems
    kind = schema.get("type")
    if kind is not None and not _is_type(payload, kind):
        return [f"{where}: expected {kind}, got {type(payload).__name__}"]
    if isinstance(payload, int | float) and not isinstance(payload, bool):
        if "minimum" in schema and payload < schema["minimum"]:
            problems.append(f"{where}: {payload} < minimum {schema['minimum']}")
        if "maximum" in schema and payload > schema["maximum"]:
            problems.append(f"{where}: {payload} > maximum {schema['maximum']}")
    if isinstance(payload, dict):
        for name in schema.get("required", ()):
            if name not in payload:
                problems.append(f"{where}: missing required {name!r}")
        for name, sub in schema.get("properties", {}).items():
            if name in payload:
                problems.extend(check_payload(payload[name], sub, f"{where}.{name}"))
    if isinstance(payload, list):
        if "minItems" in schema and len(payload) < schema["minItems"]:
            problems.append(f"{where}: {len(payload)} items < minItems {schema['minItems']}")
        if "maxItems" in schema and len(payload) > schema["maxItems"]:
            problems.append(f"{where}: {len(payload)} items > maxItems {schema['maxItems']}")
        if "items" in schema:
            for i, item in enumerate(payload):
                problems.extend(check_payload(item, schema["items"], f"{where}[{i}]"))
    return problems


def _is_type(value: object, kind: str) -> bool:
    if kind == "object":
        return isinstance(value, dict)
    if kind == "array":
        return isinstance(value, list)
    if kind == "string":
        return isinstance(value, str)
    if kind == "boolean":
        return isinstance(value, bool)
    if kind == "integer":
        return isinstance(value, int) and not isinstance(value, bool)
    if kind == "number":
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind == "null":
        return value is None
    raise ValueError(f"schema type {kind!r} is not handled by check_payload")
