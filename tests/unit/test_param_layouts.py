"""Weights and parameter files are checked against what the controller needs (issue 12, class 6).

The story: a weights file with 2 inputs crashed the run in a matrix product (a traceback), one
with 3 outputs flew with exit status 0 (the third output silently ignored), and a sliding-mode
file given to ``--controller fuzzy`` answered "missing key 'format'". Now a network must take the
RMNC's three error inputs and give its two outputs, with scales to match, and every file kind
coordland writes is recognised, so the wrong one says whose file it is.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from coordland.cli import main
from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.controllers.rmnc.network import (
    RoughNetConfig,
    init_raw,
    net_from_raw,
    save_weights,
)
from coordland.errors import InputError
from coordland.paths import REPO_ROOT

pytestmark = pytest.mark.unit

DATA = REPO_ROOT / "controllers" / "data"
FILES = {
    "smc": DATA / "smc_default.json",
    "fuzzy": DATA / "fuzzy_default.json",
    "rmnc": DATA / "rmnc_default.json",
    "bounds": REPO_ROOT / "tuning" / "data" / "smc_bounds.json",
}
#: (controller, flag) -> the kind of file it needs there
NEEDS = {
    ("smc", "params"): "smc",
    ("fuzzy", "params"): "fuzzy",
    ("rmnc", "weights"): "rmnc",
    ("rmnc-mimetic", "params"): "fuzzy",
    ("rmnc-mimetic", "weights"): "rmnc",
}
WHAT = {
    "smc": "sliding-mode parameter file",
    "fuzzy": "fuzzy rule base",
    "rmnc": "RMNC weights file",
    "bounds": "tuning bounds file",
    "mcap": "MCAP run log",
}


def one_line_error(controller: str, **files: Path) -> str:
    with pytest.raises(InputError) as info:
        controller_factory(controller, ControllerOptions(**files))
    text = str(info.value)
    assert "\n" not in text
    return text


@pytest.mark.parametrize(
    ("slot", "kind"),
    [(slot, kind) for slot, kind in itertools.product(NEEDS, FILES) if NEEDS[slot] != kind],
)
def test_another_controllers_file_is_named_as_such(slot: tuple[str, str], kind: str) -> None:
    controller, flag = slot
    text = one_line_error(controller, **{flag: FILES[kind]})
    assert f"this is a {WHAT[kind]}" in text or f"this is an {WHAT[kind]}" in text, text
    assert f"--{flag}" in text and controller in text


@pytest.mark.parametrize("slot", list(NEEDS))
def test_a_run_log_as_parameter_file(tmp_path: Path, slot: tuple[str, str]) -> None:
    log = tmp_path / "run.mcap"
    log.write_bytes(b"\x89MCAP0\r\n" + bytes(64))
    assert "MCAP run log" in one_line_error(slot[0], **{slot[1]: log})


@pytest.mark.parametrize("slot", list(NEEDS))
def test_the_right_file_loads(slot: tuple[str, str]) -> None:
    controller, flag = slot
    make = controller_factory(controller, ControllerOptions(**{flag: FILES[NEEDS[slot]]}))
    assert callable(make)


def weights(tmp_path: Path, n_inputs: int, n_hidden: int, n_outputs: int) -> Path:
    """A consistent weights file of another layout, as `coordland train` would write it."""
    config = RoughNetConfig(n_inputs=n_inputs, n_hidden=n_hidden, n_outputs=n_outputs)
    theta = init_raw(config, np.random.default_rng(3))
    net = net_from_raw(theta, config, np.ones(n_inputs), np.ones(n_outputs))
    return save_weights(net, tmp_path / f"w_{n_inputs}_{n_hidden}_{n_outputs}.json")


@pytest.mark.parametrize(
    ("layout", "words"),
    [
        ((2, 12, 2), "2 input(s)"),
        ((4, 12, 2), "4 input(s)"),
        ((1, 12, 2), "1 input(s)"),
        ((3, 12, 3), "3 output(s)"),
        ((3, 12, 1), "1 output(s)"),
        ((2, 5, 3), "2 input(s) and 3 output(s)"),
    ],
)
@pytest.mark.parametrize("controller", ["rmnc", "rmnc-mimetic"])
def test_network_of_another_layout(
    tmp_path: Path, layout: tuple[int, int, int], words: str, controller: str
) -> None:
    path = weights(tmp_path, *layout)
    text = one_line_error(controller, weights=path)
    assert words in text and "needs 3 inputs" in text and path.name in text


@pytest.mark.parametrize("hidden", [1, 5, 12, 20])
def test_any_hidden_size_with_the_right_inputs_and_outputs_loads(
    tmp_path: Path, hidden: int
) -> None:
    controller_factory("rmnc", ControllerOptions(weights=weights(tmp_path, 3, hidden, 2)))


def _edited(tmp_path: Path, edit: str) -> Path:
    doc = json.loads(FILES["rmnc"].read_text())
    arrays = doc["arrays"]
    if edit == "hidden_short":
        arrays["W_L"] = arrays["W_L"][:-1]
    elif edit == "layout_hidden":
        doc["layout"]["n_hidden"] += 1
    elif edit == "input_scale":
        doc["input_scale"] = doc["input_scale"][:2]
    elif edit == "output_scale":
        doc["output_scale"] = doc["output_scale"] + [1.0]
    elif edit == "layout_inputs":
        doc["layout"]["n_inputs"] = 2
    elif edit == "nan":
        arrays["W_U"][0][0] = "NaN"
    path = tmp_path / f"{edit}.json"
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.parametrize(
    "edit", ["hidden_short", "layout_hidden", "input_scale", "output_scale", "layout_inputs", "nan"]
)
def test_inconsistent_weights_files(tmp_path: Path, edit: str) -> None:
    path = _edited(tmp_path, edit)
    assert path.name in one_line_error("rmnc", weights=path)


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["tune", "--controller", "fuzzy", "--params", str(FILES["smc"])], "sliding-mode"),
        (["tune", "--controller", "smc", "--params", str(FILES["fuzzy"])], "fuzzy rule base"),
        (["tune", "--controller", "smc", "--bounds", str(FILES["rmnc"])], "RMNC weights"),
        (["tune", "--controller", "fuzzy", "--bounds", str(FILES["bounds"])],
         "is for controller 'smc'"),
        (["mc", "--runs", "1", "--controller", "fuzzy", "--params", str(FILES["smc"])],
         "sliding-mode"),
        (["run", "--controller", "rmnc", "--weights", str(FILES["fuzzy"])], "fuzzy rule base"),
    ],
)  # fmt: skip
def test_cli_names_the_other_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], words: str
) -> None:
    out = tmp_path / "out"
    code = main([*argv, "--out", str(out)])
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert code == 2 and len(err) == 1 and words in err[0], err
    assert not out.exists() or not any(out.iterdir())
