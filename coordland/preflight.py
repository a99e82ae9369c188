"""Checks a batch command (``mc``, ``tune``) makes in its own process before any child starts:
every vehicle's JSBSim files validated and loaded once, so that a broken aircraft, systems,
engine or IC file is one line and exit status 2, not a failure in every child's record."""

from __future__ import annotations

from pathlib import Path

from coordland.jsbsim_inputs import validate_script
from coordland.scenario import Scenario

__all__ = ["check_jsbsim_files"]


def check_jsbsim_files(scenario: Scenario, root: Path) -> None:
    """Validate (coordland.jsbsim_inputs) and load (JSBSim, one FGFDMExec each) every distinct
    script of the scenario; InputError naming the file otherwise."""
    import jsbsim

    from coordland.jsbsim_load import load_script

    jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner
    seen: set[Path] = set()
    for spec in scenario.vehicles:
        files = validate_script(spec.script, root)
        if spec.script in seen:
            continue
        seen.add(spec.script)
        fdm = jsbsim.FGFDMExec(str(root), None)
        fdm.set_debug_level(0)
        load_script(fdm, spec.name, files)
