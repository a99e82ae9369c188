"""The coordinated flare (coordland/flare.py) and the team touchdown time the coordination layer
latches for it, on point-mass vehicles that fly the commanded sink rate exactly.

The story: with each vehicle's own exponential flare (systems/autoland.xml, a rate law) the
touchdown time integrates every tracking error of the last seconds; in 10 Monte Carlo runs with
wind up to 15 kt and Milspec severity 3 the SMC team crossed the threshold within 0.3 s and
touched down up to 2.5 s apart. The coordinated flare flies a height profile against time to go
to one agreed time, so a height error becomes a sink-rate correction instead."""

from __future__ import annotations

import math

import pytest

from coordland.coordination import CoordinationConfig, Coordinator, coordination_from_table
from coordland.errors import InputError
from coordland.flare import (
    flare_duration_s,
    flare_hdot_cmd,
    flare_reference,
    flare_tau_s,
    predicted_touchdown_s,
)

pytestmark = pytest.mark.unit

NAMES = ("a1", "a2", "a3")
TAN_GS = math.tan(math.radians(3.0))
VX_FPS = 190.0  # about 112 kt of ground speed
H_F = 30.0


def test_the_profile_meets_the_glide_path_at_the_flare_height_and_the_ground_at_zero() -> None:
    c = 2.0
    tau = flare_tau_s(H_F, VX_FPS, TAN_GS, c)
    duration = flare_duration_s(H_F, tau, c)
    h, hdot = flare_reference(duration, tau, c)
    assert h == pytest.approx(H_F, rel=1e-12)
    assert hdot == pytest.approx(-VX_FPS * TAN_GS, rel=1e-12)  # continuous with the glide path
    assert flare_reference(0.0, tau, c) == pytest.approx((0.0, -c))
    h_past, hdot_past = flare_reference(-1.0, tau, c)  # past the time: keep sinking at c
    assert (h_past, hdot_past) == pytest.approx((-c, -c))


def test_the_command_never_climbs_and_bounds_the_catch_up_sink() -> None:
    tau = flare_tau_s(H_F, VX_FPS, TAN_GS, 2.0)
    # far ahead of time at the flare height: hold it (level), do not climb
    assert flare_hdot_cmd(0.0, 60.0, H_F, tau, 2.0, 0.5, 3.0, 1.0) == 0.0
    # late and high near the ground: the sink is bounded by max_sink + h/tau
    cmd = flare_hdot_cmd(10.0, 9.0, 4.0, tau, 2.0, 0.5, 3.0, 1.0)
    assert cmd == pytest.approx(-(3.0 + 4.0 / tau))
    # on the profile the command is the profile's own rate (lead 0)
    h, hdot = flare_reference(3.0, tau, 2.0)
    assert flare_hdot_cmd(0.0, 3.0, h, tau, 2.0, 0.5, 3.0, 0.0) == pytest.approx(hdot)


def test_the_prediction_of_a_vehicle_on_the_glide_path_is_its_nominal_touchdown() -> None:
    c = 2.0
    tau = flare_tau_s(H_F, VX_FPS, TAN_GS, c)
    t = predicted_touchdown_s(100.0, H_F + 50.0, VX_FPS, TAN_GS, H_F, c)
    assert t == pytest.approx(100.0 + 50.0 / (VX_FPS * TAN_GS) + flare_duration_s(H_F, tau, c))


def fly_flare(config: CoordinationConfig, h0: list[float], seconds: float = 40.0):
    """Three point masses on the glide path (different heights: different arrival times at the
    flare height) that fly the coordination layer's command exactly, the coordinated flare at
    20 Hz below the flare height, until each reaches the ground."""
    dt = 0.05
    coord = Coordinator(config, NAMES, 2, dt, flare_height_ft=H_F)
    h = list(h0)
    flaring = [False] * 3
    touchdown: list[float | None] = [None] * 3
    sink: list[float] = [0.0] * 3
    for k in range(int(seconds / dt)):
        t = k * dt
        flaring = [f or hi <= H_F for f, hi in zip(flaring, h, strict=True)]
        x = [-(hi - 50.0) / TAN_GS * 0.3048 for hi in h]
        g = coord.step(t, h, [112.0] * 3, x, [VX_FPS] * 3, list(h), [VX_FPS] * 3, flaring)
        for i in range(3):
            if touchdown[i] is not None:
                continue
            target = g[i].flare
            if flaring[i] and target is not None:
                hdot = flare_hdot_cmd(
                    t, target.t_td_s, h[i], target.tau_s, target.sink_td_fps,
                    target.k_h_per_s, target.max_sink_fps, 0.0,
                )  # fmt: skip
            else:
                hdot = -VX_FPS * TAN_GS
            h[i] += hdot * dt
            if h[i] <= 0.0:
                touchdown[i], sink[i] = t + dt, -hdot
    return touchdown, sink, coord


def test_a_team_arriving_apart_touches_down_together() -> None:
    cfg = CoordinationConfig(flare_lead_s=0.0)
    # a3 reaches the flare height 1.6 s after a1 (16 ft higher on the same glide path)
    touchdown, sink, coord = fly_flare(cfg, [60.0, 68.0, 76.0])
    assert all(t is not None for t in touchdown)
    times = [t for t in touchdown if t is not None]
    assert max(times) - min(times) < 0.15
    # a1 latched first: the mean of the three predictions; the others adopted it
    targets = [tg.t_td_s for tg in coord.flare_targets if tg is not None]
    assert len(targets) == 3 and max(targets) - min(targets) < 1e-9
    assert all(s <= cfg.flare_max_sink_fps + 0.5 for s in sink)


def test_in_trail_offsets_are_kept_in_the_flare() -> None:
    cfg = CoordinationConfig(flare_lead_s=0.0, time_offsets_s={"a2": 5.0, "a3": 10.0})
    # each already in its slot: 5 s of glide-path descent apart
    step_ft = 5.0 * VX_FPS * TAN_GS
    touchdown, _, _ = fly_flare(cfg, [60.0, 60.0 + step_ft, 60.0 + 2 * step_ft], seconds=60.0)
    t1, t2, t3 = touchdown
    assert t1 is not None and t2 is not None and t3 is not None
    assert t2 - t1 == pytest.approx(5.0, abs=0.15)
    assert t3 - t1 == pytest.approx(10.0, abs=0.15)


def test_the_own_flare_latches_nothing() -> None:
    _, _, coord = fly_flare(CoordinationConfig(flare="own"), [60.0, 68.0, 76.0])
    assert coord.flare_targets == [None, None, None]


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"flare": "exponential"}, "flare 'exponential' unknown"),
        ({"flare_sink_td_fps": 0.0}, "flare_sink_td_fps must be > 0"),
        ({"flare_k_h_per_s": -1.0}, "flare_k_h_per_s must be > 0"),
        ({"flare_lead_s": -0.5}, "flare_lead_s must be >= 0"),
    ],
)
def test_bad_flare_keys_are_refused(table: dict[str, object], message: str) -> None:
    with pytest.raises(InputError, match=message):
        coordination_from_table(table, NAMES)


def test_a_vehicle_far_off_its_schedule_does_not_drag_the_team() -> None:
    # Story: with a2's elevator stuck at 60 s (scripts/campaigns/mc_elevator_stuck.toml) the
    # healthy baseline vehicles a1 and a3 landed inside the criteria in only 19 and 14 of 30
    # runs (30 and 30 with their own flares): a2, crashed or far off the glide path, still
    # broadcast a touchdown time, and the team time the others latched was its mean with theirs.
    cfg = CoordinationConfig(flare_lead_s=0.0)
    coord = Coordinator(cfg, NAMES, 2, 0.1, flare_height_ft=H_F)
    h = [H_F - 0.5, H_F + 2.0, H_F + 1.0]
    # a2 is 300 ft up at 30 ft/s-equivalent: its prediction is many seconds late
    gear = [h[0], 300.0, h[2]]
    coord.step(
        0.0, gear, [112.0] * 3, [0.0] * 3, [VX_FPS] * 3, gear, [VX_FPS, 20.0, VX_FPS], [False] * 3
    )
    g = coord.step(
        0.1,
        gear,
        [112.0] * 3,
        [0.0] * 3,
        [VX_FPS] * 3,
        gear,
        [VX_FPS, 20.0, VX_FPS],
        [True, False, False],
    )
    own = predicted_touchdown_s(0.1, gear[0], VX_FPS, TAN_GS, H_F, cfg.flare_sink_td_fps)
    a3 = predicted_touchdown_s(0.1, gear[2], VX_FPS, TAN_GS, H_F, cfg.flare_sink_td_fps)
    assert g[0].flare is not None
    assert g[0].flare.t_td_s == pytest.approx((own + a3) / 2.0)  # a2's time left out


def test_a_vehicle_that_is_down_broadcasts_no_schedule() -> None:
    cfg = CoordinationConfig()
    coord = Coordinator(cfg, NAMES, 2, 0.1, flare_height_ft=H_F)
    gear = [H_F + 10.0, math.nan, H_F + 10.0]  # a2 is no longer flying (runner passes NaN)
    for k in range(3):
        g = coord.step(
            0.1 * k, gear, [112.0] * 3, [0.0] * 3, [VX_FPS] * 3, gear, [VX_FPS] * 3, [False] * 3
        )
    msg = g[0].received["a2"]
    assert msg is not None and math.isnan(msg.t_td_s)
    assert g[1].flare is None


def test_a_lead_ramp_makes_the_command_continuous_at_flare_entry() -> None:
    """The story: the lead L asks for the profile's rate L seconds ahead from the first flare
    step, so the command stepped at entry (calm air, default scenario: -10.2 -> -7.6 ft/s) and
    the airborne load factor peaked there (|n_z - 1| 0.21-0.27 g against 0.11-0.14 g with the
    own flare). ``flare_lead_ramp_s`` fades the lead in from entry."""
    tau = flare_tau_s(H_F, VX_FPS, TAN_GS, 2.0)
    t_td, entry = 6.0, 0.0
    h, _ = flare_reference(t_td - entry, tau, 2.0)
    no_lead = flare_hdot_cmd(entry, t_td, h, tau, 2.0, 0.5, 3.0, 0.0)
    stepped = flare_hdot_cmd(entry, t_td, h, tau, 2.0, 0.5, 3.0, 1.0)
    ramped = flare_hdot_cmd(entry, t_td, h, tau, 2.0, 0.5, 3.0, 1.0, entry, 1.0)
    assert stepped - no_lead > 1.0  # the step the ramp removes
    assert ramped == pytest.approx(no_lead)
    # half-way through the ramp: half the lead; after it: the full lead
    h2, _ = flare_reference(t_td - 0.5, tau, 2.0)
    half = flare_hdot_cmd(0.5, t_td, h2, tau, 2.0, 0.5, 3.0, 1.0, entry, 1.0)
    assert half == pytest.approx(flare_hdot_cmd(0.5, t_td, h2, tau, 2.0, 0.5, 3.0, 0.5))
    h3, _ = flare_reference(t_td - 2.0, tau, 2.0)
    full = flare_hdot_cmd(2.0, t_td, h3, tau, 2.0, 0.5, 3.0, 1.0, entry, 1.0)
    assert full == pytest.approx(flare_hdot_cmd(2.0, t_td, h3, tau, 2.0, 0.5, 3.0, 1.0))


def test_the_latched_target_carries_the_entry_time_and_the_ramp() -> None:
    cfg = coordination_from_table({"flare_lead_ramp_s": 1.5}, NAMES)
    assert cfg.flare_lead_ramp_s == 1.5
    _, _, coord = fly_flare(cfg, [60.0, 68.0, 76.0])
    entries = []
    for target in coord.flare_targets:
        assert target is not None and target.lead_ramp_s == 1.5
        entries.append(target.entry_t_s)
    # a1 reaches the flare height first (30 ft below its start on the glide path), a3 last
    assert entries == sorted(entries) and entries[0] > 0.0
    assert entries[0] == pytest.approx(30.0 / (VX_FPS * TAN_GS), abs=0.06)
    with pytest.raises(InputError, match="flare_lead_ramp_s must be >= 0"):
        coordination_from_table({"flare_lead_ramp_s": -1.0}, NAMES)
