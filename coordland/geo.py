"""Runway geometry on a spherical flat-earth (equirectangular) approximation, for placing the
lanes of a scenario and drawing positions in Foxglove.

North and east offsets from a reference point are (dlat * R, dlon * R * cos(lat_ref)), R the
mean earth radius. This is *not* the geometry the vehicles fly by: the along- and cross-track
positions logged and scored (ap/runway/along-track-m, cross-track-m) come from
systems/runway_geometry.xml (WGS-84 tangent plane with meridian convergence, 0.17 m error at
15 km). For the 250 m lane offsets the two agree within 0.5 m; for the /tf positions of a 12 km
approach this approximation is off by up to about 16 m, which the 3D view does not show.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

EARTH_RADIUS_M = 6_371_008.8  # IUGG mean radius of the WGS-84 ellipsoid
FT_TO_M = 0.3048  # exact, by definition of the international foot


@dataclass(frozen=True, slots=True)
class Lane:
    """One landing lane: its threshold, true heading and elevation."""

    name: str
    threshold_lat_deg: float
    threshold_lon_deg: float
    heading_deg: float
    elevation_ft: float
    length_m: float
    width_m: float


def offset_point(
    lat_deg: float, lon_deg: float, north_m: float, east_m: float
) -> tuple[float, float]:
    """The point ``north_m``/``east_m`` from (lat, lon) on the tangent plane."""
    lat = lat_deg + math.degrees(north_m / EARTH_RADIUS_M)
    lon = lon_deg + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat_deg))))
    return lat, lon


def north_east_m(
    lat_deg: float, lon_deg: float, ref_lat_deg: float, ref_lon_deg: float
) -> tuple[float, float]:
    """North and east metres of (lat, lon) from the reference point."""
    north = math.radians(lat_deg - ref_lat_deg) * EARTH_RADIUS_M
    east = (
        math.radians(lon_deg - ref_lon_deg) * EARTH_RADIUS_M * math.cos(math.radians(ref_lat_deg))
    )
    return north, east


def lane_offset(
    lat_deg: float, lon_deg: float, heading_deg: float, right_m: float, along_m: float = 0.0
) -> tuple[float, float]:
    """The point ``right_m`` to the right of and ``along_m`` along a heading from (lat, lon)."""
    h = math.radians(heading_deg)
    north = along_m * math.cos(h) - right_m * math.sin(h)
    east = along_m * math.sin(h) + right_m * math.cos(h)
    return offset_point(lat_deg, lon_deg, north, east)


def runway_xy_m(lat_deg: float, lon_deg: float, lane: Lane) -> tuple[float, float]:
    """(along-track, cross-track) metres of a point in a lane's frame: + past the threshold, + right."""
    north, east = north_east_m(lat_deg, lon_deg, lane.threshold_lat_deg, lane.threshold_lon_deg)
    h = math.radians(lane.heading_deg)
    return north * math.cos(h) + east * math.sin(h), -north * math.sin(h) + east * math.cos(h)


def off_runway(lane: Lane, x_m: float, y_m: float) -> str:
    """Why a point (``x_m`` past the threshold along the lane, ``y_m`` from its centreline) is
    off the lane's paved runway, or "" if it is on it."""
    if not (math.isfinite(x_m) and math.isfinite(y_m)):
        return "position unknown"
    if x_m < 0.0:
        return f"{-x_m:.0f} m before the threshold"
    if x_m > lane.length_m:
        return f"{x_m - lane.length_m:.0f} m past the runway end"
    if abs(y_m) > lane.width_m / 2.0:
        return f"{abs(y_m) - lane.width_m / 2.0:.1f} m beside the runway edge"
    return ""
