"""The compiled rough-network forward pass (controllers/rmnc/_rough.c) against numpy and torch.

``RoughNet.forward_one`` flies the kernel when it is built. It evaluates Eq. 8-9 from the same
folded float64 arrays as the numpy fast path; numpy's and torch's matrix products may sum in
another order (or fuse), and tanh is the C library's, so the paths agree to rounding, not to the
bit. Stated tolerance: |compiled - reference| <= 1e-12 times the output scale (degrees per
network output unit), against the numpy fast path, the numpy batch ``forward``, and the float64
torch forward of the trainer (``train.torch_forward``) on the raw parameters the net was built
from; for every activation and combination, several widths, inputs up to 3x the shipped input
box, and the two shipped weights files.
"""

from __future__ import annotations

import pickle
import sys

import numpy as np
import pytest
import torch

from coordland.controllers import compiled
from coordland.controllers.rmnc import network
from coordland.controllers.rmnc.controller import DEFAULT_WEIGHTS, RmncController, input_box
from coordland.controllers.rmnc.network import RoughNet, RoughNetConfig, load_weights, net_from_raw
from coordland.controllers.rmnc.train import torch_forward, torch_unflatten

pytestmark = pytest.mark.unit

REL_TOL = 1e-12  # of the output scale
IN_SCALE = np.array([6.0, 6.0, 30.0])
OUT_SCALE = np.array([20.0, 15.0])
SHIPPED = [DEFAULT_WEIGHTS, DEFAULT_WEIGHTS.with_name("rmnc_bare.json")]


def _x(n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-3.0, 3.0, (n, 3)) * IN_SCALE


def _one(net: RoughNet, x: np.ndarray) -> np.ndarray:
    return np.array([net.forward_one(*row) for row in x.tolist()])


def _assert_close(net: RoughNet, got: np.ndarray, ref: np.ndarray) -> None:
    diff = np.abs(got - ref) / net.output_scale
    assert diff.max() <= REL_TOL, f"largest difference {diff.max():.3g} of the output scale"


def test_this_build_has_the_compiled_kernel() -> None:
    assert network._kernel_module is not None, network._kernel_problem
    assert load_weights(DEFAULT_WEIGHTS).backend == "compiled"


@pytest.mark.parametrize("act", ["tanh", "sigmoid"])
@pytest.mark.parametrize("comb", ["average", "weighted"])
@pytest.mark.parametrize("hidden", [1, 10, 16])
def test_compiled_matches_numpy_and_torch(act: str, comb: str, hidden: int) -> None:
    cfg = RoughNetConfig(n_hidden=hidden, activation=act, combination=comb)  # type: ignore[arg-type]
    theta = np.random.default_rng(hidden).normal(0.0, 1.0, cfg.n_params)
    net = net_from_raw(theta, cfg, IN_SCALE, OUT_SCALE)
    assert net.backend == "compiled"
    x = _x(400, seed=hidden)
    got = _one(net, x)
    _assert_close(net, got, np.array([net.forward_one_numpy(*row) for row in x]))
    _assert_close(net, got, net.forward(x))
    with torch.no_grad():
        y_t = torch_forward(
            torch_unflatten(torch.as_tensor(theta), cfg),
            torch.as_tensor(x),
            cfg,
            input_scale=torch.as_tensor(IN_SCALE),
            output_scale=torch.as_tensor(OUT_SCALE),
        ).numpy()
    _assert_close(net, got, y_t)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_weights_fly_the_same_network(path) -> None:  # type: ignore[no-untyped-def]
    net = load_weights(path)
    x = _x(2000, seed=5)
    _assert_close(net, _one(net, x), net.forward(x))
    # the weights hash the run metadata records does not see the kernel
    ctl = RmncController(net, weights_file=str(path))
    assert ctl.identity()["weights_sha256"] == net.weights_sha256()
    assert input_box(net) is not None


def test_compiled_is_deterministic_and_picklable() -> None:
    net = load_weights(DEFAULT_WEIGHTS)
    first = net.forward_one(0.4, -0.3, 5.0)
    net.forward_one(-3.0, 2.0, 20.0)
    assert net.forward_one(0.4, -0.3, 5.0) == first
    again = pickle.loads(pickle.dumps(net))
    assert again.backend == "compiled" and again.forward_one(0.4, -0.3, 5.0) == first
    assert again.weights_sha256() == net.weights_sha256()
    assert net.forward_one(1, 0, 2) == net.forward_one(1.0, 0.0, 2.0)
    with pytest.raises(TypeError):
        net.forward_one("1", 0.0, 0.0)  # type: ignore[arg-type]


def test_without_the_kernel_numpy_flies_with_one_warning(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(network, "_kernel_module", None)
    monkeypatch.setattr(network, "_kernel_problem", "not built (test)")
    monkeypatch.setattr(compiled, "_warned", set())
    with pytest.warns(RuntimeWarning, match=r"rough-network kernel is not built \(test\)"):
        net = load_weights(DEFAULT_WEIGHTS)
    assert net.backend == "numpy"
    assert net.forward_one(0.4, -0.3, 5.0) == net.forward_one_numpy(0.4, -0.3, 5.0)


def test_a_stale_build_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    class Old:
        KERNEL_VERSION = 0

    monkeypatch.setitem(sys.modules, "coordland.controllers.rmnc._rough", Old)
    module, problem = compiled.load("coordland.controllers.rmnc._rough", 1)
    assert module is None and "stale build" in problem


def test_the_clip_to_the_teachers_box_is_inside_the_kernel() -> None:
    net = load_weights(DEFAULT_WEIGHTS)
    box = input_box(net)
    assert box is not None
    ctl = RmncController(net)
    fallback = net.clipped_forward_one(box)
    x = _x(300, seed=9)  # up to 3x the box: most rows clip at least one input
    clipped = [
        tuple(min(max(v, lo), hi) for v, (lo, hi) in zip(row, box, strict=True))
        for row in x.tolist()
    ]
    expect = [net.forward_one(*row) for row in clipped]
    assert [ctl._map(*row) for row in x.tolist()] == expect
    assert [fallback(*row) for row in x.tolist()] == expect
    assert net.clipped_forward_one(None)(*x[0]) == net.forward_one(*x[0])


def test_numpy_clip_fallback(monkeypatch: pytest.MonkeyPatch) -> None:
    net = load_weights(DEFAULT_WEIGHTS)
    box = input_box(net)
    assert box is not None
    monkeypatch.setattr(RoughNet, "_make_kernel", lambda self, box=None: None)
    f = net.clipped_forward_one(box)
    (a0, a1), (g0, g1), (h0, h1) = box
    assert f(1e3, -1e3, 0.5) == net.forward_one_numpy(a1, g0, 0.5)


@pytest.mark.parametrize("comb", ["average", "weighted"])
def test_forward_from_raw_is_the_nets_forward_bit_for_bit(comb: str) -> None:
    # the online learner's per-round shortcut: no RoughNet built, same kernel, same bits
    cfg = RoughNetConfig(n_hidden=7, combination=comb)  # type: ignore[arg-type]
    theta = np.random.default_rng(4).normal(0.0, 1.0, cfg.n_params)
    f = network.forward_one_from_raw(theta, cfg, IN_SCALE, OUT_SCALE)
    assert f is not None
    net = net_from_raw(theta, cfg, IN_SCALE, OUT_SCALE)
    x = _x(200, seed=1).tolist()
    assert [f(*row) for row in x] == [net.forward_one(*row) for row in x]
