"""The sliding-mode controller computes its effectiveness row and TVC moment with unchecked
plain floats after its first step (issue 11); those must be the numbers of the checked forms
(coordland.controllers.allocation.effectiveness), bit for bit."""

from __future__ import annotations

import dataclasses
import math

import pytest

from coordland.controllers.check import sample_observations
from coordland.controllers.smc.controller import (
    DEFAULT_PARAMS,
    SlidingModeController,
    load_smc_params,
)
from coordland.model import VehicleModel

pytestmark = pytest.mark.unit

MODEL = VehicleModel(
    "t", 260.5, 6.63, 311.6, 13440.0,
    {"Cm_de": -1.553, "CL_alpha": 4.8, "Cm0": 0.02, "Cm_alpha": -0.7, "Cm_q": -9.0},
    14.76, 1.64, 2,
)  # fmt: skip


def commands(checked_every_step: bool) -> list[tuple]:
    ctrl = SlidingModeController(load_smc_params(DEFAULT_PARAMS))
    ctrl.reset(MODEL, 2)
    out = []
    for obs in sample_observations(300):
        obs = dataclasses.replace(
            obs, wow=False, thrust_lbs=900.0 + 10.0 * obs.t_s, tvc_deg=7.0 * math.sin(obs.t_s),
            elevator_deg=-3.0 * math.cos(obs.t_s),
        )  # fmt: skip
        if checked_every_step:
            ctrl._b_checked = False  # the checked array form at every step
        cmd = ctrl.step(obs)
        out.append((cmd.elevator_deg, cmd.tvc_deg, cmd.dcm, cmd.thrust_lbs, ctrl.telemetry()))
    return out


def test_unchecked_form_gives_the_checked_numbers() -> None:
    fast, checked = commands(False), commands(True)
    assert fast == checked
    assert len({c[2] for c in fast}) > 100  # the demand moves: the comparison means something
