"""Stage 2: the R-MNC trained by Levenberg-Marquardt on the tuned teacher's flights.

Exactly as ``coordland train`` trains the shipped network (coordland/train.py, docs/rmnc.md),
so the network flies as ``coordland run --controller rmnc`` flies it:

* the samples are the teacher's map inputs and outputs logged on ``/V/controller`` (airborne),
  the inputs clipped to the teacher's input box (its universes divided by its input gains:
  what its rule base saw), the input scale the box's half-width; the box is stored in the
  weights file and the controller clips to it in flight;
* the teacher's fuzzy file is checked against the spec hash every log records;
* **held-out whole flights**: every flight of vehicle ``a2`` is left out of the fit; it drives
  early stopping and gives the *in-distribution* error (same conditions, flights never fitted);
* **out of distribution**: ``ood_flights`` teacher flights in moderate turbulence
  (:data:`coordland.reproduce.conditions.TEACHER_OOD`), a condition never trained on.

The training flights (:mod:`coordland.reproduce.conditions`): one calm flight and
``teacher_flights - 1`` flights in light turbulence with a steady wind, seeded apart from the
campaign. The network flies on the tuned teacher's augmentation (``--params`` the tuned file).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from coordland.errors import InputError

HOLDOUT_VEHICLE = "a2"


def train_rmnc(
    train_logs: list[Path],
    ood_logs: list[Path],
    teacher_params: Path,
    weights_out: Path,
    record_out: Path,
    *,
    hidden: int,
    epochs: int,
    command: str,
    seed: int = 2,
    progress: bool = False,
) -> dict[str, Any]:
    """Train, save the weights (and ``coordland train``'s PNG beside them) and an ``.npz``
    record (history, held-out fit) for the figures; return a summary of the errors."""
    from coordland.controllers.rmnc.network import load_weights
    from coordland.train import TrainOptions, read_flights, teacher_box, train

    for stale in (weights_out, weights_out.with_suffix(".png")):  # an interrupted attempt's
        stale.unlink(missing_ok=True)
    result = train(TrainOptions(
        runs=tuple(train_logs), out=weights_out, n_hidden=hidden, epochs=epochs, seed=seed,
        holdout_vehicles=(HOLDOUT_VEHICLE,), tests=tuple(ood_logs), teacher_params=teacher_params,
        command=command, progress=progress,
    ))  # fmt: skip
    box, _ = teacher_box(teacher_params)
    flights, _ = read_flights(tuple(train_logs))
    held = [f for f in flights if f.vehicle == HOLDOUT_VEHICLE]
    if not held:
        raise InputError(f"train: no flight of {HOLDOUT_VEHICLE} to hold out")
    hx = np.clip(np.concatenate([f.x for f in held]), box[:, 0], box[:, 1])
    hy = np.concatenate([f.y for f in held])
    h_net = result.net.forward(hx)
    ood, _ = read_flights(tuple(ood_logs)) if ood_logs else ([], set())
    span = np.ptp(np.concatenate([f.y for f in flights]), axis=0)
    hist = result.history
    tmp = record_out.with_name(record_out.stem + ".partial.npz")
    np.savez(
        tmp, epoch=np.array([h.epoch for h in hist]), train_mse=np.array([h.train_mse for h in hist]),
        holdout_mse=np.array([h.holdout_mse for h in hist]), mu=np.array([h.mu for h in hist]),
        holdout_teacher=hy, holdout_net=h_net, best_epoch=np.array(result.best_epoch),
    )  # fmt: skip
    tmp.replace(record_out)
    evaluation = load_weights(weights_out).metadata.get("evaluation", {})
    train_part = evaluation.get("train", {}) if isinstance(evaluation, dict) else {}
    return {
        "weights": str(weights_out), "record": str(record_out),
        "train_flights": [str(p) for p in train_logs], "ood_flights": [str(p) for p in ood_logs],
        "holdout_vehicle": HOLDOUT_VEHICLE,
        "n_train_samples": int(train_part.get("n_samples", 0)), "n_holdout_samples": int(len(hx)),
        "epochs_run": len(hist), "best_epoch": int(result.best_epoch), "stop_reason": result.stop_reason,
        "train_rms_deg": [float(v) for v in train_part.get("rms_deg", [np.nan, np.nan])],
        "in_distribution": errors(hy, h_net, span),
        "out_of_distribution": errors(
            np.concatenate([f.y for f in ood]) if ood else np.zeros((0, 2)),
            result.net.forward(np.clip(np.concatenate([f.x for f in ood]), box[:, 0], box[:, 1]))
            if ood else np.zeros((0, 2)), span),
        "train_wall_s": float(result.wall_s),
    }  # fmt: skip


def errors(teacher: np.ndarray, net: np.ndarray, span: np.ndarray) -> dict[str, Any]:
    """RMS and largest error per output (δT, δe) in deg, and the RMS as a share of the
    teacher's output range over the training flights."""
    if len(teacher) == 0:
        return {"n_samples": 0, "rms_deg": [np.nan, np.nan], "max_abs_deg": [np.nan, np.nan],
                "rms_frac": [np.nan, np.nan]}  # fmt: skip
    err = np.asarray(teacher) - np.asarray(net)
    rms = np.sqrt(np.mean(err**2, axis=0))
    return {"n_samples": int(len(err)), "rms_deg": [float(v) for v in rms],
            "max_abs_deg": [float(v) for v in np.abs(err).max(axis=0)],
            "rms_frac": [float(v) for v in rms / np.where(span > 0, span, 1.0)]}  # fmt: skip
