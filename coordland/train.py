"""``coordland train``: fit the Rough Mimetic Neural Controller to the fuzzy teacher's logs.

The training data is read from MCAP logs of runs flown by the ``fuzzy`` controller: its
``/V/controller`` channel holds, at every controller step, the three errors the teacher saw
(e_alpha_deg, e_gamma_deg, e_hdot_fps) and the map outputs it gave (u_tvc_deg, u_elevator_deg).
Samples on the runway are left out (the rollout law flies there).
"""

from __future__ import annotations

import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordland.atomic import atomic_paths
from coordland.controllers.rmnc.network import RoughNetConfig, save_weights
from coordland.controllers.rmnc.train import TrainResult, plot_training, train_lm
from coordland.errors import InputError
from coordland.log.reader import read_run, read_topic

INPUTS = ("e_alpha_deg", "e_gamma_deg", "e_hdot_fps")
OUTPUTS = ("u_tvc_deg", "u_elevator_deg")
TEACHERS = ("fuzzy",)


@dataclass(frozen=True, slots=True)
class TrainOptions:
    runs: tuple[Path, ...]
    out: Path
    n_hidden: int = 12
    combination: str = "average"
    epochs: int = 300
    seed: int = 2


def training_data(paths: tuple[Path, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) from the fuzzy teacher's logs, in the order given (vehicles in log order)."""
    xs, ys = [], []
    for path in paths:
        run = read_run(path)
        controller = run.metadata.get("controller", "")
        if controller not in TEACHERS:
            raise InputError(
                f"run log {path}: flown by {controller!r}, not by the fuzzy teacher ({', '.join(TEACHERS)})"
            )
        for vehicle in run.vehicles:
            frame = read_topic(path, f"/{vehicle}/controller")
            missing = [c for c in INPUTS + OUTPUTS + ("on_ground",) if c not in frame.columns]
            if missing:
                raise InputError(
                    f"run log {path}: /{vehicle}/controller lacks {', '.join(missing)}"
                )
            airborne = frame[~frame["on_ground"].astype(bool)]
            xs.append(airborne[list(INPUTS)].to_numpy(dtype=np.float64))
            ys.append(airborne[list(OUTPUTS)].to_numpy(dtype=np.float64))
    x = np.concatenate(xs) if xs else np.zeros((0, 3))
    if len(x) < 50:
        raise InputError(
            f"only {len(x)} training samples in {len(paths)} log(s); fly the fuzzy controller first"
        )
    return x, np.concatenate(ys)


def train(options: TrainOptions) -> TrainResult:
    out = options.out
    png = out.with_suffix(".png")
    for target in (out, png):
        if target.exists():
            raise InputError(f"{target} exists; refusing to overwrite it")
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: directory {out.parent} does not exist")
    x, y = training_data(options.runs)
    config = RoughNetConfig(n_hidden=options.n_hidden, combination=options.combination)
    command = (
        "coordland train " + " ".join(shlex.quote(a) for a in sys.argv[2:])
        if len(sys.argv) > 2
        else None
    )
    result = train_lm(
        x, y, config, epochs=options.epochs, seed=options.seed, data_sources=options.runs,
        command=command,
    )  # fmt: skip
    with atomic_paths([out, png]) as (out_tmp, png_tmp):  # both or neither, never half-written
        save_weights(result.net, out_tmp)
        plot_training(result, png_tmp)
    return result
