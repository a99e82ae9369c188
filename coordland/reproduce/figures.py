"""The report's PNG figures, drawn on Agg canvases (no global matplotlib state is changed).

Each function writes one file and returns its path. Fig. numbers follow the paper: 1 (γ
membership functions), 4-5 (training), 6-7 (six panels of the R-MNC and SMC flights), 9 (load
factor and J2 of the 2400-ft agent); plus the Pareto fronts and the Monte Carlo comparison.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def _figure(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h), dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    fig.tight_layout()
    tmp = path.with_name(path.stem + ".partial.png")
    fig.savefig(tmp)
    tmp.replace(path)
    return path


def membership(untuned: Path, tuned: Path, path: Path, variable: str = "e_gamma_deg") -> Path:
    """Fig. 1: the seven Gaussian sets of γ's error, untuned and tuned."""
    from coordland.controllers.fuzzy.spec import FuzzySpec

    fig = _figure(10, 4)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, (title, file) in zip(
        axes, (("untuned (shipped)", untuned), ("tuned (chosen member)", tuned)), strict=True
    ):
        spec = FuzzySpec.load(file).input(variable)
        lo, hi = spec.universe
        x = np.linspace(lo, hi, 601)
        for s in spec.sets:
            ax.plot(x, np.exp(-((x - s.centre) ** 2) / (2 * s.width**2)), label=s.label)
        ax.set_title(f"{variable}: {title}", fontsize=10)
        ax.set_xlabel("γ - γ_d (deg)")
        ax.grid(True, linewidth=0.3)
    axes[0].set_ylabel("membership μ")
    axes[1].legend(fontsize=8, loc="upper right")
    fig.suptitle("Fig. 1: membership functions of γ (Eq. 7)")
    return _save(fig, path)


def training(record: Path, error_path: Path, fit_path: Path) -> tuple[Path, Path]:
    """Figs 4-5: the Levenberg-Marquardt history and error, and the fit on held-out flights."""
    r = np.load(record)
    fig = _figure(11, 4)
    ax1, ax2 = fig.subplots(1, 2)
    ax1.semilogy(r["epoch"], r["train_mse"], label="training samples")
    ax1.semilogy(r["epoch"], r["holdout_mse"], label="early-stopping samples")
    ax1.axvline(int(r["best_epoch"]), color="0.5", linestyle=":", label="weights kept")
    ax1.set_xlabel("epoch")
    ax1.set_ylabel("mean squared error (normalised)")
    ax1.legend(fontsize=8)
    ax1.grid(True, linewidth=0.3)
    err = r["holdout_teacher"] - r["holdout_net"]
    for k, name in enumerate(("δT", "δe")):
        ax2.plot(err[:, k], linewidth=0.6, label=f"{name} teacher - network")
    ax2.set_xlabel("sample of the held-out flights (40 Hz; vehicles one after another)")
    ax2.set_ylabel("error (deg)")
    ax2.legend(fontsize=8)
    ax2.grid(True, linewidth=0.3)
    fig.suptitle("Fig. 4: training the rough network (Levenberg-Marquardt, Eq. 10)")
    _save(fig, error_path)
    fig = _figure(11, 6)
    axes = fig.subplots(2, 1, sharex=True)
    for ax, k, name in (
        (axes[0], 0, "TVC map output δT (deg)"),
        (axes[1], 1, "elevator map output δe (deg)"),
    ):
        ax.plot(r["holdout_teacher"][:, k], linewidth=1.2, label="fuzzy teacher")
        ax.plot(r["holdout_net"][:, k], linewidth=0.8, linestyle="--", label="R-MNC")
        ax.set_ylabel(name)
        ax.grid(True, linewidth=0.3)
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel(
        "sample of the held-out flights (vehicle a2: never fitted; they decided early stopping)"
    )
    fig.suptitle("Fig. 5: the network against its teacher on held-out flights")
    _save(fig, fit_path)
    return error_path, fit_path


def _state(log: str) -> dict[str, pd.DataFrame]:
    from coordland.log.reader import read_run

    return read_run(Path(log)).state


SIX_PANELS = {
    6: (("h_agl_ft", "(a) altitude H (ft AGL)"), ("q_dps", "(b) pitch rate q (deg/s)"),
        ("vc_kts", "(c) speed V (KCAS)"), ("gamma_deg", "(d) flight-path angle γ (deg)"),
        ("elevator_deg", "(e) elevator δe (deg)"), ("tvc_deg", "(f) thrust vector δT (deg)")),
    7: (("h_agl_ft", "(a) altitude H (ft AGL)"), ("q_dps", "(b) pitch rate q (deg/s)"),
        ("hdot_fps", "(c) altitude rate ḣ (ft/s)"), ("gamma_deg", "(d) flight-path angle γ (deg)"),
        ("elevator_deg", "(e) elevator δe (deg)"), ("tvc_deg", "(f) thrust vector δT (deg)")),
}  # fmt: skip


def six_panels(log: str, number: int, title: str, path: Path) -> Path:
    """Fig. 6 (R-MNC) or 7 (SMC): every agent's state over the mission, calm air."""
    state = _state(log)
    fig = _figure(12, 10)
    axes = fig.subplots(3, 2, sharex=True)
    for ax, (column, label) in zip(axes.ravel(), SIX_PANELS[number], strict=True):
        for vehicle, frame in state.items():
            ax.plot(frame["t_s"], frame[column], linewidth=0.9, label=vehicle)
        if column == "h_agl_ft":
            for frame in state.values():
                ax.plot(frame["t_s"], frame["h_ref_ft"], color="0.6", linewidth=0.5, linestyle="--")
        ax.set_title(label, fontsize=10)
        ax.grid(True, linewidth=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Fig. {number}: {title} (calm air; dashed: altitude references)")
    return _save(fig, path)


def load_factor_j2(logs: dict[str, str], vehicle: str, path: Path) -> Path:
    """Fig. 9: load factor and cumulative J2 = ∫δT² dt of one agent under each controller."""
    fig = _figure(11, 4)
    ax1, ax2 = fig.subplots(1, 2)
    for label, log in logs.items():
        f = _state(log)[vehicle]
        air = f[~f["wow"].astype(bool)]
        t = air["t_s"].to_numpy(dtype=float)
        ax1.plot(t, air["nz_g"], linewidth=0.8, label=label)
        dt2 = air["tvc_deg"].to_numpy(dtype=float) ** 2
        j2 = np.concatenate([[0.0], np.cumsum(0.5 * (dt2[1:] + dt2[:-1]) * np.diff(t))])
        ax2.plot(t, j2, linewidth=1.0, label=label)
    ax1.set_title(f"(a) load factor n_z of {vehicle} (airborne)", fontsize=10)
    ax1.set_ylabel("n_z (g)")
    ax2.set_title(f"(b) TVC control effort J2 of {vehicle}", fontsize=10)
    ax2.set_ylabel("∫ δT² dt (deg² s)")
    for ax in (ax1, ax2):
        ax.set_xlabel("time (s)")
        ax.grid(True, linewidth=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 9: the 2400-ft agent under both controllers (calm air)")
    return _save(fig, path)


def pareto(evaluations: Sequence[dict[str, Any]], front: Sequence[dict[str, str]], chosen: int,
           title: str, path: Path) -> Path:  # fmt: skip
    """Every evaluation (grey: infeasible, blue: feasible), the front (red), the chosen member
    (star) and the untuned parameters (the first member of generation 1, square)."""
    fig = _figure(7, 5)
    ax = fig.subplots()
    ok = [e for e in evaluations if e["ok"]]
    for feas, colour, label in ((False, "0.7", "infeasible"), (True, "tab:blue", "feasible")):
        pts = np.array([[e["J1"], e["J2"]] for e in ok if e["feasible"] is feas], dtype=float)
        if len(pts):
            ax.scatter(pts[:, 0], pts[:, 1], s=12, color=colour, label=label)
    f = np.array([[float(r["J1_elevator_deg2s"]), float(r["J2_tvc_deg2s"])] for r in front])
    if len(f):
        ax.plot(f[:, 0], f[:, 1], "o-", color="tab:red", markersize=4, linewidth=0.8, label="front")
        ax.scatter([f[chosen, 0]], [f[chosen, 1]], marker="*", s=220, color="gold",
                   edgecolor="k", zorder=5, label="chosen (lowest J1 + J2)")  # fmt: skip
    base = [e for e in ok if e["generation"] == 1 and e["index"] == 0]
    if base:
        ax.scatter([base[0]["J1"]], [base[0]["J2"]], marker="s", s=60, facecolor="none",
                   edgecolor="k", zorder=5, label="untuned")  # fmt: skip
    ax.set_xlabel("J1 = Σ ∫ δe² dt (deg² s)")
    ax.set_ylabel("J2 = Σ ∫ δT² dt (deg² s)")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.grid(True, linewidth=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title, fontsize=10)
    return _save(fig, path)


MC_PANELS = (
    ("landed_fraction", "share of the team landed inside the criteria"),
    ("sink_rate_fps", "touchdown sink rate (ft/s)"),
    ("nz_dev_peak_g", "peak |n_z - 1| airborne (g)"),
    ("h_track_rms_ft", "RMS altitude-tracking error (ft)"),
    ("q_osc_dps", "pitch-rate oscillation index (deg/s)"),
    ("j2_deg2s", "J2 per vehicle (deg² s)"),
)


def monte_carlo(
    rows: pd.DataFrame, controllers: Sequence[str], conditions: Sequence[str], path: Path
) -> Path:
    """Per condition (columns) and quantity (rows), one box per controller over runs×vehicles
    (the landed share: per run)."""
    fig = _figure(4.2 * len(conditions), 2.6 * len(MC_PANELS))
    axes = np.atleast_2d(fig.subplots(len(MC_PANELS), len(conditions), squeeze=False))
    for j, cond in enumerate(conditions):
        for i, (metric, label) in enumerate(MC_PANELS):
            ax = axes[i, j]
            data = []
            for c in controllers:
                sel = rows[(rows["condition"] == cond) & (rows["controller"] == c)]
                if metric == "landed_fraction":
                    v = sel.groupby("run")["landed"].apply(lambda s: s.astype(bool).mean())
                else:
                    v = pd.to_numeric(sel.get(metric, pd.Series(dtype=float)), errors="coerce")
                v = np.asarray(v, dtype=float)
                data.append(v[np.isfinite(v)])
            ax.boxplot(data, showfliers=True)
            ax.set_xticks(range(1, len(controllers) + 1), controllers, rotation=30, fontsize=7)
            ax.grid(True, linewidth=0.3)
            if i == 0:
                ax.set_title(cond, fontsize=10)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
    fig.suptitle("Monte Carlo comparison on identical draws")
    return _save(fig, path)
