"""The compiled sliding-mode step (controllers/smc/_smc.c) against the Python step.

The controller flies the kernel after its first step whenever the Python step would take its
unchecked branch; the kernel is that branch transcribed operation for operation, so commands
and telemetry must be the same bits (a run's log is byte-identical whichever path flies).
Checked on the controller check's observation sequence (steady, random and extreme states, a
flare, touchdown) with moving thrust, nozzle and elevator, for the shipped and for random
parameters, including switches between the paths in the middle of a run.
"""

from __future__ import annotations

import dataclasses
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from coordland.controllers.base import Observation
from coordland.controllers.check import sample_observations
from coordland.controllers.smc import controller as smc_module
from coordland.controllers.smc.controller import (
    DEFAULT_PARAMS,
    SlidingModeController,
    SmcParams,
    load_smc_params,
)
from coordland.errors import InputError
from coordland.model import VehicleModel

pytestmark = pytest.mark.unit

MODEL = VehicleModel(
    "t", 260.5, 6.63, 311.6, 13440.0,
    {"Cm_de": -1.553, "CL_alpha": 4.8, "Cm0": 0.02, "Cm_alpha": -0.7, "Cm_q": -9.0},
    14.76, 1.64, 2,
)  # fmt: skip


def _observations(seed: int) -> list[Observation]:
    rng = np.random.default_rng(seed)
    out = []
    for obs in sample_observations(400, seed=seed):
        out.append(
            dataclasses.replace(
                obs,
                thrust_lbs=float(rng.choice([0.0, -3.0, rng.uniform(200.0, 4000.0)])),
                tvc_deg=rng.uniform(-20.0, 20.0),
                elevator_deg=rng.uniform(-20.0, 20.0),
                qbar_psf=float(rng.choice([0.2, rng.uniform(5.0, 120.0)])),
                vt_fps=float(rng.choice([30.0, rng.uniform(120.0, 260.0)])),
            )
        )
    return out


def _bits(x: object) -> object:
    if type(x) is float:
        return struct.pack("<d", x)
    if isinstance(x, dict):
        return [(k, _bits(v)) for k, v in x.items()]  # the keys' order is the log's
    return x


def _fly(params: SmcParams, obs_seq: list[Observation], compiled: bool, switch_every: int = 0):
    ctrl = SlidingModeController(params)
    ctrl.reset(MODEL, 2)
    if not compiled:
        ctrl._kernel = None
    out, in_kernel = [], 0
    for k, obs in enumerate(obs_seq):
        if switch_every and k % switch_every == 0:
            ctrl._b_checked = False  # the checked Python step once: out of the kernel and back
        cmd = ctrl.step(obs)
        in_kernel += ctrl._in_kernel
        row = (cmd.elevator_deg, cmd.tvc_deg, cmd.dcm, cmd.thrust_lbs, ctrl.telemetry())
        out.append(tuple(_bits(x) for x in row))
    return out, in_kernel


def _random_params(rng: np.random.Generator) -> SmcParams:
    base = load_smc_params(DEFAULT_PARAMS)
    x = [v * 10.0 ** rng.uniform(-0.6, 0.6) for v in base.vector()]
    return dataclasses.replace(
        base.with_vector(x), flare_retard=bool(rng.integers(2)), flare_hdot_gain=rng.uniform(1, 3)
    )


def test_this_build_has_the_compiled_kernel() -> None:
    assert smc_module._kernel_module is not None, smc_module._kernel_problem


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_kernel_flies_the_python_step_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    params = load_smc_params(DEFAULT_PARAMS) if seed == 1 else _random_params(rng)
    params = dataclasses.replace(params, flare_gamma_direct=False)  # the kernel is the cascade
    obs_seq = _observations(seed)
    python, none = _fly(params, obs_seq, compiled=False)
    compiled, used = _fly(params, obs_seq, compiled=True)
    assert none == 0 and used > 300  # the kernel flew almost every step
    assert compiled == python
    switched, _ = _fly(params, obs_seq, compiled=True, switch_every=7)
    assert switched == python  # the state moves between the paths unchanged


def test_inputs_the_kernel_does_not_take_go_to_the_python_step() -> None:
    params = load_smc_params(DEFAULT_PARAMS)
    obs_seq = _observations(5)[:60]
    ints = [dataclasses.replace(o, thrust_lbs=1500) for o in obs_seq]  # an int: not a float
    python, _ = _fly(params, ints, compiled=False)
    compiled, used = _fly(params, ints, compiled=True)
    assert compiled == python and used == 0
    bad = obs_seq[:30] + [dataclasses.replace(obs_seq[30], thrust_lbs=math.nan)]
    for compiled_path in (False, True):
        ctrl = SlidingModeController(params)
        ctrl.reset(MODEL, 2)
        if not compiled_path:
            ctrl._kernel = None
        with pytest.raises(InputError, match="thrust_lbs"):
            for obs in bad:
                ctrl.step(obs)


def test_state_round_trip() -> None:
    ctrl = SlidingModeController(load_smc_params(DEFAULT_PARAMS))
    ctrl.reset(MODEL, 2)
    kernel = ctrl._kernel
    state = (None, 1.5, None, -2.0, 0.1, 0.2, 0.3, 0.4, 0.5, None, 4.0, None)
    kernel.set_state(state)
    assert kernel.state() == state
    with pytest.raises(TypeError):
        kernel.set_state(state[:-1])


# -- the optional flare loop (flare_gamma_direct) -------------------------------------------
# In the flare the γ command comes straight from the flare law's ḣ command, γ_c = γ_d =
# atan(ḣ_d / V_g),
# and the γ surface runs flare_gamma_gain times faster; everywhere else, and with the option
# off, the cascade of Eq. 18 flies unchanged (docs/controllers.md, "The SMC's flare loop").
# Found in the fifth session's turbulence campaigns: the cascade's ḣ surface integrates a
# vertical acceleration into γ_c, and its height error in the flare's last seconds reached
# ±1-2 ft. The compiled step is the cascade, so it hands the flare to the Python step.

SHIPPED = load_smc_params(DEFAULT_PARAMS)
BASE = dataclasses.replace(SHIPPED, flare_gamma_direct=False)  # the cascade in the flare too
ON = dataclasses.replace(BASE, flare_gamma_direct=True)


def test_off_by_default_and_a_switch_in_the_parameter_file(tmp_path: Path) -> None:
    # off in the dataclass (a file without the key flies the cascade), on in the shipped file
    assert SmcParams.__dataclass_fields__["flare_gamma_direct"].default is False
    assert SHIPPED.flare_gamma_direct is True and SHIPPED.flare_gamma_gain == 2.0
    data = json.loads(DEFAULT_PARAMS.read_text(encoding="utf-8"))
    data.pop("flare_gamma_direct")
    path = tmp_path / "p.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    assert load_smc_params(path).flare_gamma_direct is False
    path.write_text(json.dumps({**data, "flare_gamma_direct": True}), encoding="utf-8")
    assert load_smc_params(path).flare_gamma_direct is True
    path.write_text(json.dumps({**data, "flare_gamma_direct": "yes"}), encoding="utf-8")
    with pytest.raises(InputError, match="flare_gamma_direct must be true or false"):
        load_smc_params(path)
    with pytest.raises(InputError, match="flare_gamma_gain must be > 0"):
        SmcParams(**{**dataclasses.asdict(BASE), "flare_gamma_gain": 0.0})


def test_the_flare_flies_the_references_ground_path_gamma() -> None:
    # the flare loop's γ command is the references' γ_d = atan(ḣ_d / V_g) (runner.references),
    # the angle JSBSim's γ measures; until 2026-12-17 it recomputed asin(ḣ_d / V_true), an
    # air-path angle 11-13 % shallower in 15 kt of headwind. The check sequence's γ_d is not
    # that of its ḣ_d, so a recomputed command would not match.
    seq = _observations(3)
    flare = [k for k, o in enumerate(seq) if o.refs.flare and not o.wow]
    assert len(flare) > 5, "the check sequence has a flare"
    ctrl = SlidingModeController(ON)
    ctrl.reset(MODEL, 2)
    checked = 0
    for k, obs in enumerate(seq):
        ctrl.step(obs)
        tel = ctrl.telemetry()
        if k in flare and k > 0 and tel is not None:
            assert tel["gamma_c_deg"] == obs.refs.gamma_d_deg
            checked += 1
    assert checked > 5


def test_outside_the_flare_the_option_changes_nothing() -> None:
    seq = _observations(4)
    first = next(k for k, o in enumerate(seq) if o.refs.flare)
    off, _ = _fly(BASE, seq[:first], compiled=False)
    on, _ = _fly(ON, seq[:first], compiled=False)
    assert on == off  # the same bits up to the first flare step
    off_all, _ = _fly(BASE, seq, compiled=False)
    on_all, _ = _fly(ON, seq, compiled=False)
    assert on_all != off_all  # and it does act in the flare


@pytest.mark.parametrize("seed", [1, 6])
def test_the_compiled_cascade_hands_the_flare_to_the_python_step(seed: int) -> None:
    seq = _observations(seed)
    python, _ = _fly(ON, seq, compiled=False)
    compiled, used = _fly(ON, seq, compiled=True)
    assert used > 100 and compiled == python  # kernel outside the flare, the same bits
