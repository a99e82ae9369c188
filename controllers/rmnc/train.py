"""Levenberg-Marquardt training of the rough network on teacher data (paper Eq. 10, Fig. 4-5).

    w <- w - eta (J^T J + mu I)^-1 J^T e                                    (Eq. 10)

e is the vector of errors teacher - network over samples and outputs, in normalised output units
(each output divided by its output scale), and J = de/dw, taken with ``torch.func.jacfwd`` over the
flat raw parameter vector of :mod:`coordland.controllers.rmnc.network` (float64, one thread). A step is
accepted only if it lowers the mean squared error on the whole training set; then mu *= mu_dec,
otherwise it is rejected, mu *= mu_inc and the step is solved again (MATLAB ``trainlm`` style:
one accepted step per epoch). Training stops after ``epochs`` epochs, when mu exceeds ``mu_max``,
or when the held-out error has not improved for ``patience`` epochs; the returned network holds the
weights with the lowest held-out error.

Jacobian subsampling: if the training set has at most ``jacobian_max_samples`` samples the
Jacobian uses all of them; otherwise each epoch draws a fresh subset of that many samples without
replacement from the seeded generator. The accept/reject test always uses the full training set,
so the training loss falls at every accepted step; an epoch whose subset yields no accepted step
before mu_max is recorded as rejected, mu returns to its value at the start of that epoch, and
training stops ("mu_max") after MAX_FAILED_SUBSETS such epochs in a row (or after the first one
when the Jacobian uses the full set).
"""

from __future__ import annotations

import hashlib
import math
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from numpy.typing import NDArray

from coordland import __version__ as coordland_version
from coordland.controllers.rmnc.forward_ad import jacfwd
from coordland.controllers.rmnc.network import (
    FloatArray,
    RoughNet,
    RoughNetConfig,
    init_raw,
    net_from_raw,
)
from coordland.errors import InputError

Tensor = torch.Tensor
MAX_FAILED_SUBSETS = 5  # consecutive epochs with no accepted step before "mu_max" (subset case)


def torch_unflatten(theta: Tensor, config: RoughNetConfig) -> dict[str, Tensor]:
    """Split a flat raw parameter tensor into named views (keeps the autograd / jvp graph)."""
    out: dict[str, Tensor] = {}
    i = 0
    for name, shape in config.raw_shapes().items():
        n = math.prod(shape)
        out[name] = theta[i : i + n].reshape(shape)
        i += n
    return out


def torch_forward(
    params: Mapping[str, Tensor],
    x: Tensor,
    config: RoughNetConfig,
    *,
    input_scale: Tensor | None = None,
    output_scale: Tensor | None = None,
) -> Tensor:
    """Network outputs (n, n_outputs) from raw parameters (Eq. 8-9), same maths as RoughNet.

    Without scales, ``x`` is normalised and the result is in normalised output units; with them,
    both are physical (as :meth:`RoughNet.forward`).
    """
    if input_scale is not None:
        x = x / input_scale
    w_u = params["W_L"] + torch.nn.functional.softplus(params["D_W"])
    b_u = params["b_L"] + torch.nn.functional.softplus(params["D_b"])
    act = torch.tanh if config.activation == "tanh" else torch.sigmoid
    fu = act(x @ w_u.T + b_u)
    fl = act(x @ params["W_L"].T + params["b_L"])
    if config.combination == "average":
        o = 0.5 * (fu + fl)  # == (max + min) / 2 of Eq. 9
    else:
        beta = torch.sigmoid(params["b_beta"])
        o = beta * torch.maximum(fl, fu) + (1.0 - beta) * torch.minimum(fl, fu)
    y = o @ params["W2"].T + params["b2"]
    if output_scale is not None:
        y = y * output_scale
    return y


@dataclass(frozen=True, slots=True)
class EpochRecord:
    """One epoch: its accepted step (or the failed attempts when accepted is False)."""

    epoch: int
    train_mse: float  # normalised units, whole training set, after the epoch
    holdout_mse: float
    mu: float  # mu after the epoch's update
    n_rejected: int  # rejected trial steps in this epoch
    accepted: bool
    jacobian_samples: int


@dataclass(frozen=True, eq=False)
class TrainResult:
    """The trained network (best held-out weights) and what happened.

    RMS figures are per output, in output units (deg); ``*_rms_frac`` divides by each output's
    range (max - min of the teacher over all samples).
    """

    net: RoughNet
    theta: FloatArray  # flat raw parameters of ``net``
    history: tuple[EpochRecord, ...]
    stop_reason: str  # "epochs", "early_stop" or "mu_max"
    best_epoch: int
    final_mu: float
    train_rms: FloatArray
    holdout_rms: FloatArray
    output_range: FloatArray
    holdout_rms_frac: FloatArray
    wall_s: float
    y_teacher: FloatArray  # (n, n_outputs), all samples in the given order
    y_net: FloatArray
    holdout_mask: NDArray[np.bool_]


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for chunk in iter(lambda: f.read(1 << 20), b""):
                h.update(chunk)
    except OSError as exc:
        raise InputError(
            f"{path}: cannot read training data source ({exc.__class__.__name__})"
        ) from None
    return h.hexdigest()


def _validate(
    x: FloatArray,
    y: FloatArray,
    config: RoughNetConfig,
    epochs: int,
    mu0: float,
    mu_inc: float,
    mu_dec: float,
    eta: float,
    holdout_fraction: float,
) -> None:
    if x.ndim != 2 or x.shape[1] != config.n_inputs:
        raise InputError(f"training inputs: shape {x.shape}, needs (n, {config.n_inputs})")
    if y.shape != (x.shape[0], config.n_outputs):
        raise InputError(
            f"training targets: shape {y.shape}, needs ({x.shape[0]}, {config.n_outputs})"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise InputError("training data: non-finite values")
    checks = (
        (
            isinstance(epochs, int) and epochs >= 1,
            f"epochs must be an integer >= 1, got {epochs!r}",
        ),
        (mu0 > 0, f"mu0 must be > 0, got {mu0}"),
        (mu_inc > 1, f"mu_inc must be > 1, got {mu_inc}"),
        (0 < mu_dec < 1, f"mu_dec must be in (0, 1), got {mu_dec}"),
        (0 < eta <= 1, f"eta must be in (0, 1], got {eta}"),
        (0 < holdout_fraction < 1, f"holdout_fraction must be in (0, 1), got {holdout_fraction}"),
    )
    for ok, msg in checks:
        if not ok:
            raise InputError(f"train_lm: {msg}")
    n_hold = int(round(holdout_fraction * x.shape[0]))
    if n_hold < 1 or x.shape[0] - n_hold < 2:
        raise InputError(f"training data: {x.shape[0]} samples is too few for a held-out split")


def _default_scale(a: FloatArray) -> FloatArray:
    s = np.max(np.abs(a), axis=0)
    return np.where(s > 1e-12, s, 1.0)


def train_lm(
    x: FloatArray,
    y: FloatArray,
    config: RoughNetConfig,
    *,
    epochs: int,
    seed: int,
    mu0: float = 1e-3,
    mu_inc: float = 10.0,
    mu_dec: float = 0.1,
    mu_max: float = 1e10,
    eta: float = 1.0,
    holdout_fraction: float = 0.2,
    patience: int = 20,
    jacobian_max_samples: int = 1500,
    input_scale: FloatArray | None = None,
    output_scale: FloatArray | None = None,
    theta0: FloatArray | None = None,
    data_sources: Sequence[str | Path] = (),
    command: str | None = None,
    holdout_mask: NDArray[np.bool_] | None = None,
    extra_metadata: dict[str, object] | None = None,
    on_epoch: Callable[[EpochRecord], None] | None = None,
) -> TrainResult:
    """Fit a rough network to teacher data (x -> y) with Levenberg-Marquardt (Eq. 10).

    Parameters
    ----------
    x, y
        Inputs (n, n_inputs) in physical units and teacher outputs (n, n_outputs) in degrees.
    config
        Network layout.
    epochs
        Maximum number of epochs (accepted steps).
    seed
        Seeds the held-out split, the initial weights and the Jacobian subsets.
    mu0, mu_inc, mu_dec, mu_max
        Initial damping, its factor on a rejected and on an accepted step, and the damping at
        which training gives up (MATLAB trainlm uses 1e-3, 10, 0.1, 1e10).
    eta
        Step factor of Eq. 10.
    holdout_fraction
        Fraction of samples (random, seeded) kept out of training for early stopping and the
        reported held-out error.
    patience
        Epochs without a held-out improvement before stopping.
    jacobian_max_samples
        Above this many training samples the Jacobian is taken on a fresh seeded subset of this
        size each epoch (see the module docstring).
    input_scale, output_scale
        Normalisation; default max |x| and max |y| per column of the data.
    theta0
        Warm-start raw parameters; default :func:`rough_nn.init_raw` with ``seed``.
    data_sources, command
        Provenance for the weights file metadata (files are hashed with SHA-256).
    holdout_mask
        Which samples to hold out (e.g. whole flights), instead of a random
        ``holdout_fraction``: a random split of time-correlated samples makes the held-out
        error optimistic.
    extra_metadata
        Merged into the weights file's training record.
    on_epoch
        Called with each epoch's record as it ends (a progress display); not part of the result.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    _validate(x, y, config, epochs, mu0, mu_inc, mu_dec, eta, holdout_fraction)
    in_s = _default_scale(x) if input_scale is None else np.asarray(input_scale, dtype=np.float64)
    out_s = (
        _default_scale(y) if output_scale is None else np.asarray(output_scale, dtype=np.float64)
    )
    if in_s.shape != (config.n_inputs,) or out_s.shape != (config.n_outputs,):
        raise InputError(
            f"train_lm: scale shapes {in_s.shape}, {out_s.shape} do not fit the layout"
        )
    if not all(np.all(np.isfinite(s)) and np.all(s > 0) for s in (in_s, out_s)):
        raise InputError("train_lm: input_scale and output_scale must be finite and > 0")
    sources = [{"path": str(p), "sha256": file_sha256(p)} for p in data_sources]

    rng = np.random.default_rng(seed)
    n = x.shape[0]
    perm = rng.permutation(n)
    if holdout_mask is not None:
        hm = np.asarray(holdout_mask, dtype=bool)
        if hm.shape != (n,) or hm.all() or not hm.any():
            raise InputError("train_lm: holdout_mask must mark some, not all, of the samples")
        hold_idx, train_idx = np.flatnonzero(hm), np.flatnonzero(~hm)
    else:
        n_hold = int(round(holdout_fraction * n))
        hold_idx, train_idx = np.sort(perm[:n_hold]), np.sort(perm[n_hold:])
    theta_np = init_raw(config, rng) if theta0 is None else np.array(theta0, dtype=np.float64)
    if theta_np.shape != (config.n_params,):
        raise InputError(
            f"train_lm: theta0 shape {theta_np.shape}, layout needs ({config.n_params},)"
        )

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    try:
        theta, history, stop, best_epoch, mu = _lm_loop(
            x / in_s, y / out_s, train_idx, hold_idx, config, theta_np, rng,
            epochs=epochs, mu=mu0, mu_inc=mu_inc, mu_dec=mu_dec, mu_max=mu_max, eta=eta,
            patience=patience, jac_max=jacobian_max_samples, on_epoch=on_epoch,
        )  # fmt: skip
    finally:
        torch.set_num_threads(threads)
    wall_s = time.perf_counter() - t0

    net0 = net_from_raw(theta, config, in_s, out_s)
    y_net = net0.forward(x)
    err = y_net - y
    train_rms = np.sqrt(np.mean(err[train_idx] ** 2, axis=0))
    hold_rms = np.sqrt(np.mean(err[hold_idx] ** 2, axis=0))
    rng_out = np.ptp(y, axis=0)
    frac = hold_rms / np.where(rng_out > 0, rng_out, 1.0)
    meta: dict[str, object] = {
        "created_by": command or "coordland.controllers.rmnc.train.train_lm (Python API)",
        "data_sources": sources,
        "n_samples": int(n),
        "n_train": int(train_idx.size),
        "n_holdout": int(hold_idx.size),
        "seed": int(seed),
        "epochs_run": len(history),
        "epochs_max": int(epochs),
        "best_epoch": int(best_epoch),
        "stop_reason": stop,
        "final_mu": float(mu),
        "lm": {"mu0": mu0, "mu_inc": mu_inc, "mu_dec": mu_dec, "mu_max": mu_max, "eta": eta,
               "patience": patience, "jacobian_max_samples": jacobian_max_samples,
               "holdout_fraction": holdout_fraction},
        "train_rms": train_rms.tolist(),
        "holdout_rms": hold_rms.tolist(),
        "output_range": rng_out.tolist(),
        "holdout_rms_frac": frac.tolist(),
        "wall_s": round(wall_s, 3),
        "versions": {"python": platform.python_version(), "numpy": np.__version__,
                     "torch": torch.__version__, "coordland": coordland_version},
        "holdout": "given mask" if holdout_mask is not None else "random samples",
        **(extra_metadata or {}),
    }  # fmt: skip
    net = net_from_raw(theta, config, in_s, out_s, meta)
    mask = np.zeros(n, dtype=bool)
    mask[hold_idx] = True
    return TrainResult(
        net=net,
        theta=theta,
        history=tuple(history),
        stop_reason=stop,
        best_epoch=best_epoch,
        final_mu=float(mu),
        train_rms=train_rms,
        holdout_rms=hold_rms,
        output_range=rng_out,
        holdout_rms_frac=frac,
        wall_s=wall_s,
        y_teacher=y.copy(),
        y_net=y_net,
        holdout_mask=mask,
    )


def _lm_loop(
    xn: FloatArray,
    yn: FloatArray,
    train_idx: np.ndarray,
    hold_idx: np.ndarray,
    config: RoughNetConfig,
    theta_np: FloatArray,
    rng: np.random.Generator,
    *,
    epochs: int,
    mu: float,
    mu_inc: float,
    mu_dec: float,
    mu_max: float,
    eta: float,
    patience: int,
    jac_max: int,
    on_epoch: Callable[[EpochRecord], None] | None = None,
) -> tuple[FloatArray, list[EpochRecord], str, int, float]:
    dt = torch.float64
    x_tr = torch.as_tensor(xn[train_idx], dtype=dt)
    y_tr = torch.as_tensor(yn[train_idx], dtype=dt)
    x_ho = torch.as_tensor(xn[hold_idx], dtype=dt)
    y_ho = torch.as_tensor(yn[hold_idx], dtype=dt)
    theta = torch.as_tensor(theta_np, dtype=dt).clone()
    eye = torch.eye(theta.numel(), dtype=dt)

    def mse(th: Tensor, xs: Tensor, ys: Tensor) -> float:
        return float(torch.mean((ys - torch_forward(torch_unflatten(th, config), xs, config)) ** 2))

    n_tr = x_tr.shape[0]
    full = n_tr <= jac_max
    loss = mse(theta, x_tr, y_tr)
    best_ho, best_theta, best_epoch, since_best = mse(theta, x_ho, y_ho), theta.clone(), 0, 0
    history: list[EpochRecord] = []
    stop = "epochs"
    failed = 0
    for epoch in range(1, epochs + 1):
        if full:
            xj, yj = x_tr, y_tr
        else:
            sub = torch.as_tensor(np.sort(rng.choice(n_tr, size=jac_max, replace=False)))
            xj, yj = x_tr[sub], y_tr[sub]

        def residual(th: Tensor, xj: Tensor = xj, yj: Tensor = yj) -> Tensor:
            # e = teacher - network (paper Eq. 10), flattened over samples and outputs
            return (yj - torch_forward(torch_unflatten(th, config), xj, config)).reshape(-1)

        with torch.no_grad():
            jac = jacfwd(residual)(theta)
            e = residual(theta)
            jtj = jac.T @ jac
            jte = jac.T @ e
        rejected = 0
        accepted = False
        mu_start = mu
        while mu <= mu_max:
            step = torch.linalg.solve(jtj + mu * eye, jte)
            cand = theta - eta * step
            cand_loss = mse(cand, x_tr, y_tr)
            if cand_loss < loss:
                theta, loss, accepted = cand, cand_loss, True
                mu = max(mu * mu_dec, 1e-20)
                break
            rejected += 1
            mu *= mu_inc
        ho = mse(theta, x_ho, y_ho)
        history.append(EpochRecord(epoch, loss, ho, mu, rejected, accepted, int(xj.shape[0])))
        if on_epoch is not None:
            on_epoch(history[-1])
        if not accepted:
            # Full Jacobian: no descent step even at mu_max, a (local) minimum. Subset Jacobian:
            # the subset's direction may not lower the full-set loss; retry with a new subset
            # from the epoch's starting mu, and give up after MAX_FAILED_SUBSETS in a row.
            failed += 1
            if full or failed >= MAX_FAILED_SUBSETS:
                stop = "mu_max"
                break
            mu = mu_start
        else:
            failed = 0
        if ho < best_ho:
            best_ho, best_theta, best_epoch, since_best = ho, theta.clone(), epoch, 0
        else:
            since_best += 1
            if since_best >= patience:
                stop = "early_stop"
                break
    return best_theta.numpy().copy(), history, stop, best_epoch, mu


def plot_training(result: TrainResult, path_png: str | Path, *, n_show: int = 400) -> Path:
    """Write the paper's Fig. 4-5 analogue as one PNG.

    Per output: network and teacher output over the first ``n_show`` samples in data order (a time
    window for logged data), and the error teacher - network over all samples, held-out samples
    marked; last panel: the LM history (RMS in normalised units and mu per epoch). Uses the Agg
    canvas directly, so no global matplotlib backend is changed.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = ("delta_T_deg", "delta_e_deg")
    n_out = result.y_teacher.shape[1]
    fig = Figure(figsize=(11, 3.0 * (2 * n_out + 1) / 1.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 * n_out + 1, 1)
    k = np.arange(result.y_teacher.shape[0])
    ho = result.holdout_mask
    for j in range(n_out):
        name = names[j] if j < len(names) else f"y{j}"
        ax = axes[2 * j]
        ks = k[:n_show]
        ax.plot(ks, result.y_teacher[ks, j], lw=1.4, label="teacher")
        ax.plot(ks, result.y_net[ks, j], lw=0.9, ls="--", label="rough network")
        ax.set_xlabel(f"sample (first {ks.size} of {k.size})", fontsize=8)
        ax.set_ylabel(name)
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(
            f"{name}: held-out RMS {result.holdout_rms[j]:.4g} deg "
            f"({100 * result.holdout_rms_frac[j]:.2f} % of range {result.output_range[j]:.4g})",
            fontsize=9,
        )
        ax = axes[2 * j + 1]
        err = result.y_teacher[:, j] - result.y_net[:, j]
        ax.plot(k[~ho], err[~ho], ".", ms=1.5, label="training samples")
        ax.plot(k[ho], err[ho], ".", ms=1.5, label="held-out samples")
        ax.set_ylabel(f"error {name}")
        ax.legend(loc="upper right", fontsize=8)
    axes[2 * n_out - 1].set_xlabel("sample (all)")
    ax = axes[-1]
    ep = [r.epoch for r in result.history]
    ax.semilogy(ep, [math.sqrt(r.train_mse) for r in result.history], label="train RMS (norm.)")
    ax.semilogy(
        ep, [math.sqrt(r.holdout_mse) for r in result.history], label="held-out RMS (norm.)"
    )
    ax.semilogy(ep, [r.mu for r in result.history], lw=0.8, label="mu")
    ax.axvline(result.best_epoch, color="k", lw=0.6, ls=":")
    ax.set_xlabel(f"epoch (stop: {result.stop_reason}, best {result.best_epoch})")
    ax.legend(loc="upper right", fontsize=8)
    out = Path(path_png)
    fig.savefig(out, dpi=110)
    return out
