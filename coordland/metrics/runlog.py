"""The shape of a run log as the metrics read it, and its checks.

``RunLogLike`` is satisfied by ``coordland.log.reader.RunLog`` and by any object with the same
attributes (the unit tests build them synthetically). Field names: coordland/log/fields.py.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Protocol

import numpy as np
import pandas as pd

from coordland.errors import InputError

# The state columns the metrics read (a subset of STATE_FIELDS).
STATE_COLUMNS_USED: tuple[str, ...] = (
    "t_s",
    "h_agl_ft",
    "hdot_fps",
    "alpha_deg",
    "gamma_deg",
    "theta_deg",
    "q_dps",
    "vc_kts",
    "vt_fps",  # with hdot_cmd_fps, the air-path angle of theta's reference
    "nz_g",
    "elevator_deg",
    "tvc_deg",
    "wow",
    "x_m",
    "y_m",
    "h_ref_ft",
    "hdot_cmd_fps",
    "gamma_d_deg",
    "alpha_d_deg",
    "flare",
)
EVENT_COLUMNS_USED: tuple[str, ...] = ("t_s", "vehicle", "text")


class RunLogLike(Protocol):
    """What ``compute_metrics`` needs of a run log (the reader's ``RunLog``)."""

    @property
    def path(self) -> Path: ...

    @property
    def metadata(self) -> Mapping[str, str]: ...

    @property
    def vehicles(self) -> tuple[str, ...]: ...

    @property
    def state(self) -> Mapping[str, pd.DataFrame]: ...

    @property
    def command(self) -> Mapping[str, pd.DataFrame]: ...

    @property
    def touchdown(self) -> Mapping[str, Mapping[str, float]]: ...

    @property
    def events(self) -> pd.DataFrame: ...

    @property
    def complete(self) -> bool: ...


def check_run(run: RunLogLike) -> None:
    """Raise InputError naming the log and the problem if ``run`` cannot be measured.

    Checks: at least one vehicle; a state table per vehicle with every column the metrics
    read; strictly increasing ``t_s``; the events table's columns.
    """
    where = f"run log {run.path}"
    if len(run.vehicles) == 0:
        raise InputError(f"{where}: no vehicles")
    for vehicle in run.vehicles:
        if vehicle not in run.state:
            raise InputError(f"{where}: no state table for vehicle {vehicle!r}")
        frame = run.state[vehicle]
        missing = [c for c in STATE_COLUMNS_USED if c not in frame.columns]
        if missing:
            raise InputError(f"{where}: state of {vehicle!r} lacks column(s) {', '.join(missing)}")
        t_s = frame["t_s"].to_numpy(dtype=float)
        if not np.all(np.isfinite(t_s)):
            raise InputError(f"{where}: state of {vehicle!r} has non-finite t_s")
        if t_s.size > 1 and not np.all(np.diff(t_s) > 0):
            raise InputError(f"{where}: state of {vehicle!r} has t_s not strictly increasing")
    missing_ev = [c for c in EVENT_COLUMNS_USED if c not in run.events.columns]
    if missing_ev:
        raise InputError(f"{where}: events table lacks column(s) {', '.join(missing_ev)}")
