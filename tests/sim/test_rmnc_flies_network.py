"""``rmnc`` flies the trained network, not its fuzzy teacher, and the log says which weights flew.

Story: the review of issue 8 found no evidence that ``--controller rmnc`` flew the network (it
reproduced its teacher to within 1 % on every figure, and nothing showed the fuzzy engine was
idle), and a default-weights run recorded no weights at all in its metadata.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from coordland.controllers.fuzzy.engine import MamdaniEngine, load_default_spec
from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.controllers.rmnc.controller import DEFAULT_WEIGHTS, input_box
from coordland.controllers.rmnc.network import load_weights
from coordland.log.reader import read_run, read_topic
from coordland.paths import REPO_ROOT
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import load_scenario, resolve_scenario_path

pytestmark = pytest.mark.sim


def _no_teacher(*args: object, **kwargs: object) -> None:
    raise AssertionError("the fuzzy engine was built or evaluated in rmnc mode")


def test_rmnc_flies_the_network_and_differs_from_the_teacher(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scripts = REPO_ROOT / "scripts"
    scenario = load_scenario(resolve_scenario_path(None, scripts), scripts)
    make = controller_factory("rmnc", ControllerOptions())
    path = tmp_path / "rmnc.mcap"
    with monkeypatch.context() as m:  # any use of the teacher's engine fails the run
        for attr in ("__init__", "evaluate_one", "evaluate", "activations"):
            m.setattr(MamdaniEngine, attr, _no_teacher)
        run_scenario(scenario, make, "rmnc", RunOptions(path, seed=2, duration_s=40.0))
    net = load_weights(DEFAULT_WEIGHTS)
    box = input_box(net)
    assert box is not None
    frame = read_topic(path, "/a3/controller")
    frame = frame[~frame["on_ground"].astype(bool)]
    x = frame[["e_alpha_deg", "e_gamma_deg", "e_hdot_fps"]].to_numpy()
    logged = frame[["u_tvc_deg", "u_elevator_deg"]].to_numpy()
    lo, hi = np.array(box).T
    flown = np.array([net.forward_one(*row) for row in np.clip(x, lo, hi)])
    np.testing.assert_array_equal(logged, flown)  # bit for bit: the network's outputs
    teacher = MamdaniEngine(load_default_spec()).evaluate(x)
    diff = np.sqrt(np.mean((logged - teacher) ** 2, axis=0))
    # measured over a whole calm flight (docs/rmnc.md): 0.005..0.016 deg RMS per output; non-zero,
    # and small against the ±20 deg range
    assert np.all(diff > 1e-5), diff
    assert np.all(diff < 0.5), diff
    identity = json.loads(read_run(path).metadata["controller_identity"])
    assert identity["weights_sha256"] == net.weights_sha256()
    # relative to the repository: the same flight from another checkout gives the same log
    assert identity["weights_file"] == "controllers/data/rmnc_default.json"
    assert DEFAULT_WEIGHTS.samefile(REPO_ROOT / identity["weights_file"])
    assert identity["augmentation"] == list(load_default_spec().augmentation.enabled)  # type: ignore[union-attr]
