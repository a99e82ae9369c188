"""Geometry for the Foxglove channels: attitude quaternions, runway drawings, aircraft shapes.

Frames: ``world`` is an East-North-Up (ENU) frame on the ground (the runner puts its origin at
the reference runway threshold, ``up`` from the runway elevation); each vehicle ``V`` has a
Forward-Left-Up (FLU) body frame named ``V``. JSBSim gives Euler angles of the Forward-Right-Down
body in the North-East-Down frame; in ENU/FLU the same attitude is roll = phi, pitch = -theta,
yaw = pi/2 - psi (shared/notes/pitfalls.md; checked against the full rotation matrices in
tests/unit/test_log_scene.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Payload = dict[str, object]

#: Colours of the vehicles, in vehicle order, cycled: matplotlib's "tab10" (blue, orange, green,
#: red, purple). The Foxglove layout (docs/foxglove/coordland-layout.json) uses the same ones.
VEHICLE_COLOURS_HEX: tuple[str, ...] = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd")

# Runway markings, FAA AC 150/5340-1M "Standards for Airport Markings": centreline stripes
# 120 ft long with 80 ft gaps, 36 in wide on precision-instrument runways; threshold bar 10 ft.
FT_TO_M = 0.3048  # exact, by definition of the international foot
CENTRELINE_STRIPE_M = 120.0 * FT_TO_M
CENTRELINE_GAP_M = 80.0 * FT_TO_M
CENTRELINE_WIDTH_M = 36.0 * 0.0254
THRESHOLD_BAR_M = 10.0 * FT_TO_M
#: Centreline stripes start this far past the threshold (past the threshold stripes, 150 ft long
#: in the same circular, and the designation numbers) and end as far before the far end.
CENTRELINE_START_M = 400.0 * FT_TO_M
RUNWAY_THICKNESS_M = 0.2  # drawing only
MARK_THICKNESS_M = 0.05  # drawn on top of the surface, no z-fighting

_GREY = {"r": 0.25, "g": 0.25, "b": 0.27, "a": 1.0}
_WHITE = {"r": 0.95, "g": 0.95, "b": 0.95, "a": 1.0}

# A generic aircraft made of cubes in its FLU body frame, metres (centre x, y, z; size x, y, z).
# Illustrative only, roughly the size of a small jet; not to scale of any particular aircraft.
_AIRCRAFT_CUBES: tuple[tuple[tuple[float, float, float], tuple[float, float, float]], ...] = (
    ((0.0, 0.0, 0.0), (14.0, 1.6, 1.6)),  # fuselage
    ((0.5, 0.0, -0.2), (3.0, 11.0, 0.25)),  # wing
    ((-6.0, 0.0, 0.3), (1.6, 4.5, 0.15)),  # horizontal tail
    ((-6.2, 0.0, 1.5), (2.0, 0.2, 2.4)),  # fin
)


@dataclass(frozen=True, slots=True)
class RunwayDrawing:
    """A runway to draw in the ``world`` frame of the 3D panel.

    ``heading_deg`` is the true direction of landing, clockwise from north; the threshold is the
    landing end, in metres east, north and up of the ``world`` origin.
    """

    name: str
    threshold_east_m: float
    threshold_north_m: float
    heading_deg: float
    length_m: float
    width_m: float
    threshold_up_m: float = 0.0
    #: the glide path to draw (degrees), None: none; it crosses the threshold at
    #: ``threshold_crossing_height_m`` and is drawn ``glide_path_length_m`` out
    glide_slope_deg: float | None = None
    threshold_crossing_height_m: float = 15.24
    glide_path_length_m: float = 15_000.0
    #: the touchdown box to draw: (from, to) metres past the threshold, half width (m); None: none
    touchdown_zone_m: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        for label, value in (
            ("threshold_east_m", self.threshold_east_m),
            ("threshold_north_m", self.threshold_north_m),
            ("threshold_up_m", self.threshold_up_m),
            ("heading_deg", self.heading_deg),
        ):
            if not math.isfinite(value):
                raise ValueError(f"runway {self.name!r}: {label} {value!r} is not finite")
        for label, value in (("length_m", self.length_m), ("width_m", self.width_m)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"runway {self.name!r}: {label} {value!r} must be > 0")
        if self.glide_slope_deg is not None and not 0.0 < self.glide_slope_deg < 45.0:
            raise ValueError(f"runway {self.name!r}: glide_slope_deg {self.glide_slope_deg!r}")
        if self.touchdown_zone_m is not None:
            x_min, x_max, half = self.touchdown_zone_m
            if not (math.isfinite(x_min) and math.isfinite(x_max) and x_min < x_max and half > 0):
                raise ValueError(
                    f"runway {self.name!r}: touchdown_zone_m {self.touchdown_zone_m!r}"
                )


def quaternion_xyzw(roll_rad: float, pitch_rad: float, yaw_rad: float) -> tuple[float, ...]:
    """The unit quaternion (x, y, z, w) of the intrinsic z-y'-x'' rotation yaw, pitch, roll."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def flu_in_enu_xyzw(phi_rad: float, theta_rad: float, psi_rad: float) -> tuple[float, ...]:
    """The attitude of a FLU body in an ENU frame, from JSBSim's NED/FRD Euler angles."""
    return quaternion_xyzw(phi_rad, -theta_rad, 0.5 * math.pi - psi_rad)


def stamp(log_time_ns: int) -> dict[str, int]:
    """A Foxglove ``time`` object."""
    sec, nsec = divmod(log_time_ns, 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def colour_rgba(index: int) -> dict[str, float]:
    """The Foxglove colour of the vehicle with this index (cycled)."""
    hexcode = VEHICLE_COLOURS_HEX[index % len(VEHICLE_COLOURS_HEX)]
    r, g, b = (int(hexcode[i : i + 2], 16) / 255.0 for i in (1, 3, 5))
    return {"r": r, "g": g, "b": b, "a": 1.0}


def _cube(
    centre: tuple[float, float, float],
    size: tuple[float, float, float],
    orientation: tuple[float, ...],
    colour: dict[str, float],
) -> Payload:
    x, y, z, w = orientation
    return {
        "pose": {
            "position": {"x": centre[0], "y": centre[1], "z": centre[2]},
            "orientation": {"x": x, "y": y, "z": z, "w": w},
        },
        "size": {"x": size[0], "y": size[1], "z": size[2]},
        "color": colour,
    }


def _entity(
    stamp_: dict[str, int],
    frame_id: str,
    entity_id: str,
    frame_locked: bool,
    cubes: list[Payload],
    texts: list[Payload],
) -> Payload:
    return {
        "timestamp": stamp_,
        "frame_id": frame_id,
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},  # permanent
        "frame_locked": frame_locked,
        "metadata": [],
        "arrows": [],
        "cubes": cubes,
        "spheres": [],
        "cylinders": [],
        "lines": [],
        "triangles": [],
        "texts": texts,
        "models": [],
    }


def runway_entity(runway: RunwayDrawing, log_time_ns: int) -> Payload:
    """A flat grey box with a threshold bar, centreline stripes and a label, in ``world``."""
    heading = math.radians(runway.heading_deg)
    along_e, along_n = math.sin(heading), math.cos(heading)
    orientation = quaternion_xyzw(0.0, 0.0, 0.5 * math.pi - heading)
    e0, n0, u0 = runway.threshold_east_m, runway.threshold_north_m, runway.threshold_up_m

    def at(distance_m: float, z_m: float) -> tuple[float, float, float]:
        return (e0 + along_e * distance_m, n0 + along_n * distance_m, z_m)

    mark_z = u0 + 0.5 * MARK_THICKNESS_M
    cubes = [
        _cube(
            at(0.5 * runway.length_m, u0 - 0.5 * RUNWAY_THICKNESS_M),
            (runway.length_m, runway.width_m, RUNWAY_THICKNESS_M),
            orientation,
            _GREY,
        ),
        _cube(
            at(0.5 * THRESHOLD_BAR_M, mark_z),
            (THRESHOLD_BAR_M, runway.width_m, MARK_THICKNESS_M),
            orientation,
            _WHITE,
        ),
    ]
    start = CENTRELINE_START_M
    while start + CENTRELINE_STRIPE_M <= runway.length_m - CENTRELINE_START_M:
        cubes.append(
            _cube(
                at(start + 0.5 * CENTRELINE_STRIPE_M, mark_z),
                (CENTRELINE_STRIPE_M, CENTRELINE_WIDTH_M, MARK_THICKNESS_M),
                orientation,
                _WHITE,
            )
        )
        start += CENTRELINE_STRIPE_M + CENTRELINE_GAP_M
    label_e, label_n, _ = at(-20.0, 0.0)
    texts: list[Payload] = [
        {
            "pose": {
                "position": {"x": label_e, "y": label_n, "z": u0 + 5.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            },
            "billboard": True,
            "font_size": 14.0,
            "scale_invariant": True,
            "color": _WHITE,
            "text": runway.name,
        }
    ]
    return _entity(stamp(log_time_ns), "world", f"runway/{runway.name}", False, cubes, texts)


def aircraft_entity(vehicle: str, index: int, log_time_ns: int) -> Payload:
    """A cube aircraft in the vehicle's own frame, frame-locked so it moves with ``/tf``."""
    colour = colour_rgba(index)
    identity = (0.0, 0.0, 0.0, 1.0)
    cubes = [_cube(centre, size, identity, colour) for centre, size in _AIRCRAFT_CUBES]
    texts: list[Payload] = [
        {
            "pose": {
                "position": {"x": 0.0, "y": 0.0, "z": 4.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
            },
            "billboard": True,
            "font_size": 14.0,
            "scale_invariant": True,
            "color": colour,
            "text": vehicle,
        }
    ]
    return _entity(stamp(log_time_ns), vehicle, f"aircraft/{vehicle}", True, cubes, texts)


# The glide path the baseline autoland flies (systems/autoland.xml: ap/glideslope/angle-deg 3.0,
# ap/glideslope/tch-ft 50, threshold crossing height): drawn so the approach reads in 3D.
GLIDE_SLOPE_DEG = 3.0
THRESHOLD_CROSSING_HEIGHT_M = 50.0 * FT_TO_M
GLIDE_PATH_LENGTH_M = 15_000.0  # drawn out to 15 km before the threshold (the starts: ~12 km)
GLIDE_PATH_TICK_M = 1_000.0  # a tick down to the ground every km, for scale
_GLIDE_COLOUR = {"r": 1.0, "g": 0.85, "b": 0.2, "a": 0.9}
_TICK_COLOUR = {"r": 1.0, "g": 0.85, "b": 0.2, "a": 0.35}
_ZONE_COLOUR = {"r": 0.2, "g": 0.9, "b": 0.3, "a": 0.35}


def _line(
    points: list[tuple[float, float, float]], colour: dict[str, float], thickness: float
) -> Payload:
    return {
        "type": 0,  # LINE_STRIP
        "pose": {
            "position": {"x": 0.0, "y": 0.0, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
        },
        "thickness": thickness,
        "scale_invariant": True,  # pixels: readable from 100 m and from 10 km
        "points": [{"x": x, "y": y, "z": z} for x, y, z in points],
        "color": colour,
        "colors": [],
        "indices": [],
    }


def glide_path_entity(runway: RunwayDrawing, log_time_ns: int) -> Payload | None:
    """The glide path of ``runway`` (its ``glide_slope_deg``), from 15 km out to where it meets
    the ground past the threshold, with a tick to the ground every kilometre; None without one."""
    if runway.glide_slope_deg is None:
        return None
    heading = math.radians(runway.heading_deg)
    along_e, along_n = math.sin(heading), math.cos(heading)
    tan_g = math.tan(math.radians(runway.glide_slope_deg))
    e0, n0, u0 = runway.threshold_east_m, runway.threshold_north_m, runway.threshold_up_m

    def point(x_m: float) -> tuple[float, float, float]:  # x_m along the lane, + past threshold
        h = max(0.0, runway.threshold_crossing_height_m - x_m * tan_g)
        return (e0 + along_e * x_m, n0 + along_n * x_m, u0 + h)

    aim_m = runway.threshold_crossing_height_m / tan_g
    lines = [_line([point(-runway.glide_path_length_m), point(aim_m)], _GLIDE_COLOUR, 3.0)]
    x = -GLIDE_PATH_TICK_M
    while x >= -runway.glide_path_length_m:
        top = point(x)
        lines.append(_line([top, (top[0], top[1], u0)], _TICK_COLOUR, 1.5))
        x -= GLIDE_PATH_TICK_M
    entity = _entity(stamp(log_time_ns), "world", f"glide_path/{runway.name}", False, [], [])
    entity["lines"] = lines
    return entity


def touchdown_zone_entity(runway: RunwayDrawing, log_time_ns: int) -> Payload | None:
    """The touchdown box of the landing criteria (``touchdown_zone_m``: from, to, half width),
    a translucent green slab on the runway; None without one."""
    if runway.touchdown_zone_m is None:
        return None
    x_min, x_max, half_width = runway.touchdown_zone_m
    heading = math.radians(runway.heading_deg)
    along_e, along_n = math.sin(heading), math.cos(heading)
    mid = 0.5 * (x_min + x_max)
    centre = (
        runway.threshold_east_m + along_e * mid,
        runway.threshold_north_m + along_n * mid,
        runway.threshold_up_m + MARK_THICKNESS_M,
    )
    orientation = quaternion_xyzw(0.0, 0.0, 0.5 * math.pi - heading)
    cube = _cube(
        centre, (x_max - x_min, 2.0 * half_width, MARK_THICKNESS_M), orientation, _ZONE_COLOUR
    )
    return _entity(stamp(log_time_ns), "world", f"touchdown_zone/{runway.name}", False, [cube], [])


def runway_entities(runway: RunwayDrawing, log_time_ns: int) -> list[Payload]:
    """The runway, its touchdown zone and its glide path (those it has)."""
    extra = (touchdown_zone_entity(runway, log_time_ns), glide_path_entity(runway, log_time_ns))
    return [runway_entity(runway, log_time_ns), *(e for e in extra if e is not None)]
