"""The flight conditions of the reproduction, as Monte Carlo campaign dispersions and faults.

Every set of flights the pipeline makes (teacher flights, robustness screens, the campaign) is
one :class:`coordland.montecarlo.CampaignSpec` per condition (:mod:`coordland.reproduce.flights`):
run k of a condition draws its wind, direction and turbulence seed from ``SeedSequence(seed,
spawn_key=(k, ...))`` whatever the controller, so the controllers fly identical draws (paired;
docs/montecarlo.md, "Paired draws and seeds"). Each condition has its own seed, so no campaign
draw was flown in training or in a screen.

Turbulence levels: JSBSim's FGWinds documentation (src/models/atmosphere/FGWinds.h, "Reference
values (cf. figures 7 and 9 from the milspec)"): light = severity 3 with 15 kt at 20 ft AGL,
moderate = severity 4 with 30 kt, severe = severity 6 with 45 kt (MIL-F-8785C).

The actuator fault: the campaign's ``elevator_stuck`` fault (JSBSim's own actuator malfunction
``fcs/elevator/actuator/malfunction/fail_stuck``) on a2 at t = 60 s (docs/montecarlo.md's
example): a2's elevator holds where it was and the TVC nozzle alone can move its pitch axis.
(A first smoke run stuck every TVC nozzle at trim from t = 0 s instead: trim leaves the nozzle
at 0 deg, so that case flew like calm air for every controller, J2 = 0, and could not tell the
controllers apart; it was replaced before any default-budget verdict was read.)

The robustness screen of a tuned member (tuning_stage.py) is issue 8's turbulence acceptance
check: steady wind uniform in 0-15 kt from any direction, Milspec severity 3 (light).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from coordland.montecarlo import Distribution, FaultSpec

LIGHT_SEVERITY, LIGHT_WIND_KTS = 3, 15.0  # FGWinds.h reference values
MODERATE_SEVERITY, MODERATE_WIND_KTS = 4, 30.0
VEHICLES = ("a1", "a2", "a3")  # scripts/three_ship.toml


@dataclass(frozen=True, slots=True)
class Condition:
    """One flight condition: the campaign dispersions and faults, and the seed of its draws."""

    name: str
    description: str
    seed: int
    dispersions: Mapping[str, Any] = field(default_factory=dict)
    faults: tuple[FaultSpec, ...] = ()


def _wind(max_kts: float) -> dict[str, Any]:
    return {"wind_kts": Distribution.uniform(0.0, max_kts), "wind_from_deg": Distribution.uniform(0.0, 360.0)}  # fmt: skip


def _turbulence(severity: int, wind_kts: float) -> dict[str, Any]:
    return {"turbulence_severity": severity, "turbulence_wind_kts": wind_kts}


CALM = Condition("calm", "calm air: no wind, no turbulence, no fault", seed=2)
TURBULENCE = Condition(
    "turbulence",
    "moderate turbulence (Milspec severity 4, 30 kt at 20 ft AGL; JSBSim FGWinds reference "
    "values) and a steady wind uniform in 0-10 kt from a uniform direction",
    seed=2,
    dispersions={**_wind(10.0), **_turbulence(MODERATE_SEVERITY, MODERATE_WIND_KTS)},
)
FAULT_VEHICLE, FAULT_T_S = "a2", 60.0
ELEVATOR_FAULT = Condition(
    "elevator_stuck",
    f"actuator fault: {FAULT_VEHICLE}'s elevator stuck where it is at t = {FAULT_T_S:g} s "
    "(campaign fault elevator_stuck: fcs/elevator/actuator/malfunction/fail_stuck; only the "
    "TVC nozzle can then move its pitch axis) and a steady wind uniform in 0-10 kt",
    seed=2,
    dispersions=_wind(10.0),
    faults=(FaultSpec("elevator_stuck", FAULT_VEHICLE, Distribution.fixed(FAULT_T_S)),),
)
CAMPAIGN_CONDITIONS: tuple[Condition, ...] = (CALM, TURBULENCE, ELEVATOR_FAULT)

#: The teacher's training flights: one calm flight, the others in light turbulence.
TEACHER_CALM = Condition("teacher_calm", "calm air", seed=2)
TEACHER = Condition(
    "teacher",
    "light turbulence (Milspec severity 3, 15 kt at 20 ft AGL) and a steady wind uniform in "
    "0-10 kt",
    seed=1002,
    dispersions={**_wind(10.0), **_turbulence(LIGHT_SEVERITY, LIGHT_WIND_KTS)},
)
#: Teacher flights never trained on, in a condition not trained on: the out-of-distribution error.
TEACHER_OOD = Condition(
    "teacher_ood",
    "moderate turbulence (Milspec severity 4, 30 kt at 20 ft AGL) and a steady wind uniform "
    "in 0-10 kt, seeds apart from the campaign's",
    seed=2002,
    dispersions={**_wind(10.0), **_turbulence(MODERATE_SEVERITY, MODERATE_WIND_KTS)},
)
#: The robustness screen of tuned members (issue 8's turbulence acceptance conditions).
SCREEN = Condition(
    "screen",
    "steady wind uniform in 0-15 kt from a uniform direction, light turbulence (Milspec "
    "severity 3, 15 kt at 20 ft AGL)",
    seed=3001,
    dispersions={**_wind(15.0), **_turbulence(LIGHT_SEVERITY, LIGHT_WIND_KTS)},
)
