"""Tests of the online mimetic learner (Fig. 2): its numpy Jacobian (oracle: torch.func.jacfwd),
the hand-over to the network on a learnable teacher, no hand-over on random noise, hand-back on
a changed teacher, and determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from coordland.controllers.rmnc.forward_ad import jacfwd
from coordland.controllers.rmnc.mimetic import MimeticLearner, forward_jacobian
from coordland.controllers.rmnc.network import RoughNetConfig
from coordland.controllers.rmnc.train import torch_forward, torch_unflatten, train_lm
from coordland.errors import InputError

IN_SCALE = np.array([6.0, 6.0, 30.0])
DT_S = 1.0 / 40.0  # controller rate 40 Hz
FREQ_HZ = np.array([[0.05, 0.13, 0.31], [0.07, 0.11, 0.23], [0.03, 0.17, 0.29]])


def trajectory(n: int, seed: int) -> np.ndarray:
    """Smooth error trajectory: sums of sines per input, spanning most of +-IN_SCALE."""
    phase = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, (3, 3))
    t = np.arange(n)[:, None, None] * DT_S
    return np.sum(np.sin(2 * np.pi * FREQ_HZ * t + phase), axis=2) / 3.0 * IN_SCALE


def smooth_teacher(x: np.ndarray) -> np.ndarray:
    a, b, c = x / IN_SCALE
    return np.array(
        [
            15 * np.tanh(1.5 * a - 0.8 * c) + 3 * np.sin(2 * b),
            -12 * np.tanh(a + 0.7 * b) + 4 * np.tanh(3 * c),
        ]
    )


def learner(**kw: object) -> MimeticLearner:
    args: dict[str, object] = {
        "window": 200,
        "update_every": 20,
        "threshold_rms_frac": 0.02,
        "hold_s": 2.0,
        "input_scale": IN_SCALE,
        "seed": 0,
    }
    args.update(kw)
    return MimeticLearner(RoughNetConfig(n_hidden=10), **args)  # type: ignore[arg-type]


@pytest.mark.unit
@pytest.mark.parametrize("comb", ["average", "weighted"])
@pytest.mark.parametrize("act", ["tanh", "sigmoid"])
def test_numpy_jacobian_equals_jacfwd(comb: str, act: str) -> None:
    cfg = RoughNetConfig(n_hidden=7, activation=act, combination=comb)  # type: ignore[arg-type]
    rng = np.random.default_rng(3)
    theta = rng.normal(0.0, 1.0, cfg.n_params)
    x = rng.normal(0.0, 1.0, (60, 3))
    y, jac = forward_jacobian(theta, x, cfg)
    xt = torch.as_tensor(x)

    def out(th: torch.Tensor) -> torch.Tensor:
        return torch_forward(torch_unflatten(th, cfg), xt, cfg).reshape(-1)

    jac_t = jacfwd(out)(torch.as_tensor(theta)).numpy()
    np.testing.assert_allclose(
        y.reshape(-1), out(torch.as_tensor(theta)).numpy(), rtol=0, atol=1e-12
    )
    np.testing.assert_allclose(jac, jac_t, rtol=0, atol=1e-10)


def run(ml: MimeticLearner, xs: np.ndarray, teacher) -> list:  # type: ignore[no-untyped-def]
    return [ml.step(k * DT_S, x, teacher(k, x)) for k, x in enumerate(xs)]


@pytest.mark.unit
def test_hand_over_on_learnable_teacher() -> None:
    ml = learner()
    xs = trajectory(1600, seed=1)  # 40 s
    st = run(ml, xs, lambda k, x: smooth_teacher(x))
    first = next(i for i, s in enumerate(st) if s.in_command)
    # the error figure was below threshold for hold_s before the hand-over
    below = [s.error_frac < 0.02 for s in st]
    hold_steps = int(round(2.0 / DT_S))
    assert all(below[first - hold_steps : first + 1])
    assert not st[first - 1].in_command and st[first].commander == "rmnc"
    assert st[first].u_applied_deg == st[first].u_nn_deg
    assert st[first - 1].u_applied_deg == st[first - 1].u_teacher_deg
    assert st[-1].in_command and ml.in_command and ml.n_handovers >= 1
    assert st[-1].error_frac < 0.02
    # hand-over needs a full error window: nan and teacher in command before it
    assert math.isnan(st[0].error_frac) and st[0].commander == "teacher"
    # the network it learned generalises along the trajectory (not only memorises the window)
    err = ml.net.forward(xs[-200:]) - np.array([smooth_teacher(x) for x in xs[-200:]])
    assert np.sqrt(np.mean(err**2)) < 0.02 * 40.0


@pytest.mark.unit
def test_no_hand_over_on_random_noise() -> None:
    ml = learner()
    rng = np.random.default_rng(5)
    noise = rng.uniform(-20.0, 20.0, (1600, 2))
    st = run(ml, trajectory(1600, seed=1), lambda k, x: noise[k])
    assert not any(s.in_command for s in st)
    assert ml.n_handovers == 0
    assert min(s.error_frac for s in st if not math.isnan(s.error_frac)) > 0.1
    assert all(s.u_applied_deg == s.u_teacher_deg for s in st)


@pytest.mark.unit
def test_hands_back_when_teacher_changes() -> None:
    ml = learner()
    xs = trajectory(2000, seed=2)

    def teacher(k: int, x: np.ndarray) -> np.ndarray:
        y = smooth_teacher(x)
        return y if k < 1200 else -y + 10.0  # at 30 s the teacher becomes a different function

    st = run(ml, xs, teacher)
    assert any(s.in_command for s in st[:1200])
    back = next(i for i in range(1200, 2000) if not st[i].in_command)
    # hand-back only once the figure exceeded twice the threshold
    assert st[back].error_frac > 2 * 0.02
    assert all(s.error_frac <= 2 * 0.02 for s in st[1200:back])
    assert ml.n_handbacks >= 1


@pytest.mark.unit
def test_deterministic() -> None:
    xs = trajectory(500, seed=3)
    a = run(learner(), xs, lambda k, x: smooth_teacher(x))
    b = run(learner(), xs, lambda k, x: smooth_teacher(x))
    assert repr(a) == repr(
        b
    )  # repr: exact floats, and nan (before the error window fills) compares
    c = run(learner(seed=1), xs, lambda k, x: smooth_teacher(x))
    assert repr(a) != repr(c)


@pytest.mark.unit
def test_warm_start_from_trained_network() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (1500, 3)) * IN_SCALE
    y = np.array([smooth_teacher(r) for r in x])
    res = train_lm(x, y, RoughNetConfig(n_hidden=10), epochs=60, seed=0, input_scale=IN_SCALE)
    ml = learner(initial=res.net, hold_s=0.5)
    st = run(ml, trajectory(120, seed=4), lambda k, x: smooth_teacher(x))
    # already accurate: the first full error window is below threshold and command follows hold_s
    assert st[40].error_frac < 0.02
    assert st[-1].in_command
    with pytest.raises(InputError, match="initial network layout"):
        MimeticLearner(RoughNetConfig(n_hidden=4), window=10, update_every=5,
                       threshold_rms_frac=0.02, hold_s=1.0, initial=res.net)  # fmt: skip


@pytest.mark.unit
@pytest.mark.parametrize(
    ("kw", "needle"),
    [
        ({"window": 1}, "window"),
        ({"update_every": 0}, "update_every"),
        ({"threshold_rms_frac": 0.0}, "threshold_rms_frac"),
        ({"hold_s": float("nan")}, "hold_s"),
        ({"hand_back_factor": 0.5}, "hand_back_factor"),
        ({"output_range": (40.0,)}, "output_range"),
        ({"input_scale": (1.0, -1.0, 1.0)}, "input_scale"),
    ],
)
def test_bad_arguments(kw: dict[str, object], needle: str) -> None:
    with pytest.raises(InputError, match=needle):
        learner(**kw)


@pytest.mark.unit
def test_bad_step_inputs() -> None:
    ml = learner()
    with pytest.raises(InputError, match="shape"):
        ml.step(0.0, [1.0, 2.0], [0.0, 0.0])
    with pytest.raises(InputError, match="non-finite"):
        ml.step(0.0, [1.0, 2.0, float("nan")], [0.0, 0.0])


@pytest.mark.unit
def test_rounds_are_skipped_only_while_the_error_is_below_the_skip_level() -> None:
    """skip_below_frac (issue 11): a due round is skipped while the a-priori error figure is
    below the level, and runs again once the teacher changes and the error grows."""
    xs = trajectory(2400, seed=5)
    plain, skipping = learner(lm_iterations=1), learner(lm_iterations=1, skip_below_frac=0.002)
    for k, x in enumerate(xs[:1600]):
        u = smooth_teacher(x)
        plain.step(k * DT_S, x, u)
        s = skipping.step(k * DT_S, x, u)
    assert plain.n_skipped == 0 and plain.last_status is not None
    assert plain.last_status.n_updates == 1600 // 20
    assert skipping.n_skipped > 0
    assert s.n_updates + skipping.n_skipped == 1600 // 20
    assert s.error_frac < 0.02  # it still mimics well enough to hold command
    before = s.n_updates
    for k, x in enumerate(xs[1600:], start=1600):  # the teacher changes: the error grows
        s = skipping.step(k * DT_S, x, smooth_teacher(x) + np.array([3.0, -2.0]))
    assert s.n_updates > before + 5
    with pytest.raises(InputError, match="skip_below_frac"):
        learner(skip_below_frac=0.02)
