"""The Foxglove layout shipped in docs/foxglove: its panels point at channels the writer writes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from coordland.log.fields import STATE_FIELDS
from coordland.log.scene import VEHICLE_COLOURS_HEX

pytestmark = pytest.mark.unit

VEHICLES = ("a1", "a2", "a3")
PLOTTED = ("h_agl_ft", "q_dps", "vc_kts", "gamma_deg", "elevator_deg", "tvc_deg")
# Panel types of Foxglove's built-in panels (foxglove/studio packages/studio-base/src/panels/index.ts)
KNOWN_PANEL_TYPES = {"Plot", "3D", "map", "RosOut", "RawMessages"}


@pytest.fixture(scope="module")
def layout(repo_root: Path) -> dict[str, Any]:
    return json.loads((repo_root / "docs" / "foxglove" / "coordland-layout.json").read_text())


def leaves(node: Any) -> list[str]:
    if isinstance(node, str):
        return [node]
    assert node["direction"] in ("row", "column")
    assert 0 < node["splitPercentage"] < 100
    return leaves(node["first"]) + leaves(node["second"])


def test_every_panel_is_placed_once_and_configured(layout: dict[str, Any]) -> None:
    placed = leaves(layout["layout"])
    assert sorted(placed) == sorted(layout["configById"])
    for panel_id in placed:
        kind, _, suffix = panel_id.partition("!")
        assert kind in KNOWN_PANEL_TYPES and suffix


def test_plots_cover_the_three_vehicles(layout: dict[str, Any]) -> None:
    plots = {k: v for k, v in layout["configById"].items() if k.startswith("Plot!")}
    fields = set()
    for config in plots.values():
        assert config["xAxisVal"] == "timestamp"
        values = [p["value"] for p in config["paths"]]
        field = values[0].rsplit(".", 1)[1]
        assert field in STATE_FIELDS
        assert values == [f"/{v}/state.{field}" for v in VEHICLES]
        assert [p["color"] for p in config["paths"]] == list(VEHICLE_COLOURS_HEX[:3])
        # floating legends hid data (a3's start at 2,400 ft): legends sit above the plot
        assert config["legendDisplay"] == "top"
        fields.add(field)
    assert fields == set(PLOTTED)


def test_map_3d_log_and_raw_panels(layout: dict[str, Any]) -> None:
    config = layout["configById"]
    (map_id,) = [k for k in config if k.startswith("map!")]
    assert set(config[map_id]["topicColors"]) == {f"/{v}/fix" for v in VEHICLES}
    assert config[map_id]["disabledTopics"] == []
    # The story: one 3D panel sat 1,500 m from the world origin; on the approach the aircraft
    # were ~12 km out and off-screen, at touchdown a 14 m model was ~4 px. Now one chase view
    # per vehicle follows that vehicle's frame at ~120 m.
    three_d = sorted(k for k in config if k.startswith("3D!"))
    assert [config[k]["followTf"] for k in three_d] == list(VEHICLES)
    for k in three_d:
        assert config[k]["followMode"] in ("follow-pose", "follow-position")
        assert 60 <= config[k]["cameraState"]["distance"] <= 200
        assert set(config[k]["topics"]) == {"/scene", "/tf"}
    (log_id,) = [k for k in config if k.startswith("RosOut!")]
    assert config[log_id]["topicToRender"] == "/log"
    (raw_id,) = [k for k in config if k.startswith("RawMessages!")]
    assert config[raw_id]["topicPath"] == "/a1/state"
