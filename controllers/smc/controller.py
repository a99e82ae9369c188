"""Sliding-mode longitudinal controller: paper section 3.3, Eq. 15-19, u = [F, M] (Eq. 16).

Three surfaces on the paper's variables ḣ, γ and α exactly as Eq. 18 writes them, each with
its own λ, δ, ε (the nine parameters NSGA-II tunes, section 3.4), and the boundary-layer
reaching law of Eq. 19 read as ṡ = -ε·tanh(s/δ) (δ: boundary-layer width; docs/controllers.md
says why). The pitching moment M goes to the allocator; the thrust F to the engines (the
autothrottle is off while the SMC flies, systems/autothrottle.xml ``ap/throttle-mode``).

M: a cascade of the three surfaces, each of relative degree two in its own virtual input
(three surfaces, one moment: the paper's system is not square, see docs/controllers.md):

1. ḣ -> vertical-jerk command. s_ḣ = (ḧ - ḧ_d) + λ_ḣ(ḣ - ḣ_d) (Eq. 18, third row). With the
   jerk as virtual input, ṡ_ḣ = -ε_ḣ tanh(s_ḣ/δ_ḣ) gives h⃛_c = -λ_ḣ(ḧ - ḧ_d) - ε_ḣ tanh(s_ḣ/δ_ḣ)
   (h⃛_d, the third derivative of the reference, taken as 0). Integrated: ḧ_c (bounded),
   γ̇_c = ḧ_c/(V cos γ), γ̈_c = h⃛_c/(V cos γ), γ_c = ∫γ̇_c.
2. γ -> angle-of-attack rate. s_γ = (γ̇ - γ̇_c) + λ_γ(γ - γ_c); with γ̈ ≈ Z_α·α̇ and
   Z_α = q̄ S C_Lα/(m V): α̇_c = (γ̈_c - λ_γ(γ̇ - γ̇_c) - ε_γ tanh(s_γ/δ_γ))/Z_α, α_c = ∫α̇_c.
3. α -> pitching moment. s_α = (α̇ - α̇_c) + λ_α(α - α_c), α̇ = q - γ̇; α̈ ≈ q̇ = M/I_yy, so the
   equivalent control plus switching gives the total moment coefficient
   C_m,req = I_yy(-λ_α(α̇ - α̇_c) - ε_α tanh(s_α/δ_α))/(q̄ S c̄), and the control part of it
   C_m,ctrl = C_m,req - (C_m0 + C_mα α + C_mq q̂) (Eq. 6, coefficients read from the aircraft
   XML), bounded to what ±20° of both actuators can produce. The controller asks the
   allocator for the increment over the present deflections' moment.

F: thrust on the speed error (the coordination layer's speed command). The paper's error
vector (Eq. 17) has no speed, yet with M flying the path something must hold the energy:
a fourth surface s_V = V - V_d (relative degree one in thrust), ṡ_V = -ε_V tanh(s_V/δ_V),
equivalent control F = F_0 + m·V̇_des/cos α, F_0 = T - m V̇/cos α the thrust that would hold
the present speed, low-passed (a drag observer, τ in the parameters). A named departure.

ḧ, γ̇, ḣ_d's rate and V̇ come from first-order filtered differences. On the runway (weight on
wheels) the JSBSim rollout law takes over (derotation, brakes, idle).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from coordland.controllers import compiled
from coordland.controllers.allocation.effectiveness import (
    pitch_effectiveness,
    pitch_effectiveness_pair,
    tvc_pitch_moment_lbsft,
    tvc_pitch_moment_unchecked,
)
from coordland.controllers.base import Observation, PitchCommand, new_command
from coordland.errors import InputError
from coordland.model import VehicleModel

DEFAULT_PARAMS = Path(__file__).resolve().parents[1] / "data" / "smc_default.json"
DEG = math.pi / 180.0
KT_TO_FPS = 6076.11549 / 3600.0
LIMIT_DEG = 20.0  # paper Table 2: both pitch actuators within ±20 deg
#: Time constant of the filtered differences (ḧ, γ̇, ḣ_d rate, V̇), s. Project choice: a few
#: controller periods, well below the slowest surface (1/λ_α = 0.25 s).
DIFF_TAU_S = 0.1
#: The constructor layout of controllers/smc/_smc.c this module speaks (its KERNEL_VERSION).
KERNEL_VERSION = 1
_kernel_module, _kernel_problem = compiled.load("coordland.controllers.smc._smc", KERNEL_VERSION)
#: the state the step carries, in the order of the kernel's state() (None: no value yet)
_STATE = (
    "_prev_hdot", "_prev_hdot_d", "_prev_gamma", "_prev_vt", "_rate_hdot", "_rate_hdot_d",
    "_rate_gamma", "_rate_vt", "hddot_c_fps2", "gamma_c_deg", "alpha_c_deg", "f0_lbs",
)  # fmt: skip


_BOOL_FIELDS = ("flare_retard", "flare_gamma_direct")


@dataclass(frozen=True, slots=True)
class SmcParams:
    """λ (1/s), δ (boundary layer) and ε (reaching gain) of each surface (paper section 3.4),
    then the bounds of the virtual commands and the thrust channel (not tuned)."""

    lambda_hdot_per_s: float
    delta_hdot_fps2: float
    epsilon_hdot_fps3: float
    lambda_gamma_per_s: float
    delta_gamma_dps: float
    epsilon_gamma_dps2: float
    lambda_alpha_per_s: float
    delta_alpha_dps: float
    epsilon_alpha_dps2: float
    alpha_min_deg: float = -2.0  # limits of the α command
    alpha_max_deg: float = 12.0
    hddot_max_fps2: float = 6.0  # bound of the vertical-acceleration command (about 0.19 g)
    gamma_max_abs_deg: float = 10.0  # bound of the flight-path command
    speed_delta_kts: float = 3.0  # boundary layer of the speed surface
    speed_epsilon_fps2: float = 1.0  # reaching gain of the speed surface (along-path accel.)
    drag_tau_s: float = 5.0  # low-pass of the thrust-for-zero-acceleration estimate F_0
    #: In the flare (refs.flare) the ḣ surface's λ_ḣ and ε_ḣ scaled by this factor (both of
    #: its poles this much faster while the flare law's ḣ_d falls to the touchdown sink).
    #: 1: no change.
    flare_hdot_gain: float = 2.0
    #: In the flare: F = 0, idle (a flare retard). Off in the shipped
    #: controllers/data/smc_default.json since 2026-12-16: the speed surface keeps F through the
    #: flare, as systems/autothrottle.xml's speed hold now does for every other controller (the
    #: nozzle is a pitch effector only while there is thrust; docs/controllers.md). True in the
    #: dataclass: a parameter file without the key retards.
    flare_retard: bool = True
    #: In the flare, the γ command straight from the flare law's ḣ command instead of the ḣ
    #: surface's integrated vertical acceleration: γ_c = γ_d = atan(ḣ_d / V_g) (the
    #: references' ground-path angle; asin(ḣ_d / V_true) before 2026-12-17),
    #: γ̇_c = ḧ_d cos²γ_c / V_g (ḧ_d the filtered rate of ḣ_d), γ̈_c = 0, and the γ surface's
    #: λ_γ and ε_γ times
    #: ``flare_gamma_gain``. A departure from Eq. 18's cascade in the flare only (off: the
    #: cascade as everywhere else; docs/controllers.md, "The SMC's flare loop").
    flare_gamma_direct: bool = False
    flare_gamma_gain: float = 2.0

    NINE: ClassVar[tuple[str, ...]] = (
        "lambda_gamma_per_s", "lambda_alpha_per_s", "lambda_hdot_per_s",
        "delta_gamma_dps", "delta_alpha_dps", "delta_hdot_fps2",
        "epsilon_gamma_dps2", "epsilon_alpha_dps2", "epsilon_hdot_fps3",
    )  # fmt: skip

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _BOOL_FIELDS:
                if not isinstance(value, bool):
                    raise InputError(
                        f"sliding-mode parameter {f.name} must be true or false, got {value!r}"
                    )
                continue
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise InputError(
                    f"sliding-mode parameter {f.name} must be a finite number, got {value!r}"
                )
            if f.name not in ("alpha_min_deg", "alpha_max_deg") and value <= 0:
                raise InputError(f"sliding-mode parameter {f.name} must be > 0, got {value!r}")
        if not self.alpha_min_deg < self.alpha_max_deg:
            raise InputError("sliding-mode parameters: alpha_min_deg must be < alpha_max_deg")

    def vector(self) -> list[float]:
        return [float(getattr(self, k)) for k in self.NINE]

    def with_vector(self, x: list[float]) -> SmcParams:
        return SmcParams(**{**asdict(self), **dict(zip(self.NINE, map(float, x), strict=True))})


def load_smc_params(path: Path) -> SmcParams:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(
            f"sliding-mode parameter file {path}: cannot read: {exc.strerror}"
        ) from None
    except json.JSONDecodeError as exc:
        raise InputError(f"sliding-mode parameter file {path}: malformed JSON: {exc}") from None
    if not isinstance(data, dict):
        raise InputError(f"sliding-mode parameter file {path}: expected a JSON object")
    data = {k: v for k, v in data.items() if not k.startswith("_")}  # "_comment", "_source"
    names = {f.name for f in fields(SmcParams)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise InputError(f"sliding-mode parameter file {path}: unknown key(s) {', '.join(unknown)}")
    missing = [k for k in SmcParams.NINE if k not in data]
    if missing:
        raise InputError(f"sliding-mode parameter file {path}: missing {', '.join(missing)}")
    try:
        return SmcParams(**data)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def save_smc_params(params: SmcParams, path: Path, note: str = "") -> None:
    payload: dict[str, object] = {"_comment": note} if note else {}
    payload.update(asdict(params))
    path.write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")


class SlidingModeController:
    name: ClassVar[str] = "smc"

    def __init__(self, params: SmcParams):
        self.p = params
        self._tel: dict[str, float | bool] = {}
        self._kernel: Any = None
        self._in_kernel = False  # the state is the kernel's (else these attributes')
        # the compiled step is the cascade: with the flare loop on, the flare's steps fly the
        # Python step (the state moves between the two as for any input the kernel declines)
        self._gamma_direct = params.flare_gamma_direct

    def reset(self, model: VehicleModel, seed: int) -> None:
        self.m = model
        # the design model's numbers, read once (plain floats: the step is scalar arithmetic,
        # where numpy on 2-vectors and dict look-ups cost more than they compute)
        self._cl_alpha = model.coeff("CL_alpha")
        self._cm0 = model.coeff("Cm0")
        self._cm_alpha = model.coeff("Cm_alpha")
        self._cm_q = model.coeff("Cm_q")
        self._cm_de = model.coeff("Cm_de")
        self._z_e_ft = -model.nozzle_z_above_ft  # positive below the CG
        # last values of the differentiated signals (None: none yet) and their filtered rates
        self._prev_hdot: float | None = None
        self._prev_hdot_d: float | None = None
        self._prev_gamma: float | None = None
        self._prev_vt: float | None = None
        self._rate_hdot = self._rate_hdot_d = self._rate_gamma = self._rate_vt = 0.0
        self.hddot_c_fps2 = 0.0
        self.gamma_c_deg: float | None = None
        self.alpha_c_deg: float | None = None
        self.f0_lbs: float | None = None
        self._b_checked = False  # the effectiveness inputs were validated once (first step)
        self._tel = {}
        self._kernel = self._make_kernel()
        self._in_kernel = False

    def _make_kernel(self) -> Any:
        """The compiled step (controllers/smc/_smc.c) for this run's parameters and model, or
        None where it is not built (one warning per process; the Python step flies)."""
        if _kernel_module is None:
            compiled.warn_fallback(
                "sliding-mode step", _kernel_problem, "about 3 us per call",
                "the Python step flies instead (the same bits",
            )  # fmt: skip
            return None
        p, m = self.p, self.m
        return _kernel_module.Smc(
            p.lambda_hdot_per_s, p.delta_hdot_fps2, p.epsilon_hdot_fps3, p.lambda_gamma_per_s,
            p.delta_gamma_dps, p.epsilon_gamma_dps2, p.lambda_alpha_per_s, p.delta_alpha_dps,
            p.epsilon_alpha_dps2, p.alpha_min_deg, p.alpha_max_deg, p.hddot_max_fps2,
            p.gamma_max_abs_deg, p.speed_delta_kts, p.speed_epsilon_fps2, p.drag_tau_s,
            p.flare_hdot_gain, p.flare_retard, m.wing_area_ft2, m.mass_slug, self._cl_alpha,
            m.chord_ft, m.iyy_slugft2, self._cm0, self._cm_alpha, self._cm_q, self._cm_de,
            m.nozzle_arm_ft, self._z_e_ft, DEG, 180.0 / math.pi, KT_TO_FPS, DIFF_TAU_S, LIMIT_DEG,
        )  # fmt: skip

    def step(self, obs: Observation) -> PitchCommand:
        if obs.wow:
            self._tel = {**self._tel, "on_ground": True}
            return PitchCommand(None, None)
        kernel = self._kernel
        if kernel is not None and self._b_checked and not (self._gamma_direct and obs.refs.flare):
            # the compiled form of the unchecked branch below, the same bits
            # (tests/unit/test_smc_kernel.py); None where that branch would not be taken
            if not self._in_kernel:
                kernel.set_state(tuple(getattr(self, name) for name in _STATE))
                self._in_kernel = True
            refs = obs.refs
            out = kernel.step(
                obs.dt_s, obs.vt_fps, obs.gamma_deg, obs.hdot_fps, refs.hdot_d_fps, refs.flare,
                obs.qbar_psf, obs.alpha_deg, obs.q_dps, obs.thrust_lbs, obs.elevator_deg,
                obs.tvc_deg, obs.vc_kts, refs.speed_cmd_kts,
            )  # fmt: skip
            if out is not None:
                self._tel = out[2]
                return new_command(0.0, 0.0, out[0], out[1])
        if self._in_kernel:  # back to the Python step: the state comes with it
            for name, value in zip(_STATE, kernel.state(), strict=True):
                setattr(self, name, value)
            self._in_kernel = False
        return self._step(obs)

    def _step(self, obs: Observation) -> PitchCommand:
        """The reference step (off the wheels): the checked forms at the first step and for a
        non-finite input, the unchecked ones otherwise."""
        p, m, dt = self.p, self.m, obs.dt_s
        vt = max(obs.vt_fps, 50.0)
        cos_g = max(math.cos(obs.gamma_deg * DEG), 0.5)
        refs = obs.refs
        # filtered differences d(value)/dt, 0 on the first step:
        # rate += (dt / (tau + dt)) * ((value - previous) / dt - rate)
        k_diff = dt / (DIFF_TAU_S + dt)
        hdot, hdot_d, gamma = obs.hdot_fps, refs.hdot_d_fps, obs.gamma_deg
        if self._prev_hdot is not None:
            self._rate_hdot += k_diff * ((hdot - self._prev_hdot) / dt - self._rate_hdot)
        if self._prev_hdot_d is not None:
            self._rate_hdot_d += k_diff * ((hdot_d - self._prev_hdot_d) / dt - self._rate_hdot_d)
        if self._prev_gamma is not None:
            self._rate_gamma += k_diff * ((gamma - self._prev_gamma) / dt - self._rate_gamma)
        self._prev_hdot, self._prev_hdot_d, self._prev_gamma = hdot, hdot_d, gamma
        # 1. ḣ surface (Eq. 18) -> vertical-jerk command -> γ command
        flare = refs.flare
        lam_h = p.lambda_hdot_per_s * (p.flare_hdot_gain if flare else 1.0)
        eps_h = p.epsilon_hdot_fps3 * (p.flare_hdot_gain if flare else 1.0)
        e_h = hdot - hdot_d
        hddot = self._rate_hdot
        hddot_d = self._rate_hdot_d
        s_h = (hddot - hddot_d) + lam_h * e_h
        jerk_c = -lam_h * (hddot - hddot_d) - eps_h * math.tanh(s_h / p.delta_hdot_fps2)
        hddot_c = self.hddot_c_fps2 + jerk_c * dt
        if abs(hddot_c) > p.hddot_max_fps2:
            hddot_c = math.copysign(p.hddot_max_fps2, hddot_c)
            jerk_c = 0.0
        self.hddot_c_fps2 = hddot_c
        gamma_c_dot = math.degrees(hddot_c / (vt * cos_g))
        gamma_c_ddot = math.degrees(jerk_c / (vt * cos_g))
        if self.gamma_c_deg is None:
            self.gamma_c_deg = gamma
        gamma_c = self.gamma_c_deg + gamma_c_dot * dt
        if abs(gamma_c) > p.gamma_max_abs_deg:
            gamma_c = math.copysign(p.gamma_max_abs_deg, gamma_c)
            gamma_c_dot = gamma_c_ddot = 0.0
        self.gamma_c_deg = gamma_c
        lam_g, eps_g = p.lambda_gamma_per_s, p.epsilon_gamma_dps2
        if flare and p.flare_gamma_direct:  # the flare's γ command from ḣ_d (see SmcParams)
            # the reference's ground-path angle atan(ḣ_d / V_g), the angle JSBSim's γ measures,
            # and its rate for a steady V_g: d/dt atan(ḣ_d / V_g) = ḧ_d cos²γ_c / V_g
            gamma_c = refs.gamma_d_deg
            cos_gc = math.cos(gamma_c * DEG)
            gamma_c_dot = math.degrees(self._rate_hdot_d * cos_gc * cos_gc / max(obs.vg_fps, 50.0))
            gamma_c_ddot = 0.0
            self.gamma_c_deg = gamma_c
            self.hddot_c_fps2 = hddot_c = self._rate_hdot_d
            lam_g *= p.flare_gamma_gain
            eps_g *= p.flare_gamma_gain
        # 2. γ surface -> α command
        gamma_dot = self._rate_gamma
        de_g = gamma_dot - gamma_c_dot
        s_g = de_g + lam_g * (gamma - gamma_c)
        qbar = max(obs.qbar_psf, 1.0)
        area = m.wing_area_ft2
        z_alpha = qbar * area * self._cl_alpha / (m.mass_slug * vt)  # 1/s
        alpha_c_dot = (
            gamma_c_ddot - lam_g * de_g - eps_g * math.tanh(s_g / p.delta_gamma_dps)
        ) / z_alpha
        alpha = obs.alpha_deg
        if self.alpha_c_deg is None:
            self.alpha_c_deg = alpha
        alpha_c = self.alpha_c_deg + alpha_c_dot * dt
        if not p.alpha_min_deg <= alpha_c <= p.alpha_max_deg:
            alpha_c = max(p.alpha_min_deg, min(p.alpha_max_deg, alpha_c))
            alpha_c_dot = 0.0
        self.alpha_c_deg = alpha_c
        # 3. α surface -> pitching moment
        q_dps = obs.q_dps
        alpha_dot = q_dps - gamma_dot
        de_a = alpha_dot - alpha_c_dot
        s_a = de_a + p.lambda_alpha_per_s * (alpha - alpha_c)
        alpha_ddot = -p.lambda_alpha_per_s * de_a - p.epsilon_alpha_dps2 * math.tanh(
            s_a / p.delta_alpha_dps
        )
        chord = m.chord_ft
        qsc = qbar * area * chord
        cm_req = m.iyy_slugft2 * alpha_ddot * DEG / qsc
        q_hat = q_dps * DEG * chord / (2.0 * vt)
        cm_aero = self._cm0 + self._cm_alpha * alpha * DEG + self._cm_q * q_hat
        thrust = max(obs.thrust_lbs, 0.0)
        cm_de, arm, z_e = self._cm_de, m.nozzle_arm_ft, self._z_e_ft
        elevator, tvc_deg = obs.elevator_deg, obs.tvc_deg
        tvc = tvc_deg * DEG
        args = (cm_de, qbar, area, chord, thrust, arm, z_e, tvc)
        if self._b_checked and math.isfinite(qbar + thrust + tvc_deg):
            # the model's constants were checked at the first step and the state is finite:
            # the unchecked forms of the same formulas, the same numbers
            m_tvc = tvc_pitch_moment_unchecked(thrust, arm, z_e, tvc)
            b0, b1 = pitch_effectiveness_pair(*args)
        else:  # InputError for what the formulas cannot use
            m_tvc = tvc_pitch_moment_lbsft(thrust, arm, z_e, tvc)
            b0, b1 = (float(x) for x in pitch_effectiveness(*args))
            self._b_checked = True
        cm_ctrl_now = cm_de * elevator * DEG + m_tvc / qsc
        # the demand as the allocator sees it (B·u + dcm), bounded to what ±20° can produce
        cm_lin_now = b0 * elevator * DEG + b1 * tvc_deg * DEG
        cm_max = (abs(b0) + abs(b1)) * LIMIT_DEG * DEG  # moment_authority((b0, b1))
        v = max(-cm_max, min(cm_max, cm_lin_now + (cm_req - cm_aero) - cm_ctrl_now))
        dcm = v - cm_lin_now
        # F: speed surface -> thrust
        thrust_c = self._thrust(obs, vt, thrust, dt)
        if flare and p.flare_retard:
            thrust_c = 0.0
        self._tel = {
            "on_ground": False, "s_hdot_fps2": s_h, "s_gamma_dps": s_g, "s_alpha_dps": s_a,
            "hddot_c_fps2": hddot_c, "gamma_c_deg": gamma_c, "alpha_c_deg": alpha_c, "dcm": dcm,
            "thrust_c_lbs": thrust_c,
        }  # fmt: skip
        return PitchCommand(0.0, 0.0, dcm, thrust_c)

    def _thrust(self, obs: Observation, vt: float, thrust: float, dt: float) -> float:
        """Thrust of the speed surface s_V = V - V_d: F = F_0 + m V̇_des / cos α."""
        p, m = self.p, self.m
        vc = obs.vc_kts
        ratio = vt / max(vc * KT_TO_FPS, 1.0)  # true over calibrated airspeed
        s_v = (vc - obs.refs.speed_cmd_kts) * KT_TO_FPS * ratio  # ft/s
        value = obs.vt_fps
        if self._prev_vt is not None:
            self._rate_vt += (dt / (DIFF_TAU_S + dt)) * (
                (value - self._prev_vt) / dt - self._rate_vt
            )
        self._prev_vt = value
        vdot = self._rate_vt
        cos_a = max(math.cos(obs.alpha_deg * DEG), 0.5)
        f0_now = thrust - m.mass_slug * vdot / cos_a
        if self.f0_lbs is None:
            self.f0_lbs = thrust  # trimmed: zero acceleration
        self.f0_lbs += (dt / (p.drag_tau_s + dt)) * (f0_now - self.f0_lbs)
        vdot_des = -p.speed_epsilon_fps2 * math.tanh(s_v / (p.speed_delta_kts * KT_TO_FPS))
        return max(0.0, self.f0_lbs + m.mass_slug * vdot_des / cos_a)

    def telemetry(self) -> dict[str, float | bool] | None:
        # a new dict every step (never mutated after), so the caller may keep it
        return self._tel if self._tel else None


def moment_authority(b: np.ndarray) -> float:
    """Largest |C_m| the two pitch actuators produce within ±20 deg (linearised, B per rad)."""
    return float(np.sum(np.abs(b))) * LIMIT_DEG * DEG
