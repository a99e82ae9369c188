"""The ``fuzzy`` controller: the paper's Mamdani teacher (controllers/fuzzy/engine.py) in the loop."""

from __future__ import annotations

from typing import ClassVar

from coordland.controllers.error_map import ErrorMapController, MapLoop
from coordland.controllers.fuzzy.engine import MamdaniEngine
from coordland.controllers.fuzzy.spec import FuzzySpec


class FuzzyController(ErrorMapController):
    name: ClassVar[str] = "fuzzy"

    def __init__(self, spec: FuzzySpec, integrator: MapLoop | None = None):
        super().__init__(integrator)
        self.engine = MamdaniEngine(spec)

    def _map(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        return self.engine.evaluate_one(e_alpha_deg, e_gamma_deg, e_hdot_fps)
