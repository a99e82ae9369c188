"""Consensus on kinematic point-mass vehicles: what each graph converges to, and the link model."""

from __future__ import annotations

import math

import pytest

from coordland.coordination import (
    CoordinationConfig,
    Coordinator,
    adjacency,
    coordination_from_table,
)
from coordland.errors import InputError

pytestmark = pytest.mark.unit

NAMES = ("a1", "a2", "a3")
DT = 0.025
KTS_FPS = 1.6878


def fly(config: CoordinationConfig, h0, x0, v0, seconds: float, seed: int = 2):
    """Point masses that follow the commands exactly (altitude rate, speed with a 5 s lag)."""
    coord = Coordinator(config, NAMES, seed, DT)
    h, x, v = list(h0), list(x0), list(v0)
    history = []
    for k in range(int(seconds / DT)):
        g = coord.step(k * DT, h, v, x, [vi * KTS_FPS for vi in v])
        history.append(g)
        for i in range(3):
            h[i] += g[i].hdot_cmd_fps * DT
            v[i] += (g[i].speed_cmd_kts - v[i]) / 5.0 * DT
            x[i] += v[i] * 0.5144 * DT
    return h, x, v, coord, history


FAR = [-40000.0] * 3  # glide path far above: pure altitude consensus


def test_all_to_all_agrees_on_the_average() -> None:
    h, _, _, coord, _ = fly(CoordinationConfig(), [1200.0, 1800.0, 2400.0], FAR, [115.0] * 3, 200.0)
    assert coord.xi_ft is not None
    assert max(coord.xi_ft) - min(coord.xi_ft) < 1.0
    assert sum(coord.xi_ft) / 3 == pytest.approx(1800.0, abs=1.0)
    assert max(h) - min(h) < 15.0


def test_leader_follower_agrees_on_the_leader() -> None:
    cfg = CoordinationConfig(graph="leader-follower", leader="a3")
    h, _, _, coord, _ = fly(cfg, [1200.0, 1800.0, 2400.0], FAR, [115.0] * 3, 300.0)
    assert coord.xi_ft is not None
    assert coord.xi_ft == pytest.approx([2400.0] * 3, abs=2.0)


def test_ring_of_three_is_all_to_all() -> None:
    assert (adjacency("ring", NAMES) == adjacency("all-to-all", NAMES)).all()
    ring4 = adjacency("ring", NAMES + ("a4",))
    assert ring4.sum(axis=1).tolist() == [2.0] * 4


def test_timing_converges_and_keeps_in_trail_slots() -> None:
    x0 = [-40000.0, -40300.0, -39800.0]
    _, x, v, _, _ = fly(CoordinationConfig(), [2000.0] * 3, x0, [115.0] * 3, 300.0)
    assert max(x) - min(x) < 5.0
    assert max(v) - min(v) < 0.5
    cfg = CoordinationConfig(time_offsets_s={"a2": 10.0})
    _, x, _, _, _ = fly(cfg, [2000.0] * 3, [-40000.0] * 3, [115.0] * 3, 400.0)
    slot = 115.0 * 1852 / 3600 * 10.0
    assert x[0] - x[1] == pytest.approx(slot, abs=5.0)


def test_glide_path_caps_the_team_altitude() -> None:
    coord = Coordinator(CoordinationConfig(), NAMES, 2, DT)
    g = coord.step(0.0, [2400.0, 1800.0, 1200.0], [115.0] * 3, [-12000.0] * 3, [194.0] * 3)
    h_gs = coord.glideslope_h_ft(-12000.0)
    assert 2100 < h_gs < 2130  # 50 ft + 12 km * tan 3 deg
    assert g[0].on_glideslope and g[0].h_cmd_ft == pytest.approx(h_gs)
    assert not g[2].on_glideslope and g[2].h_cmd_ft == 1200.0


def test_on_the_glide_slope_in_a_headwind_the_command_holds_the_path_over_the_ground() -> None:
    """Regression (2026-12-17, tenth session): the glide slope's feed-forward was
    -V_true sin γ_gs, but the slope is fixed over the ground, so a vehicle on it sinks at
    -V_x tan γ_gs with V_x its ground speed along the lane. With 25 ft/s of headwind the old
    feed-forward was 1.3 ft/s too steep and k_h = 0.1 /s held the vehicles 13 ft below the
    slope. Point masses that fly the command exactly, at 194 ft/s true and 169 over the ground,
    now stay on it."""
    coord = Coordinator(CoordinationConfig(), NAMES, 2, DT)
    ground_fps = 194.0 - 25.0
    x = [-9000.0, -9200.0, -9400.0]
    h = [coord.glideslope_h_ft(xi) for xi in x]
    for k in range(int(60.0 / DT)):
        g = coord.step(k * DT, h, [115.0] * 3, x, [ground_fps] * 3)
        for i in range(3):
            h[i] += g[i].hdot_cmd_fps * DT
            x[i] += ground_fps * 0.3048 * DT
    for i in range(3):
        assert g[i].on_glideslope
        assert h[i] - coord.glideslope_h_ft(x[i]) == pytest.approx(0.0, abs=0.5)
        assert g[i].hdot_cmd_fps == pytest.approx(
            -ground_fps * math.tan(math.radians(3.0)), abs=0.05
        )


def test_drops_are_seeded_and_delay_holds_old_messages() -> None:
    cfg = CoordinationConfig(drop_probability=0.3, delay_s=0.5)
    *_, hist_a = fly(cfg, [1200.0, 1800.0, 2400.0], FAR, [115.0] * 3, 20.0, seed=7)
    *_, hist_b = fly(cfg, [1200.0, 1800.0, 2400.0], FAR, [115.0] * 3, 20.0, seed=7)
    *_, hist_c = fly(cfg, [1200.0, 1800.0, 2400.0], FAR, [115.0] * 3, 20.0, seed=8)
    drops_a = [g[0].dropped for g in hist_a]
    assert drops_a == [g[0].dropped for g in hist_b]
    assert drops_a != [g[0].dropped for g in hist_c]
    n_drop = sum(len(g[0].dropped) for g in hist_a)
    n_links = 2 * (len(hist_a) - 20)
    assert 0.2 < n_drop / n_links < 0.4
    # with a 0.5 s delay (20 steps) nothing arrives before step 20, then messages are 0.5 s old
    assert all(m is None for m in hist_a[19][0].received.values())
    late = hist_a[200][0].received["a2"]
    assert late is not None and 200 * DT - late.t_s >= 0.5 - 1e-9


def test_config_errors() -> None:
    with pytest.raises(
        InputError, match="graph 'star' unknown; valid: all-to-all, ring, leader-follower"
    ):
        coordination_from_table({"graph": "star"}, NAMES)
    with pytest.raises(InputError, match="unknown key 'gain'"):
        coordination_from_table({"gain": 1.0}, NAMES)
    with pytest.raises(InputError, match="drop_probability"):
        coordination_from_table({"drop_probability": 1.5}, NAMES)
    with pytest.raises(InputError, match="leader 'a9'"):
        coordination_from_table({"graph": "leader-follower", "leader": "a9"}, NAMES)
    with pytest.raises(InputError, match="enabled must be true or false"):
        coordination_from_table({"enabled": 1}, NAMES)
    cfg = coordination_from_table(
        {"enabled": False, "delay_s": 1, "time_offsets_s": {"a2": 5}}, NAMES
    )
    assert cfg.delay_s == 1.0 and cfg.time_offsets_s == {"a2": 5.0} and not cfg.enabled
