"""Mamdani inference for the paper's fuzzy teacher (section 3.1, Eq. 7, Table 1).

Three inputs (errors, measured minus desired, of angle of attack, flight-path angle and altitude
rate) and two outputs (TVC nozzle angle and elevator angle, degrees), defined entirely by a
:class:`~coordland.controllers.fuzzy.spec.FuzzySpec` (default: ``data/fuzzy_default.json``).

Inference, per output:

0. multiply each input by its ``scaling.input_gain`` (the map's input normalisation);
1. clip each input to its universe (pyfuzzylite's ``lock_range=True``; its default does not clip);
2. memberships ``mu = exp(-(x - c)**2 / (2 sigma**2))`` (Eq. 7);
3. rule strength ``w = AND(mu_a, mu_b)`` (min or product);
4. implication ``min(w, mu_out(y))`` or ``w * mu_out(y)``, aggregation ``max`` over the rules;
5. centroid on the midpoints of ``resolution`` equal cells of the output universe;
6. multiply by the output's ``sign`` and its ``scaling.output_gain``.

If every rule strength underflows to zero (impossible with Gaussian sets in double precision
for the shipped universes) the output is 0.0, not NaN.

Two implementations of the same inference (docs/fuzzy.md, "Which path flies"):

- **compiled** (``controllers/fuzzy/_mamdani.c``, built by ``make setup``): flies whenever it is
  built, for :meth:`MamdaniEngine.evaluate_one` and :meth:`MamdaniEngine.evaluate` alike, so the
  two stay bit-identical to each other. It differs from the numpy path only in ``exp`` (the C
  library's; numpy uses its own SIMD one), by at most a few 1e-15 deg on the shipped spec;
  deterministic (tests/unit/test_fuzzy_kernel.py bounds the difference over random inputs).
- **numpy** (:meth:`MamdaniEngine.evaluate_numpy`, :meth:`MamdaniEngine.evaluate_one_numpy`): the
  reference the compiled path is tested against, and the fallback where the extension is not
  built (one warning per process).

Examples
--------
>>> eng = MamdaniEngine(load_default_spec())
>>> dt, de = eng.evaluate_one(0.0, 0.0, 0.0)
>>> abs(dt) < 1e-9 and abs(de) < 1e-9
True
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np

from coordland.controllers import compiled
from coordland.controllers.fuzzy.spec import (
    INPUT_LABELS,
    INPUT_NAMES,
    OUTPUT_NAMES,
    FuzzySpec,
    OutputSpec,
    default_bounds,
)
from coordland.errors import InputError

__all__ = [
    "BACKENDS",
    "DEFAULT_SPEC_PATH",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "FuzzySpec",
    "MamdaniEngine",
    "default_bounds",
    "load_default_spec",
    "output_grid",
]

#: The shipped rule bases, centres and widths.
DEFAULT_SPEC_PATH: Path = Path(
    str(resources.files("coordland.controllers") / "data" / "fuzzy_default.json")
)

Backend = Literal["auto", "compiled", "numpy"]
#: ``auto``: the compiled kernel if it is built, else numpy (with one warning per process).
BACKENDS: tuple[str, ...] = ("auto", "compiled", "numpy")
#: The constructor layout of controllers/fuzzy/_mamdani.c this module speaks (its KERNEL_VERSION).
KERNEL_VERSION = 1


_kernel_module, _kernel_problem = compiled.load(
    "coordland.controllers.fuzzy._mamdani", KERNEL_VERSION
)


def kernel_status() -> str:
    """``"compiled"`` if the compiled kernel is available, else why it is not."""
    return "compiled" if _kernel_module is not None else _kernel_problem


#: Rows per block in :meth:`MamdaniEngine.evaluate` (two (rows, resolution) buffers; measured
#: fastest of 32..512 on this machine's 1 MiB L2).
_BLOCK_ROWS = 128


def load_default_spec() -> FuzzySpec:
    """The spec in :data:`DEFAULT_SPEC_PATH`."""
    return FuzzySpec.load(DEFAULT_SPEC_PATH)


def output_grid(out: OutputSpec, resolution: int) -> np.ndarray:
    """Midpoints of ``resolution`` equal cells of ``out``'s universe (the centroid's nodes).

    Same nodes as ``fuzzylite.Op.midpoints(lo, hi, resolution)``.
    """
    lo, hi = out.universe
    return lo + (np.arange(resolution) + 0.5) * ((hi - lo) / resolution)


class MamdaniEngine:
    """Evaluate a :class:`FuzzySpec`: batched (:meth:`evaluate`) or one sample (:meth:`evaluate_one`).

    Parameters
    ----------
    spec
        The validated definition; the engine precomputes the output membership grids from it,
        so build a new engine for new parameters (cheap: about 0.1 ms).
    backend
        ``"auto"`` (default): the compiled kernel where it is built, otherwise the numpy path
        with a one-time :class:`RuntimeWarning`; ``"compiled"``: the kernel or InputError;
        ``"numpy"``: the reference path. :attr:`backend` says which one flies.
    """

    def __init__(self, spec: FuzzySpec, backend: Backend = "auto") -> None:
        if backend not in BACKENDS:
            raise InputError(f"fuzzy engine backend {backend!r}: valid: {', '.join(BACKENDS)}")
        self._spec = spec
        ops = spec.operators
        self._and_min = ops.and_op == "min"
        self._impl_min = ops.implication == "min"
        # inputs: clip bounds, centres, 1 / (2 sigma^2)
        self._lo = np.array([v.universe[0] for v in spec.inputs])
        self._hi = np.array([v.universe[1] for v in spec.inputs])
        self._gin = np.array(spec.scaling.input_gain, dtype=np.float64)
        self._gin_t = tuple(float(g) for g in spec.scaling.input_gain)
        self._c = np.array([[s.centre for s in v.sets] for v in spec.inputs])  # (3, 7)
        self._k = np.array([[0.5 / s.width**2 for s in v.sets] for v in spec.inputs])
        # outputs: grids and membership grids, padded to a common set count with zero rows
        n_out = len(spec.outputs)
        n_sets = max(len(o.sets) for o in spec.outputs)
        res = ops.resolution
        self._n_sets = n_sets
        self._y = np.stack([output_grid(o, res) for o in spec.outputs])  # (2, R)
        self._m = np.zeros((n_out, n_sets, res))  # (2, L, R)
        for j, o in enumerate(spec.outputs):
            for k, s in enumerate(o.sets):
                self._m[j, k] = np.exp(-((self._y[j] - s.centre) ** 2) / (2.0 * s.width**2))
        self._m_flat = self._m.reshape(n_out * n_sets, res)
        gout = spec.scaling.output_gain
        self._sign = np.array([float(o.sign) * g for o, g in zip(spec.outputs, gout, strict=True)])
        self._sign_t = tuple(float(x) for x in self._sign)
        # rule bases: input columns and, per rule (i, j) in row-major order, the output set index
        self._pairs: list[tuple[int, int]] = []
        self._conseq: list[np.ndarray] = []  # (49,) output set index per flattened (i, j)
        n7 = len(INPUT_LABELS)
        first, second, slot = [], [], []  # scalar path: flat indices into mu (3 * 7,) and act
        for j, rb in enumerate(spec.rule_bases):
            labels = [s.label for s in spec.outputs[j].sets]
            table = rb.table()
            p, q = (INPUT_NAMES.index(n) for n in rb.inputs)
            self._pairs.append((p, q))
            idx = np.array(
                [labels.index(table[(a, b)]) for a in INPUT_LABELS for b in INPUT_LABELS]
            )
            self._conseq.append(idx)
            for r in range(idx.size):
                first.append(p * n7 + r // n7)
                second.append(q * n7 + r % n7)
                slot.append(j * n_sets + int(idx[r]))
        # group the rules by the (output, set) slot they conclude, for one maximum.reduceat
        order = np.argsort(np.array(slot), kind="stable")
        slots_sorted = np.array(slot)[order]
        self._r_first = np.array(first)[order]
        self._r_second = np.array(second)[order]
        self._r_starts = np.flatnonzero(np.r_[True, slots_sorted[1:] != slots_sorted[:-1]])
        self._r_slots = slots_sorted[self._r_starts]
        self._act1 = np.zeros(n_out * n_sets)
        self._lo_t = tuple(float(x) for x in self._lo)
        self._hi_t = tuple(float(x) for x in self._hi)
        self._buf1 = np.empty((n_out * n_sets, res))
        self._backend_asked = backend
        self._kernel = self._make_kernel(backend)

    def __getstate__(self) -> dict[str, Any]:
        # the compiled kernel is not picklable: rebuilt from the arrays on unpickling
        return {k: v for k, v in self.__dict__.items() if k != "_kernel"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._kernel = self._make_kernel(self._backend_asked)

    def _make_kernel(self, backend: str) -> Any:
        if backend == "numpy":
            return None
        if _kernel_module is None:
            if backend == "compiled":
                raise InputError(
                    f"fuzzy engine backend 'compiled': the kernel is {_kernel_problem}"
                )
            compiled.warn_fallback("fuzzy kernel", _kernel_problem, "about 10x slower per call")
            return None
        # per rule (in the reduceat order), its (output, set) slot
        slots = np.repeat(self._r_slots, np.diff(np.r_[self._r_starts, self._r_first.size]))
        i32 = np.int32
        return _kernel_module.Kernel(
            self._and_min, self._impl_min, self._c.shape[1], self._n_sets, self._y.shape[1],
            self._gin.tobytes(), self._lo.tobytes(), self._hi.tobytes(),
            np.ascontiguousarray(self._c).tobytes(), np.ascontiguousarray(self._k).tobytes(),
            self._r_first.astype(i32).tobytes(), self._r_second.astype(i32).tobytes(),
            slots.astype(i32).tobytes(),
            np.array([len(o.sets) for o in self._spec.outputs], dtype=i32).tobytes(),
            self._sign.tobytes(), np.ascontiguousarray(self._m).tobytes(), self._y.tobytes(),
            InputError, INPUT_NAMES,
        )  # fmt: skip

    @property
    def backend(self) -> str:
        """Which path flies: ``"compiled"`` or ``"numpy"``."""
        return "compiled" if self._kernel is not None else "numpy"

    @property
    def spec(self) -> FuzzySpec:
        """The definition this engine evaluates."""
        return self._spec

    @property
    def output_grids(self) -> np.ndarray:
        """Centroid nodes, shape (n_outputs, resolution)."""
        return self._y.copy()

    # -- batched -------------------------------------------------------------------------
    def memberships(self, x: np.ndarray) -> np.ndarray:
        """Membership of each (normalised, clipped) input in each set, shape (n, 3, 7)."""
        xc = np.clip(self._check_batch(x) * self._gin, self._lo, self._hi)
        return np.exp(-((xc[:, :, None] - self._c[None]) ** 2) * self._k[None])

    def activations(self, x: np.ndarray) -> np.ndarray:
        """Per output and output set, the max strength of the rules concluding it: (n, 2, L)."""
        mu = self.memberships(x)
        n = mu.shape[0]
        act = np.zeros((n, len(self._pairs), self._n_sets))
        for j, ((p, q), idx) in enumerate(zip(self._pairs, self._conseq, strict=True)):
            a, b = mu[:, p, :, None], mu[:, q, None, :]
            w = (np.minimum(a, b) if self._and_min else a * b).reshape(n, a.shape[1] * b.shape[2])
            for k in range(self._n_sets):
                sel = np.flatnonzero(idx == k)
                if sel.size:
                    act[:, j, k] = w[:, sel].max(axis=1)
        return act

    def rule_strengths(self, x: np.ndarray) -> np.ndarray:
        """Firing strength of every rule, shape (n, 2, 49): per output's rule base, the rules in
        row-major order of (label of its first input, label of its second input)."""
        mu = self.memberships(x)
        n = mu.shape[0]
        out = np.empty((n, len(self._pairs), len(INPUT_LABELS) ** 2))
        for j, (p, q) in enumerate(self._pairs):
            a, b = mu[:, p, :, None], mu[:, q, None, :]
            w = np.minimum(a, b) if self._and_min else a * b
            out[:, j] = w.reshape(n, -1)
        return out

    def evaluate(self, x: np.ndarray) -> np.ndarray:
        """Outputs for each row of ``x`` (on the path :attr:`backend` names).

        Parameters
        ----------
        x
            Shape (n, 3): columns ``e_alpha_deg, e_gamma_deg, e_hdot_fps``.

        Returns
        -------
        numpy.ndarray
            Shape (n, 2): columns ``delta_t_deg, delta_e_deg``.
        """
        if self._kernel is None:
            return self.evaluate_numpy(x)
        arr = np.ascontiguousarray(self._check_batch(x))
        out = np.empty((arr.shape[0], len(self._pairs)))
        self._kernel.batch(arr, out)
        return out

    def evaluate_numpy(self, x: np.ndarray) -> np.ndarray:
        """:meth:`evaluate` on the numpy reference path."""
        act = self.activations(x)
        n, n_out, n_sets = act.shape
        res = self._y.shape[1]
        out = np.empty((n, n_out))
        rows = min(n, _BLOCK_ROWS)
        agg_buf, tmp_buf = np.empty((rows, res)), np.empty((rows, res))
        implication = np.minimum if self._impl_min else np.multiply
        for j in range(n_out):
            m, y = self._m[j], self._y[j]
            for s in range(0, n, _BLOCK_ROWS):
                a = act[s : s + _BLOCK_ROWS, j]
                agg, tmp = agg_buf[: a.shape[0]], tmp_buf[: a.shape[0]]
                # aggregation = max over the output sets of the implied sets (a loop over the
                # sets is faster than one (rows, sets, res) buffer: it stays in cache)
                implication(a[:, 0, None], m[0], out=agg)
                for k in range(1, n_sets):
                    implication(a[:, k, None], m[k], out=tmp)
                    np.maximum(agg, tmp, out=agg)
                # row sums (pairwise, per row) rather than a BLAS product, so that a row's
                # result does not depend on the batch it is in and equals evaluate_one's
                den = agg.sum(axis=1)
                num = np.multiply(agg, y, out=tmp).sum(axis=1)
                with np.errstate(invalid="ignore", divide="ignore"):
                    out[s : s + a.shape[0], j] = np.where(den > 0.0, num / den, 0.0)
        return out * self._sign

    def _check_batch(self, x: np.ndarray) -> np.ndarray:
        arr = np.asarray(x, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != len(INPUT_NAMES):
            raise InputError(f"fuzzy engine input: expected shape (n, 3), got {arr.shape}")
        if not np.isfinite(arr).all():
            raise InputError("fuzzy engine input: non-finite value in the batch")
        return arr

    # -- one sample ----------------------------------------------------------------------
    def evaluate_one(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        """``(delta_t_deg, delta_e_deg)`` for one sample; bit-identical to :meth:`evaluate`."""
        if self._kernel is not None:
            return self._kernel.one(e_alpha_deg, e_gamma_deg, e_hdot_fps)  # type: ignore[no-any-return]
        return self.evaluate_one_numpy(e_alpha_deg, e_gamma_deg, e_hdot_fps)

    def evaluate_one_numpy(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        """:meth:`evaluate_one` on the numpy reference path; bit-identical to
        :meth:`evaluate_numpy`."""
        xs = [e_alpha_deg, e_gamma_deg, e_hdot_fps]
        for i, x in enumerate(xs):
            if not math.isfinite(x):
                raise InputError(f"fuzzy engine input: {INPUT_NAMES[i]} is not finite ({x})")
            xs[i] = min(max(x * self._gin_t[i], self._lo_t[i]), self._hi_t[i])
        mu = np.exp(-((np.array(xs)[:, None] - self._c) ** 2) * self._k).ravel()
        a1, a2 = mu[self._r_first], mu[self._r_second]
        w = np.minimum(a1, a2) if self._and_min else a1 * a2
        act = self._act1
        act[self._r_slots] = np.maximum.reduceat(w, self._r_starts)
        b = self._buf1
        if self._impl_min:
            np.minimum(act[:, None], self._m_flat, out=b)
        else:
            np.multiply(act[:, None], self._m_flat, out=b)
        agg = b.reshape(self._m.shape).max(axis=1)
        d0, d1 = agg.sum(axis=1).tolist()
        n0, n1 = (agg * self._y).sum(axis=1).tolist()
        t = n0 / d0 if d0 > 0.0 else 0.0
        e = n1 / d1 if d1 > 0.0 else 0.0
        return t * self._sign_t[0], e * self._sign_t[1]
