"""The rough neural network of the Rough Mimetic Neural Controller (paper section 3.2, Eq. 8-9).

Inputs x = (e_alpha_deg, e_gamma_deg, e_hdot_fps), each divided by a stated input scale; one hidden
layer of ``n_hidden`` rough neurons; a linear output layer whose two outputs (delta_T_deg,
delta_e_deg), multiplied by stated output scales, are the nozzle and elevator angle requests.

A rough neuron j has an upper and a lower part (Eq. 8)::

    net_U = W_U x + b_U,   net_L = W_L x + b_L
    o_U = max(f(net_L), f(net_U)),   o_L = min(f(net_L), f(net_U))          (Eq. 9)
    "average":  o = (o_U + o_L) / 2  (the paper's Eq. 9; equals (f(net_U) + f(net_L)) / 2)
    "weighted": o = beta * o_U + (1 - beta) * o_L,  beta = sigmoid(b_beta) per neuron
    y = output_scale * (W2 o + b2)

Upper >= lower holds by construction: the trainable ("raw") parameters are W_L, D_W, b_L, D_b with
W_U = W_L + softplus(D_W) and b_U = b_L + softplus(D_b). Softplus rather than D**2 because it is
monotone with a nonzero gradient everywhere (D**2 has a zero gradient and a sign symmetry at 0).

The weights file is JSON (see :func:`save_weights`); docs/rmnc.md gives the format.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, cast, get_args

import numpy as np
from numpy.typing import NDArray

from coordland.controllers import compiled
from coordland.errors import InputError

Activation = Literal["tanh", "sigmoid"]
Combination = Literal["average", "weighted"]
ACTIVATIONS: tuple[str, ...] = get_args(Activation)
COMBINATIONS: tuple[str, ...] = get_args(Combination)

FORMAT_NAME = "coordland.rough_net"
FORMAT_VERSION = 1
PARAMETRISATION = "W_U = W_L + softplus(D_W); b_U = b_L + softplus(D_b); beta = sigmoid(b_beta)"
INPUT_NAMES: tuple[str, ...] = ("e_alpha_deg", "e_gamma_deg", "e_hdot_fps")
OUTPUT_NAMES: tuple[str, ...] = ("delta_T_deg", "delta_e_deg")

FloatArray = NDArray[np.float64]

#: The constructor layout of controllers/rmnc/_rough.c this module speaks (its KERNEL_VERSION).
KERNEL_VERSION = 2
_kernel_module, _kernel_problem = compiled.load("coordland.controllers.rmnc._rough", KERNEL_VERSION)


@dataclass(frozen=True, slots=True)
class RoughNetConfig:
    """Layout of a rough network.

    Parameters
    ----------
    n_inputs, n_hidden, n_outputs
        Layer widths; the controller uses 3 inputs (e_alpha, e_gamma, e_hdot) and 2 outputs
        (delta_T, delta_e). The paper does not state n_hidden; 12 is our default.
    activation
        Hidden activation f: "tanh" or "sigmoid".
    combination
        "average" (paper Eq. 9) or "weighted" (trainable beta per neuron, paper Fig. 3 text:
        "combined using weight coefficients or averaging").
    """

    n_inputs: int = 3
    n_hidden: int = 12
    n_outputs: int = 2
    activation: Activation = "tanh"
    combination: Combination = "average"

    def __post_init__(self) -> None:
        for name in ("n_inputs", "n_hidden", "n_outputs"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InputError(
                    f"RoughNetConfig.{name}: must be a positive integer, got {value!r}"
                )
        if self.activation not in ACTIVATIONS:
            raise InputError(
                f"RoughNetConfig.activation: {self.activation!r} is not one of {ACTIVATIONS}"
            )
        if self.combination not in COMBINATIONS:
            raise InputError(
                f"RoughNetConfig.combination: {self.combination!r} is not one of {COMBINATIONS}"
            )

    def to_dict(self) -> dict[str, object]:
        return {
            "n_inputs": self.n_inputs,
            "n_hidden": self.n_hidden,
            "n_outputs": self.n_outputs,
            "activation": self.activation,
            "combination": self.combination,
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, object], source: str = "layout") -> RoughNetConfig:
        """Build from a mapping with exactly the dataclass's keys; InputError names ``source``."""
        keys = ("n_inputs", "n_hidden", "n_outputs", "activation", "combination")
        missing = [k for k in keys if k not in data]
        extra = [k for k in data if k not in keys]
        if missing or extra:
            raise InputError(f"{source}: layout keys missing {missing}, unexpected {extra}")
        try:
            return cls(**cast(dict[str, Any], dict(data)))
        except InputError as exc:
            raise InputError(f"{source}: {exc}") from None

    def explicit_shapes(self) -> dict[str, tuple[int, ...]]:
        """Shapes of the explicit arrays (as stored in the weights file) this layout implies."""
        h, i, o = self.n_hidden, self.n_inputs, self.n_outputs
        shapes: dict[str, tuple[int, ...]] = {
            "W_U": (h, i),
            "W_L": (h, i),
            "b_U": (h,),
            "b_L": (h,),
            "W2": (o, h),
            "b2": (o,),
        }
        if self.combination == "weighted":
            shapes["beta"] = (h,)
        return shapes

    def raw_shapes(self) -> dict[str, tuple[int, ...]]:
        """Shapes of the trainable (raw) parameters, in the order of the flat vector."""
        h, i, o = self.n_hidden, self.n_inputs, self.n_outputs
        shapes: dict[str, tuple[int, ...]] = {
            "W_L": (h, i),
            "D_W": (h, i),
            "b_L": (h,),
            "D_b": (h,),
        }
        if self.combination == "weighted":
            shapes["b_beta"] = (h,)
        shapes["W2"] = (o, h)
        shapes["b2"] = (o,)
        return shapes

    @property
    def n_params(self) -> int:
        return sum(math.prod(s) for s in self.raw_shapes().values())


# --- raw (trainable) parametrisation, shared by the torch trainer and the online learner ---------


def softplus(z: FloatArray) -> FloatArray:
    """log(1 + exp(z)) without overflow (same formula as torch.nn.functional.softplus)."""
    return np.logaddexp(0.0, z)


def softplus_inv(s: FloatArray) -> FloatArray:
    """Inverse of softplus for s > 0: log(expm1(s)), stable for large s."""
    return s + np.log(-np.expm1(-s))


def unflatten(theta: FloatArray, config: RoughNetConfig) -> dict[str, FloatArray]:
    """Split a flat raw parameter vector into named arrays (views, no copy)."""
    if theta.shape != (config.n_params,):
        raise InputError(
            f"raw parameter vector: shape {theta.shape}, layout needs ({config.n_params},)"
        )
    out: dict[str, FloatArray] = {}
    i = 0
    for name, shape in config.raw_shapes().items():
        n = math.prod(shape)
        out[name] = theta[i : i + n].reshape(shape)
        i += n
    return out


def flatten(raw: Mapping[str, FloatArray], config: RoughNetConfig) -> FloatArray:
    """Concatenate named raw arrays into the flat vector, in :meth:`RoughNetConfig.raw_shapes` order."""
    return np.concatenate(
        [np.asarray(raw[k], dtype=np.float64).ravel() for k in config.raw_shapes()]
    )


def init_raw(config: RoughNetConfig, rng: np.random.Generator) -> FloatArray:
    """Seeded initial raw parameters.

    W_L, b_L ~ U(-1, 1) (inputs are scaled to about [-1, 1]); upper minus lower starts small and
    positive, softplus(D) ~ 0.1 (paper: "the initial weights are chosen such that the upper bound
    weight exceeds the lower bound weight"); W2 ~ N(0, 1/n_hidden) * 0.5, b2 = 0; beta = 0.5.
    """
    h, i, o = config.n_hidden, config.n_inputs, config.n_outputs
    raw: dict[str, FloatArray] = {
        "W_L": rng.uniform(-1.0, 1.0, (h, i)),
        "D_W": softplus_inv(rng.uniform(0.05, 0.15, (h, i))),
        "b_L": rng.uniform(-1.0, 1.0, h),
        "D_b": softplus_inv(rng.uniform(0.05, 0.15, h)),
        "W2": rng.normal(0.0, 0.5 / math.sqrt(h), (o, h)),
        "b2": np.zeros(o),
    }
    if config.combination == "weighted":
        raw["b_beta"] = np.zeros(h)
    return flatten(raw, config)


def explicit_from_raw(theta: FloatArray, config: RoughNetConfig) -> dict[str, FloatArray]:
    """Explicit arrays W_U, W_L, b_U, b_L, (beta), W2, b2 from the flat raw vector."""
    raw = unflatten(np.asarray(theta, dtype=np.float64), config)
    out = {
        "W_U": raw["W_L"] + softplus(raw["D_W"]),
        "W_L": raw["W_L"].copy(),
        "b_U": raw["b_L"] + softplus(raw["D_b"]),
        "b_L": raw["b_L"].copy(),
        "W2": raw["W2"].copy(),
        "b2": raw["b2"].copy(),
    }
    if config.combination == "weighted":
        out["beta"] = 0.5 * (1.0 + np.tanh(0.5 * raw["b_beta"]))  # sigmoid, overflow-free
    return out


def raw_from_explicit(
    params: Mapping[str, FloatArray], config: RoughNetConfig, min_gap: float = 1e-9
) -> FloatArray:
    """Inverse of :func:`explicit_from_raw` (to warm-start training from a weights file).

    Gaps upper - lower below ``min_gap`` (and beta outside [1e-12, 1 - 1e-12]) are clipped to be
    invertible, so the round trip is exact only for gaps >= min_gap.
    """
    raw: dict[str, FloatArray] = {
        "W_L": params["W_L"],
        "D_W": softplus_inv(np.maximum(params["W_U"] - params["W_L"], min_gap)),
        "b_L": params["b_L"],
        "D_b": softplus_inv(np.maximum(params["b_U"] - params["b_L"], min_gap)),
        "W2": params["W2"],
        "b2": params["b2"],
    }
    if config.combination == "weighted":
        beta = np.clip(params["beta"], 1e-12, 1.0 - 1e-12)
        raw["b_beta"] = np.log(beta) - np.log1p(-beta)
    return flatten(raw, config)


def _activation(name: str, z: FloatArray) -> FloatArray:
    if name == "tanh":
        return np.tanh(z)
    return 0.5 * (1.0 + np.tanh(0.5 * z))  # sigmoid(z), identical, no exp overflow


# --- the network -----------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class RoughNet:
    """A rough network ready to evaluate, with its scales and training metadata.

    Parameters
    ----------
    config
        The layout.
    params
        Explicit arrays named as in :meth:`RoughNetConfig.explicit_shapes` (W_U, W_L, b_U, b_L,
        W2, b2, and beta for "weighted"); validated on construction (shapes, finite, upper >= lower,
        beta in [0, 1]).
    input_scale
        Physical input units per normalised unit, shape (n_inputs,), > 0.
    output_scale
        Physical output units (deg) per network output unit, shape (n_outputs,), > 0.
    metadata
        Training metadata carried into the weights file (JSON-serialisable).
    source
        Names the origin (a file path) in validation errors.
    """

    config: RoughNetConfig
    params: Mapping[str, FloatArray]
    input_scale: FloatArray
    output_scale: FloatArray
    metadata: Mapping[str, object] = field(default_factory=dict)
    source: str = "rough network"
    # folded copies for the fast path (set in __post_init__)
    _a: FloatArray = field(init=False, repr=False)
    _b: FloatArray = field(init=False, repr=False)
    _w2: FloatArray = field(init=False, repr=False)
    _b2: FloatArray = field(init=False, repr=False)
    _kernel: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cfg = self.config
        params = {k: _as_array(v, f"{self.source}: array {k!r}") for k, v in self.params.items()}
        _check_arrays(params, cfg, self.source)
        in_s = _as_array(self.input_scale, f"{self.source}: input_scale")
        out_s = _as_array(self.output_scale, f"{self.source}: output_scale")
        for name, arr, n in (
            ("input_scale", in_s, cfg.n_inputs),
            ("output_scale", out_s, cfg.n_outputs),
        ):
            if arr.shape != (n,):
                raise InputError(
                    f"{self.source}: {name} has shape {arr.shape}, layout needs ({n},)"
                )
            if not np.all(np.isfinite(arr)) or not np.all(arr > 0):
                raise InputError(
                    f"{self.source}: {name} must be finite and > 0, got {arr.tolist()}"
                )
        for p in params.values():
            p.setflags(write=False)
        in_s.setflags(write=False)
        out_s.setflags(write=False)
        object.__setattr__(self, "params", params)
        object.__setattr__(self, "input_scale", in_s)
        object.__setattr__(self, "output_scale", out_s)
        object.__setattr__(self, "metadata", dict(self.metadata))
        a, b, w2, b2 = _fold(params, cfg, in_s, out_s)
        object.__setattr__(self, "_a", a)
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_w2", w2)
        object.__setattr__(self, "_b2", b2)
        object.__setattr__(self, "_kernel", self._make_kernel())

    def _make_kernel(self, box: tuple[tuple[float, float], ...] | None = None) -> Any:
        """The compiled one-sample forward pass (controllers/rmnc/_rough.c), or None where it
        is not built or the layout is not 3 in, 2 out (numpy then, with one warning). With
        ``box`` ((lo, hi) per input) it clips its inputs to the box first."""
        cfg = self.config
        if cfg.n_inputs != 3 or cfg.n_outputs != 2:
            return None
        if _kernel_module is None:
            compiled.warn_fallback("rough-network kernel", _kernel_problem, "a few us per call")
            return None
        beta = self.params["beta"] if cfg.combination == "weighted" else None
        return _kernel(cfg, self._a, self._b, self._w2, self._b2, beta, box)

    def __getstate__(self) -> dict[str, Any]:
        # the compiled kernel is not picklable: rebuilt from the arrays on unpickling
        return {k: v for k, v in self.__dict__.items() if k != "_kernel"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        object.__setattr__(self, "_kernel", self._make_kernel())

    @property
    def backend(self) -> str:
        """Which path :meth:`forward_one` flies: ``"compiled"`` or ``"numpy"``."""
        return "compiled" if self._kernel is not None else "numpy"

    def weights_sha256(self) -> str:
        """Identifies the network that flies: layout, scales and every explicit array (float64,
        little-endian, in sorted name order); the metadata is not part of it."""
        import hashlib

        h = hashlib.sha256(json.dumps(self.config.to_dict(), sort_keys=True).encode())
        for arr in (self.input_scale, self.output_scale):
            h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
        for name in sorted(self.params):
            h.update(name.encode())
            h.update(np.ascontiguousarray(self.params[name], dtype="<f8").tobytes())
        return h.hexdigest()

    def hidden(self, x: FloatArray) -> FloatArray:
        """Hidden outputs o_j (Eq. 9), shape (n, n_hidden), for physical inputs x (n, n_inputs)."""
        p, cfg = self.params, self.config
        xn = self._check_x(x) / self.input_scale
        fu = _activation(cfg.activation, xn @ p["W_U"].T + p["b_U"])
        fl = _activation(cfg.activation, xn @ p["W_L"].T + p["b_L"])
        if cfg.combination == "average":
            # (max(fl, fu) + min(fl, fu)) / 2 == (fu + fl) / 2 exactly, also in floating point.
            return 0.5 * (fu + fl)
        beta = p["beta"]
        return beta * np.maximum(fl, fu) + (1.0 - beta) * np.minimum(fl, fu)

    def forward(self, x: FloatArray) -> FloatArray:
        """Outputs (n, n_outputs) in degrees for physical inputs x (n, n_inputs)."""
        p = self.params
        return (self.hidden(x) @ p["W2"].T + p["b2"]) * self.output_scale

    def forward_one(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        """One sample, no validation: (delta_T_deg, delta_e_deg). Needs n_inputs=3, n_outputs=2.

        The compiled kernel where it is built (:attr:`backend`), else :meth:`forward_one_numpy`;
        the two differ by rounding only (tests/unit/test_rough_kernel.py)."""
        if self._kernel is not None:
            return self._kernel.one(e_alpha_deg, e_gamma_deg, e_hdot_fps)  # type: ignore[no-any-return]
        return self.forward_one_numpy(e_alpha_deg, e_gamma_deg, e_hdot_fps)

    def clipped_forward_one(
        self, box: tuple[tuple[float, float], ...] | None
    ) -> Callable[[float, float, float], tuple[float, float]]:
        """``f(e_alpha_deg, e_gamma_deg, e_hdot_fps)``: :meth:`forward_one` of the inputs clipped
        to ``box`` ((lo, hi) per input, as ``min(max(x, lo), hi)``; None: no clipping), the clip
        inside the compiled kernel where it is built."""
        if box is None:
            return self.forward_one
        kernel = self._make_kernel(box) if self._kernel is not None else None
        if kernel is not None:
            return kernel.one  # type: ignore[no-any-return]
        (a0, a1), (g0, g1), (h0, h1) = box
        one = self.forward_one_numpy

        def clipped(
            e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
        ) -> tuple[float, float]:
            return one(
                min(max(e_alpha_deg, a0), a1),
                min(max(e_gamma_deg, g0), g1),
                min(max(e_hdot_fps, h0), h1),
            )

        return clipped

    def forward_one_numpy(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        """:meth:`forward_one` in numpy, from the same folded arrays (the reference)."""
        n = self._a @ np.array((e_alpha_deg, e_gamma_deg, e_hdot_fps)) + self._b
        f = np.tanh(n) if self.config.activation == "tanh" else 0.5 * (1.0 + np.tanh(0.5 * n))
        h = self.config.n_hidden
        fu = f[:h]
        fl = f[h:]
        if self.config.combination == "average":
            o = fu + fl
        else:
            beta = self.params["beta"]
            o = beta * np.maximum(fu, fl) + (1.0 - beta) * np.minimum(fu, fl)
        y = self._w2 @ o + self._b2
        return float(y[0]), float(y[1])

    def _check_x(self, x: FloatArray) -> FloatArray:
        arr = np.asarray(x, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != self.config.n_inputs:
            raise InputError(
                f"rough network input: shape {arr.shape}, needs (n, {self.config.n_inputs})"
            )
        return arr


def _fold(
    params: Mapping[str, FloatArray], cfg: RoughNetConfig, in_s: FloatArray, out_s: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The fast path's arrays: one (2H, n_in) matrix on physical inputs, its biases, and the
    output weights and biases with the output scale (and for "average" the 1/2) folded in."""
    a = np.ascontiguousarray(np.vstack([params["W_U"], params["W_L"]]) / in_s)
    b = np.concatenate([params["b_U"], params["b_L"]])
    w2 = params["W2"] * out_s[:, None]
    if cfg.combination == "average":
        w2 = 0.5 * w2
    return a, b, np.ascontiguousarray(w2), params["b2"] * out_s


def _kernel(
    cfg: RoughNetConfig,
    a: FloatArray,
    b: FloatArray,
    w2: FloatArray,
    b2: FloatArray,
    beta: FloatArray | None,
    box: tuple[tuple[float, float], ...] | None = None,
) -> Any:
    """A compiled ``_rough.Net`` from folded arrays (the caller checked that it is built)."""
    assert _kernel_module is not None
    return _kernel_module.Net(
        cfg.n_hidden, cfg.n_outputs, cfg.activation == "tanh", beta is not None,
        a.tobytes(), b.tobytes(), w2.tobytes(), b2.tobytes(),
        np.empty(0) .tobytes() if beta is None else np.ascontiguousarray(beta, dtype=np.float64).tobytes(),
        *([] if box is None else [np.array([lo for lo, _ in box]).tobytes(),
                                  np.array([hi for _, hi in box]).tobytes()]),
    )  # fmt: skip


def forward_one_from_raw(
    theta: FloatArray, config: RoughNetConfig, input_scale: FloatArray, output_scale: FloatArray
) -> Callable[[float, float, float], tuple[float, float]] | None:
    """``net_from_raw(theta, ...).forward_one`` without building (and validating) the
    :class:`RoughNet`: the same compiled kernel from the same folded arrays, so the same bits.
    For the online learner, which replaces its network every round. None where the kernel is
    not built or the layout is not 3 in, 2 out (then build the RoughNet)."""
    if _kernel_module is None or config.n_inputs != 3 or config.n_outputs != 2:
        return None
    params = explicit_from_raw(theta, config)
    a, b, w2, b2 = _fold(params, config, input_scale, output_scale)
    kernel = _kernel(config, a, b, w2, b2, params.get("beta"))
    return kernel.one  # type: ignore[no-any-return]


def net_from_raw(
    theta: FloatArray,
    config: RoughNetConfig,
    input_scale: FloatArray,
    output_scale: FloatArray,
    metadata: Mapping[str, object] | None = None,
) -> RoughNet:
    """A :class:`RoughNet` from a flat raw parameter vector."""
    return RoughNet(
        config,
        explicit_from_raw(theta, config),
        np.asarray(input_scale, dtype=np.float64),
        np.asarray(output_scale, dtype=np.float64),
        metadata if metadata is not None else {},
    )


def _as_array(value: object, what: str) -> FloatArray:
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(f"{what}: not a numeric array") from None


def _check_arrays(params: Mapping[str, FloatArray], cfg: RoughNetConfig, source: str) -> None:
    shapes = cfg.explicit_shapes()
    layout = f"layout {cfg.to_dict()}"
    missing = [k for k in shapes if k not in params]
    if missing:
        raise InputError(f"{source}: array(s) {missing} missing for {layout}")
    extra = [k for k in params if k not in shapes]
    if extra:
        raise InputError(f"{source}: unexpected array(s) {extra} for {layout}")
    for name, shape in shapes.items():
        arr = params[name]
        if arr.shape != shape:
            raise InputError(
                f"{source}: array {name!r} has shape {arr.shape}, {layout} needs {shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{source}: array {name!r} has non-finite values")
    for up, lo in (("W_U", "W_L"), ("b_U", "b_L")):
        bad = int(np.count_nonzero(params[up] < params[lo]))
        if bad:
            raise InputError(
                f"{source}: {bad} element(s) with {up} < {lo} (upper must be >= lower)"
            )
    if "beta" in params and not np.all((params["beta"] >= 0.0) & (params["beta"] <= 1.0)):
        raise InputError(f"{source}: beta outside [0, 1]")


# --- weights file ----------------------------------------------------------------------------


def save_weights(net: RoughNet, path: str | Path) -> Path:
    """Write ``net`` as a JSON weights file and return its path.

    JSON because the parameters are a few hundred numbers: Python writes floats with repr, which
    reads back bit-identically; the metadata is human-readable and diffable; nothing is unpickled.
    """
    doc = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "layout": net.config.to_dict(),
        "parametrisation": PARAMETRISATION,
        "input_names": list(INPUT_NAMES[: net.config.n_inputs]),
        "output_names": list(OUTPUT_NAMES[: net.config.n_outputs]),
        "input_scale": net.input_scale.tolist(),
        "output_scale": net.output_scale.tolist(),
        "arrays": {k: np.asarray(v).tolist() for k, v in net.params.items()},
        "training": dict(net.metadata),
    }
    out = Path(path)
    tmp = out.with_name(out.name + ".partial")
    tmp.write_text(json.dumps(doc, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    tmp.replace(out)
    return out


def load_weights(path: str | Path, expect: RoughNetConfig | None = None) -> RoughNet:
    """Read and validate a weights file written by :func:`save_weights`.

    Raises InputError (naming the file and the problem) if the file is unreadable, not a weights
    file, lacks a valid layout, has a missing, extra, wrongly shaped or non-finite array, violates
    upper >= lower, or (with ``expect``) has a different layout.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read weights file ({exc.__class__.__name__})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{p}: not a weights file (invalid JSON: {exc.msg})") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT_NAME:
        raise InputError(f"{p}: not a weights file (no 'format': {FORMAT_NAME!r})")
    if doc.get("format_version") != FORMAT_VERSION:
        raise InputError(
            f"{p}: format_version {doc.get('format_version')!r}, this reader knows {FORMAT_VERSION}"
        )
    for key, kind in (("layout", dict), ("arrays", dict), ("training", dict)):
        if not isinstance(doc.get(key), kind):
            raise InputError(f"{p}: '{key}' missing or not an object")
    config = RoughNetConfig.from_dict(doc["layout"], source=f"{p}: layout")
    if expect is not None and config != expect:
        raise InputError(
            f"{p}: layout {config.to_dict()} does not match the required {expect.to_dict()}"
        )
    for key in ("input_scale", "output_scale"):
        if key not in doc:
            raise InputError(f"{p}: '{key}' missing")
    arrays = {k: _as_array(v, f"{p}: array {k!r}") for k, v in doc["arrays"].items()}
    return RoughNet(
        config,
        arrays,
        _as_array(doc["input_scale"], f"{p}: input_scale"),
        _as_array(doc["output_scale"], f"{p}: output_scale"),
        doc["training"],
        source=str(p),
    )
