"""Tests of the numpy rough network (Eq. 8-9), its parametrisation and its weights file.

The forward pass is checked against a literal transcription of Eq. 8-9 written here (with the
max/min pair of Eq. 9 kept), and against torch in test_rough_train.py.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from coordland.controllers.rmnc.network import (
    RoughNet,
    RoughNetConfig,
    explicit_from_raw,
    init_raw,
    load_weights,
    net_from_raw,
    raw_from_explicit,
    save_weights,
)
from coordland.errors import InputError

IN_SCALE = np.array([6.0, 6.0, 30.0])
OUT_SCALE = np.array([20.0, 20.0])


def _net(comb: str = "average", act: str = "tanh", hidden: int = 6, seed: int = 1) -> RoughNet:
    cfg = RoughNetConfig(n_hidden=hidden, activation=act, combination=comb)  # type: ignore[arg-type]
    theta = np.random.default_rng(seed).normal(0.0, 1.0, cfg.n_params)
    return net_from_raw(theta, cfg, IN_SCALE, OUT_SCALE, {"note": "test"})


def _eq9_literal(net: RoughNet, x: np.ndarray) -> np.ndarray:
    """Eq. 8-9 as printed, neuron by neuron, with o_U = max and o_L = min."""
    p, cfg = net.params, net.config
    f = np.tanh if cfg.activation == "tanh" else (lambda z: 1.0 / (1.0 + np.exp(-z)))
    out = np.zeros((x.shape[0], cfg.n_outputs))
    for n, row in enumerate(x / net.input_scale):
        o1 = np.zeros(cfg.n_hidden)
        for j in range(cfg.n_hidden):
            net_u = sum(p["W_U"][j, i] * row[i] for i in range(cfg.n_inputs)) + p["b_U"][j]
            net_l = sum(p["W_L"][j, i] * row[i] for i in range(cfg.n_inputs)) + p["b_L"][j]
            o_u = max(f(net_l), f(net_u))
            o_l = min(f(net_l), f(net_u))
            if cfg.combination == "average":
                o1[j] = (o_u + o_l) / 2
            else:
                o1[j] = p["beta"][j] * o_u + (1 - p["beta"][j]) * o_l
        out[n] = (p["W2"] @ o1 + p["b2"]) * net.output_scale
    return out


@pytest.mark.unit
@pytest.mark.parametrize("comb", ["average", "weighted"])
@pytest.mark.parametrize("act", ["tanh", "sigmoid"])
def test_forward_matches_literal_eq9_and_fast_path(comb: str, act: str) -> None:
    net = _net(comb, act)
    x = np.random.default_rng(7).normal(0.0, 1.0, (40, 3)) * IN_SCALE
    y = net.forward(x)
    assert y.shape == (40, 2)
    np.testing.assert_allclose(y, _eq9_literal(net, x), rtol=0, atol=1e-12)
    fast = np.array([net.forward_one(*row) for row in x])
    np.testing.assert_allclose(fast, y, rtol=0, atol=1e-12)


@pytest.mark.unit
def test_weighted_with_beta_half_equals_average() -> None:
    # beta = 1/2 (b_beta = 0) reduces the weighted combination to the paper's average
    cfg_w = RoughNetConfig(n_hidden=5, combination="weighted")
    cfg_a = RoughNetConfig(n_hidden=5, combination="average")
    theta_w = init_raw(cfg_w, np.random.default_rng(3))
    p = explicit_from_raw(theta_w, cfg_w)
    assert np.all(p["beta"] == 0.5)
    p_a = {k: v for k, v in p.items() if k != "beta"}
    net_w = RoughNet(cfg_w, p, IN_SCALE, OUT_SCALE)
    net_a = RoughNet(cfg_a, p_a, IN_SCALE, OUT_SCALE)
    x = np.random.default_rng(4).normal(0.0, 3.0, (30, 3))
    np.testing.assert_allclose(net_w.forward(x), net_a.forward(x), rtol=0, atol=1e-13)
    # while beta != 1/2 makes the ordered pair matter
    p2 = dict(p, beta=np.full(5, 0.9))
    assert (
        np.max(np.abs(RoughNet(cfg_w, p2, IN_SCALE, OUT_SCALE).forward(x) - net_a.forward(x)))
        > 1e-3
    )


@pytest.mark.unit
@pytest.mark.parametrize("comb", ["average", "weighted"])
def test_upper_not_below_lower_by_construction(comb: str) -> None:
    cfg = RoughNetConfig(n_hidden=20, combination=comb)  # type: ignore[arg-type]
    theta = np.random.default_rng(0).normal(0.0, 30.0, cfg.n_params)  # wild raw values
    p = explicit_from_raw(theta, cfg)
    assert np.all(p["W_U"] >= p["W_L"]) and np.all(p["b_U"] >= p["b_L"])
    if comb == "weighted":
        assert np.all((p["beta"] >= 0) & (p["beta"] <= 1))


@pytest.mark.unit
@pytest.mark.parametrize("comb", ["average", "weighted"])
def test_raw_explicit_round_trip(comb: str) -> None:
    cfg = RoughNetConfig(n_hidden=7, combination=comb)  # type: ignore[arg-type]
    theta = np.random.default_rng(5).normal(0.0, 1.0, cfg.n_params)
    back = raw_from_explicit(explicit_from_raw(theta, cfg), cfg)
    np.testing.assert_allclose(back, theta, rtol=0, atol=1e-9)


@pytest.mark.unit
@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"activation": "relu"}, "('tanh', 'sigmoid')"),
        ({"combination": "mean"}, "('average', 'weighted')"),
        ({"n_hidden": 0}, "n_hidden"),
        ({"n_inputs": 2.5}, "n_inputs"),
    ],
)
def test_config_validation_lists_valid_values(kwargs: dict[str, object], needle: str) -> None:
    with pytest.raises(InputError) as exc:
        RoughNetConfig(**kwargs)  # type: ignore[arg-type]
    assert needle in str(exc.value)


@pytest.mark.unit
@pytest.mark.parametrize("comb", ["average", "weighted"])
def test_weights_round_trip_is_exact(tmp_path: Path, comb: str) -> None:
    net = _net(comb, "sigmoid", hidden=9)
    path = save_weights(net, tmp_path / "w.json")
    back = load_weights(path, expect=net.config)
    assert back.config == net.config
    for k, v in net.params.items():
        assert np.array_equal(back.params[k], v), k
    assert np.array_equal(back.input_scale, net.input_scale)
    assert np.array_equal(back.output_scale, net.output_scale)
    assert back.metadata == {"note": "test"}
    x = np.random.default_rng(2).normal(0.0, 5.0, (20, 3))
    assert np.array_equal(back.forward(x), net.forward(x))
    assert not (tmp_path / "w.json.partial").exists()


def _doc(tmp_path: Path, comb: str = "average") -> tuple[Path, dict]:
    path = save_weights(_net(comb), tmp_path / "w.json")
    return path, json.loads(path.read_text())


def _write(path: Path, doc: object) -> Path:
    path.write_text(json.dumps(doc))
    return path


@pytest.mark.unit
def test_wrong_shape_names_file_and_array(tmp_path: Path) -> None:
    path, doc = _doc(tmp_path)
    doc["arrays"]["W_U"] = doc["arrays"]["W_U"][:-1]
    with pytest.raises(InputError) as exc:
        load_weights(_write(path, doc))
    msg = str(exc.value)
    assert str(path) in msg and "'W_U'" in msg and "(5, 3)" in msg and "(6, 3)" in msg


@pytest.mark.unit
def test_other_layout_rejected_by_expect(tmp_path: Path) -> None:
    path, _ = _doc(tmp_path)
    with pytest.raises(InputError, match="does not match the required") as exc:
        load_weights(path, expect=RoughNetConfig(n_hidden=12))
    assert str(path) in str(exc.value)
    with pytest.raises(InputError, match="does not match"):
        load_weights(path, expect=RoughNetConfig(n_hidden=6, combination="weighted"))
    assert load_weights(path, expect=RoughNetConfig(n_hidden=6)).config.n_hidden == 6


@pytest.mark.unit
def test_arrays_of_another_layout_rejected(tmp_path: Path) -> None:
    # a "weighted" file whose layout says "average": the extra beta is reported
    path, doc = _doc(tmp_path, "weighted")
    doc["layout"]["combination"] = "average"
    with pytest.raises(InputError, match=r"unexpected array\(s\) \['beta'\]"):
        load_weights(_write(path, doc))
    # an "average" file whose layout says "weighted": beta is missing
    path, doc = _doc(tmp_path, "average")
    doc["layout"]["combination"] = "weighted"
    with pytest.raises(InputError, match=r"\['beta'\] missing"):
        load_weights(_write(path, doc))
    # layout grown by one hidden unit: every hidden array has the wrong shape
    path, doc = _doc(tmp_path)
    doc["layout"]["n_hidden"] = 7
    with pytest.raises(InputError, match="has shape"):
        load_weights(_write(path, doc))


@pytest.mark.unit
@pytest.mark.parametrize("name", ["W_L", "b2", "W2"])
def test_missing_array(tmp_path: Path, name: str) -> None:
    path, doc = _doc(tmp_path)
    del doc["arrays"][name]
    with pytest.raises(InputError, match=rf"\['{name}'\] missing") as exc:
        load_weights(_write(path, doc))
    assert str(path) in str(exc.value)


@pytest.mark.unit
def test_non_finite_rejected(tmp_path: Path) -> None:
    path, doc = _doc(tmp_path)
    doc["arrays"]["W2"][1][2] = float("nan")
    path.write_text(json.dumps(doc))  # Python's json writes NaN
    with pytest.raises(InputError, match="'W2' has non-finite"):
        load_weights(path)
    path, doc = _doc(tmp_path)
    doc["input_scale"][0] = 0.0
    with pytest.raises(InputError, match="input_scale must be finite and > 0"):
        load_weights(_write(path, doc))
    path, doc = _doc(tmp_path)
    doc["arrays"]["b_L"][0] = "x"
    with pytest.raises(InputError, match="not a numeric array"):
        load_weights(_write(path, doc))


@pytest.mark.unit
def test_upper_below_lower_in_file_rejected(tmp_path: Path) -> None:
    path, doc = _doc(tmp_path)
    doc["arrays"]["W_U"][0][0] = doc["arrays"]["W_L"][0][0] - 0.1
    with pytest.raises(InputError, match="W_U < W_L"):
        load_weights(_write(path, doc))


@pytest.mark.unit
def test_not_a_weights_file(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read"):
        load_weights(tmp_path / "missing.json")
    garbage = tmp_path / "g.json"
    garbage.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff")
    with pytest.raises(InputError, match=r"cannot read|not a weights file") as exc:
        load_weights(garbage)
    assert str(garbage) in str(exc.value)
    text = tmp_path / "t.json"
    text.write_text("hello")
    with pytest.raises(InputError, match="invalid JSON"):
        load_weights(text)
    with pytest.raises(InputError, match="not a weights file"):
        load_weights(_write(tmp_path / "o.json", {"layout": {}}))
    with pytest.raises(InputError, match="not a weights file"):
        load_weights(_write(tmp_path / "l.json", [1, 2, 3]))
    path, doc = _doc(tmp_path)
    del doc["layout"]
    with pytest.raises(InputError, match="'layout' missing"):
        load_weights(_write(path, doc))
    path, doc = _doc(tmp_path)
    doc["layout"]["activation"] = "relu"
    with pytest.raises(InputError, match="tanh"):
        load_weights(_write(path, doc))


@pytest.mark.unit
def test_forward_input_shape_checked() -> None:
    with pytest.raises(InputError, match=r"needs \(n, 3\)"):
        _net().forward(np.zeros((4, 2)))
