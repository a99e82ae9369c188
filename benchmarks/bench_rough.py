"""Cost of the rough network: forward pass (numpy fast path vs torch), LM epochs, online learner.

Usage: .venv/bin/python benchmarks/bench_rough.py [--samples 20000] [--hidden 16] [--epochs 400]
       [--combination average|weighted] [--teacher synthetic|fuzzy] [--seed 1] [--png PATH]

From one run, prints

1. ``RoughNet.forward_one`` (one sample; the compiled kernel controllers/rmnc/_rough.c where it
   is built), ``RoughNet.forward_one_numpy`` and the float64 torch forward of one sample (one
   thread, no autograd), in microseconds per call, and the ratios;
2. ``train_lm`` on ``--samples`` samples (uniform over the fuzzy universes) of a smooth synthetic
   teacher (tanh/sin of the three inputs, outputs of tens of degrees) or, with ``--teacher
   fuzzy``, of the Mamdani teacher of controllers/fuzzy/engine.py with its default spec: wall time, epochs, seconds per epoch, Jacobian samples,
   stop reason and the held-out RMS per output as a percentage of its range;
3. ``MimeticLearner.step`` microseconds per step (window 200, update every 20 steps, 2 LM
   iterations per update) over 60 s of a 40 Hz smooth trajectory of the synthetic teacher:
   amortised, without and with an update round, and when the network took command.

Timings of the forward passes are the best of five passes of 5000 calls.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from coordland.controllers.rmnc.mimetic import MimeticLearner
from coordland.controllers.rmnc.network import RoughNetConfig, init_raw, net_from_raw
from coordland.controllers.rmnc.train import (
    plot_training,
    torch_forward,
    torch_unflatten,
    train_lm,
)

IN_SCALE = np.array([6.0, 6.0, 30.0])  # the fuzzy teacher's universes (data/fuzzy_default.json)


def teacher(x: np.ndarray) -> np.ndarray:
    a, b, c = (x / IN_SCALE).T
    return np.stack(
        [
            15.0 * np.tanh(1.5 * a - 0.8 * c) + 3.0 * np.sin(2.0 * b),
            -12.0 * np.tanh(a + 0.7 * b) * np.cos(c) + 4.0 * np.tanh(3.0 * c),
        ],
        axis=-1,
    )


def best_us(fn, calls: int = 5000, passes: int = 5) -> float:  # type: ignore[no-untyped-def]
    best = float("inf")
    for _ in range(passes):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls * 1e6)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--hidden", type=int, default=16)
    ap.add_argument("--epochs", type=int, default=400)
    ap.add_argument("--combination", choices=("average", "weighted"), default="average")
    ap.add_argument("--teacher", choices=("synthetic", "fuzzy"), default="synthetic")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--png", default=None, help="also write the training figure here")
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = RoughNetConfig(n_hidden=args.hidden, combination=args.combination)
    rng = np.random.default_rng(args.seed)

    # 1. forward passes
    theta = init_raw(cfg, rng)
    net = net_from_raw(theta, cfg, IN_SCALE, np.array([20.0, 20.0]))
    us_c = best_us(lambda: net.forward_one(1.0, -0.5, 3.0))
    us_np = best_us(lambda: net.forward_one_numpy(1.0, -0.5, 3.0))
    params = torch_unflatten(torch.as_tensor(theta), cfg)
    xt = torch.tensor([[1.0, -0.5, 3.0]], dtype=torch.float64)
    in_t, out_t = torch.as_tensor(IN_SCALE), torch.tensor([20.0, 20.0], dtype=torch.float64)
    with torch.no_grad():
        us_t = best_us(lambda: torch_forward(params, xt, cfg, input_scale=in_t, output_scale=out_t))
    print(f"layout {cfg.to_dict()}, {cfg.n_params} parameters")
    print(f"forward, one sample: forward_one ({net.backend}) {us_c:.2f} us/call, forward_one_numpy "
          f"{us_np:.1f} us/call, torch {us_t:.1f} us/call; numpy/forward_one = {us_np / us_c:.1f}, "
          f"torch/forward_one = {us_t / us_c:.1f}")  # fmt: skip
    print(f"  40 Hz x 3 vehicles = 120 calls/s -> {120 * us_c / 1e3:.3f} ms of CPU per simulated s")

    # 2. LM training
    x = rng.uniform(-1.0, 1.0, (args.samples, 3)) * IN_SCALE
    if args.teacher == "fuzzy":
        from coordland.controllers.fuzzy.engine import MamdaniEngine, load_default_spec

        y = MamdaniEngine(load_default_spec()).evaluate(x)
    else:
        y = teacher(x)
    res = train_lm(x, y, cfg, epochs=args.epochs, seed=args.seed, input_scale=IN_SCALE)
    n_ep = len(res.history)
    print(f"train_lm: {args.teacher} teacher, {args.samples} samples, {n_ep} epochs in {res.wall_s:.1f} s "
          f"({res.wall_s / n_ep:.3f} s/epoch incl. rejected trials), Jacobian on "
          f"{res.history[0].jacobian_samples} samples/epoch, stop {res.stop_reason} "
          f"(best epoch {res.best_epoch}), final mu {res.final_mu:.3g}")  # fmt: skip
    print("  held-out RMS: " + ", ".join(
        f"{r:.4g} deg = {100 * f:.3f} % of range {g:.4g}"
        for r, f, g in zip(res.holdout_rms, res.holdout_rms_frac, res.output_range, strict=True)
    ))  # fmt: skip
    if args.png:
        print(f"  figure: {plot_training(res, args.png)}")

    # 3. online mimetic learner
    ml = MimeticLearner(
        RoughNetConfig(n_hidden=args.hidden, combination=args.combination),
        window=200,
        update_every=20,
        threshold_rms_frac=0.02,
        hold_s=2.0,
        input_scale=IN_SCALE,
        seed=args.seed,
    )
    dt_s, n = 1.0 / 40.0, 2400
    freq = np.array([[0.05, 0.13, 0.31], [0.07, 0.11, 0.23], [0.03, 0.17, 0.29]])
    phase = rng.uniform(0.0, 2 * np.pi, (3, 3))
    t = np.arange(n)[:, None, None] * dt_s
    xs = np.sum(np.sin(2 * np.pi * freq * t + phase), axis=2) / 3.0 * IN_SCALE
    us_ = teacher(xs)
    first = None
    step_s = np.zeros(n)
    for k in range(n):
        t0 = time.perf_counter()
        s = ml.step(k * dt_s, xs[k], us_[k])
        step_s[k] = time.perf_counter() - t0
        if s.in_command and first is None:
            first = s.t_s
    upd = (np.arange(n) + 1) % 20 == 0
    print(f"MimeticLearner: {1e6 * step_s.mean():.0f} us/step amortised over {n} steps "
          f"({s.n_updates} LM rounds); steps without an update {1e6 * np.median(step_s[~upd]):.0f} us "
          f"(median), with one {1e3 * np.median(step_s[upd]):.1f} ms (median), "
          f"{1e3 * step_s.max():.1f} ms (max); took command at t = {first:.3f} s, "
          f"final error {100 * s.error_frac:.2f} % of range")  # fmt: skip


if __name__ == "__main__":
    main()
