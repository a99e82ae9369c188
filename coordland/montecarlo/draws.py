"""The draws of one run, addressed by (campaign seed, run index) alone: paired across controllers.

Each dispersion key has its own random stream, ``SeedSequence(seed, spawn_key=(run, crc32(key)))``
(and ``(run, crc32(key), vehicle)`` for a per-vehicle key), so adding or removing a key never
changes the values drawn for the others, and a run's draws do not depend on how many runs the
campaign has or which controllers fly it. The run's simulation seed (JSBSim turbulence, the
communication losses, the controllers) is ``SeedSequence(seed, spawn_key=(run,))``'s first
word, mapped to >= 2 (pitfalls.md: seeds 0, 1 and -1 gave the same turbulence).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from coordland.montecarlo.spec import DISPERSIONS, CampaignSpec, FaultSpec

#: Value of a dispersion key that the campaign does not set (the scenario's nominal condition).
NOMINAL: dict[str, float] = {
    "wind_kts": 0.0, "wind_from_deg": 0.0, "turbulence_severity": 0.0, "turbulence_wind_kts": 15.0,
    "gust_kts": 0.0, "gust_from_deg": float("nan"), "gust_vertical_kts": 0.0, "gust_start_s": 60.0,
    "gust_length_s": 4.0, "comm_delay_s": float("nan"), "comm_drop_probability": float("nan"),
    "gross_weight_delta_lbs": 0.0, "cg_x_delta_in": 0.0, "altitude_offset_ft": 0.0,
    "along_track_offset_m": 0.0, "speed_offset_kts": 0.0,
    "alpha_noise_deg": 0.0, "alpha_bias_deg": 0.0, "gamma_noise_deg": 0.0, "gamma_bias_deg": 0.0,
    "hdot_noise_fps": 0.0, "hdot_bias_fps": 0.0, "h_noise_ft": 0.0, "h_bias_ft": 0.0,
    "elevator_lag_factor": 1.0, "elevator_rate_factor": 1.0, "tvc_lag_factor": 1.0,
    "tvc_rate_factor": 1.0,
}  # fmt: skip
RUN_KEYS = tuple(k for k, v in DISPERSIONS.items() if not v.per_vehicle)
VEHICLE_KEYS = tuple(k for k, v in DISPERSIONS.items() if v.per_vehicle)
SENSOR_NOISE_STREAM = "sensor-noise"


def key_id(name: str) -> int:
    return zlib.crc32(name.encode())


def run_seed(seed: int, run: int) -> int:
    state = np.random.SeedSequence(seed, spawn_key=(run,)).generate_state(1)[0]
    return int(state % 2_000_000_000) + 2


@dataclass(frozen=True, slots=True)
class FaultDraw:
    spec: FaultSpec
    t_s: float

    @property
    def label(self) -> str:
        return self.spec.label(self.t_s)


@dataclass(frozen=True, slots=True)
class RunDraw:
    """What run ``run`` flies, whoever controls it."""

    run: int
    seed: int  # the simulation seed of the run
    campaign_seed: int
    values: dict[str, float]  # per-run keys
    vehicles: dict[str, dict[str, float]]  # vehicle -> per-vehicle keys
    faults: tuple[FaultDraw, ...]

    def noise_seed(self, vehicle_index: int) -> np.random.SeedSequence:
        """The stream of vehicle ``vehicle_index``'s sensor noise in this run."""
        return np.random.SeedSequence(
            self.campaign_seed, spawn_key=(self.run, key_id(SENSOR_NOISE_STREAM), vehicle_index)
        )

    def fault_label(self, vehicle: str) -> str:
        return "; ".join(f.label for f in self.faults if f.spec.vehicle == vehicle)


def _rng(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def draw_run(spec: CampaignSpec, run: int, vehicles: tuple[str, ...]) -> RunDraw:
    """The draws of run ``run`` (see the module docstring)."""
    values = dict.fromkeys(RUN_KEYS, 0.0)
    for name in RUN_KEYS:
        dist = spec.dispersions.get(name)
        values[name] = (
            NOMINAL[name] if dist is None else dist.draw(_rng(spec.seed, run, key_id(name)))
        )
    per_vehicle: dict[str, dict[str, float]] = {}
    for vi, vname in enumerate(vehicles):
        row = {}
        for name in VEHICLE_KEYS:
            dist = spec.dispersions.get(name)
            row[name] = (
                NOMINAL[name] if dist is None else dist.draw(_rng(spec.seed, run, key_id(name), vi))
            )
        per_vehicle[vname] = row
    faults = tuple(
        FaultDraw(f, f.t_s.draw(_rng(spec.seed, run, key_id(f"fault-{i}-t_s"))))
        for i, f in enumerate(spec.faults)
    )
    return RunDraw(run, run_seed(spec.seed, run), spec.seed, values, per_vehicle, faults)
