"""Linear model of the sliding-mode controller's γ–α cascade: its closed-loop poles.

Why: in the flare the SMC's pitch is busier than the fuzzy controller's (docs/controllers.md,
"Ninth session"), and parameter changes flown in turbulence failed in ways the nine
parameters' design poles do not show (the flare γ gain 3: a limit cycle; boundary layers
widened at the same poles: touchdown spreads of several seconds). This model shows what the
design poles leave out.

What it is: the law of controllers/smc/controller.py inside its boundary layers (tanh(s/δ) ≈
s/δ, so each surface has the two poles λ and K = ε/δ), sampled at the controller period, with

- the γ rate from the controller's own filtered difference (time constant ``diff_tau_s``),
- α̇ = q − γ̇ (filtered), as the controller forms it,
- the plant the law is designed on: γ̇ = Z_α α, α̇ = q − γ̇, q̇ = the moment the law asks for,
  delivered through a first-order actuator of bandwidth ``actuator_rad_s`` (the elevator
  carries about 88 % of the SMC's moment in the flare: 2050 of the 2330 lbf·ft a degree of
  both actuators gives at 43.8 psf and 1100 lbf), integrated exactly over the period with the
  request held (zero-order hold);
- the law's cancellation of C_m0, C_mα α and C_mq q̂ taken as exact and instant (in flight it
  goes out through the same lagged actuators: a simplification, worth a few hundredths of ζ);
- the γ command held at zero: the outer loops are open (the flare's height loop of the
  guidance; in cruise also the ḣ surface, which sets γ_c there), so these are the poles of
  the γ–α cascade alone.

The law drops α̈_c from the α surface's equivalent control and takes α̈ ≈ q̇ (the γ̈ part
left out), so even without actuator lag, rate filter and sampling the cascade is triangular,
with the poles λ_α, K_α, λ_γ, K_γ, only when the γ loop is much slower than the α loop
(tests/unit/test_smc_loop_model.py). With the lags the two loops meet, and the least damped
pair is what turbulence rings.

Default numbers (the ce500tvc on the 3° approach at 115 kt; sources):
- Z_α = q̄ S C_Lα / (m V) = 43.8 · 260.49 · 5.16 / (311.6 · 192.0) = 0.98 /s: q̄ and V the
  mean over the flare of a flown log (``coordland mc ... --seed 90``, a1), S, C_Lα and m from
  aircraft/ce500tvc/ce500tvc.xml (inertia/mass-slugs after run_ic);
- actuator 20 rad/s: fcs/elevator/lag-rad_sec in systems/actuators.xml;
- controller period 0.025 s (scenario ``dt``), rate filter 0.1 s (controller.DIFF_TAU_S).

Outside the boundary layers (most of the flare in turbulence: |s_α| > δ_α 89 % of the time on
``--seed 90``) the reaching term saturates and the linear poles no longer hold; the model is
for the design inside the layers, the one the nine parameters set.

    python -m coordland.controllers.smc.loop_model [PARAMS.json]
"""

from __future__ import annotations

import argparse
import cmath
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.linalg import expm

from coordland.controllers.smc.controller import (
    DEFAULT_PARAMS,
    DIFF_TAU_S,
    SmcParams,
    load_smc_params,
)
from coordland.errors import InputError

Z_ALPHA_PER_S = 0.98
ACTUATOR_RAD_S = 20.0
DT_S = 0.025
N_STATES = 7  # γ, α, q, moment, last γ, filtered γ̇, α_c


@dataclass(frozen=True, slots=True)
class Pole:
    """One closed-loop pole (continuous equivalent of the sampled one), 1/s."""

    real: float
    imag: float

    @property
    def natural_rad_s(self) -> float:
        return math.hypot(self.real, self.imag)

    @property
    def damping(self) -> float:
        w = self.natural_rad_s
        return -self.real / w if w > 0 else 1.0


@dataclass(frozen=True, slots=True)
class LoopGains:
    """The cascade's four poles by design: α surface (λ_α, K_α = ε_α/δ_α), γ surface
    (λ_γ, K_γ = ε_γ/δ_γ)."""

    lambda_alpha: float
    k_alpha: float
    lambda_gamma: float
    k_gamma: float

    @classmethod
    def of(cls, p: SmcParams, *, flare: bool) -> LoopGains:
        g = p.flare_gamma_gain if (flare and p.flare_gamma_direct) else 1.0
        return cls(
            p.lambda_alpha_per_s,
            p.epsilon_alpha_dps2 / p.delta_alpha_dps,
            p.lambda_gamma_per_s * g,
            p.epsilon_gamma_dps2 * g / p.delta_gamma_dps,
        )


def _plant_map(z_alpha: float, actuator_rad_s: float, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold map of the plant and actuator over one period: x⁺ = Φx + Γu for
    x = (γ, α, q, moment), u the α̈ asked (held over the period)."""
    a = np.array([
        [0.0, z_alpha, 0.0, 0.0],
        [0.0, -z_alpha, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, -actuator_rad_s],
    ])  # fmt: skip
    aug = np.zeros((5, 5))
    aug[:4, :4] = a
    aug[3, 4] = actuator_rad_s
    e = expm(aug * dt_s)
    return e[:4, :4], e[:4, 4]


def _step_matrix(
    k: LoopGains, z_alpha: float, actuator_rad_s: float, dt_s: float, diff_tau_s: float
) -> np.ndarray:
    """The one-period map of the (linear) sampled loop, column by column."""
    kd = dt_s / (diff_tau_s + dt_s)
    phi, gam = _plant_map(z_alpha, actuator_rad_s, dt_s)

    def step(x: np.ndarray) -> np.ndarray:
        g, a, q, m, g_prev, g_rate, a_c = x
        g_rate = g_rate + kd * ((g - g_prev) / dt_s - g_rate)
        s_g = g_rate + k.lambda_gamma * g
        a_c_dot = (-k.lambda_gamma * g_rate - k.k_gamma * s_g) / z_alpha
        a_c = a_c + a_c_dot * dt_s
        a_dot = q - g_rate
        s_a = (a_dot - a_c_dot) + k.lambda_alpha * (a - a_c)
        u = -k.lambda_alpha * (a_dot - a_c_dot) - k.k_alpha * s_a  # α̈ asked (= q̇ asked)
        plant = phi @ np.array([g, a, q, m]) + gam * u
        return np.array([*plant, x[0], g_rate, a_c])

    return np.column_stack([step(e) for e in np.eye(N_STATES)])


def loop_poles(
    k: LoopGains,
    *,
    z_alpha: float = Z_ALPHA_PER_S,
    actuator_rad_s: float = ACTUATOR_RAD_S,
    dt_s: float = DT_S,
    diff_tau_s: float = DIFF_TAU_S,
) -> list[Pole]:
    """The closed-loop poles (one of each conjugate pair), slowest first; poles of the
    sampling itself (|s| beyond 20/dt) are left out."""
    eig = np.linalg.eigvals(_step_matrix(k, z_alpha, actuator_rad_s, dt_s, diff_tau_s))
    poles = []
    for z in eig:
        if abs(z) < 1e-12:
            continue
        s = cmath.log(complex(z)) / dt_s
        if s.imag < -1e-9 or abs(s) > 20.0 / dt_s:
            continue
        poles.append(Pole(s.real, abs(s.imag)))
    return sorted(poles, key=lambda p: p.natural_rad_s)


def least_damped(poles: list[Pole], above_rad_s: float = 0.3) -> Pole:
    """The pole of least damping among those faster than ``above_rad_s``."""
    return min((p for p in poles if p.natural_rad_s > above_rad_s), key=lambda p: p.damping)


def report(params: SmcParams) -> str:
    lines = []
    for phase, flare in (("cruise", False), ("flare", True)):
        k = LoopGains.of(params, flare=flare)
        poles = loop_poles(k)
        worst = least_damped(poles)
        lines.append(
            f"{phase:6s} design poles α ({k.lambda_alpha:g}, {k.k_alpha:g}) γ "
            f"({k.lambda_gamma:g}, {k.k_gamma:g}) 1/s -> least damped "
            f"ζ {worst.damping:.2f} at {worst.natural_rad_s:.1f} rad/s; slowest decay "
            f"{min(-p.real for p in poles):.2f} /s"
        )
        lines.append(
            "       poles: "
            + ", ".join(f"{p.damping:.2f}@{p.natural_rad_s:.1f}" for p in poles)
            + "  (ζ@ω rad/s)"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m coordland.controllers.smc.loop_model",
        description="closed-loop poles of the SMC's γ–α cascade inside its boundary layers",
    )
    ap.add_argument("params", nargs="?", type=Path, default=DEFAULT_PARAMS)
    args = ap.parse_args(argv)
    try:
        params = load_smc_params(args.params)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(report(params))
    return 0


if __name__ == "__main__":
    sys.exit(main())
