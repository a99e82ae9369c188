"""Attitude conversion (JSBSim NED/FRD Euler angles to a FLU body in ENU) and scene geometry."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from coordland.log.scene import (
    CENTRELINE_GAP_M,
    CENTRELINE_START_M,
    CENTRELINE_STRIPE_M,
    RunwayDrawing,
    aircraft_entity,
    flu_in_enu_xyzw,
    quaternion_xyzw,
    runway_entity,
)

pytestmark = pytest.mark.unit

EAST, NORTH, UP = np.eye(3)


def rotate(q_xyzw: tuple[float, ...], v: np.ndarray) -> np.ndarray:
    return Rotation.from_quat(q_xyzw).apply(v)  # scipy's quaternions are (x, y, z, w) too


def test_level_facing_north() -> None:
    q = flu_in_enu_xyzw(0.0, 0.0, 0.0)
    assert rotate(q, EAST) == pytest.approx(NORTH)  # body forward -> north
    assert rotate(q, NORTH) == pytest.approx(-EAST)  # body left -> west
    assert rotate(q, UP) == pytest.approx(UP)
    assert q == pytest.approx((0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)))


def test_heading_east_is_the_identity() -> None:
    assert flu_in_enu_xyzw(0.0, 0.0, math.radians(90.0)) == pytest.approx((0.0, 0.0, 0.0, 1.0))


def test_ten_degrees_nose_up_is_negative_foxglove_pitch() -> None:
    theta = math.radians(10.0)
    q = flu_in_enu_xyzw(0.0, theta, math.radians(90.0))  # facing east, nose up
    assert rotate(q, EAST) == pytest.approx([math.cos(theta), 0.0, math.sin(theta)])
    # a rotation about the body's left (+y) axis by -10 deg: y component negative
    assert q == pytest.approx((0.0, -math.sin(theta / 2), 0.0, math.cos(theta / 2)))
    north = flu_in_enu_xyzw(0.0, theta, 0.0)  # facing north, nose up: forward goes north and up
    assert rotate(north, EAST) == pytest.approx([0.0, math.cos(theta), math.sin(theta)])


def test_right_wing_down_raises_the_left_wing() -> None:
    phi = math.radians(20.0)
    q = flu_in_enu_xyzw(phi, 0.0, math.radians(90.0))  # facing east, banked right
    assert rotate(q, NORTH) == pytest.approx([0.0, math.cos(phi), math.sin(phi)])


def ned_frd_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body (FRD) to NED direction cosines, the aerospace z-y-x Euler sequence, written out."""
    cf, sf, ct, st, cp, sp = (
        math.cos(phi),
        math.sin(phi),
        math.cos(theta),
        math.sin(theta),
        math.cos(psi),
        math.sin(psi),
    )
    return np.array(
        [
            [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
            [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
            [-st, sf * ct, cf * ct],
        ]
    )


def test_random_attitudes_match_the_frame_change_of_the_dcm() -> None:
    ned_to_enu = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
    flu_to_frd = np.diag([1.0, -1.0, -1.0])
    rng = np.random.default_rng(5)
    for _ in range(200):
        phi, psi = rng.uniform(-math.pi, math.pi, 2)
        theta = rng.uniform(-0.49 * math.pi, 0.49 * math.pi)
        expected = ned_to_enu @ ned_frd_matrix(phi, theta, psi) @ flu_to_frd
        got = Rotation.from_quat(flu_in_enu_xyzw(phi, theta, psi)).as_matrix()
        np.testing.assert_allclose(got, expected, atol=1e-12)


def test_quaternion_matches_scipy_intrinsic_zyx() -> None:
    rng = np.random.default_rng(6)
    for roll, pitch, yaw in rng.uniform(-3.0, 3.0, (50, 3)):
        expected = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat()
        got = np.array(quaternion_xyzw(roll, pitch, yaw))
        assert min(np.abs(got - expected).max(), np.abs(got + expected).max()) < 1e-12


def test_runway_box_and_marks_lie_on_the_runway() -> None:
    runway = RunwayDrawing("09", 100.0, 50.0, 90.0, 3000.0, 45.0, threshold_up_m=2.0)
    entity = runway_entity(runway, 1_000_000_123)
    assert entity["frame_id"] == "world" and entity["id"] == "runway/09"
    assert entity["lifetime"] == {"sec": 0, "nsec": 0}
    assert entity["timestamp"] == {"sec": 1, "nsec": 123}
    cubes: list[Any] = entity["cubes"]  # type: ignore[assignment]
    surface, bar, *stripes = cubes
    assert surface["pose"]["position"] == pytest.approx({"x": 1600.0, "y": 50.0, "z": 1.9})
    assert surface["size"] == pytest.approx({"x": 3000.0, "y": 45.0, "z": 0.2})
    usable = 3000.0 - 2 * CENTRELINE_START_M
    n_expected = int((usable + CENTRELINE_GAP_M) // (CENTRELINE_STRIPE_M + CENTRELINE_GAP_M))
    assert len(stripes) == n_expected > 30
    for cube in [bar, *stripes]:
        x = cube["pose"]["position"]["x"] - 100.0
        half = cube["size"]["x"] / 2
        assert 0.0 <= x - half and x + half <= 3000.0
        assert cube["pose"]["position"]["y"] == pytest.approx(50.0)
        assert cube["pose"]["position"]["z"] > 2.0  # on top of the surface
    assert entity["texts"][0]["text"] == "09"  # type: ignore[index]


def test_runway_heading_rotates_the_box() -> None:
    entity = runway_entity(RunwayDrawing("36", 0.0, 0.0, 0.0, 2000.0, 30.0), 0)
    surface = entity["cubes"][0]  # type: ignore[index]
    assert surface["pose"]["position"]["y"] == pytest.approx(1000.0)  # along north
    o = surface["pose"]["orientation"]
    along = Rotation.from_quat([o["x"], o["y"], o["z"], o["w"]]).apply(EAST)  # box x axis
    assert along == pytest.approx(NORTH)


def test_runway_rejects_nonsense() -> None:
    with pytest.raises(ValueError, match="length_m"):
        RunwayDrawing("x", 0.0, 0.0, 0.0, -5.0, 30.0)
    with pytest.raises(ValueError, match="heading_deg"):
        RunwayDrawing("x", 0.0, 0.0, math.nan, 100.0, 30.0)


def test_aircraft_is_frame_locked_in_its_own_frame() -> None:
    entity = aircraft_entity("a2", 1, 0)
    assert entity["frame_id"] == "a2" and entity["frame_locked"] is True
    fuselage = entity["cubes"][0]  # type: ignore[index]
    assert fuselage["size"]["x"] > fuselage["size"]["y"]  # long along the body x (forward) axis
    assert fuselage["color"]["g"] == pytest.approx(0x7F / 255)  # the second colour, orange


def test_glide_path_follows_the_autoland_glide_slope() -> None:
    """The 3D view showed no glide path, so scale and motion were hard to read on approach.
    The drawn path is the baseline autoland's (systems/autoland.xml), on the lane's heading."""
    import xml.etree.ElementTree as ET

    from coordland.log.scene import (
        GLIDE_SLOPE_DEG,
        THRESHOLD_CROSSING_HEIGHT_M,
        glide_path_entity,
        runway_entities,
    )
    from coordland.paths import REPO_ROOT

    xml = ET.parse(REPO_ROOT / "systems" / "autoland.xml").getroot()
    values = {
        p.text.strip(): float(p.get("value", "nan"))
        for p in xml.iter("property")
        if p.text and p.get("value") is not None  # declarations, not uses
    }
    assert values["ap/glideslope/angle-deg"] == GLIDE_SLOPE_DEG
    assert values["ap/glideslope/tch-ft"] * 0.3048 == pytest.approx(THRESHOLD_CROSSING_HEIGHT_M)

    runway = RunwayDrawing("27", 10.0, 20.0, 270.0, 3000.0, 45.0, threshold_up_m=1.0,
                           glide_slope_deg=3.0, touchdown_zone_m=(61.0, 823.0, 10.0))  # fmt: skip
    entity = glide_path_entity(runway, 0)
    assert entity is not None and entity["id"] == "glide_path/27"
    path, *ticks = entity["lines"]  # type: ignore[misc]
    start, end = path["points"]
    tan_g = math.tan(math.radians(3.0))
    # 15 km out (heading 270: out is east), at the threshold crossing height plus 15 km's climb
    assert start["x"] == pytest.approx(10.0 + 15_000.0) and start["y"] == pytest.approx(20.0)
    assert start["z"] == pytest.approx(1.0 + THRESHOLD_CROSSING_HEIGHT_M + 15_000.0 * tan_g)
    # meets the ground at the aim point past the threshold (west of it)
    assert end["x"] == pytest.approx(10.0 - THRESHOLD_CROSSING_HEIGHT_M / tan_g)
    assert end["z"] == pytest.approx(1.0)
    assert len(ticks) == 15 and all(t["points"][1]["z"] == pytest.approx(1.0) for t in ticks)
    ids = [e["id"] for e in runway_entities(runway, 0)]
    assert ids == ["runway/27", "touchdown_zone/27", "glide_path/27"]
    # without guides, only the runway (what an older caller gets)
    assert [e["id"] for e in runway_entities(RunwayDrawing("9", 0, 0, 90, 100, 10), 0)] == [
        "runway/9"
    ]


def test_touchdown_zone_spans_the_criteria_box() -> None:
    from coordland.log.scene import touchdown_zone_entity

    runway = RunwayDrawing("36", 0.0, 0.0, 0.0, 3000.0, 45.0, touchdown_zone_m=(60.0, 820.0, 10.0))
    entity = touchdown_zone_entity(runway, 0)
    assert entity is not None
    (zone,) = entity["cubes"]  # type: ignore[misc]
    assert zone["pose"]["position"]["y"] == pytest.approx(440.0)  # along north, mid-box
    assert zone["size"]["x"] == pytest.approx(760.0) and zone["size"]["y"] == pytest.approx(20.0)
    assert zone["color"]["a"] < 1.0  # translucent: the runway marks show through
    with pytest.raises(ValueError, match="touchdown_zone_m"):
        RunwayDrawing("x", 0.0, 0.0, 0.0, 100.0, 30.0, touchdown_zone_m=(800.0, 60.0, 10.0))
