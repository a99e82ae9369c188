"""A touchdown or roll-out off the paved runway is never reported as "landed: on the runway".

The story (issue 12, class 5): with a glide slope of −3° the jets touched down kilometres before
the threshold, and the run's first line still said ``end: landed`` with "on the runway below
40 kt". The runner now checks the touchdown point and the stopping point against the lane's
runway (length and width from the scenario): off it, the vehicle ends "off runway" with where.
These drive the runner's own checks with a stand-in vehicle at chosen positions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from coordland import runner
from coordland import vehicle as V
from coordland.geo import Lane, off_runway
from coordland.scenario import DEFAULT_ENVELOPE

pytestmark = pytest.mark.unit

LANE = Lane("a1", 52.0, 4.0, 240.0, 0.0, 2500.0, 45.0)


@dataclass
class StandIn:
    """What the runner's checks read of a vehicle: a lane, a name, a state, no structure hit."""

    raw: list[float]
    lane: Lane = LANE
    name: str = "a1"

    def raw_state(self) -> list[float]:
        return list(self.raw)

    def structure_contact(self) -> bool:
        return False


@dataclass
class Log:
    events: list[tuple[float, str, str]] = field(default_factory=list)

    def event(self, t_s: float, level: str, text: str, vehicle: str | None = None) -> None:
        self.events.append((t_s, level, text))

    def touchdown(self, vehicle: str, t_s: float, values: tuple) -> None:
        pass


def state(x_m: float, y_m: float, *, wow: bool, vg_fps: float) -> list[float]:
    raw = [0.0] * (V.I_THRUST + 1)
    raw[V.I_X], raw[V.I_Y] = x_m, y_m
    raw[V.I_WOW] = 1.0 if wow else 0.0
    raw[V.I_VG], raw[V.I_HDOT], raw[V.I_VC], raw[V.I_H_AGL] = vg_fps, -2.0, 100.0, 0.0
    return raw


def fly_to_a_stop(
    touchdown_xy: tuple[float, float], stop_xy: tuple[float, float]
) -> tuple[runner.Flight, Log]:
    """Touch down at one point, then sit on the wheels at another, slowed, for over a second."""
    f = runner.Flight(StandIn(state(*touchdown_xy, wow=True, vg_fps=190.0)), controller=None)  # type: ignore[arg-type]
    log = Log()
    runner._touchdown(f, dict(DEFAULT_ENVELOPE), log, 100.0)  # type: ignore[arg-type]
    for k in range(60):  # 1.5 s at 40 Hz on the wheels below 40 kt
        raw = state(*stop_xy, wow=True, vg_fps=30.0)
        runner._check_state(f, raw, dict(DEFAULT_ENVELOPE), log, 100.0 + k / 40.0)  # type: ignore[arg-type]
        if f.status != runner.STATUS_FLYING:
            break
    return f, log


@pytest.mark.parametrize(
    ("touchdown", "stop", "words"),
    [
        ((-2400.0, 0.0), (-1800.0, 0.0), "2400 m before the threshold"),  # the −3° glide slope
        ((-5.0, 0.0), (600.0, 0.0), "5 m before the threshold"),  # undershoot, rolls onto it
        ((400.0, 30.0), (1200.0, 30.0), "beside the runway edge"),  # wheels in the grass
        ((400.0, -23.0), (1300.0, 0.0), "beside the runway edge"),  # just over the left edge
        ((2300.0, 0.0), (2900.0, 0.0), "past the runway end"),  # overrun in the roll-out
        ((400.0, 0.0), (1500.0, 40.0), "beside the runway edge"),  # runway excursion
        ((400.0, 0.0), (2600.0, 0.0), "past the runway end"),
    ],
)
def test_off_the_runway_is_never_landed(
    touchdown: tuple[float, float], stop: tuple[float, float], words: str
) -> None:
    f, log = fly_to_a_stop(touchdown, stop)
    assert f.status == "off runway"
    assert words in f.reason
    texts = [t for _, _, t in log.events]
    assert not any("landed" in t for t in texts), texts
    assert runner._run_reason([f]) == "off runway (a1)"


@pytest.mark.parametrize(
    ("touchdown", "stop"),
    [((0.0, 0.0), (900.0, 0.0)), ((400.0, 22.5), (1200.0, -22.0)), ((2400.0, 0.0), (2500.0, 0.0))],
)
def test_on_the_runway_is_landed(touchdown: tuple[float, float], stop: tuple[float, float]) -> None:
    f, _ = fly_to_a_stop(touchdown, stop)
    assert f.status == "landed" and "on the runway" in f.reason
    assert runner._run_reason([f]) == "landed"


@pytest.mark.parametrize(
    ("x_m", "y_m", "words"),
    [(float("nan"), 0.0, "unknown"), (0.0, float("inf"), "unknown"), (-0.5, 0.0, "before"),
     (2500.5, 0.0, "past"), (10.0, 22.6, "beside"), (10.0, -22.6, "beside")],
)  # fmt: skip
def test_off_runway_geometry(x_m: float, y_m: float, words: str) -> None:
    assert words in off_runway(LANE, x_m, y_m)
    assert off_runway(LANE, 1000.0, 0.0) == ""
