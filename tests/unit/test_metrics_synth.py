"""Synthetic run logs for the metrics tests, shaped like coordland.log.reader.RunLog, and the
checks that they honour the field contract (coordland/log/fields.py).

Other metrics test modules import the builders from here (pytest puts tests/unit on sys.path).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pandas as pd
import pytest

from coordland.log.fields import COMMAND_FIELDS, STATE_FIELDS, TOUCHDOWN_FIELDS
from coordland.metrics import compute_metrics

RATE_HZ = 40.0  # the controller rate of the logs


def times(duration_s: float, rate_hz: float = RATE_HZ, t0_s: float = 0.0) -> np.ndarray:
    """Sample times 0, 1/rate, ..., duration (inclusive), offset by t0_s."""
    n = int(round(duration_s * rate_hz)) + 1
    return t0_s + np.arange(n) / rate_hz


# A steady, on-reference glide by default: every deviation 0, captured from the first sample.
DEFAULT_STATE: dict[str, float | bool] = {
    "h_agl_ft": 1000.0,
    "h_sl_ft": 1000.0,
    "hdot_fps": -10.0,
    "alpha_deg": 4.0,
    "beta_deg": 0.0,
    "gamma_deg": -3.0,
    "theta_deg": 1.0,
    "phi_deg": 0.0,
    "psi_deg": 90.0,
    "q_dps": 0.0,
    "vc_kts": 115.0,
    # the true airspeed at which the -10 ft/s command is a -3° path in calm air (the air-path
    # angle asin(hdot_cmd / vt) makes the pitch reference theta_d with alpha_d)
    "vt_fps": 10.0 / math.sin(math.radians(3.0)),
    "nz_g": 1.0,
    "qbar_psf": 45.0,
    "elevator_deg": 0.0,
    "tvc_deg": 0.0,
    "throttle_norm": 0.5,
    "thrust_lbs": 1500.0,
    "wow": False,
    "x_m": -3000.0,
    "y_m": 0.0,
    "lat_deg": 52.0,
    "lon_deg": 4.0,
    "h_ref_ft": 1000.0,
    "hdot_cmd_fps": -10.0,
    "gamma_d_deg": -3.0,
    "alpha_d_deg": 4.0,
    "speed_cmd_kts": 115.0,
    "flare": False,
}


def state_frame(t_s: npt.ArrayLike, **columns: npt.ArrayLike | float | bool) -> pd.DataFrame:
    """A state table with exactly STATE_FIELDS; ``columns`` override DEFAULT_STATE."""
    t = np.asarray(t_s, dtype=float)
    unknown = set(columns) - set(STATE_FIELDS)
    assert not unknown, f"not state fields: {unknown}"
    data: dict[str, np.ndarray] = {"t_s": t}
    for name, kind in STATE_FIELDS.items():
        if name == "t_s":
            continue
        value = columns.get(name, DEFAULT_STATE[name])
        arr = np.broadcast_to(np.asarray(value), t.shape).copy()
        data[name] = arr.astype(bool) if kind is bool else arr.astype(float)
    return pd.DataFrame(data, columns=list(STATE_FIELDS))


def command_frame(t_s: npt.ArrayLike) -> pd.DataFrame:
    """A command table with exactly COMMAND_FIELDS (the metrics do not read it)."""
    t = np.asarray(t_s, dtype=float)
    data: dict[str, object] = {}
    for name, kind in COMMAND_FIELDS.items():
        if name == "t_s":
            data[name] = t
        elif kind is bool:
            data[name] = np.zeros(t.shape, dtype=bool)
        elif kind is str:
            data[name] = [""] * t.size
        else:
            data[name] = np.zeros(t.shape)
    return pd.DataFrame(data, columns=list(COMMAND_FIELDS))


def touchdown_record(**values: float) -> dict[str, float]:
    """A touchdown record with exactly TOUCHDOWN_FIELDS (defaults: a gentle landing)."""
    base = {"t_s": 100.0, "sink_rate_fps": 2.0, "x_m": 300.0, "y_m": 0.0}
    base.update({"vc_kts": 110.0, "theta_deg": 4.0, "nz_g": 1.3})
    base.update(values)
    assert set(base) == set(TOUCHDOWN_FIELDS)
    return base


def events_frame(rows: list[tuple[float, str, str]] | None = None) -> pd.DataFrame:
    """Events (t_s, vehicle, text) with level "info"."""
    rows = rows or []
    return pd.DataFrame(
        {
            "t_s": [r[0] for r in rows],
            "vehicle": [r[1] for r in rows],
            "level": ["info"] * len(rows),
            "text": [r[2] for r in rows],
        },
        columns=["t_s", "vehicle", "level", "text"],
    )


@dataclass(frozen=True)
class SynthRun:
    """RunLog-shaped (the reader's dataclass), built in memory."""

    path: Path
    metadata: dict[str, str]
    vehicles: tuple[str, ...]
    state: dict[str, pd.DataFrame]
    command: dict[str, pd.DataFrame]
    touchdown: dict[str, dict[str, float]]
    events: pd.DataFrame
    complete: bool = True
    extra: dict[str, str] = field(default_factory=dict)


def make_run(
    states: Mapping[str, pd.DataFrame],
    touchdown: Mapping[str, dict[str, float]] | None = None,
    events: pd.DataFrame | None = None,
) -> SynthRun:
    """A run of the given vehicles (in mapping order)."""
    return SynthRun(
        path=Path("synthetic.mcap"),
        metadata={"scenario": "synthetic", "controller": "none", "seed": "2"},
        vehicles=tuple(states),
        state=dict(states),
        command={v: command_frame(f["t_s"]) for v, f in states.items()},
        touchdown=dict(touchdown or {}),
        events=events if events is not None else events_frame(),
    )


@pytest.mark.unit
def test_builders_honour_the_field_contract() -> None:
    frame = state_frame(times(1.0), h_agl_ft=500.0)
    assert list(frame.columns) == list(STATE_FIELDS)
    assert frame["wow"].dtype == bool and frame["flare"].dtype == bool
    assert list(command_frame(times(1.0)).columns) == list(COMMAND_FIELDS)
    assert set(touchdown_record()) == set(TOUCHDOWN_FIELDS)
    assert len(frame) == 41 and frame["t_s"].iloc[-1] == pytest.approx(1.0)


@pytest.mark.unit
def test_on_reference_glide_has_zero_deviation() -> None:
    run = make_run({"A": state_frame(times(60.0))})
    vm = compute_metrics(run).vehicles["A"]
    for name in ("gamma", "nz", "q", "hdot", "h", "alpha", "theta"):
        assert vm.variable(name).deviation == pytest.approx(0.0, abs=1e-12), name
    assert vm.window.capture_s == 0.0 and vm.window.end_s == pytest.approx(60.0)
