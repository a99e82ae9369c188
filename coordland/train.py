"""``coordland train``: fit the Rough Mimetic Neural Controller to the fuzzy teacher's logs.

The training data is read from MCAP logs of runs flown by the ``fuzzy`` controller: its
``/V/controller`` channel holds, at every controller step, the three errors the teacher saw
(e_alpha_deg, e_gamma_deg, e_hdot_fps) and the map outputs it gave (u_tvc_deg, u_elevator_deg).
Samples on the runway are left out (the rollout law flies there).

Honest evaluation (docs/rmnc.md): the held-out set is made of **whole flights** (every flight
of the vehicles named by ``holdout_vehicles``), not a random subset of time-correlated samples;
it drives early stopping and gives the in-distribution error. ``tests`` are logs never trained
on (another scenario, turbulence seeds never flown in training): their error is the
out-of-distribution figure. All of it goes into the weights file's training record.
"""

from __future__ import annotations

import contextlib
import json
import shlex
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordland.atomic import atomic_paths
from coordland.controllers.rmnc.network import RoughNet, RoughNetConfig, save_weights
from coordland.controllers.rmnc.train import EpochRecord, TrainResult, plot_training, train_lm
from coordland.errors import InputError
from coordland.log.reader import read_run, read_topic
from coordland.progress import Progress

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
    holdout_vehicles: tuple[str, ...] = ()  # whole flights held out (default: a random split)
    tests: tuple[Path, ...] = ()  # logs never trained on: the out-of-distribution error
    teacher_params: Path | None = None  # the teacher's fuzzy file (default: the shipped one)
    command: str | None = None  # created_by (default: this process's argv)
    progress: bool = False  # the epoch progress display on stderr (coordland.progress)


@dataclass(frozen=True, slots=True)
class Flight:
    """One vehicle's airborne samples from one log."""

    path: Path
    vehicle: str
    x: np.ndarray
    y: np.ndarray


def _teacher_identity(path: Path, metadata: dict[str, str]) -> str:
    text = metadata.get("controller_identity", "")
    try:
        return str(json.loads(text).get("fuzzy_spec_sha256", "")) if text else ""
    except (ValueError, AttributeError):
        raise InputError(f"run log {path}: malformed controller_identity metadata") from None


def read_flights(paths: tuple[Path, ...]) -> tuple[list[Flight], set[str]]:
    """Every vehicle's airborne (x, y) in the logs, and the teacher spec hashes they record."""
    flights, specs = [], set()
    for path in paths:
        run = read_run(path)
        controller = run.metadata.get("controller", "")
        if controller not in TEACHERS:
            raise InputError(
                f"run log {path}: flown by {controller!r}, not by the fuzzy teacher ({', '.join(TEACHERS)})"
            )
        sha = _teacher_identity(path, run.metadata)
        if sha:
            specs.add(sha)
        for vehicle in run.vehicles:
            frame = read_topic(path, f"/{vehicle}/controller")
            missing = [c for c in INPUTS + OUTPUTS + ("on_ground",) if c not in frame.columns]
            if missing:
                raise InputError(
                    f"run log {path}: /{vehicle}/controller lacks {', '.join(missing)}"
                )
            airborne = frame[~frame["on_ground"].astype(bool)]
            flights.append(
                Flight(
                    path,
                    vehicle,
                    airborne[list(INPUTS)].to_numpy(dtype=np.float64),
                    airborne[list(OUTPUTS)].to_numpy(dtype=np.float64),
                )
            )
    return flights, specs


def training_data(paths: tuple[Path, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) from the fuzzy teacher's logs, in the order given (vehicles in log order)."""
    flights, _ = read_flights(paths)
    x = np.concatenate([f.x for f in flights]) if flights else np.zeros((0, 3))
    if len(x) < 50:
        raise InputError(
            f"only {len(x)} training samples in {len(paths)} log(s); fly the fuzzy controller first"
        )
    return x, np.concatenate([f.y for f in flights])


def _errors(net: RoughNet, flights: list[Flight], box: np.ndarray, rng_out: np.ndarray) -> dict:
    x = np.concatenate([f.x for f in flights])
    y = np.concatenate([f.y for f in flights])
    err = net.forward(np.clip(x, box[:, 0], box[:, 1])) - y
    rms = np.sqrt(np.mean(err**2, axis=0))
    return {
        "flights": [f"{f.path.name}:{f.vehicle}" for f in flights],
        "n_samples": int(len(x)),
        "rms_deg": rms.tolist(),
        "max_abs_deg": np.abs(err).max(axis=0).tolist(),
        "rms_frac_of_range": (rms / np.where(rng_out > 0, rng_out, 1.0)).tolist(),
    }


def teacher_box(params: Path | None) -> tuple[np.ndarray, str]:
    """The physical input box the teacher clips to (universe / input gain), and its spec hash."""
    from coordland.controllers.fuzzy.controller import spec_sha256
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH
    from coordland.controllers.fuzzy.spec import FuzzySpec

    spec = FuzzySpec.load(params or DEFAULT_SPEC_PATH)
    box = np.array(
        [[v.universe[0] / g, v.universe[1] / g] for v, g in zip(spec.inputs, spec.scaling.input_gain, strict=True)]
    )  # fmt: skip
    return box, spec_sha256(spec)


class _EpochDisplay:
    """The ``on_epoch`` of :func:`train_lm` feeding a :class:`coordland.progress.Progress`."""

    def __init__(self, bar: Progress) -> None:
        self.bar = bar

    def __call__(self, record: EpochRecord) -> None:
        step = "accepted" if record.accepted else f"rejected x{record.n_rejected}"
        self.bar.update(
            completed=record.epoch,
            status=f"train mse {record.train_mse:.3g} · held-out mse {record.holdout_mse:.3g} "
            f"· mu {record.mu:.1e} · {step}",
        )

    def finish(self, result: TrainResult) -> None:
        """End at 100 % with the outcome: an early stop is the end of the work, said so."""
        n = len(result.history)
        self.bar.set_total(n)
        self.bar.update(
            completed=n,
            status=f"stop: {result.stop_reason} after {n} epochs, best epoch {result.best_epoch}",
        )


@contextlib.contextmanager
def epoch_progress(epochs: int, description: str, enabled: bool) -> Iterator[_EpochDisplay]:
    """A progress display of LM epochs (a bar on a terminal, a line every ~10 s otherwise)."""
    with Progress(total=epochs, description=description, unit="epoch", enabled=enabled) as bar:
        yield _EpochDisplay(bar)


def train(options: TrainOptions) -> TrainResult:
    out = options.out
    png = out.with_suffix(".png")
    for target in (out, png):
        if target.exists():
            raise InputError(f"{target} exists; refusing to overwrite it")
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: directory {out.parent} does not exist")
    box, teacher_sha = teacher_box(options.teacher_params)
    flights, specs = read_flights(options.runs)
    tests, test_specs = read_flights(options.tests) if options.tests else ([], set())
    foreign = sorted((specs | test_specs) - {teacher_sha})
    if foreign:
        raise InputError(
            f"the logs were flown by a fuzzy teacher other than {options.teacher_params or 'the shipped one'} "
            f"(spec sha256 {foreign[0][:12]}...); pass its file with --teacher-params"
        )
    x = np.concatenate([f.x for f in flights]) if flights else np.zeros((0, 3))
    if len(x) < 50:
        raise InputError(
            f"only {len(x)} training samples in {len(options.runs)} log(s); fly the fuzzy controller first"
        )
    y = np.concatenate([f.y for f in flights])
    held = [f.vehicle in options.holdout_vehicles for f in flights]
    unknown = sorted(set(options.holdout_vehicles) - {f.vehicle for f in flights})
    if unknown:
        raise InputError(f"--holdout {', '.join(unknown)}: no such vehicle in the training logs")
    mask = np.concatenate([np.full(len(f.x), h) for f, h in zip(flights, held, strict=True)])
    x = np.clip(x, box[:, 0], box[:, 1])  # what the teacher's rule base saw
    config = RoughNetConfig(n_hidden=options.n_hidden, combination=options.combination)
    command = options.command or (
        "coordland train " + " ".join(shlex.quote(a) for a in sys.argv[2:])
        if len(sys.argv) > 2
        else None
    )
    extra: dict[str, object] = {
        "input_box": box.tolist(),
        "teacher_spec_sha256": teacher_sha,
        "holdout_flights": [f"{f.path.name}:{f.vehicle}" for f, h in zip(flights, held, strict=True) if h],
    }  # fmt: skip
    with epoch_progress(options.epochs, f"train rmnc ({len(x)} samples)", options.progress) as show:
        result = train_lm(
            x, y, config, epochs=options.epochs, seed=options.seed,
            data_sources=options.runs + options.tests, command=command,
            holdout_mask=mask if mask.any() else None, input_scale=np.abs(box).max(axis=1),
            extra_metadata=extra, on_epoch=show,
        )  # fmt: skip
        show.finish(result)
    rng_out = np.ptp(y, axis=0)
    evaluation: dict[str, object] = {
        "train": _errors(result.net, [f for f, h in zip(flights, held, strict=True) if not h], box, rng_out)
    }  # fmt: skip
    if mask.any():
        evaluation["held_out_flights"] = _errors(
            result.net, [f for f, h in zip(flights, held, strict=True) if h], box, rng_out
        )
    for path in options.tests:
        evaluation[f"test:{path}"] = _errors(
            result.net, [f for f in tests if f.path == path], box, rng_out
        )
    meta = dict(result.net.metadata)
    meta["evaluation"] = evaluation
    net = RoughNet(
        result.net.config, result.net.params, result.net.input_scale, result.net.output_scale, meta
    )
    with atomic_paths([out, png]) as (out_tmp, png_tmp):  # both or neither, never half-written
        save_weights(net, out_tmp)
        plot_training(result, png_tmp)
    return result
