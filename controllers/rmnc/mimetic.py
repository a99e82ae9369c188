"""Online mimetic learning and hand-over (paper section 3.2, Fig. 2).

The rough network runs in parallel with the teacher (the fuzzy controller). Each controller step
the learner is given the inputs x and the teacher's output u_f; it predicts u_nn with its current
weights, records the a-priori error u_f - u_nn (the prediction is made before the sample is
learned), stores (x, u_f) in a bounded window, and every ``update_every`` steps runs a few
Levenberg-Marquardt iterations (Eq. 10) on the window, in numpy with an analytic Jacobian.

Hand-over: the error figure is max over outputs of RMS(u_f - u_nn) over the last
``error_window`` steps divided by that output's range. The network takes command once the error
window is full and the figure has stayed below ``threshold_rms_frac`` for ``hold_s`` seconds of
simulated time. It hands command back to the teacher only if the figure exceeds
``hand_back_factor * threshold_rms_frac`` (default 2x); then the hold timer starts again. The
teacher keeps being evaluated and learned from while the network is in command, so the error
stays observable. Everything is deterministic for a seed (seeded initial weights, fixed order).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from coordland.controllers.rmnc import network
from coordland.controllers.rmnc.network import (
    FloatArray,
    RoughNet,
    RoughNetConfig,
    forward_one_from_raw,
    init_raw,
    net_from_raw,
    raw_from_explicit,
    unflatten,
)
from coordland.errors import InputError

# Defaults, each an assumption stated here (the paper gives no numbers for the online mode):
# outputs: Table 2 limits delta_E, delta_T in [-20, 20] deg -> range 40 deg each.
DEFAULT_OUTPUT_RANGE_DEG = (40.0, 40.0)
# inputs: e_alpha, e_gamma 5 deg (Table 2: X_alpha = 5 deg); e_hdot 20 ft/s (about twice the
# 3-degree glide-slope sink at 120 kt, -0.0523 * 203 ft/s = -10.6 ft/s). Normalisation only.
DEFAULT_INPUT_SCALE = (5.0, 5.0, 20.0)
MU_MIN, MU_MAX = 1e-12, 1e10  # clamp of the online damping
MAX_TRIES = 8  # trial steps per LM iteration before giving up on that iteration


def _sigmoid(x: FloatArray) -> FloatArray:
    """The logistic function in the tanh form every path of the rough net uses (the same bits
    as controllers/rmnc/network.py and the compiled kernels' references)."""
    return 0.5 * (1.0 + np.tanh(0.5 * x))


def _softplus_and_slope(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """softplus(x) (the width of the rough interval) and its derivative, the sigmoid."""
    return np.logaddexp(0.0, x), _sigmoid(x)


def _activation_and_slope(net: FloatArray, activation: str) -> tuple[FloatArray, FloatArray]:
    """f(net) and f'(net) written through f, for the hidden layer's tanh or sigmoid."""
    if activation == "tanh":
        f = np.tanh(net)
        return f, 1.0 - f * f
    f = _sigmoid(net)
    return f, f * (1.0 - f)


def forward_jacobian(
    theta: FloatArray, xn: FloatArray, config: RoughNetConfig
) -> tuple[FloatArray, FloatArray]:
    """Network output and its Jacobian w.r.t. the flat raw parameters, in numpy.

    Parameters
    ----------
    theta
        Flat raw parameters (see :func:`rough_nn.unflatten`).
    xn
        Normalised inputs, shape (m, n_inputs).

    Returns
    -------
    y, jac
        Normalised outputs (m, n_outputs) and dy/dtheta with rows ordered sample-major
        (row i * n_outputs + k is sample i, output k), shape (m * n_outputs, n_params).
        The entries are those of :func:`forward_jacobian_t`, rearranged.
    """
    y, jt = forward_jacobian_t(theta, xn, config)
    m, n_o = xn.shape[0], config.n_outputs
    jac = np.ascontiguousarray(jt.reshape(-1, n_o, m).transpose(2, 1, 0)).reshape(m * n_o, -1)
    return y, jac


def forward_jacobian_t(
    theta: FloatArray, xn: FloatArray, config: RoughNetConfig
) -> tuple[FloatArray, FloatArray]:
    """Network output and the *transposed* Jacobian, the layout the LM update uses.

    Returns ``y`` (m, n_outputs) and ``jt`` of shape (n_params, n_outputs * m): column
    ``k * m + i`` is output k of sample i (output-major). Every block is one broadcast product
    whose innermost axis is the m samples (long and contiguous), instead of the 2- or 3-long
    axes of the sample-major layout: about 4x faster for the mimetic window (1600 x 102;
    issue 11). Each entry is the same floating-point product as in the sample-major form.
    """
    raw = unflatten(theta, config)
    m, n_o = xn.shape[0], config.n_outputs
    sd_w, sig_dw = _softplus_and_slope(raw["D_W"])
    sd_b, sig_db = _softplus_and_slope(raw["D_b"])
    nu = xn @ (raw["W_L"] + sd_w).T + (raw["b_L"] + sd_b)
    nl = xn @ raw["W_L"].T + raw["b_L"]
    fu, du = _activation_and_slope(nu, config.activation)
    fl, dl = _activation_and_slope(nl, config.activation)
    if config.combination == "average":
        h = 0.5 * (fu + fl)
        gu, gl = 0.5 * du, 0.5 * dl
        dh_beta = None
    else:
        beta = 0.5 * (1.0 + np.tanh(0.5 * raw["b_beta"]))
        upper_is_u = fu >= fl
        hi, lo = np.where(upper_is_u, fu, fl), np.where(upper_is_u, fl, fu)
        h = beta * hi + (1.0 - beta) * lo
        cu = np.where(upper_is_u, beta, 1.0 - beta)
        gu, gl = cu * du, (1.0 - cu) * dl
        dh_beta = (hi - lo) * (beta * (1.0 - beta))
    w2 = raw["W2"]
    y = h @ w2.T + raw["b2"]
    # blocks in the order of RoughNetConfig.raw_shapes, each (rows, n_o, m); w2t[j, k, None]
    # broadcasts a weight over the samples, xt[l] is input l of every sample
    n_h, n_i = config.n_hidden, config.n_inputs
    jt = np.empty((theta.shape[0], n_o, m))
    xt = np.ascontiguousarray(xn.T)  # (n_i, m)
    w2t = w2.T[:, :, None]  # (H, o, 1)
    hi = n_h * n_i
    a_sum = jt[2 * hi : 2 * hi + n_h]  # b_L: dy_k / d(b_L)_j, (H, o, m)
    np.multiply((gu + gl).T[:, None, :], w2t, out=a_sum)
    a_up = gu.T[:, None, :] * w2t  # dy_k / d(net_U)_j
    np.multiply(a_sum[:, None], xt[None, :, None, :], out=jt[:hi].reshape(n_h, n_i, n_o, m))  # W_L
    np.multiply(
        a_up[:, None], (sig_dw[:, :, None] * xt[None])[:, :, None, :],
        out=jt[hi : 2 * hi].reshape(n_h, n_i, n_o, m),
    )  # D_W  # fmt: skip
    off = 2 * hi + n_h
    np.multiply(a_up, sig_db[:, None, None], out=jt[off : off + n_h])  # D_b
    off += n_h
    if dh_beta is not None:
        np.multiply(dh_beta.T[:, None, :], w2t, out=jt[off : off + n_h])  # b_beta
        off += n_h
    eye = np.eye(n_o)
    np.multiply(
        eye[:, None, :, None], h.T[None, :, None, :],
        out=jt[off : off + n_o * n_h].reshape(n_o, n_h, n_o, m),
    )  # W2  # fmt: skip
    jt[off + n_o * n_h :] = eye[:, :, None]  # b2
    return y, jt.reshape(theta.shape[0], n_o * m)


_NE_LAYOUTS: dict[RoughNetConfig, tuple[np.ndarray, tuple[np.ndarray, np.ndarray], list]] = {}


def _ne_layout(config: RoughNetConfig):  # type: ignore[no-untyped-def]
    """Index arrays of :func:`normal_equations` for one layout (built once, then cached): the
    neuron of each hidden row, the (row, column) index of the hidden block into W2'W2, and per
    output its parameters' indices and their block."""
    got = _NE_LAYOUTS.get(config)
    if got is not None:
        return got
    n_h, n_i, n_o = config.n_hidden, config.n_inputs, config.n_outputs
    weighted = config.combination == "weighted"
    nj = np.concatenate(
        [np.repeat(np.arange(n_h), n_i)] * 2 + [np.arange(n_h)] * (3 if weighted else 2)
    )
    n_hid = nj.size
    out_idx = []
    for k in range(n_o):
        idx = np.r_[n_hid + k * n_h : n_hid + (k + 1) * n_h, n_hid + n_o * n_h + k]
        out_idx.append((idx, np.ix_(idx, idx)))
    got = (nj, (nj[:, None], nj[None, :]), out_idx)
    _NE_LAYOUTS[config] = got
    return got


def normal_equations(
    theta: FloatArray, xn: FloatArray, yn: FloatArray, config: RoughNetConfig
) -> tuple[FloatArray, FloatArray, float]:
    """``(J'J, J'e, e'e)`` of the LM step at ``theta`` on the samples (xn, yn), with J the
    Jacobian of :func:`forward_jacobian_t` and e = yn - y(theta), without forming J.

    Every row of J for a hidden-layer parameter p (of neuron j(p)) is, for output k and sample
    i, ``W2[k, j(p)] * s_p(i)`` with s_p independent of k; a W2[k, j] row is ``h_j(i)`` on
    output k and 0 on the others, a b2[k] row 1 on output k. So with Z the (hidden rows, h, 1)
    by samples matrix, G = Z Z' (one product over m samples instead of n_outputs * m, on about
    90 rows instead of 102 for H = 10), J'J = (W2'W2)[j(p), j(q)] * G[p, q] on the hidden block,
    W2[k, j(p)] * G[p, .] against output k's (W2[k, :], b2[k]), and G's (h, 1) block on each
    output's own diagonal block. Same matrix as ``jt @ jt.T`` up to rounding (tested to 1e-12
    relative in tests/unit/test_mimetic_jacobian.py); 3-4x faster for the mimetic window.
    """
    raw = unflatten(theta, config)
    m, n_h, n_i = xn.shape[0], config.n_hidden, config.n_inputs
    sd_w, sig_dw = _softplus_and_slope(raw["D_W"])
    sd_b, sig_db = _softplus_and_slope(raw["D_b"])
    xt = np.ascontiguousarray(xn.T)  # (n_i, m)
    nu = (raw["W_L"] + sd_w) @ xt + (raw["b_L"] + sd_b)[:, None]  # (H, m): samples innermost
    nl = raw["W_L"] @ xt + raw["b_L"][:, None]
    fu, du = _activation_and_slope(nu, config.activation)
    fl, dl = _activation_and_slope(nl, config.activation)
    weighted = config.combination == "weighted"
    if not weighted:
        h = 0.5 * (fu + fl)
        gu, gl = 0.5 * du, 0.5 * dl
    else:
        beta = (0.5 * (1.0 + np.tanh(0.5 * raw["b_beta"])))[:, None]
        upper_is_u = fu >= fl
        hi, lo = np.where(upper_is_u, fu, fl), np.where(upper_is_u, fl, fu)
        h = beta * hi + (1.0 - beta) * lo
        cu = np.where(upper_is_u, beta, 1.0 - beta)
        gu, gl = cu * du, (1.0 - cu) * dl
    w2 = raw["W2"]  # (o, H)
    # Z: rows in raw_shapes order up to W2 (W_L, D_W, b_L, D_b[, b_beta]), then h, then ones
    hi_n = n_h * n_i
    n_hid = 2 * hi_n + (3 if weighted else 2) * n_h
    z = np.empty((n_hid + n_h + 1, m))
    g_sum = np.add(gu, gl, out=z[2 * hi_n : 2 * hi_n + n_h])  # b_L rows
    np.multiply(g_sum[:, None, :], xt[None], out=z[:hi_n].reshape(n_h, n_i, m))  # W_L
    np.multiply(
        (gu[:, None, :] * sig_dw[:, :, None]), xt[None], out=z[hi_n : 2 * hi_n].reshape(n_h, n_i, m)
    )  # D_W
    off = 2 * hi_n + n_h
    np.multiply(gu, sig_db[:, None], out=z[off : off + n_h])  # D_b
    if weighted:
        np.multiply(hi - lo, beta * (1.0 - beta), out=z[off + n_h : off + 2 * n_h])  # b_beta
    z[n_hid : n_hid + n_h] = h
    z[n_hid + n_h] = 1.0
    y = (w2 @ h + raw["b2"][:, None]).T  # (m, o)
    e = np.ascontiguousarray((yn - y).T)  # (o, m)
    g = np.dot(z, z.T)  # symmetric rank-m update (BLAS syrk)
    q = z @ e.T  # (rows, o)
    nj, hid_block, out_idx = _ne_layout(config)
    wj = w2[:, nj]  # (o, n_hid): W2[k, j(p)]
    n_p = theta.shape[0]
    jtj = np.empty((n_p, n_p))
    jte = np.empty(n_p)
    jtj[:n_hid, :n_hid] = (w2.T @ w2)[hid_block] * g[:n_hid, :n_hid]
    jte[:n_hid] = np.einsum("kp,pk->p", wj, q[:n_hid])
    g_out = g[n_hid:, n_hid:]
    jtj[n_hid:, n_hid:] = 0.0
    for k, (idx, block) in enumerate(out_idx):
        # output k's own parameters: W2[k, :] then b2[k]
        cross = wj[k][:, None] * g[:n_hid, n_hid:]  # (n_hid, H + 1)
        jtj[:n_hid, idx] = cross
        jtj[idx, :n_hid] = cross.T
        jtj[block] = g_out
        jte[idx] = q[n_hid:, k]
    return jtj, jte, float(np.sum(e * e))


def normal_equations_compiled(
    theta: FloatArray, xn: FloatArray, yn: FloatArray, config: RoughNetConfig
) -> tuple[FloatArray, FloatArray, float]:
    """:func:`normal_equations` with the features and the assembly in the compiled kernel
    (controllers/rmnc/_rough.c: ne_features, ne_assemble); numpy keeps the two small matrix
    products and the activations (its SIMD tanh), BLAS the product z z'. The numpy function
    where the kernel is not built. Same matrices up to rounding (tested to 1e-12)."""
    kern = network._kernel_module
    if kern is None:
        return normal_equations(theta, xn, yn, config)
    raw = unflatten(theta, config)
    m, n_o, n_h, n_i = xn.shape[0], config.n_outputs, config.n_hidden, config.n_inputs
    weighted = config.combination == "weighted"
    xt = np.ascontiguousarray(xn.T)
    w_l, b_l = raw["W_L"], raw["b_L"]
    w = np.concatenate([w_l + np.logaddexp(0.0, raw["D_W"]), w_l])  # (2H, n_i): upper, lower
    b = np.concatenate([b_l + np.logaddexp(0.0, raw["D_b"]), b_l])
    net_ul = w @ xt + b[:, None]
    f = np.tanh(net_ul) if config.activation == "tanh" else 0.5 * (1.0 + np.tanh(0.5 * net_ul))
    sig_dw, sig_db = _sigmoid(raw["D_W"]), _sigmoid(raw["D_b"])  # softplus' = sigmoid
    beta = 0.5 * (1.0 + np.tanh(0.5 * raw["b_beta"])) if weighted else np.empty(0)
    nj = _ne_layout(config)[0]
    n_hid = nj.size
    z = np.empty((n_hid + n_h + 1, m))
    e = np.empty((n_o, m))
    w2 = np.ascontiguousarray(raw["W2"])
    loss = kern.ne_features(
        n_h, n_i, n_o, m, config.activation == "tanh", weighted, f[:n_h], f[n_h:], xt,
        np.ascontiguousarray(sig_dw), sig_db, beta, w2, np.ascontiguousarray(raw["b2"]),
        np.ascontiguousarray(yn.T), z, e,
    )  # fmt: skip
    g = np.dot(z, z.T)  # symmetric rank-m update (BLAS syrk)
    q = np.ascontiguousarray(np.dot(e, z.T).T)
    n_p = theta.shape[0]
    jtj = np.empty((n_p, n_p))
    jte = np.empty(n_p)
    kern.ne_assemble(n_hid, n_h, n_o, _ne_nj32(config), w2, g, q, jtj, jte)
    return jtj, jte, float(loss)


_NJ32: dict[RoughNetConfig, np.ndarray] = {}


def _ne_nj32(config: RoughNetConfig) -> np.ndarray:
    got = _NJ32.get(config)
    if got is None:
        got = _NJ32[config] = np.ascontiguousarray(_ne_layout(config)[0], dtype=np.int32)
    return got


@dataclass(frozen=True, slots=True)
class MimeticStatus:
    """What one learner step reports (for the controller and the log)."""

    t_s: float
    u_nn_deg: tuple[float, ...]  # network prediction (delta_T, delta_e) at this step
    u_teacher_deg: tuple[float, ...]
    u_applied_deg: tuple[float, ...]  # u_nn if the network is in command, else the teacher's
    in_command: bool
    commander: str  # "rmnc" or "teacher"
    error_rms_deg: tuple[
        float, ...
    ]  # a-priori RMS per output over the error window (nan: not full)
    error_frac: float  # max over outputs of error_rms / output range (nan until the window is full)
    n_updates: int  # LM update rounds so far


class MimeticLearner:
    """Online rough-network learner that takes command from its teacher (Fig. 2).

    Parameters
    ----------
    config
        Network layout.
    window
        Samples kept for learning (the most recent ones).
    update_every
        Steps between LM update rounds.
    threshold_rms_frac
        Hand-over threshold on the error figure (fraction of each output's range).
    hold_s
        Simulated seconds the figure must stay below the threshold before hand-over.
    lm_iterations
        LM iterations per update round.
    error_window
        Steps over which the a-priori RMS error is taken.
    hand_back_factor
        The network hands command back when the figure exceeds this times the threshold.
    input_scale, output_range
        Input normalisation (physical units per unit) and each output's range (deg), which also
        sets the output normalisation (range / 2).
    initial
        Warm start from a trained network (its layout must be ``config``; its input and output
        scales then replace ``input_scale`` and range / 2).
    seed
        Seeds the initial weights when ``initial`` is None.
    mu0, mu_inc, mu_dec, eta
        LM damping schedule and step factor (Eq. 10), as in :func:`rough_train.train_lm`.
    skip_below_frac
        An update round falls due but is skipped while the error figure is below this (0: never
        skipped): the network learns when its a-priori error says there is something to learn.
    """

    def __init__(
        self,
        config: RoughNetConfig,
        *,
        window: int,
        update_every: int,
        threshold_rms_frac: float,
        hold_s: float,
        lm_iterations: int = 2,
        error_window: int = 40,
        hand_back_factor: float = 2.0,
        input_scale: Sequence[float] = DEFAULT_INPUT_SCALE,
        output_range: Sequence[float] = DEFAULT_OUTPUT_RANGE_DEG,
        initial: RoughNet | None = None,
        seed: int = 0,
        mu0: float = 1e-3,
        mu_inc: float = 10.0,
        mu_dec: float = 0.1,
        eta: float = 1.0,
        skip_below_frac: float = 0.0,
    ) -> None:
        checks = (
            (window >= 2, f"window must be >= 2, got {window}"),
            (update_every >= 1, f"update_every must be >= 1, got {update_every}"),
            (0 < threshold_rms_frac < 1, f"threshold_rms_frac must be in (0, 1), got {threshold_rms_frac}"),
            (hold_s >= 0 and math.isfinite(hold_s), f"hold_s must be finite and >= 0, got {hold_s}"),
            (lm_iterations >= 1, f"lm_iterations must be >= 1, got {lm_iterations}"),
            (error_window >= 1, f"error_window must be >= 1, got {error_window}"),
            (hand_back_factor >= 1, f"hand_back_factor must be >= 1, got {hand_back_factor}"),
            (mu0 > 0 and mu_inc > 1 and 0 < mu_dec < 1, "need mu0 > 0, mu_inc > 1, 0 < mu_dec < 1"),
            (0 < eta <= 1, f"eta must be in (0, 1], got {eta}"),
            (0 <= skip_below_frac < threshold_rms_frac, f"skip_below_frac must be in [0, threshold_rms_frac), got {skip_below_frac}"),
        )  # fmt: skip
        for ok, msg in checks:
            if not ok:
                raise InputError(f"MimeticLearner: {msg}")
        rng_out = np.array(output_range, dtype=np.float64)
        if rng_out.shape != (config.n_outputs,) or not np.all(rng_out > 0):
            raise InputError(
                f"MimeticLearner: output_range {list(output_range)} needs {config.n_outputs} values > 0"
            )
        if initial is not None:
            if initial.config != config:
                raise InputError(
                    f"MimeticLearner: initial network layout {initial.config.to_dict()} "
                    f"is not {config.to_dict()}"
                )
            in_s = np.array(initial.input_scale)
            out_s = np.array(initial.output_scale)
            theta = raw_from_explicit(initial.params, config)
        else:
            in_s = np.array(input_scale, dtype=np.float64)
            if in_s.shape != (config.n_inputs,) or not np.all(in_s > 0):
                raise InputError(
                    f"MimeticLearner: input_scale {list(input_scale)} needs {config.n_inputs} values > 0"
                )
            out_s = rng_out / 2.0
            theta = init_raw(config, np.random.default_rng(seed))
        self.config = config
        self.window = window
        self.update_every = update_every
        self.threshold_rms_frac = threshold_rms_frac
        self.hold_s = hold_s
        self.lm_iterations = lm_iterations
        self.error_window = error_window
        self.hand_back_factor = hand_back_factor
        self.skip_below_frac = skip_below_frac
        self.n_skipped = (
            0  # update rounds skipped because the error figure was below skip_below_frac
        )
        self.output_range = rng_out
        self._in_s, self._out_s = in_s, out_s
        self._mu, self._mu_inc, self._mu_dec, self._eta = mu0, mu_inc, mu_dec, eta
        self._theta = theta
        self._eye = np.eye(config.n_params)
        self._net: RoughNet | None = net_from_raw(theta, config, in_s, out_s)
        self._fast = config.n_inputs == 3 and config.n_outputs == 2  # RoughNet.forward_one applies
        self._forward = self._net.forward_one
        self._x = np.zeros((window, config.n_inputs))
        self._y = np.zeros((window, config.n_outputs))
        self._n_seen = 0
        self._err2 = [[0.0] * error_window for _ in range(config.n_outputs)]  # per output
        self._in_list = [float(v) for v in in_s]
        self._out_list = [float(v) for v in out_s]
        self._range_list = [float(v) for v in rng_out]
        self._n_steps = 0
        self._n_updates = 0
        self._in_command = False
        self._below_since: float | None = None
        self.n_handovers = 0
        self.n_handbacks = 0
        self.last_status: MimeticStatus | None = None

    @property
    def in_command(self) -> bool:
        return self._in_command

    @property
    def net(self) -> RoughNet:
        """The current network (after every update round built when first asked for)."""
        if self._net is None:
            self._net = net_from_raw(self._theta, self.config, self._in_s, self._out_s)
        return self._net

    @property
    def mu(self) -> float:
        return self._mu

    def step(self, t_s: float, x: Sequence[float], u_teacher: Sequence[float]) -> MimeticStatus:
        """Feed one controller step: inputs (e_alpha_deg, e_gamma_deg, e_hdot_fps) and the
        teacher's (delta_T_deg, delta_e_deg). Returns the status, including who is in command."""
        # plain floats below: on 3 + 2 numbers numpy's per-call overhead dominates (measured
        # 100 us/step with numpy arrays, see benchmarks/bench_rough.py for the current figure)
        cfg = self.config
        try:
            xs = [float(v) for v in x]
            us = [float(v) for v in u_teacher]
        except (TypeError, ValueError):
            raise InputError(
                "MimeticLearner.step: x and u_teacher must be sequences of numbers"
            ) from None
        if len(xs) != cfg.n_inputs or len(us) != cfg.n_outputs:
            raise InputError(
                f"MimeticLearner.step: x has {len(xs)} values, u_teacher {len(us)}; "
                f"need {cfg.n_inputs} and {cfg.n_outputs} (shape mismatch)"
            )
        if not all(math.isfinite(v) for v in xs + us):
            raise InputError(f"MimeticLearner.step: non-finite x {xs} or u_teacher {us}")
        if self._fast:
            u_nn: tuple[float, ...] = self._forward(xs[0], xs[1], xs[2])
        else:
            u_nn = tuple(float(v) for v in self.net.forward(np.array([xs]))[0])
        i_err = self._n_steps % self.error_window
        for k, err2 in enumerate(self._err2):
            err2[i_err] = (us[k] - u_nn[k]) ** 2
        slot = self._n_seen % self.window
        self._x[slot] = [v / s for v, s in zip(xs, self._in_list, strict=True)]
        self._y[slot] = [v / s for v, s in zip(us, self._out_list, strict=True)]
        self._n_seen += 1
        self._n_steps += 1
        if self._n_steps >= self.error_window:
            rms = tuple(math.sqrt(math.fsum(e) / self.error_window) for e in self._err2)
            frac = max(r / g for r, g in zip(rms, self._range_list, strict=True))
        else:
            rms = (math.nan,) * cfg.n_outputs
            frac = math.nan
        if self._n_steps % self.update_every == 0:
            # event-triggered: no round while the a-priori error figure (this step's, NaN until
            # the error window is full) is below skip_below_frac; a growing error resumes them
            if frac < self.skip_below_frac:
                self.n_skipped += 1
            else:
                self._update()
        self._hand_over(t_s, frac)
        u_f = tuple(us)
        status = MimeticStatus(
            t_s=float(t_s),
            u_nn_deg=u_nn,
            u_teacher_deg=u_f,
            u_applied_deg=u_nn if self._in_command else u_f,
            in_command=self._in_command,
            commander="rmnc" if self._in_command else "teacher",
            error_rms_deg=rms,
            error_frac=frac,
            n_updates=self._n_updates,
        )
        self.last_status = status
        return status

    def _hand_over(self, t_s: float, frac: float) -> None:
        if math.isnan(frac):
            return
        if self._in_command:
            if frac > self.hand_back_factor * self.threshold_rms_frac:
                self._in_command = False
                self._below_since = None
                self.n_handbacks += 1
            return
        if frac < self.threshold_rms_frac:
            if self._below_since is None:
                self._below_since = t_s
            if t_s - self._below_since >= self.hold_s:
                self._in_command = True
                self.n_handovers += 1
        else:
            self._below_since = None

    def _update(self) -> None:
        n = min(self._n_seen, self.window)
        xw, yw = self._x[:n], self._y[:n]
        theta = self._theta
        # J'J and J'e from the structured products (normal_equations), not from J itself
        jtj, jte, loss = normal_equations_compiled(theta, xw, yw, self.config)
        for it in range(self.lm_iterations):
            if it > 0:
                jtj, jte, _ = normal_equations_compiled(theta, xw, yw, self.config)
            # J_e = de/dtheta = -jac, so Eq. 10 w - eta (J_e'J_e + mu I)^-1 J_e'e is a "+" here
            accepted = False
            for _ in range(MAX_TRIES):
                cand = theta + self._eta * np.linalg.solve(jtj + self._mu * self._eye, jte)
                r = yw - _forward_raw(cand, xw, self.config)
                cand_loss = float(np.sum(r * r))
                if cand_loss < loss:  # False for nan: a diverged step is rejected
                    theta, loss, accepted = cand, cand_loss, True
                    self._mu = max(self._mu * self._mu_dec, MU_MIN)
                    break
                self._mu = min(self._mu * self._mu_inc, MU_MAX)
            if not accepted:
                break
        self._theta = theta
        # the per-step forward pass straight from theta (the same kernel, same bits, as
        # net_from_raw(...).forward_one); the RoughNet itself only when .net is asked for
        fast = forward_one_from_raw(theta, self.config, self._in_s, self._out_s)
        self._net = (
            None if fast is not None else net_from_raw(theta, self.config, self._in_s, self._out_s)
        )
        self._forward = fast if fast is not None else self.net.forward_one
        self._n_updates += 1


def _forward_raw(theta: FloatArray, xn: FloatArray, config: RoughNetConfig) -> FloatArray:
    """Normalised outputs from raw parameters, the maths of RoughNet.forward without its
    validation (a diverged trial step must give a rejected loss, not an exception)."""
    raw = unflatten(theta, config)
    nu = (
        xn @ (raw["W_L"] + np.logaddexp(0.0, raw["D_W"])).T
        + raw["b_L"]
        + np.logaddexp(0.0, raw["D_b"])
    )
    nl = xn @ raw["W_L"].T + raw["b_L"]
    if config.activation == "tanh":
        fu, fl = np.tanh(nu), np.tanh(nl)
    else:
        fu, fl = 0.5 * (1.0 + np.tanh(0.5 * nu)), 0.5 * (1.0 + np.tanh(0.5 * nl))
    if config.combination == "average":
        h = 0.5 * (fu + fl)
    else:
        beta = 0.5 * (1.0 + np.tanh(0.5 * raw["b_beta"]))
        h = beta * np.maximum(fu, fl) + (1.0 - beta) * np.minimum(fu, fl)
    return h @ raw["W2"].T + raw["b2"]
