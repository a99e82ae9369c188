"""What a caller may change in a run without touching the loop: the ``RunOptions.hooks`` protocol.

The Monte Carlo (:mod:`coordland.montecarlo`) uses it for its per-run dispersions and faults;
``run_scenario`` calls each method at a fixed point, so a run with hooks stays deterministic:

* ``prepare(index, fdm)``: vehicle ``index``'s FGFDMExec after its script is loaded, before
  its initial condition is applied and trimmed (IC offsets, mass and CG);
* ``after_trim(index, vehicle)``: after the trim (atmosphere, actuator degradation);
* ``step(t_s, vehicles, log)``: at every controller step, before the state is read (timed
  events: gusts, faults; announce them on the log);
* ``sense(index, observation)``: the observation the controller of vehicle ``index`` gets
  (sensor noise and bias); the log keeps the true state.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from coordland.controllers.base import Observation
    from coordland.log.background import LogWriter
    from coordland.vehicle import Vehicle


class RunHooks(Protocol):
    def prepare(self, index: int, fdm: Any) -> None: ...

    def after_trim(self, index: int, vehicle: Vehicle) -> None: ...

    def step(self, t_s: float, vehicles: Sequence[Vehicle], log: LogWriter) -> None: ...

    def sense(self, index: int, observation: Observation) -> Observation: ...
