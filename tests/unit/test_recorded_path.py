"""The run metadata names the R-MNC weights file relative to the repository.

Regression: ``controller_identity`` held the absolute path of the shipped weights
(``/home/x/coordland/controllers/data/rmnc_default.json``), so the same rmnc flight from two
checkouts gave logs that differed in that one field, against the rule that the same scenario,
parameters and seed give byte-identical logs.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from coordland.controllers.registry import ControllerOptions, controller_factory, recorded_path
from coordland.controllers.rmnc.controller import DEFAULT_WEIGHTS
from coordland.paths import REPO_ROOT

pytestmark = pytest.mark.unit


def test_shipped_file_is_recorded_relative_to_the_repository() -> None:
    assert recorded_path(DEFAULT_WEIGHTS) == "controllers/data/rmnc_default.json"
    # however it was spelled on the command line
    spelled = REPO_ROOT / "controllers" / ".." / "controllers" / "data" / "rmnc_default.json"
    assert recorded_path(spelled) == "controllers/data/rmnc_default.json"


def test_a_file_outside_the_repository_is_recorded_as_given(tmp_path: Path) -> None:
    outside = tmp_path / "net.json"
    assert recorded_path(outside) == str(outside)


def test_the_default_rmnc_records_the_relative_name() -> None:
    controller = controller_factory("rmnc", ControllerOptions())()
    assert controller.identity()["weights_file"] == "controllers/data/rmnc_default.json"  # type: ignore[attr-defined]
