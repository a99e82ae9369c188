"""Campaign figures (PNG): touchdowns over the runway, sink-rate histograms per controller."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from coordland.metrics.campaign import AC_X_MAX_M, AC_X_MIN_M, AC_Y_GEAR_MAX_M, HALF_MAIN_TRACK_M
from coordland.metrics.config import TouchdownCriteria

COLUMNS = [
    "controller",
    "process_ok",
    "touched_down",
    "sink_rate_fps",
    "touchdown_x_m",
    "touchdown_y_m",
]


def _save(fig: object, path: Path) -> None:
    tmp = path.with_name(path.stem + ".partial.png")
    fig.savefig(tmp, dpi=110)  # type: ignore[attr-defined]
    os.replace(tmp, path)


def write_figures(
    table: Path, touchdowns_png: Path, sink_png: Path, controllers: Sequence[str]
) -> tuple[Path, ...]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    frame = pd.read_parquet(table, columns=COLUMNS)
    frame = frame[frame["process_ok"] & frame["touched_down"]]
    crit = TouchdownCriteria()
    fig, ax = plt.subplots(figsize=(10, 4.8))
    y_ac = AC_Y_GEAR_MAX_M - HALF_MAIN_TRACK_M
    ax.add_patch(Rectangle((AC_X_MIN_M, -y_ac), AC_X_MAX_M - AC_X_MIN_M, 2 * y_ac, fill=False, ec="tab:red",
                           lw=1.5, label="AC 120-28D box (200-2700 ft, outboard gear 70 ft)"))  # fmt: skip
    ax.add_patch(Rectangle((crit.x_min_m, -crit.y_max_abs_m), crit.x_max_m - crit.x_min_m, 2 * crit.y_max_abs_m,
                           fill=False, ec="tab:green", ls="--", lw=1.5,
                           label=f"project criteria (|y| <= {crit.y_max_abs_m:g} m, sink <= {crit.sink_max_fps:g} ft/s)"))  # fmt: skip
    ax.axvline(0.0, color="k", lw=0.8)
    ax.text(5, y_ac + 1, "threshold", fontsize=8)
    markers = "os^Dv<>p"
    for i, c in enumerate(controllers):
        rows = frame[frame["controller"] == c]
        over = rows["sink_rate_fps"] > crit.sink_max_fps
        ax.scatter(rows["touchdown_x_m"], rows["touchdown_y_m"], s=14, marker=markers[i % len(markers)],
                   alpha=0.7, label=f"{c} ({len(rows)})")  # fmt: skip
        if over.any():
            ax.scatter(rows.loc[over, "touchdown_x_m"], rows.loc[over, "touchdown_y_m"], s=60,
                       facecolors="none", edgecolors="k", lw=0.8)  # fmt: skip
    ax.set_xlabel("touchdown past the threshold, m")
    ax.set_ylabel("cross-track of the CG, m (+ right)")
    xs = frame["touchdown_x_m"].to_numpy(dtype=float)
    xs = xs[np.isfinite(xs)]
    ax.set_xlim(
        min(-20.0, float(xs.min(initial=0.0)) - 20), max(900.0, float(xs.max(initial=0.0)) + 20)
    )
    ax.set_ylim(-y_ac - 5, y_ac + 5)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title("touchdowns (circled: sink above the criterion)")
    fig.tight_layout()
    _save(fig, touchdowns_png)
    plt.close(fig)

    n = max(len(controllers), 1)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n + 1, 3.2), sharey=True, squeeze=False)
    sinks = frame["sink_rate_fps"].to_numpy(dtype=float)
    hi = max(crit.sink_structural_fps, float(sinks[np.isfinite(sinks)].max(initial=0.0))) + 0.5
    bins = np.linspace(0.0, hi, 30)
    for ax, c in zip(axes[0], controllers, strict=False):
        v = frame.loc[frame["controller"] == c, "sink_rate_fps"].to_numpy(dtype=float)
        ax.hist(v[np.isfinite(v)], bins=bins, color="tab:blue", alpha=0.8)
        ax.axvline(
            crit.sink_max_fps,
            color="tab:green",
            ls="--",
            label=f"{crit.sink_max_fps:g} ft/s criterion",
        )
        ax.axvline(
            crit.sink_structural_fps,
            color="tab:red",
            label=f"{crit.sink_structural_fps:g} ft/s limit",
        )
        ax.set_title(f"{c} ({np.isfinite(v).sum()} touchdowns)", fontsize=9)
        ax.set_xlabel("sink rate at touchdown, ft/s")
    axes[0][0].set_ylabel("touchdowns")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    _save(fig, sink_png)
    plt.close(fig)
    return (touchdowns_png, sink_png)
