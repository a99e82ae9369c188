"""The compiled pieces of the log reader (coordland/log/_walk.c) against its Python paths.

read_run flies them where they are built: the record walk of each chunk and the float table of
each state (and command) topic. They must give what the Python paths give: the same message
lists in the same order, the same tables bit for bit, and a refusal wherever the Python path
refuses or converts differently (then that path runs, and raises or converts as before).
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_log_writer import command_values, state_values

from coordland.log import reader
from coordland.log.fields import STATE_FIELDS
from coordland.log.writer import RunLogWriter

pytestmark = pytest.mark.unit


def test_this_build_has_the_compiled_kernel() -> None:
    assert reader._walk_module is not None, reader._walk_problem


def _log(tmp_path: Path) -> Path:
    path = tmp_path / "run.mcap"
    with RunLogWriter(path, vehicles=("a1", "a2"), metadata={"scenario": "s"}) as log:
        for k in range(600):
            t_s = k * 0.025
            for v in ("a1", "a2"):
                log.state(v, t_s, state_values(t_s, k))
                log.command(v, t_s, command_values(t_s, k, "tvc_rate" if k % 7 == 0 else ""))
            if k % 8 == 0:
                log.fix("a1", t_s, 48.0, 11.0, 520.0)
            if k == 300:
                log.event(t_s, "INFO", "half way", "a2")
    return path


@pytest.mark.parametrize("wanted", [None, ["/a1/state"], ["/log", "/a2/command", "/a1/fix"]])
def test_the_walk_finds_what_the_python_walk_finds(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, wanted: list[str] | None
) -> None:
    blob = reader._open_bytes(_log(tmp_path))
    compiled = reader._scan(blob, wanted)
    monkeypatch.setattr(reader, "_walk_module", None)
    monkeypatch.setattr(reader.compiled, "warn_fallback", lambda *args: None)
    python = reader._scan(blob, wanted)
    assert compiled.times == python.times and compiled.data == python.data
    assert compiled.channels == python.channels and not compiled.damage
    assert sum(map(len, compiled.times.values())) >= 600


def _record(opcode: int, body: bytes) -> bytes:
    return struct.pack("<BQ", opcode, len(body)) + body


def _message(channel: int, log_time: int, payload: bytes) -> bytes:
    return _record(0x05, struct.pack("<HIQQ", channel, 0, log_time, log_time) + payload)


@pytest.mark.parametrize(
    "data",
    [
        _message(1, 5, b"{}") + _message(2, 6, b"[1]") + _message(9, 7, b"x") + _record(0x0A, b"z"),
        _message(1, 5, b"{}")[:-1],  # the last record runs past the end
        _message(1, 5, b"{}") + b"\x05\x00",  # a header cut short
        _record(0x05, b"\x01\x00" + b"\x00" * 6) + _message(1, 3, b"{}"),  # a short message
        _message(1, 5, b"{}") + _record(0x05, b"\x01\x00\x00"),  # short, at the very end
    ],
)
def test_the_walk_of_odd_chunks_is_the_python_walk(data: bytes) -> None:
    results = []
    for walk in ("compiled", "python"):
        scan = reader._Scan()
        scan.channels[2] = None  # type: ignore[assignment]  # known, not wanted
        scan.channels[1] = None  # type: ignore[assignment]
        scan.times[1], scan.data[1] = [], []
        try:
            if walk == "compiled":
                stop = reader._walk_module.walk(data, 0, {1}, scan.channels, scan.times, scan.data)
                assert stop is None
            else:
                reader._scan_chunk_python(scan, data, None, {1})
            results.append(("ok", scan.times, scan.data))
        except (ValueError, struct.error):
            results.append(("refused", scan.times, scan.data))
    assert results[0] == results[1]


def _frame(rows: list, monkeypatch: pytest.MonkeyPatch, compiled: bool) -> object:
    with monkeypatch.context() as m:
        if not compiled:
            m.setattr(reader, "_walk_module", None)
        try:
            return reader._table(rows, STATE_FIELDS, "run log x", "/a1/state")
        except Exception as exc:  # noqa: BLE001 - whatever the Python path raises, both raise
            return f"{type(exc).__name__}: {exc}"


def _rows(k: int, change: dict[str, object] | None = None) -> list[dict[str, object]]:
    rows = [dict(zip(STATE_FIELDS, state_values(i * 0.025, i), strict=True)) for i in range(k)]
    if change:
        rows[k // 2].update(change)
    return rows


@pytest.mark.parametrize(
    "rows",
    [
        _rows(50),
        _rows(0),
        _rows(40, {"h_agl_ft": None, "x_m": 3, "y_m": True, "vc_kts": -0.0}),  # null, int, bool
        _rows(40, {"h_agl_ft": 10**400}),  # an int no float holds
        _rows(40, {"wow": 1}),  # not a JSON boolean
        _rows(40, {"flare": None}),
        _rows(40, {"h_agl_ft": "3.5"}),
        [*_rows(20), {k: v for k, v in reversed(_rows(1)[0].items())}],  # another key order
        [*_rows(20), {**_rows(1)[0], "extra": 1.0}],
        [*_rows(20), {k: v for k, v in _rows(1)[0].items() if k != "psi_deg"}],
    ],
)
def test_the_float_table_is_the_python_table(rows: list, monkeypatch: pytest.MonkeyPatch) -> None:
    got = _frame(rows, monkeypatch, compiled=True)
    want = _frame(rows, monkeypatch, compiled=False)
    if isinstance(want, str):
        assert got == want
        return
    assert isinstance(got, pd.DataFrame) and isinstance(want, pd.DataFrame)
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    for name in STATE_FIELDS:  # and bit for bit (NaN, -0.0)
        a, b = got[name].to_numpy(), want[name].to_numpy()
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), name
    if rows and rows[len(rows) // 2].get("vc_kts") == 0.0:
        assert math.copysign(1.0, float(got["vc_kts"].iloc[len(rows) // 2])) == -1.0
    assert all(np.isnan(got["h_agl_ft"]) == np.isnan(want["h_agl_ft"]))
