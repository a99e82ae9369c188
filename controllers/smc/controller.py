"""Sliding-mode longitudinal controller (paper section 3.3, Eq. 14-19), as a cascade.

Three surfaces on the paper's variables ḣ, γ and α (Eq. 17-18), each with its own λ, δ, ε
(the nine parameters NSGA-II tunes), and the boundary-layer reaching law of Eq. 19 read as
ṡ = -ε·tanh(s/δ) (δ: boundary-layer width). Each surface has relative degree two in its own
virtual input, which makes the cascade well posed with the two physical inputs (the pitching
moment here; speed is held by the autothrottle):

1. ḣ → flight-path command. σ = ∫(ḣ - ḣ_d)dt, s_ḣ = (ḣ - ḣ_d) + λ_ḣ·σ = (d/dt + λ_ḣ)σ.
   ḣ_c = ḣ_d - λ_ḣ·σ - ε_ḣ·tanh(s_ḣ/δ_ḣ), γ_c = asin(ḣ_c/V). If ḣ follows ḣ_c, s_ḣ = -ε tanh(s_ḣ/δ)
   holds only at s_ḣ = 0, on which σ̇ = -λ_ḣ σ: the altitude-rate error decays.
2. γ → angle-of-attack rate. s_γ = (γ̇ - γ̇_c) + λ_γ(γ - γ_c); with γ̈ ≈ Z_α·α̇ and
   Z_α = q̄ S C_Lα/(m V): α̇_c = (-λ_γ(γ̇ - γ̇_c) - ε_γ tanh(s_γ/δ_γ))/Z_α, α_c = ∫α̇_c.
3. α → pitching moment. s_α = (α̇ - α̇_c) + λ_α(α - α_c), α̇ = q - γ̇; α̈ ≈ q̇ = M/I_yy, so the
   equivalent control plus switching gives the total moment coefficient
   C_m,req = I_yy(-λ_α(α̇ - α̇_c) - ε_α tanh(s_α/δ_α))/(q̄ S c̄), and the control part of it
   C_m,ctrl = C_m,req - (C_m0 + C_mα α + C_mq q̂) (the model of Eq. 6, coefficients read from the
   aircraft XML). The controller asks the allocator for the increment over the present
   deflections' moment; the preferred point is zero deflection (least effort, J1 and J2).

On the runway (weight on wheels) the JSBSim rollout law takes over (derotation, brakes).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import ClassVar

from coordland.controllers.allocation.effectiveness import tvc_pitch_moment_lbsft
from coordland.controllers.base import Observation, PitchCommand
from coordland.errors import InputError
from coordland.model import VehicleModel

DEFAULT_PARAMS = Path(__file__).resolve().parents[1] / "data" / "smc_default.json"
DEG = math.pi / 180.0


@dataclass(frozen=True, slots=True)
class SmcParams:
    """λ (1/s), δ (boundary layer) and ε (reaching gain) of each surface, paper section 3.4."""

    lambda_hdot_per_s: float
    delta_hdot_fps: float
    epsilon_hdot_fps: float
    lambda_gamma_per_s: float
    delta_gamma_dps: float
    epsilon_gamma_dps2: float
    lambda_alpha_per_s: float
    delta_alpha_dps: float
    epsilon_alpha_dps2: float
    alpha_min_deg: float = -2.0  # limits of the α command
    alpha_max_deg: float = 12.0
    sigma_max_ft: float = 300.0  # anti-windup of the ḣ integral

    NINE: ClassVar[tuple[str, ...]] = (
        "lambda_gamma_per_s", "lambda_alpha_per_s", "lambda_hdot_per_s",
        "delta_gamma_dps", "delta_alpha_dps", "delta_hdot_fps",
        "epsilon_gamma_dps2", "epsilon_alpha_dps2", "epsilon_hdot_fps",
    )  # fmt: skip

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise InputError(
                    f"sliding-mode parameter {f.name} must be a finite number, got {value!r}"
                )
            if f.name in self.NINE and value <= 0:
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

    def reset(self, model: VehicleModel, seed: int) -> None:
        self.m = model
        self.sigma_ft = 0.0
        self.alpha_c_deg: float | None = None
        self.prev_gamma_deg: float | None = None
        self.prev_gamma_c_deg: float | None = None
        self.gamma_dot_dps = 0.0
        self.gamma_c_dot_dps = 0.0
        self._tel = {}

    def _filter(self, previous: float | None, value: float, rate: float, dt: float) -> float:
        if previous is None:
            return 0.0
        tau = 0.1  # s: first-order filter on the differentiated angles
        return rate + (dt / (tau + dt)) * ((value - previous) / dt - rate)

    def step(self, obs: Observation) -> PitchCommand:
        p, m, dt = self.p, self.m, obs.dt_s
        if obs.wow:
            self._tel = {**self._tel, "on_ground": True}
            return PitchCommand(None, None)
        vt = max(obs.vt_fps, 50.0)
        # 1. ḣ surface -> γ command
        e_h = obs.hdot_fps - obs.refs.hdot_d_fps
        self.sigma_ft = max(-p.sigma_max_ft, min(p.sigma_max_ft, self.sigma_ft + e_h * dt))
        s_h = e_h + p.lambda_hdot_per_s * self.sigma_ft
        hdot_c = (
            obs.refs.hdot_d_fps
            - p.lambda_hdot_per_s * self.sigma_ft
            - p.epsilon_hdot_fps * math.tanh(s_h / p.delta_hdot_fps)
        )
        gamma_c = math.degrees(math.asin(max(-0.5, min(0.5, hdot_c / vt))))
        # 2. γ surface -> α command
        self.gamma_dot_dps = self._filter(
            self.prev_gamma_deg, obs.gamma_deg, self.gamma_dot_dps, dt
        )
        self.gamma_c_dot_dps = self._filter(
            self.prev_gamma_c_deg, gamma_c, self.gamma_c_dot_dps, dt
        )
        self.prev_gamma_deg, self.prev_gamma_c_deg = obs.gamma_deg, gamma_c
        de_g = self.gamma_dot_dps - self.gamma_c_dot_dps
        s_g = de_g + p.lambda_gamma_per_s * (obs.gamma_deg - gamma_c)
        qbar = max(obs.qbar_psf, 1.0)
        z_alpha = qbar * m.wing_area_ft2 * m.coeff("CL_alpha") / (m.mass_slug * vt)  # 1/s
        alpha_c_dot = (
            -p.lambda_gamma_per_s * de_g - p.epsilon_gamma_dps2 * math.tanh(s_g / p.delta_gamma_dps)
        ) / z_alpha
        if self.alpha_c_deg is None:
            self.alpha_c_deg = obs.alpha_deg
        alpha_c = self.alpha_c_deg + alpha_c_dot * dt
        if not p.alpha_min_deg <= alpha_c <= p.alpha_max_deg:
            alpha_c = max(p.alpha_min_deg, min(p.alpha_max_deg, alpha_c))
            alpha_c_dot = 0.0
        self.alpha_c_deg = alpha_c
        # 3. α surface -> pitching moment
        alpha_dot = obs.q_dps - self.gamma_dot_dps
        de_a = alpha_dot - alpha_c_dot
        s_a = de_a + p.lambda_alpha_per_s * (obs.alpha_deg - alpha_c)
        alpha_ddot = -p.lambda_alpha_per_s * de_a - p.epsilon_alpha_dps2 * math.tanh(
            s_a / p.delta_alpha_dps
        )
        qsc = qbar * m.wing_area_ft2 * m.chord_ft
        cm_req = m.iyy_slugft2 * alpha_ddot * DEG / qsc
        q_hat = obs.q_dps * DEG * m.chord_ft / (2.0 * vt)
        cm_aero = (
            m.coeff("Cm0") + m.coeff("Cm_alpha") * obs.alpha_deg * DEG + m.coeff("Cm_q") * q_hat
        )
        cm_ctrl_now = (
            m.coeff("Cm_de") * obs.elevator_deg * DEG
            + tvc_pitch_moment_lbsft(
                max(obs.thrust_lbs, 0.0), m.nozzle_arm_ft, -m.nozzle_z_above_ft, obs.tvc_deg * DEG
            )
            / qsc
        )
        dcm = (cm_req - cm_aero) - cm_ctrl_now
        self._tel = {
            "on_ground": False, "s_hdot_fps": s_h, "s_gamma_dps": s_g, "s_alpha_dps": s_a,
            "gamma_c_deg": gamma_c, "alpha_c_deg": alpha_c, "hdot_c_fps": hdot_c, "dcm": dcm,
        }  # fmt: skip
        return PitchCommand(0.0, 0.0, dcm)

    def telemetry(self) -> dict[str, float | bool] | None:
        return dict(self._tel) if self._tel else None
