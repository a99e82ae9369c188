"""``check_controller``: what every controller must pass (Gymnasium's check_env, for us).

It checks the interface (name, reset, step, telemetry), determinism (two fresh instances fed the
same observations give identical commands and telemetry), finite output, and that every request
lies inside the actuator limits of paper Table 2 (|δe|, |δT| <= 20 deg), on a fixed, seeded set of
observations that spans an approach and a flare, including far-off-nominal states. A request
made as a pitching-moment demand (``PitchCommand.dcm``, the sliding-mode law) is inside the
limits when the moment it asks for, ``B·u + dcm`` with ``u`` the present deflections, is one the
two actuators can produce within ±20 deg (``|v| <= Σ|B_i|·20°``, B linearised at the
observation); a thrust command must be finite and >= 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from coordland.controllers.allocation.effectiveness import pitch_effectiveness
from coordland.controllers.base import Controller, Observation, PitchCommand, References
from coordland.model import VehicleModel

LIMIT_DEG = 20.0  # paper Table 2: δE and δT in [-20, 20] deg


def sample_observations(n: int = 400, seed: int = 12345, dt_s: float = 0.025) -> list[Observation]:
    """A seeded sequence: a steady descent, then random and extreme states, then a flare."""
    rng = np.random.default_rng(seed)
    base = Observation(
        t_s=0.0, dt_s=dt_s, h_agl_ft=1500.0, hdot_fps=-10.0, alpha_deg=4.0, gamma_deg=-3.0,
        theta_deg=1.0, q_dps=0.0, vc_kts=115.0, vt_fps=195.0, vg_fps=194.7, nz_g=1.0,
        qbar_psf=44.0,
        thrust_lbs=1500.0, elevator_deg=-2.0, tvc_deg=0.0, wow=False, x_m=-8000.0, y_m=0.0,
        refs=References(hdot_d_fps=-10.0, gamma_d_deg=-3.0, alpha_d_deg=4.0, speed_cmd_kts=115.0),
    )  # fmt: skip
    out: list[Observation] = []
    for k in range(n):
        t = k * dt_s
        if k < n // 4:
            obs = replace(base, t_s=t)
        elif k < 3 * n // 4:
            scale = 1.0 if k % 10 else 8.0  # every tenth sample far off nominal
            obs = replace(
                base, t_s=t,
                hdot_fps=-10.0 + scale * rng.normal(0, 5.0),
                alpha_deg=4.0 + scale * rng.normal(0, 1.5),
                gamma_deg=-3.0 + scale * rng.normal(0, 1.5),
                theta_deg=1.0 + scale * rng.normal(0, 2.0),
                q_dps=scale * rng.normal(0, 2.0),
                nz_g=1.0 + scale * rng.normal(0, 0.1),
                vc_kts=115.0 + rng.normal(0, 5.0),
            )  # fmt: skip
        else:
            h = max(0.0, 40.0 - (k - 3 * n // 4) * 0.4)
            refs = replace(base.refs, hdot_d_fps=-h / 4.0 - 1.5, flare=True)
            obs = replace(base, t_s=t, h_agl_ft=h, hdot_fps=-h / 4.0 - 2.0, refs=refs, wow=h <= 0.0)
        out.append(obs)
    return out


class ControllerCheckError(AssertionError):
    pass


def _run(
    make: Callable[[], Controller], model: VehicleModel, observations: list[Observation]
) -> list[tuple]:
    ctrl = make()
    for attr in ("name", "reset", "step", "telemetry"):
        if not hasattr(ctrl, attr):
            raise ControllerCheckError(f"controller lacks {attr!r}")
    ctrl.reset(model, 7)
    out: list[tuple] = []
    for obs in observations:
        cmd = ctrl.step(obs)
        if not isinstance(cmd, PitchCommand):
            raise ControllerCheckError(f"step returned {type(cmd).__name__}, not PitchCommand")
        _check_demand(cmd, obs, model, len(out))
        out.append((cmd.elevator_deg, cmd.tvc_deg, ctrl.telemetry()))
    return out


def _check_demand(cmd: PitchCommand, obs: Observation, model: VehicleModel, k: int) -> None:
    """The moment demand and the thrust command of one step (see the module doc)."""
    if cmd.thrust_lbs is not None and not (math.isfinite(cmd.thrust_lbs) and cmd.thrust_lbs >= 0):
        raise ControllerCheckError(f"step {k}: thrust request {cmd.thrust_lbs} is not finite >= 0")
    if cmd.dcm is None:
        return
    if not math.isfinite(cmd.dcm):
        raise ControllerCheckError(f"step {k}: non-finite moment request {cmd.dcm}")
    b = pitch_effectiveness(
        model.coefficients["Cm_de"], max(obs.qbar_psf, 1.0), model.wing_area_ft2, model.chord_ft,
        max(obs.thrust_lbs, 0.0), model.nozzle_arm_ft, -model.nozzle_z_above_ft,
        math.radians(obs.tvc_deg),
    )  # fmt: skip
    v = float(b[0] * math.radians(obs.elevator_deg) + b[1] * math.radians(obs.tvc_deg)) + cmd.dcm
    v_max = float(abs(b[0]) + abs(b[1])) * math.radians(LIMIT_DEG)
    if abs(v) > v_max * (1.0 + 1e-9):
        raise ControllerCheckError(
            f"step {k}: moment request {v:.4f} beyond the ±{LIMIT_DEG:g} deg authority {v_max:.4f}"
        )


def check_controller(
    make: Callable[[], Controller],
    model: VehicleModel,
    observations: list[Observation] | None = None,
) -> None:
    """Raise ControllerCheckError naming the first thing the controller gets wrong."""
    obs = observations if observations is not None else sample_observations()
    first = _run(make, model, obs)
    second = _run(make, model, obs)
    keys = None
    for k, ((e1, t1, tel1), (e2, t2, tel2)) in enumerate(zip(first, second, strict=True)):
        if (e1 is None) != (t1 is None):
            raise ControllerCheckError(
                f"step {k}: elevator and TVC must both be None or both numbers"
            )
        for label, value in (("elevator", e1), ("tvc", t1)):
            if value is None:
                continue
            if not math.isfinite(value):
                raise ControllerCheckError(f"step {k}: non-finite {label} request {value}")
            if abs(value) > LIMIT_DEG + 1e-9:
                raise ControllerCheckError(
                    f"step {k}: {label} request {value:.3f} deg outside ±{LIMIT_DEG:g}"
                )
        if (e1, t1) != (e2, t2) or tel1 != tel2:
            raise ControllerCheckError(f"not deterministic at step {k}: {(e1, t1)} vs {(e2, t2)}")
        if tel1 is not None:
            if keys is None:
                keys = set(tel1)
            if set(tel1) != keys:
                raise ControllerCheckError(f"step {k}: telemetry keys changed")
            for key, value in tel1.items():
                if not isinstance(value, bool) and not math.isfinite(float(value)):
                    raise ControllerCheckError(f"step {k}: telemetry {key} is {value}")
