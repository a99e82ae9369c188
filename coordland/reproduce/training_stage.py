"""Stage 2: the R-MNC trained by Levenberg-Marquardt on the tuned teacher's flights.

The tuned fuzzy teacher flies ``teacher_flights`` flights over dispersed conditions
(:data:`coordland.reproduce.conditions.TEACHER`); the last ``teacher_holdout`` flights are held
out whole and never seen in training. ``coordland.controllers.rmnc.train.train_lm`` fits the
network to the others (its own random 20 % of those samples decides early stopping), and the
held-out flights measure how well the network imitates its teacher on flights it never saw.
Input scales: the teacher's universes (so the network's operating range is the teacher's);
output scales: the ±20 deg of paper Table 2.
"""

from __future__ import annotations

import json
import shlex
import sys
from pathlib import Path

import numpy as np


def train_rmnc(
    train_logs: list[Path],
    holdout_logs: list[Path],
    teacher_params: Path,
    weights_out: Path,
    record_out: Path,
    *,
    hidden: int,
    epochs: int,
    seed: int = 2,
    progress: bool = False,
) -> dict[str, object]:
    """Train, save the weights and an ``.npz`` record (history, held-out fit); return a summary."""
    from coordland.controllers.fuzzy.spec import INPUT_NAMES, FuzzySpec
    from coordland.controllers.rmnc.network import RoughNetConfig, save_weights
    from coordland.controllers.rmnc.train import train_lm

    spec = FuzzySpec.load(teacher_params)
    input_scale = np.array([max(abs(v) for v in spec.input(n).universe) for n in INPUT_NAMES])
    x, y = samples(train_logs)
    from coordland.train import epoch_progress

    command = "coordland reproduce " + " ".join(shlex.quote(a) for a in sys.argv[2:])
    with epoch_progress(epochs, f"train rmnc ({len(x)} samples)", progress) as show:
        result = train_lm(
            x, y, RoughNetConfig(n_hidden=hidden), epochs=epochs, seed=seed,
            input_scale=input_scale, output_scale=np.array([20.0, 20.0]),
            data_sources=tuple(train_logs), command=command, on_epoch=show,
        )  # fmt: skip
        show.finish(result)
    tmp = weights_out.with_name(weights_out.stem + ".partial.json")
    save_weights(result.net, tmp)
    tmp.replace(weights_out)
    hx, hy = samples(holdout_logs)
    h_net = result.net.forward(hx)
    err = hy - h_net
    rms = np.sqrt(np.mean(err**2, axis=0))
    span = np.ptp(y, axis=0)
    hist = result.history
    np.savez(
        record_out.with_name(record_out.stem + ".partial.npz"),
        epoch=np.array([h.epoch for h in hist]), train_mse=np.array([h.train_mse for h in hist]),
        holdout_mse=np.array([h.holdout_mse for h in hist]), mu=np.array([h.mu for h in hist]),
        holdout_teacher=hy, holdout_net=h_net, best_epoch=np.array(result.best_epoch),
    )  # fmt: skip
    record_out.with_name(record_out.stem + ".partial.npz").replace(record_out)
    return {
        "weights": str(weights_out), "record": str(record_out),
        "train_flights": [str(p) for p in train_logs], "holdout_flights": [str(p) for p in holdout_logs],
        "n_train_samples": int(len(x)), "n_holdout_samples": int(len(hx)),
        "epochs_run": len(hist), "best_epoch": int(result.best_epoch), "stop_reason": result.stop_reason,
        "early_stop_rms_deg": [float(v) for v in result.holdout_rms],
        "holdout_flights_rms_deg": [float(v) for v in rms],
        "holdout_flights_rms_frac": [float(v) for v in rms / np.where(span > 0, span, 1.0)],
        "train_wall_s": float(result.wall_s),
    }  # fmt: skip


def samples(paths: list[Path]) -> tuple[np.ndarray, np.ndarray]:
    """(errors, teacher outputs) of every vehicle's airborne samples in the teacher's logs
    (``coordland.train``'s reader: ``read_flights``, or ``training_data`` before issue 8a)."""
    import coordland.train as reader

    if hasattr(reader, "read_flights"):
        flights, _ = reader.read_flights(tuple(paths))
        return np.concatenate([f.x for f in flights]), np.concatenate([f.y for f in flights])
    x, y = reader.training_data(tuple(paths))
    return np.asarray(x), np.asarray(y)


def summary_json(summary: dict[str, object]) -> str:
    return json.dumps(summary, indent=2)
