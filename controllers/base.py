"""The one controller interface every longitudinal controller implements.

A controller is reset once per run with the design model of the vehicle it flies (read from
the loaded aircraft), then stepped at the controller
rate on an :class:`Observation`; it returns a :class:`PitchCommand` (elevator and TVC nozzle
angles it asks for) and can expose its internals through ``telemetry()``. The runner passes
that request through the allocator before it reaches the JSBSim actuators. Units are in the names; angles in degrees, JSBSim body axes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import ClassVar, Protocol, runtime_checkable

from coordland.controllers import compiled
from coordland.model import VehicleModel

_loop_module, _loop_problem = compiled.load_loop()


@dataclass(slots=True)
class References:
    """What guidance (or the coordination layer) asks of the longitudinal loop. Read-only by
    convention (not frozen: a frozen dataclass costs ~3x to build, and one is built per vehicle
    per controller step)."""

    hdot_d_fps: float  # desired altitude rate
    gamma_d_deg: float  # desired flight-path angle
    alpha_d_deg: float  # desired angle of attack (trim estimate)
    speed_cmd_kts: float  # autothrottle target, calibrated airspeed
    flare: bool = False  # flare law active


@dataclass(slots=True)
class Observation:
    """Measured state of one vehicle at one controller step. Read-only by convention (not
    frozen, for the same reason as :class:`References`)."""

    t_s: float
    dt_s: float  # controller period
    h_agl_ft: float
    hdot_fps: float
    alpha_deg: float
    gamma_deg: float
    theta_deg: float
    q_dps: float
    vc_kts: float
    vt_fps: float
    vg_fps: float  # ground speed (JSBSim velocities/vg-fps): gamma_deg is atan(hdot / vg)
    nz_g: float
    qbar_psf: float
    thrust_lbs: float  # total over engines
    elevator_deg: float  # actuator position
    tvc_deg: float  # actuator position
    wow: bool
    x_m: float
    y_m: float
    refs: References

    FIELDS: ClassVar[tuple[str, ...]] = ()


Observation.FIELDS = tuple(f.name for f in fields(Observation) if f.name != "refs")


@dataclass(frozen=True, slots=True)
class PitchCommand:
    """A controller's request for the two pitch-plane actuators (degrees).

    Without ``dcm`` the pair is the request itself: the allocator realises it (unchanged when it
    is feasible; otherwise the cheapest feasible pair with the same pitching moment). With
    ``dcm`` (a pitching-moment coefficient increment over the present deflections, e.g. the
    sliding-mode law's demand) the allocator produces that moment and the pair is only the
    preferred point it pulls toward. ``None`` for both deflections means "the JSBSim-native
    baseline autoland is in command". ``thrust_lbs`` (total over the engines) is a thrust
    command for controllers that command the engines (u = [F, M], paper Eq. 16: the SMC);
    ``None`` leaves the throttles to the JSBSim autothrottle.
    """

    elevator_deg: float | None
    tvc_deg: float | None
    dcm: float | None = None
    thrust_lbs: float | None = None


#: ``new_command(elevator_deg, tvc_deg, dcm, thrust_lbs)``: a :class:`PitchCommand` with all
#: four fields given, made through its slots where coordland/_loop.c is built (the same object
#: as the dataclass's own __init__ makes, at about a fifth of its cost: controllers make one
#: per vehicle per step), else the class itself. The runner warns once where it is not built.
new_command: Callable[[float | None, float | None, float | None, float | None], PitchCommand] = (
    PitchCommand
    if _loop_module is None
    else _loop_module.Maker(PitchCommand, ("elevator_deg", "tvc_deg", "dcm", "thrust_lbs"))
)


@runtime_checkable
class Controller(Protocol):
    """reset(vehicle) once per run, then step(obs) -> PitchCommand at the controller rate."""

    name: ClassVar[str]

    def reset(self, model: VehicleModel, seed: int) -> None: ...

    def step(self, obs: Observation) -> PitchCommand: ...

    def telemetry(self) -> dict[str, float | bool] | None:
        """Internals of the last step (inputs, raw outputs, surfaces, who is in command), logged
        on /V/controller with the same keys every step; None if the controller has none."""
        ...
