"""The ``rmnc`` controllers: the Rough Mimetic Neural Controller in the loop (paper section 3.2).

- :class:`RmncController` flies a trained rough network (weights file from ``coordland train``):
  the same three errors in, (δT, δe) out, on the same trim + augmentation structure as the fuzzy
  teacher (controllers/error_map.py), evaluated by the compiled forward pass
  (controllers/rmnc/_rough.c; the numpy one where it is not built; no torch per step, no
  fuzzy engine: nothing of the teacher is built). Its inputs are clipped to the box the teacher
  clips to (``input_box`` in the weights file's training record, the teacher's universes divided
  by its input gains), so outside the trained region the network sees what the teacher saw.
- :class:`MimeticController` is the mimetic mode of Fig. 2: the fuzzy teacher flies while the
  network learns online from it (controllers/rmnc/mimetic.py); once the network's error has stayed
  under the threshold it takes command. Telemetry logs who is in command at every step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from coordland.controllers.base import Observation
from coordland.controllers.error_map import Augmentation, ErrorMapController
from coordland.controllers.fuzzy.engine import MamdaniEngine
from coordland.controllers.fuzzy.spec import FuzzySpec
from coordland.controllers.rmnc.mimetic import MimeticLearner
from coordland.controllers.rmnc.network import RoughNet, RoughNetConfig
from coordland.model import VehicleModel

DEFAULT_WEIGHTS = Path(__file__).resolve().parents[1] / "data" / "rmnc_default.json"


def input_box(net: RoughNet) -> tuple[tuple[float, float], ...] | None:
    """The teacher's input box from the weights file's training record (None if absent)."""
    box = net.metadata.get("input_box")
    if not isinstance(box, list) or len(box) != 3:
        return None
    out = []
    for pair in box:
        if not (isinstance(pair, list) and len(pair) == 2):
            return None
        lo, hi = (float(v) for v in pair)
        if not lo < hi:
            return None
        out.append((lo, hi))
    return tuple(out)


class RmncController(ErrorMapController):
    name: ClassVar[str] = "rmnc"

    def __init__(
        self, net: RoughNet, augmentation: Augmentation | None = None, weights_file: str = ""
    ):
        super().__init__(augmentation)
        self.net = net
        self._box = input_box(net)
        self._forward = net.clipped_forward_one(self._box)  # clip and forward in one call
        self._sha = net.weights_sha256()
        self._file = weights_file

    def identity(self) -> dict[str, object]:
        return {**super().identity(), "weights_sha256": self._sha, "weights_file": self._file}

    def _map(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        return self._forward(e_alpha_deg, e_gamma_deg, e_hdot_fps)

    def _pure_map(self) -> Callable[[float, float, float], tuple[float, float]] | None:
        return self._forward  # the clipped forward pass: no state


@dataclass(frozen=True, slots=True)
class MimeticSettings:
    """Online learning and hand-over settings of the mimetic mode."""

    n_hidden: int = 10
    # samples kept: 400 = 10 s at 40 Hz since issue 11 (was 800 = 20 s) ...
    window: int = 400
    update_every: int = 20  # one LM round every 0.5 s ...
    # ... of this many LM iterations: 1 since issue 11 (was 2). With mu_dec below: about 0.3x
    # the learner's cost per step, the a-priori mimic error as before or lower
    # (benchmarks/bench_mimetic.py, docs/rmnc.md "The controller's schedule")
    lm_iterations: int = 1
    # LM damping times this after an accepted step: 0.5 since issue 11 (was the learner's 0.1,
    # which with mu_inc 10 rejected every round's first trial step: 2.0 solves per round, now 1.3)
    mu_dec: float = 0.5
    # no LM round while the a-priori error figure is below 0.05 % of the output range (0.02 deg
    # RMS, 1/40 of the hand-over threshold): since issue 11 (was: a round every 20 steps
    # regardless), about 1/5 of the learner's cost, the mimic error's 95th percentile the same
    skip_below_frac: float = 0.0005
    threshold_rms_frac: float = 0.02  # hand over below 2 % of each output's range ...
    hold_s: float = 10.0  # ... held for 10 s


class MimeticController(ErrorMapController):
    name: ClassVar[str] = "rmnc-mimetic"

    def __init__(
        self,
        spec: FuzzySpec,
        settings: MimeticSettings,
        initial: RoughNet | None = None,
        augmentation: Augmentation | None = None,
    ):
        super().__init__(augmentation if augmentation is not None else spec.augmentation)
        self.teacher = MamdaniEngine(spec)
        self.settings = settings
        self.initial = initial

    def identity(self) -> dict[str, object]:
        return {**super().identity(), "fuzzy_backend": self.teacher.backend}

    def reset(self, model: VehicleModel, seed: int) -> None:
        super().reset(model, seed)
        s = self.settings
        config = (
            self.initial.config if self.initial is not None else RoughNetConfig(n_hidden=s.n_hidden)
        )
        self.learner = MimeticLearner(
            config, window=s.window, update_every=s.update_every, threshold_rms_frac=s.threshold_rms_frac,
            hold_s=s.hold_s, lm_iterations=s.lm_iterations, mu_dec=s.mu_dec,
            skip_below_frac=s.skip_below_frac, initial=self.initial, seed=seed,
        )  # fmt: skip

    def _map(
        self, e_alpha_deg: float, e_gamma_deg: float, e_hdot_fps: float
    ) -> tuple[float, float]:
        return self.teacher.evaluate_one(e_alpha_deg, e_gamma_deg, e_hdot_fps)

    def _extra(
        self, obs: Observation, e: tuple[float, float, float], u: tuple[float, float]
    ) -> tuple[float, float]:
        status = self.learner.step(obs.t_s, e, u)
        frac = status.error_frac
        self._tel = {
            "rmnc_in_command": status.in_command,
            "u_teacher_tvc_deg": status.u_teacher_deg[0], "u_teacher_elevator_deg": status.u_teacher_deg[1],
            "u_nn_tvc_deg": status.u_nn_deg[0], "u_nn_elevator_deg": status.u_nn_deg[1],
            "nn_error_frac": frac if frac == frac else -1.0,  # -1 until the error window is full
        }  # fmt: skip
        a = status.u_applied_deg
        return float(a[0]), float(a[1])
