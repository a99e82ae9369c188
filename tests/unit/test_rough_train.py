"""Tests of the Levenberg-Marquardt trainer (Eq. 10) and the torch forward pass.

Oracles: torch (float64) for the numpy forward pass; the fuzzy teacher of controllers/fuzzy/engine.py
(written separately) for one fit. The synthetic teacher is a smooth tanh/sin combination of the
three inputs with outputs of roughly fuzzy-controller size (tens of degrees).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
import torch

from coordland.controllers.rmnc.network import (
    RoughNetConfig,
    init_raw,
    load_weights,
    net_from_raw,
    save_weights,
)
from coordland.controllers.rmnc.train import (
    plot_training,
    torch_forward,
    torch_unflatten,
    train_lm,
)
from coordland.errors import InputError

IN_SCALE = np.array([6.0, 6.0, 30.0])


def synthetic(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Smooth fuzzy-like teacher: inputs uniform over (+-6 deg, +-6 deg, +-30 ft/s)."""
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, (n, 3))
    a, b, c = u.T
    y = np.stack(
        [
            15.0 * np.tanh(1.5 * a - 0.8 * c) + 3.0 * np.sin(2.0 * b),
            -12.0 * np.tanh(a + 0.7 * b) * np.cos(c) + 4.0 * np.tanh(3.0 * c),
        ],
        axis=1,
    )
    return u * IN_SCALE, y


@pytest.mark.unit
@pytest.mark.parametrize("comb", ["average", "weighted"])
@pytest.mark.parametrize("act", ["tanh", "sigmoid"])
def test_numpy_equals_torch(comb: str, act: str) -> None:
    cfg = RoughNetConfig(n_hidden=11, activation=act, combination=comb)  # type: ignore[arg-type]
    rng = np.random.default_rng(42)
    for _ in range(3):
        theta = rng.normal(0.0, 1.5, cfg.n_params)
        in_s, out_s = rng.uniform(0.5, 30.0, 3), rng.uniform(1.0, 20.0, 2)
        x = rng.normal(0.0, 1.0, (200, 3)) * in_s * 2
        y_np = net_from_raw(theta, cfg, in_s, out_s).forward(x)
        y_t = torch_forward(
            torch_unflatten(torch.as_tensor(theta), cfg),
            torch.as_tensor(x),
            cfg,
            input_scale=torch.as_tensor(in_s),
            output_scale=torch.as_tensor(out_s),
        )
        assert y_t.dtype == torch.float64
        np.testing.assert_allclose(y_np, y_t.numpy(), rtol=0, atol=1e-10)


def _small_fit(seed: int = 1, comb: str = "average", epochs: int = 60):
    x, y = synthetic(1500, seed=11)
    cfg = RoughNetConfig(n_hidden=10, combination=comb)  # type: ignore[arg-type]
    return train_lm(x, y, cfg, epochs=epochs, seed=seed, input_scale=IN_SCALE), x, y


@pytest.mark.unit
def test_reaches_two_percent_target_and_lm_is_monotone() -> None:
    # No wall-time assertion: it failed at 187 s on a loaded 2-core machine (speed lives in
    # benchmarks/bench_rough.py, never in a timed test).
    res, x, y = _small_fit(epochs=150)
    # held-out RMS per output <= 2 % of that output's range (measured 0.05 %)
    assert np.all(res.holdout_rms_frac <= 0.02), res.holdout_rms_frac
    assert np.all(res.output_range > 20.0)
    # independent check of the reported figure on the held-out samples
    err = res.net.forward(x) - y
    ho = res.holdout_mask
    np.testing.assert_allclose(np.sqrt(np.mean(err[ho] ** 2, axis=0)), res.holdout_rms, rtol=1e-12)
    # Eq. 10 with adaptive mu: training loss falls at every accepted step
    accepted = [r.train_mse for r in res.history if r.accepted]
    assert len(accepted) >= 10
    assert all(b < a for a, b in zip(accepted, accepted[1:], strict=False))
    assert accepted[-1] < 1e-2 * accepted[0]
    assert res.stop_reason in ("epochs", "early_stop", "mu_max")


@pytest.mark.unit
@pytest.mark.parametrize("comb", ["average", "weighted"])
def test_upper_not_below_lower_after_training(comb: str) -> None:
    res, _, _ = _small_fit(comb=comb, epochs=15)
    p = res.net.params
    assert np.all(p["W_U"] >= p["W_L"]) and np.all(p["b_U"] >= p["b_L"])
    assert np.any(p["W_U"] > p["W_L"])  # a genuine interval, not collapsed everywhere
    if comb == "weighted":
        assert np.all((p["beta"] >= 0) & (p["beta"] <= 1))
        assert np.any(np.abs(p["beta"] - 0.5) > 1e-6)  # beta was trained


@pytest.mark.unit
def test_deterministic_for_a_seed() -> None:
    a, _, _ = _small_fit(seed=3, epochs=12)
    b, _, _ = _small_fit(seed=3, epochs=12)
    c, _, _ = _small_fit(seed=4, epochs=12)
    assert np.array_equal(a.theta, b.theta)
    assert [r.train_mse for r in a.history] == [r.train_mse for r in b.history]
    assert not np.array_equal(a.theta, c.theta)


@pytest.mark.unit
def test_jacobian_subset_used_for_large_sets() -> None:
    x, y = synthetic(3000, seed=2)
    res = train_lm(x, y, RoughNetConfig(n_hidden=6), epochs=5, seed=0, jacobian_max_samples=500)
    assert {r.jacobian_samples for r in res.history} == {500}
    accepted = [r.train_mse for r in res.history if r.accepted]
    assert all(b < a for a, b in zip(accepted, accepted[1:], strict=False))
    full = train_lm(x[:400], y[:400], RoughNetConfig(n_hidden=6), epochs=2, seed=0)
    assert {r.jacobian_samples for r in full.history} == {320}  # 80 % of 400, all of them


@pytest.mark.unit
def test_metadata_and_weights_file(tmp_path: Path) -> None:
    x, y = synthetic(600, seed=5)
    src = tmp_path / "teacher.csv"
    src.write_text("fake data source\n")
    res = train_lm(
        x,
        y,
        RoughNetConfig(n_hidden=5),
        epochs=4,
        seed=9,
        data_sources=[src],
        command="coordland train x",
    )
    m = res.net.metadata
    assert m["data_sources"] == [
        {"path": str(src), "sha256": hashlib.sha256(src.read_bytes()).hexdigest()}
    ]
    assert m["n_samples"] == 600 and m["n_holdout"] == 120 and m["seed"] == 9
    assert m["created_by"] == "coordland train x"
    assert m["epochs_run"] == len(res.history)
    assert m["final_mu"] == res.final_mu
    assert m["holdout_rms"] == res.holdout_rms.tolist()
    assert set(m["versions"]) >= {"numpy", "torch", "python"}  # type: ignore[arg-type]
    back = load_weights(
        save_weights(res.net, tmp_path / "w.json"), expect=RoughNetConfig(n_hidden=5)
    )
    assert back.metadata == m
    assert np.array_equal(back.forward(x), res.net.forward(x))
    with pytest.raises(InputError, match="cannot read training data source"):
        train_lm(
            x, y, RoughNetConfig(n_hidden=5), epochs=1, seed=0, data_sources=[tmp_path / "nope"]
        )


@pytest.mark.unit
def test_plot_training_writes_png(tmp_path: Path) -> None:
    import matplotlib.image

    res, _, _ = _small_fit(epochs=5)
    before = matplotlib.get_backend()
    out = plot_training(res, tmp_path / "fit.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = matplotlib.image.imread(out)
    assert img.shape[0] > 500 and img.shape[1] > 500
    assert matplotlib.get_backend() == before  # no global backend change


@pytest.mark.unit
@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"epochs": 0}, "epochs"),
        ({"mu0": 0.0}, "mu0"),
        ({"mu_inc": 1.0}, "mu_inc"),
        ({"mu_dec": 1.0}, "mu_dec"),
        ({"eta": 1.5}, "eta"),
        ({"holdout_fraction": 0.0}, "holdout_fraction"),
        ({"input_scale": np.array([1.0, 0.0, 1.0])}, "input_scale"),
        ({"theta0": np.zeros(3)}, "theta0"),
    ],
)
def test_bad_arguments(kwargs: dict[str, object], needle: str) -> None:
    x, y = synthetic(50, seed=0)
    args: dict[str, object] = {"epochs": 2, "seed": 0, **kwargs}
    with pytest.raises(InputError, match=needle):
        train_lm(x, y, RoughNetConfig(n_hidden=3), **args)  # type: ignore[arg-type]


@pytest.mark.unit
def test_bad_data() -> None:
    x, y = synthetic(50, seed=0)
    cfg = RoughNetConfig(n_hidden=3)
    with pytest.raises(InputError, match="training inputs"):
        train_lm(x[:, :2], y, cfg, epochs=1, seed=0)
    with pytest.raises(InputError, match="training targets"):
        train_lm(x, y[:-1], cfg, epochs=1, seed=0)
    y2 = y.copy()
    y2[3, 1] = np.inf
    with pytest.raises(InputError, match="non-finite"):
        train_lm(x, y2, cfg, epochs=1, seed=0)


@pytest.mark.unit
def test_warm_start_continues_from_theta0() -> None:
    x, y = synthetic(800, seed=6)
    cfg = RoughNetConfig(n_hidden=6)
    first = train_lm(x, y, cfg, epochs=10, seed=1, input_scale=IN_SCALE)
    again = train_lm(x, y, cfg, epochs=1, seed=1, input_scale=IN_SCALE, theta0=first.theta,
                     output_scale=first.net.output_scale)  # fmt: skip
    assert again.history[0].train_mse <= first.history[-1].train_mse
    assert not np.array_equal(init_raw(cfg, np.random.default_rng(1)), again.theta)


@pytest.mark.unit
def test_fits_the_fuzzy_teacher() -> None:
    import dataclasses

    from coordland.controllers.fuzzy.engine import MamdaniEngine, load_default_spec
    from coordland.controllers.fuzzy.spec import Scaling

    # the rule-base surface itself (unit gains) on its universes
    eng = MamdaniEngine(dataclasses.replace(load_default_spec(), scaling=Scaling()))
    x = np.random.default_rng(8).uniform(-1.0, 1.0, (1500, 3)) * IN_SCALE
    y = eng.evaluate(x)
    res = train_lm(x, y, RoughNetConfig(n_hidden=12), epochs=80, seed=2, input_scale=IN_SCALE)
    # this fit measured 0.83 % and 0.55 % of range (20k samples, H = 16: 1.05 %, 0.63 %)
    assert np.all(res.holdout_rms_frac <= 0.02), res.holdout_rms_frac
