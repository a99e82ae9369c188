"""The online learner's Jacobian, written in place (issue 11), equals the block-by-block
concatenation it replaced bit for bit, for every layout: the speed-up changed no number."""

from __future__ import annotations

import numpy as np
import pytest

from coordland.controllers.rmnc import network
from coordland.controllers.rmnc.mimetic import (
    forward_jacobian,
    forward_jacobian_t,
    normal_equations,
    normal_equations_compiled,
)
from coordland.controllers.rmnc.network import RoughNetConfig, init_raw, unflatten

pytestmark = pytest.mark.unit


def concatenated_jacobian(theta: np.ndarray, xn: np.ndarray, config: RoughNetConfig) -> np.ndarray:
    """The formula as first written: each parameter block built, then np.concatenate."""
    raw = unflatten(theta, config)
    m, n_o = xn.shape[0], config.n_outputs
    sig_dw = 0.5 * (1.0 + np.tanh(0.5 * raw["D_W"]))
    sig_db = 0.5 * (1.0 + np.tanh(0.5 * raw["D_b"]))
    nu = xn @ (raw["W_L"] + np.logaddexp(0.0, raw["D_W"])).T + (
        raw["b_L"] + np.logaddexp(0.0, raw["D_b"])
    )
    nl = xn @ raw["W_L"].T + raw["b_L"]
    if config.activation == "tanh":
        fu, fl = np.tanh(nu), np.tanh(nl)
        du, dl = 1.0 - fu * fu, 1.0 - fl * fl
    else:
        fu, fl = 0.5 * (1.0 + np.tanh(0.5 * nu)), 0.5 * (1.0 + np.tanh(0.5 * nl))
        du, dl = fu * (1.0 - fu), fl * (1.0 - fl)
    dh_beta = None
    if config.combination == "average":
        h, gu, gl = 0.5 * (fu + fl), 0.5 * du, 0.5 * dl
    else:
        beta = 0.5 * (1.0 + np.tanh(0.5 * raw["b_beta"]))
        upper_is_u = fu >= fl
        hi, lo = np.where(upper_is_u, fu, fl), np.where(upper_is_u, fl, fu)
        h = beta * hi + (1.0 - beta) * lo
        cu = np.where(upper_is_u, beta, 1.0 - beta)
        gu, gl = cu * du, (1.0 - cu) * dl
        dh_beta = (hi - lo) * (beta * (1.0 - beta))
    w2 = raw["W2"]
    a_sum = (gu + gl)[:, None, :] * w2[None, :, :]
    a_up = gu[:, None, :] * w2[None, :, :]
    blocks = [
        (a_sum[..., None] * xn[:, None, None, :]).reshape(m, n_o, -1),
        (a_up[..., None] * (sig_dw[None, None] * xn[:, None, None, :])).reshape(m, n_o, -1),
        a_sum,
        a_up * sig_db,
    ]
    if dh_beta is not None:
        blocks.append(dh_beta[:, None, :] * w2[None, :, :])
    eye = np.eye(n_o)
    blocks.append((eye[None, :, :, None] * h[:, None, None, :]).reshape(m, n_o, -1))
    blocks.append(np.broadcast_to(eye, (m, n_o, n_o)))
    return np.concatenate(blocks, axis=2).reshape(m * n_o, -1)


@pytest.mark.parametrize("combination", ["average", "weighted"])
@pytest.mark.parametrize("activation", ["tanh", "sigmoid"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_in_place_jacobian_is_the_concatenated_one_bit_for_bit(
    combination: str, activation: str, seed: int
) -> None:
    config = RoughNetConfig(n_hidden=5 + seed, activation=activation, combination=combination)  # type: ignore[arg-type]
    rng = np.random.default_rng(seed)
    theta = init_raw(config, rng) * (1.0 + seed)
    xn = rng.normal(size=(37 + seed, config.n_inputs))
    _, jac = forward_jacobian(theta, xn, config)
    ref = concatenated_jacobian(theta, xn, config)
    assert jac.shape == ref.shape and jac.flags["C_CONTIGUOUS"]
    assert np.array_equal(jac, ref)
    assert np.array_equal(np.signbit(jac), np.signbit(ref))  # even the zeros' signs


@pytest.mark.parametrize("combination", ["average", "weighted"])
@pytest.mark.parametrize("activation", ["tanh", "sigmoid"])
def test_transposed_jacobian_is_the_same_entries_and_gives_the_same_normal_equations(
    combination: str, activation: str
) -> None:
    """The LM update builds J transposed with output-major columns (issue 11: the sample axis
    innermost made the Jacobian ~3x cheaper) and forms J'J as np.dot(jt, jt.T) (one BLAS
    syrk). The entries must be the sample-major ones permuted, bit for bit, and the normal
    equations those of jac.T @ jac up to rounding: a wrong permutation (outputs and samples
    interleaved the other way) would pair residuals with the wrong rows and change J'e."""
    config = RoughNetConfig(n_hidden=6, activation=activation, combination=combination)  # type: ignore[arg-type]
    rng = np.random.default_rng(11)
    theta = init_raw(config, rng) * 2.0
    xn = rng.normal(size=(53, config.n_inputs))
    y, jt = forward_jacobian_t(theta, xn, config)
    y2, jac = forward_jacobian(theta, xn, config)
    m, n_o = xn.shape[0], config.n_outputs
    assert np.array_equal(y, y2)
    assert jt.shape == (config.n_params, n_o * m)
    assert np.array_equal(jt.reshape(-1, n_o, m).transpose(2, 1, 0).reshape(m * n_o, -1), jac)
    e_sample_major = rng.normal(size=(m, n_o))
    jtj = np.dot(jt, jt.T)
    assert np.array_equal(jtj, jtj.T)
    ref = jac.T @ jac
    np.testing.assert_allclose(jtj, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(
        jt @ e_sample_major.T.reshape(-1),
        jac.T @ e_sample_major.reshape(-1),
        rtol=1e-12,
        atol=1e-12,
    )


@pytest.mark.parametrize("combination", ["average", "weighted"])
@pytest.mark.parametrize("activation", ["tanh", "sigmoid"])
@pytest.mark.parametrize(("n_hidden", "m"), [(1, 5), (6, 53), (10, 800)])
def test_structured_normal_equations_are_those_of_the_jacobian(
    combination: str, activation: str, n_hidden: int, m: int
) -> None:
    """The LM update forms J'J and J'e from the per-sample features without J (issue 11:
    normal_equations, ~1.6x cheaper for the mimetic window): the same matrices as from the full
    transposed Jacobian up to rounding, stated as 1e-12 of the largest entry (measured ~4e-16),
    and the same loss. A wrong neuron index or a swapped output block would be O(1) off."""
    config = RoughNetConfig(n_hidden=n_hidden, activation=activation, combination=combination)  # type: ignore[arg-type]
    rng = np.random.default_rng(n_hidden)
    theta = init_raw(config, rng) + rng.normal(0.0, 0.5, config.n_params)
    xn = rng.normal(size=(m, config.n_inputs))
    yn = rng.normal(size=(m, config.n_outputs))
    y, jt = forward_jacobian_t(theta, xn, config)
    e = (yn - y).T.reshape(-1)
    jtj, jte, loss = normal_equations(theta, xn, yn, config)
    ref = jt @ jt.T
    assert np.abs(jtj - ref).max() <= 1e-12 * np.abs(ref).max()
    assert np.abs(jte - jt @ e).max() <= 1e-12 * np.abs(jt @ e).max()
    assert loss == pytest.approx(float(e @ e), rel=1e-13)
    assert np.array_equal(jtj, jtj.T)


@pytest.mark.parametrize("combination", ["average", "weighted"])
@pytest.mark.parametrize("activation", ["tanh", "sigmoid"])
@pytest.mark.parametrize(("n_hidden", "m"), [(1, 3), (10, 400), (16, 257)])
def test_compiled_normal_equations_match_numpy(
    combination: str, activation: str, n_hidden: int, m: int
) -> None:
    """What the learner's update calls (features and assembly in controllers/rmnc/_rough.c)
    against the numpy normal_equations: 1e-12 of the largest entry (measured ~1e-16)."""
    assert network._kernel_module is not None, network._kernel_problem
    config = RoughNetConfig(n_hidden=n_hidden, activation=activation, combination=combination)  # type: ignore[arg-type]
    rng = np.random.default_rng(m)
    theta = init_raw(config, rng) + rng.normal(0.0, 0.5, config.n_params)
    xn = rng.normal(size=(m, config.n_inputs))
    yn = rng.normal(size=(m, config.n_outputs))
    ref = normal_equations(theta, xn, yn, config)
    got = normal_equations_compiled(theta, xn, yn, config)
    for a, b in zip(got[:2], ref[:2], strict=True):
        assert a.shape == b.shape
        assert np.abs(a - b).max() <= 1e-12 * np.abs(b).max()
    assert got[2] == pytest.approx(ref[2], rel=1e-13)
    assert np.array_equal(got[0], got[0].T)


def test_without_the_kernel_the_update_uses_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    config = RoughNetConfig(n_hidden=4)
    rng = np.random.default_rng(0)
    theta, xn, yn = init_raw(config, rng), rng.normal(size=(20, 3)), rng.normal(size=(20, 2))
    monkeypatch.setattr(network, "_kernel_module", None)
    got, ref = (
        normal_equations_compiled(theta, xn, yn, config),
        normal_equations(theta, xn, yn, config),
    )
    for a, b in zip(got, ref, strict=True):
        assert np.array_equal(a, b)
