"""Optimal pitch-plane control allocation between the elevator and the TVC nozzle.

Every controller's pitch command goes through :class:`PitchAllocator`. It solves, each step, the
weighted least-squares allocation problem of Härkegård (O. Härkegård, "Efficient active set
algorithms for solving constrained least squares problems in aircraft control allocation",
Proc. 41st IEEE CDC, 2002) for two actuators ``u = [delta_e, delta_T]``:

    minimise  ||W_u (u - u_p)||^2 + gamma ||W_v (B u - v)||^2
    over      the position-limit box  intersected with  [u_prev - r dt, u_prev + r dt]

with a one-row effectiveness ``B`` (``dCm/du`` per radian, from
:func:`coordland.controllers.allocation.effectiveness.pitch_effectiveness`) and a pitching-moment
coefficient demand ``v = Delta Cm``.

Scaling (the problem is posed and solved in these variables)
------------------------------------------------------------
* ``x_i = u_i / s_i`` with ``s_i`` the half-range of actuator i's position limits, so each
  actuator's full travel is 2 units of ``x``.
* ``b_i = B_i s_i / beta`` and ``v_hat = v / beta`` with ``beta = ||(B_1 s_1, B_2 s_2)||_2``
  (``beta = 1`` when both entries are 0), so ``|b| = 1``.
* Cost ``J(x) = w_e^2 (x_1 - p_1)^2 + w_T^2 (x_2 - p_2)^2 + gamma (b . x - v_hat)^2``, i.e.
  ``W_u = diag(w_e, w_T)`` acts on the normalised deflections and ``W_v = 1/beta``.
  With ``gamma = 1e6`` and unit weights an unsaturated allocation misses ``v - B u_p`` by
  about 1e-6 of itself.

Solution (exact, closed form, deterministic): see :func:`solve_box_wls`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from coordland.controllers import compiled
from coordland.errors import InputError

_RAD_PER_DEG = math.pi / 180.0

LIMIT_NAMES: tuple[str, ...] = (
    "elevator_min",
    "elevator_max",
    "tvc_min",
    "tvc_max",
    "elevator_rate",
    "tvc_rate",
)


@dataclass(frozen=True, slots=True)
class AllocatorConfig:
    """Actuator limits and allocation weights.

    Position limits: paper Table 2 (delta_E and delta_T in [-20, 20] deg). The paper gives no
    rate limits; 40 deg/s (elevator) and 30 deg/s (nozzle) are this project's choice (issue 3),
    and the JSBSim actuator components in ``systems/`` must use the same rates so that the
    allocator never asks for a move the simulated actuator cannot make.
    """

    elevator_limits_deg: tuple[float, float] = (-20.0, 20.0)  # paper Table 2
    tvc_limits_deg: tuple[float, float] = (-20.0, 20.0)  # paper Table 2
    elevator_rate_dps: float = 40.0  # project choice (issue 3); = JSBSim elevator actuator rate
    tvc_rate_dps: float = 30.0  # project choice (issue 3); = JSBSim nozzle actuator rate
    weight_elevator: float = 1.0  # W_u on the normalised elevator deflection
    weight_tvc: float = 1.0  # W_u on the normalised nozzle deflection
    gamma: float = 1e6  # moment-error weight; Härkegård (2002) uses a large gamma

    def __post_init__(self) -> None:
        for name in ("elevator_limits_deg", "tvc_limits_deg"):
            lim = getattr(self, name)
            if not isinstance(lim, tuple | list) or len(lim) != 2:
                raise InputError(f"{name}: must be a pair (min_deg, max_deg), got {lim!r}")
            lo, hi = lim
            if not (_is_number(lo) and _is_number(hi)) or not (
                math.isfinite(lo) and math.isfinite(hi)
            ):
                raise InputError(f"{name}: both limits must be finite numbers, got {lim!r}")
            if not lo < hi:
                raise InputError(f"{name}: min must be < max, got {lim!r}")
        for name in ("elevator_rate_dps", "tvc_rate_dps", "weight_elevator", "weight_tvc", "gamma"):
            val = getattr(self, name)
            if not _is_number(val) or not math.isfinite(val) or val <= 0.0:
                raise InputError(f"{name}: must be a finite number > 0, got {val!r}")


#: The constructor layout of controllers/allocation/_wls.c this module speaks (its KERNEL_VERSION).
KERNEL_VERSION = 1
_kernel_module, _kernel_problem = compiled.load(
    "coordland.controllers.allocation._wls", KERNEL_VERSION
)


def _is_number(x: object) -> bool:
    if type(x) is float:  # the usual case, decided without the isinstance chain
        return True
    return isinstance(x, int | float | np.floating | np.integer) and not isinstance(x, bool)


@dataclass(frozen=True, slots=True)
class Allocation:
    """One step's allocation (degrees) and the moment it achieves.

    ``active_limits`` names the limits the result sits on, in the order of ``LIMIT_NAMES``;
    a rate name appears when the rate box, not the position box, is the bound reached.
    """

    elevator_deg: float
    tvc_deg: float
    v_demand: float  # Delta Cm asked for
    v_achieved: float  # B . u with u the returned deflections (rad)
    active_limits: tuple[str, ...]


def solve_box_wls(
    a1: float,
    a2: float,
    p1: float,
    p2: float,
    b1: float,
    b2: float,
    v: float,
    gamma: float,
    lo1: float,
    hi1: float,
    lo2: float,
    hi2: float,
) -> tuple[float, float]:
    """Exact minimiser of a two-variable weighted least-squares problem on a box.

    Minimises ``J(x) = a1 (x1-p1)^2 + a2 (x2-p2)^2 + gamma (b1 x1 + b2 x2 - v)^2`` subject to
    ``lo1 <= x1 <= hi1``, ``lo2 <= x2 <= hi2`` (``lo == hi`` allowed), with ``a1, a2, gamma > 0``
    so that ``J`` is strictly convex and the minimiser unique.

    1. The unconstrained minimiser ``x* = p + A^-1 b (v - b.p) / (b A^-1 b + 1/gamma)``; if it is
       in the box it is the answer.
    2. Otherwise the answer is on the box boundary (an interior constrained minimum of a convex
       function would be the unconstrained one). On each of the four edges ``x_i = bound`` the
       restriction of ``J`` is a 1-D convex quadratic in the other variable, so its minimiser on
       the edge is the 1-D stationary point clipped to the edge; corners come from the clip.
    3. The best edge candidate wins. Candidates are compared by the exact difference
       ``J(x) - J(y) = sum a_i (x_i-y_i)(x_i+y_i-2p_i) + gamma (b.(x-y)) (b.(x+y) - 2v)``, whose
       rounding error is proportional to ``|x - y|`` (comparing the two costs themselves loses
       ~eps*J, which picked the wrong edge near corners of saturated problems). Ties keep the
       earlier candidate in the order (x1=lo1, x1=hi1, x2=lo2, x2=hi2).

    Returns
    -------
    tuple of float
        ``(x1, x2)``; a variable on a bound equals that bound exactly.
    """
    # 1. unconstrained optimum
    c1 = b1 / a1
    c2 = b2 / a2
    k = (v - b1 * p1 - b2 * p2) / (b1 * c1 + b2 * c2 + 1.0 / gamma)
    x1 = p1 + c1 * k
    x2 = p2 + c2 * k
    if lo1 <= x1 <= hi1 and lo2 <= x2 <= hi2:
        return x1, x2

    # 2. edge candidates: 1-D minimiser of the free variable, clipped
    gb1 = gamma * b1
    gb2 = gamma * b2
    d1 = a1 + gb1 * b1
    d2 = a2 + gb2 * b2
    n1 = a1 * p1 + gb1 * v
    n2 = a2 * p2 + gb2 * v

    best1 = lo1
    y = (n2 - gb2 * b1 * lo1) / d2
    best2 = lo2 if y < lo2 else hi2 if y > hi2 else y

    for c1_, c2_ in (
        (hi1, (n2 - gb2 * b1 * hi1) / d2),
        ((n1 - gb1 * b2 * lo2) / d1, lo2),
        ((n1 - gb1 * b2 * hi2) / d1, hi2),
    ):
        # clip the free coordinate (the fixed one is already a bound)
        if c1_ < lo1:
            c1_ = lo1
        elif c1_ > hi1:
            c1_ = hi1
        if c2_ < lo2:
            c2_ = lo2
        elif c2_ > hi2:
            c2_ = hi2
        # 3. exact cost difference J(c) - J(best)
        e1 = c1_ - best1
        e2 = c2_ - best2
        diff = (
            a1 * e1 * (c1_ + best1 - 2.0 * p1)
            + a2 * e2 * (c2_ + best2 - 2.0 * p2)
            + gamma * (b1 * e1 + b2 * e2) * (b1 * (c1_ + best1) + b2 * (c2_ + best2) - 2.0 * v)
        )
        if diff < 0.0:
            best1 = c1_
            best2 = c2_
    return best1, best2


def _pair(name: str, value: Sequence[float] | np.ndarray) -> tuple[float, float]:
    """Two finite floats from a length-2 sequence, or InputError naming ``name``."""
    if type(value) is tuple and len(value) == 2:  # the per-step case: two finite floats
        x, y = value
        if type(x) is float and type(y) is float and math.isfinite(x) and math.isfinite(y):
            return x, y
    try:
        if isinstance(value, np.ndarray):
            if value.shape != (2,):
                raise InputError(f"{name}: must have shape (2,), got shape {value.shape}")
            first, second = value.tolist()
        else:
            first, second = value
        x, y = float(first), float(second)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: must be two numbers, got {value!r}") from exc
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InputError(f"{name}: must be finite, got {value!r}")
    return x, y


def control_moment(
    b_per_rad: np.ndarray | Sequence[float], elevator_deg: float, tvc_deg: float
) -> float:
    """``B . u``: the Delta Cm the linear model gives the deflections (degrees in).

    ``v`` for :meth:`PitchAllocator.allocate` lives in this model. A controller that wants an
    increment ``dCm`` over the present deflections ``u0`` asks for
    ``v = control_moment(B, *allocator.last_deg) + dCm``.
    """
    b1, b2 = _pair("b_per_rad", b_per_rad)
    return (b1 * float(elevator_deg) + b2 * float(tvc_deg)) * _RAD_PER_DEG


class PitchAllocator:
    """Allocates a pitching-moment demand to the elevator and the TVC nozzle, step by step.

    The allocator remembers its last output (set by :meth:`reset`, initially the position
    nearest 0 inside the limits) and limits each step's change by ``rate * dt_s``.

    Examples
    --------
    >>> import numpy as np
    >>> alloc = PitchAllocator(AllocatorConfig())
    >>> alloc.reset(elevator_deg=0.0, tvc_deg=0.0)
    >>> out = alloc.allocate(np.array([-1.5, -0.3]), -0.01, (0.0, 0.0), dt_s=0.025)
    >>> round(out.elevator_deg, 4), round(out.tvc_deg, 4), out.active_limits
    (0.3673, 0.0735, ())
    """

    def __init__(self, config: AllocatorConfig) -> None:
        if not isinstance(config, AllocatorConfig):
            raise InputError(f"config: must be an AllocatorConfig, got {type(config).__name__}")
        self.config = config
        self._lo1, self._hi1 = (float(x) for x in config.elevator_limits_deg)
        self._lo2, self._hi2 = (float(x) for x in config.tvc_limits_deg)
        self._s1_deg = 0.5 * (self._hi1 - self._lo1)  # half-ranges: the scaling of x
        self._s2_deg = 0.5 * (self._hi2 - self._lo2)
        self._s1_rad = self._s1_deg * _RAD_PER_DEG
        self._s2_rad = self._s2_deg * _RAD_PER_DEG
        self._a1 = float(config.weight_elevator) ** 2
        self._a2 = float(config.weight_tvc) ** 2
        self._r1_dps = float(config.elevator_rate_dps)
        self._r2_dps = float(config.tvc_rate_dps)
        self._gamma = float(config.gamma)
        self._u1_deg = min(max(0.0, self._lo1), self._hi1)
        self._u2_deg = min(max(0.0, self._lo2), self._hi2)

    @property
    def last_deg(self) -> tuple[float, float]:
        """The last allocated (elevator_deg, tvc_deg), from which the next step's rate box is."""
        return self._u1_deg, self._u2_deg

    def reset(self, elevator_deg: float, tvc_deg: float) -> None:
        """Start a run from these actuator positions (must lie within the position limits)."""
        for name, val, lo, hi in (
            ("elevator_deg", elevator_deg, self._lo1, self._hi1),
            ("tvc_deg", tvc_deg, self._lo2, self._hi2),
        ):
            if not _is_number(val) or not math.isfinite(val):
                raise InputError(f"{name}: must be a finite number, got {val!r}")
            if not lo <= val <= hi:
                raise InputError(f"{name}: {val!r} is outside the position limits [{lo}, {hi}]")
        self._u1_deg = float(elevator_deg)
        self._u2_deg = float(tvc_deg)

    def _box(self, dt_s: float) -> tuple[float, float, float, float, float, float, float, float]:
        """Position box intersected with the rate box: (lo1, hi1, lo2, hi2, rate bounds...)."""
        step1 = self._r1_dps * dt_s
        step2 = self._r2_dps * dt_s
        rlo1 = self._u1_deg - step1
        rhi1 = self._u1_deg + step1
        rlo2 = self._u2_deg - step2
        rhi2 = self._u2_deg + step2
        return (
            self._lo1 if self._lo1 > rlo1 else rlo1,
            self._hi1 if self._hi1 < rhi1 else rhi1,
            self._lo2 if self._lo2 > rlo2 else rlo2,
            self._hi2 if self._hi2 < rhi2 else rhi2,
            rlo1,
            rhi1,
            rlo2,
            rhi2,
        )

    def _finish(
        self,
        e_deg: float,
        t_deg: float,
        box: tuple[float, float, float, float, float, float, float, float],
        b1: float,
        b2: float,
        v: float,
    ) -> Allocation:
        lo1, hi1, lo2, hi2, rlo1, rhi1, rlo2, rhi2 = box
        active: list[str] = []
        if e_deg == lo1 and lo1 == self._lo1:
            active.append("elevator_min")
        if e_deg == hi1 and hi1 == self._hi1:
            active.append("elevator_max")
        if t_deg == lo2 and lo2 == self._lo2:
            active.append("tvc_min")
        if t_deg == hi2 and hi2 == self._hi2:
            active.append("tvc_max")
        if (e_deg == lo1 and lo1 == rlo1) or (e_deg == hi1 and hi1 == rhi1):
            active.append("elevator_rate")
        if (t_deg == lo2 and lo2 == rlo2) or (t_deg == hi2 and hi2 == rhi2):
            active.append("tvc_rate")
        self._u1_deg = e_deg
        self._u2_deg = t_deg
        return Allocation(
            e_deg,
            t_deg,
            v,
            (b1 * e_deg + b2 * t_deg) * _RAD_PER_DEG,
            tuple(active),
        )

    @staticmethod
    def _check_step(v: float, p1: float, p2: float, dt_s: float) -> None:
        if not math.isfinite(v + p1 + p2 + dt_s) or dt_s < 0.0:
            for name, val in (("v_demand", v), ("preferred_deg", p1), ("preferred_deg", p2)):
                if not math.isfinite(val):
                    raise InputError(f"{name}: must be finite, got {val!r}")
            if not (math.isfinite(dt_s) and dt_s >= 0.0):
                raise InputError(f"dt_s: must be a finite number >= 0, got {dt_s!r}")

    def allocate(
        self,
        b_per_rad: np.ndarray | Sequence[float],
        v_demand: float,
        preferred_deg: tuple[float, float],
        dt_s: float,
    ) -> Allocation:
        """Allocate the moment demand ``v_demand`` (Delta Cm) for one step of ``dt_s`` seconds.

        Parameters
        ----------
        b_per_rad
            ``[dCm/d(delta_e), dCm/d(delta_T)]`` per radian (see ``pitch_effectiveness``).
        v_demand
            Pitching-moment coefficient increment to produce, ``B . u``.
        preferred_deg
            ``u_p``: the (elevator, tvc) pair the cost pulls toward (trim or neutral point, or a
            controller's own request); it may lie outside the limits.
        dt_s
            Step length; the rate box is ``last +- rate * dt_s``.
        """
        b1, b2 = _pair("b_per_rad", b_per_rad)
        try:
            v = float(v_demand)
            p1, p2 = float(preferred_deg[0]), float(preferred_deg[1])
            dt = float(dt_s)
        except (TypeError, ValueError, IndexError) as exc:
            raise InputError(
                "v_demand, preferred_deg, dt_s: must be a number, a pair of numbers and a"
                f" number, got {v_demand!r}, {preferred_deg!r}, {dt_s!r}"
            ) from exc
        self._check_step(v, p1, p2, dt)
        return self._solve(b1, b2, v, p1, p2, self._box(dt))

    def _solve(
        self,
        b1: float,
        b2: float,
        v: float,
        p1: float,
        p2: float,
        box: tuple[float, float, float, float, float, float, float, float],
    ) -> Allocation:
        s1, s2 = self._s1_deg, self._s2_deg
        bt1 = b1 * self._s1_rad  # Delta Cm per unit of normalised deflection
        bt2 = b2 * self._s2_rad
        beta = math.hypot(bt1, bt2)
        if beta == 0.0:
            beta = 1.0
        lo1, hi1, lo2, hi2 = box[0], box[1], box[2], box[3]
        x1, x2 = solve_box_wls(
            self._a1,
            self._a2,
            p1 / s1,
            p2 / s2,
            bt1 / beta,
            bt2 / beta,
            v / beta,
            self._gamma,
            lo1 / s1,
            hi1 / s1,
            lo2 / s2,
            hi2 / s2,
        )
        # Back to degrees. A coordinate the solver put on a bound maps to the bound in degrees
        # exactly; interior values are clamped against rounding in x * s.
        if x1 == lo1 / s1:
            e = lo1
        elif x1 == hi1 / s1:
            e = hi1
        else:
            e = x1 * s1
            e = lo1 if e < lo1 else hi1 if e > hi1 else e
        if x2 == lo2 / s2:
            t = lo2
        elif x2 == hi2 / s2:
            t = hi2
        else:
            t = x2 * s2
            t = lo2 if t < lo2 else hi2 if t > hi2 else t
        return self._finish(e, t, box, b1, b2, v)

    def honour(
        self,
        request_deg: tuple[float, float],
        b_per_rad: np.ndarray | Sequence[float],
        dt_s: float,
    ) -> Allocation:
        """Realise a controller's own (elevator, tvc) request within limits and rates.

        For controllers that output both deflections directly (fuzzy, rough neural): the demand
        is the moment of the request, ``v = B . request``, and the request is the preferred
        point. A feasible request is returned unchanged (it is the exact optimum, cost 0); an
        infeasible one becomes the cheapest feasible pair producing that moment.
        """
        b1, b2 = _pair("b_per_rad", b_per_rad)
        r1, r2 = _pair("request_deg", request_deg)
        dt = float(dt_s) if _is_number(dt_s) else math.nan
        if not (math.isfinite(dt) and dt >= 0.0):
            raise InputError(f"dt_s: must be a finite number >= 0, got {dt_s!r}")
        v = (b1 * r1 + b2 * r2) * _RAD_PER_DEG
        box = self._box(dt)
        if box[0] <= r1 <= box[1] and box[2] <= r2 <= box[3]:
            return self._finish(r1, r2, box, b1, b2, v)
        return self._solve(b1, b2, v, r1, r2, box)


def compiled_step(
    allocator: PitchAllocator,
    cm_de_per_rad: float,
    wing_area_ft2: float,
    chord_ft: float,
    nozzle_arm_ft: float,
    nozzle_z_ft: float,
    setters: tuple[Any, Any, Any] | None = None,
) -> Any:
    """The runner's allocation step compiled (controllers/allocation/_wls.c), starting from
    ``allocator``'s configuration and last deflections, or None where the kernel is not built
    (one warning per process; the caller flies ``allocator`` itself).

    Its ``apply(t_s, qbar_psf, thrust_lbs, tvc_pos_deg, request_e, request_t, dcm, dt_s)`` is
    :func:`pitch_effectiveness_pair` of the runner's arguments (``max(qbar, 1)``,
    ``max(thrust, 0)``, the nozzle angle in radians), then :meth:`PitchAllocator.honour`
    (``dcm`` None) or :meth:`PitchAllocator.allocate` of ``control_moment(B, last) + dcm``, the
    same bits (tests/unit/test_allocation_kernel.py), returned as the ``/V/command`` row
    ``(t_s, False, request_e, request_t, elevator_deg, tvc_deg, v_demand, v_achieved,
    active_limits)``; None (nothing changed) for an input that is not a finite float or a
    negative ``dt_s``, which the checked path then names. With ``setters`` (the bound
    ``set_double_value`` of ``ap/pitch-mode`` and the two external commands) it also writes
    them as :meth:`coordland.vehicle.Vehicle.command_pitch` does. ``last`` is the last
    (elevator_deg, tvc_deg). The model's numbers must have passed
    :func:`pitch_effectiveness`'s checks (the runner calls it once per flight).
    """
    if _kernel_module is None:
        compiled.warn_fallback(
            "allocation step", _kernel_problem, "about 8 us per call",
            "the Python path flies instead (the same bits",
        )  # fmt: skip
        return None
    a = allocator
    return _kernel_module.Alloc(
        a._lo1, a._hi1, a._lo2, a._hi2, a._a1, a._a2, a._r1_dps, a._r2_dps, a._gamma,
        float(cm_de_per_rad), float(wing_area_ft2), float(chord_ft), float(nozzle_arm_ft),
        float(nozzle_z_ft), a._u1_deg, a._u2_deg, math.hypot, *(setters or ()),
    )  # fmt: skip
