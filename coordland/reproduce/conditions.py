"""The flight conditions of the campaign and of the teacher's training flights.

Each condition is drawn per run by the Monte Carlo draw of :mod:`coordland.montecarlo`
(``draw_jobs``: run k's seed, steady wind speed and direction from ``SeedSequence(seed,
spawn_key=(k,))``), so every controller flies identical draws: the campaign is paired.

Turbulence levels: JSBSim's FGWinds documentation (src/models/atmosphere/FGWinds.h, "Reference
values (cf. figures 7 and 9 from the milspec)"): light = severity 3 with 15 kt at 20 ft AGL,
moderate = severity 4 with 30 kt, severe = severity 6 with 45 kt (MIL-F-8785C).

The actuator fault: JSBSim's own actuator malfunction ``fcs/tvc/actuator/malfunction/fail_stuck``
set on every vehicle right after trim (the TVC nozzle stays where trim left it for the whole
approach; notes/pitfalls.md, "Faults"). The elevator alone must then fly the pitch axis.
"""

from __future__ import annotations

from dataclasses import dataclass

LIGHT_SEVERITY, LIGHT_WIND_KTS = 3, 15.0  # FGWinds.h reference values
MODERATE_SEVERITY, MODERATE_WIND_KTS = 4, 30.0
TVC_STUCK = (("fcs/tvc/actuator/malfunction/fail_stuck", 1.0),)


@dataclass(frozen=True, slots=True)
class Condition:
    """One flight condition: steady wind, Milspec turbulence, JSBSim faults."""

    name: str
    description: str
    wind_max_kts: float = 0.0  # steady wind speed uniform in [0, this], direction uniform
    turbulence_severity: int = 0  # Milspec severity, 0 = off
    turbulence_wind_kts: float = 0.0  # windspeed_at_20ft_AGL of the turbulence model
    fault: tuple[tuple[str, float], ...] = ()  # JSBSim properties set after trim
    seed: int = 2  # root of the per-run draws (the same for every controller)


CALM = Condition("calm", "calm air: no wind, no turbulence, no fault")
TURBULENCE = Condition(
    "turbulence",
    "moderate turbulence (Milspec severity 4, 30 kt at 20 ft AGL; JSBSim FGWinds reference "
    "values) and a steady wind up to 10 kt from a uniform direction",
    wind_max_kts=10.0,
    turbulence_severity=MODERATE_SEVERITY,
    turbulence_wind_kts=MODERATE_WIND_KTS,
)
TVC_FAULT = Condition(
    "tvc_stuck",
    "actuator fault: every vehicle's TVC nozzle stuck at its trim position "
    "(fcs/tvc/actuator/malfunction/fail_stuck) and a steady wind up to 10 kt",
    wind_max_kts=10.0,
    fault=TVC_STUCK,
)
CAMPAIGN_CONDITIONS: tuple[Condition, ...] = (CALM, TURBULENCE, TVC_FAULT)

#: The teacher's training flights: light turbulence and steady wind, seeded apart from the
#: campaign (seed 1002) so that no campaign draw was seen in training.
TEACHER = Condition(
    "teacher",
    "light turbulence (Milspec severity 3, 15 kt at 20 ft AGL) and a steady wind up to 10 kt",
    wind_max_kts=10.0,
    turbulence_severity=LIGHT_SEVERITY,
    turbulence_wind_kts=LIGHT_WIND_KTS,
    seed=1002,
)
