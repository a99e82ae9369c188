"""The ``fuzzy`` controller: the paper's Mamdani teacher (controllers/fuzzy/engine.py) in the loop."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from typing import ClassVar

from coordland.controllers.error_map import Augmentation, ErrorMapController
from coordland.controllers.fuzzy.engine import MamdaniEngine
from coordland.controllers.fuzzy.spec import FuzzySpec


def spec_sha256(spec: FuzzySpec) -> str:
    """Identifies what the engine evaluates: the canonical JSON of the spec (notes included)."""
    text = json.dumps(spec.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


class FuzzyController(ErrorMapController):
    name: ClassVar[str] = "fuzzy"

    def __init__(self, spec: FuzzySpec, augmentation: Augmentation | None = None):
        super().__init__(augmentation if augmentation is not None else spec.augmentation)
        self.engine = MamdaniEngine(spec)
        self._sha = spec_sha256(spec)

    def identity(self) -> dict[str, object]:
        return {
            **super().identity(),
            "fuzzy_spec_sha256": self._sha,
            "fuzzy_backend": self.engine.backend,  # "compiled" or "numpy" (docs/fuzzy.md)
        }

    def _map(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        return self.engine.evaluate_one(e_alpha_deg, e_gamma_deg, e_hdot_fps)

    def _pure_map(self) -> Callable[[float, float, float], tuple[float, float]] | None:
        # the compiled Mamdani kernel's one-sample call itself where it is built (what
        # evaluate_one calls), else evaluate_one on the numpy path (pure as well)
        kernel = self.engine._kernel
        return kernel.one if kernel is not None else self.engine.evaluate_one
