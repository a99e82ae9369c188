"""Figures read from a run log: the paper's Fig. 6a (altitudes) and 6c (speeds), plus pitch rate,
flight-path angle, elevator and TVC angle of every vehicle (Fig. 6b, 6d-f)."""

from __future__ import annotations

import json
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from coordland.errors import InputError
from coordland.log.reader import RunLog

PANELS = (
    ("h_agl_ft", "altitude AGL (ft)", "(a) altitude"),
    ("q_dps", "pitch rate (deg/s)", "(b) pitch rate"),
    ("vc_kts", "calibrated airspeed (kt)", "(c) speed agreement"),
    ("gamma_deg", "flight-path angle (deg)", "(d) flight-path angle"),
    ("elevator_deg", "elevator (deg)", "(e) elevator"),
    ("tvc_deg", "TVC nozzle (deg)", "(f) thrust vector angle"),
)


def plot_title(metadata: dict[str, str]) -> str:
    """Scenario, controller, seed and the parameter (and weights) file the run flew with, from
    the log's ``run`` metadata (its ``parameters`` record)."""
    controller = metadata.get("controller", "?")
    files = []
    try:
        record = json.loads(metadata.get("parameters", "") or "{}")
    except ValueError:
        record = {}
    if isinstance(record, dict):
        for key in ("params", "weights"):
            if record.get(key):
                files.append(f"{key} {Path(str(record[key])).name}")
    if not files and isinstance(record, dict) and "params" in record:
        files.append("shipped parameters")  # the record says no file was given
    used = "".join(f", {f}" for f in files)
    return (
        f"{metadata.get('scenario', '')}: {controller}, seed {metadata.get('seed', '?')}{used} "
        "(dotted: touchdowns)"
    )


def plot_run(run: RunLog, path: Path) -> Path:
    """Write the six-panel figure of a run as PNG (Agg canvas; no global backend change)."""
    if path.exists():
        raise InputError(f"{path} exists; refusing to overwrite it")
    fig = Figure(figsize=(12, 10), dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 2, sharex=True)
    for ax, (column, label, title) in zip(axes.ravel(), PANELS, strict=True):
        for vehicle, frame in run.state.items():
            ax.plot(frame["t_s"], frame[column], label=vehicle, linewidth=1.0)
        for td in run.touchdown.values():
            ax.axvline(td["t_s"], color="0.7", linewidth=0.6, linestyle=":")
        ax.set_ylabel(label)
        ax.set_title(title, fontsize=10)
        ax.grid(True, linewidth=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend(loc="upper right")
    fig.suptitle(plot_title(run.metadata))
    fig.tight_layout()
    fig.savefig(path)
    return path
