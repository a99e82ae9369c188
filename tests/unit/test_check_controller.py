"""check_controller accepts a good controller and names what a bad one gets wrong."""

from __future__ import annotations

import itertools
import math
from typing import ClassVar

import pytest

from coordland.controllers.base import Observation, PitchCommand
from coordland.controllers.baseline import BaselineController
from coordland.controllers.check import ControllerCheckError, check_controller
from coordland.model import VehicleModel

MODEL = VehicleModel("t", 260.5, 6.63, 311.6, 13440.0, {"Cm_de": -1.553}, 14.76, 1.64, 2)

pytestmark = pytest.mark.unit


class Proportional:
    name: ClassVar[str] = "p"

    def __init__(self, gain: float = 0.5, bad: str = ""):
        self.gain, self.bad = gain, bad
        self.counter = itertools.count()

    def reset(self, model: VehicleModel, seed: int) -> None:
        self.last = 0.0

    def step(self, obs: Observation) -> PitchCommand:
        e = obs.hdot_fps - obs.refs.hdot_d_fps
        u = max(-20.0, min(20.0, self.gain * e))
        if self.bad == "nan" and obs.t_s > 3:
            u = math.nan
        if self.bad == "limit":
            u = 25.0
        if self.bad == "random":
            u = float(next(self.counter) % 3)  # shared counter: differs between instances
        self.last = u
        return PitchCommand(u, -u / 2)

    def telemetry(self) -> dict[str, float | bool] | None:
        return {"u": self.last}


def test_good_controllers_pass() -> None:
    check_controller(BaselineController, MODEL)
    check_controller(Proportional, MODEL)


@pytest.mark.parametrize(
    ("bad", "message"), [("nan", "non-finite"), ("limit", "outside"), ("random", "deterministic")]
)
def test_bad_controllers_fail(bad: str, message: str) -> None:
    shared = Proportional(bad=bad)
    make = (lambda: shared) if bad == "random" else (lambda: Proportional(bad=bad))
    with pytest.raises(ControllerCheckError, match=message):
        check_controller(make, MODEL)


class MomentDemand:
    """Asks for a pitching moment (like the sliding-mode law) and, optionally, a thrust."""

    name: ClassVar[str] = "m"

    def __init__(self, dcm: float = 0.01, thrust_lbs: float | None = 1500.0):
        self.dcm, self.thrust_lbs = dcm, thrust_lbs

    def reset(self, model: VehicleModel, seed: int) -> None:
        pass

    def step(self, obs: Observation) -> PitchCommand:
        return PitchCommand(0.0, 0.0, self.dcm, self.thrust_lbs)

    def telemetry(self) -> dict[str, float | bool] | None:
        return None


def test_moment_demand_inside_the_authority_passes() -> None:
    check_controller(MomentDemand, MODEL)


# Regression: the ±20° check looked only at the (elevator, TVC) pair, which a moment-demanding
# controller sets to its preferred point (0, 0): a sliding-mode law asking for ten times the
# moment the two actuators can produce passed. The demand is now judged in moment terms.
@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: MomentDemand(dcm=2.0), "beyond the ±20 deg authority"),
        (lambda: MomentDemand(dcm=math.nan), "non-finite moment"),
        (lambda: MomentDemand(thrust_lbs=-5.0), "thrust request"),
    ],
)
def test_moment_and_thrust_requests_can_fail(make: object, message: str) -> None:
    with pytest.raises(ControllerCheckError, match=message):
        check_controller(make, MODEL)  # type: ignore[arg-type]
