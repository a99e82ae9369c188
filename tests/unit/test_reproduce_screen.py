"""The robustness screen and the member rule of ``coordland reproduce`` (issue 10, item 4).

The previous default run shipped nothing because every tuned set failed issue 8's turbulence
acceptance when it was checked by hand after the run; the rule is now part of the pipeline:
the feasible members are tried lowest J1 + J2 first and the first that passes the screen is
the one flown and shippable; if none passes the lowest one is flown and marked unshippable.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pandas as pd
import pytest

from coordland.controllers.smc.controller import SmcParams, load_smc_params
from coordland.montecarlo import draw_run
from coordland.reproduce.conditions import (
    CAMPAIGN_CONDITIONS,
    ELEVATOR_FAULT,
    SCREEN,
    TEACHER,
    TEACHER_OOD,
)
from coordland.reproduce.flights import Flyer, campaign_spec
from coordland.reproduce.screen import SPREAD_MAX_S, judge
from coordland.reproduce.tuning_stage import candidates, choose_screened

pytestmark = pytest.mark.unit
VEHICLES = ("a1", "a2", "a3")


def screen_rows(landed: list[list[bool]], spread: list[float], ok: bool = True) -> pd.DataFrame:
    return pd.DataFrame([{"run": k, "vehicle": v, "process_ok": ok, "landed": landed[k][i],
                          "touchdown_spread_s": spread[k]}
                         for k in range(len(landed)) for i, v in enumerate(VEHICLES)])  # fmt: skip


def test_screen_passes_only_when_every_vehicle_lands_inside_and_touchdowns_are_together():
    good = judge(screen_rows([[True] * 3, [True] * 3], [0.2, SPREAD_MAX_S]), runs=2)
    assert good.passed and good.vehicles_landed == 6 and good.spread_max_s == SPREAD_MAX_S
    one_out = judge(screen_rows([[True] * 3, [True, False, True]], [0.2, 0.3]), runs=2)
    assert not one_out.passed and "5/6 vehicles" in one_out.why
    apart = judge(screen_rows([[True] * 3], [1.01]), runs=1)
    assert not apart.passed and "spread" in apart.why
    missing = judge(screen_rows([[True] * 3], [0.1]), runs=2)  # run 1 never flown
    assert not missing.passed and "1 of 2 runs not flown" in missing.why
    crashed = judge(screen_rows([[False] * 3], [float("nan")], ok=False), runs=1)
    assert not crashed.passed


def smc_front(tmp: Path, members: list[tuple[bool, float, float]]) -> Path:
    """A front.csv of SMC members: member i's λ_ḣ is 0.5 + i / 10 (to tell the files apart)."""
    base = load_smc_params(
        Path(__file__).resolve().parents[2] / "controllers/data/smc_default.json"
    )
    names = SmcParams.NINE
    fields = [
        "member",
        "knee",
        "feasible",
        *names,
        "J1_elevator_deg2s",
        "J2_tvc_deg2s",
        "generation",
        "index",
    ]
    with (tmp / "front.csv").open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fields)
        w.writeheader()
        for i, (feasible, j1, j2) in enumerate(members):
            x = dict(zip(names, base.vector(), strict=True))
            x["lambda_hdot_per_s"] = 0.5 + i / 10
            w.writerow({"member": i, "knee": int(i == 0), "feasible": int(feasible), **x,
                        "J1_elevator_deg2s": j1, "J2_tvc_deg2s": j2, "generation": 1, "index": i})  # fmt: skip
    return tmp


def test_candidates_are_the_feasible_members_by_total_effort():
    rows = [{"feasible": f, "J1_elevator_deg2s": str(a), "J2_tvc_deg2s": str(b)}
            for f, a, b in (("1", 5, 5), ("0", 1, 1), ("1", 2, 3), ("1", 3, 2), ("1", 9, 0))]  # fmt: skip
    assert candidates(rows) == [2, 3, 4, 0]  # 5 (J1 2) before 5 (J1 3), then 9, 10; 1 infeasible


def test_the_first_candidate_that_passes_is_chosen_and_its_file_says_why(tmp_path):
    tune = smc_front(tmp_path, [(True, 10, 10), (True, 1, 1), (False, 0, 0), (True, 2, 2)])
    tried: list[int] = []

    def screen(i: int, params: Path) -> tuple[bool, dict[str, object]]:
        tried.append(i)
        assert load_smc_params(params).lambda_hdot_per_s == pytest.approx(0.5 + i / 10)
        return i == 3, {"why": f"member {i}"}

    chosen = choose_screened("smc", tune, tmp_path / "smc_tuned.json", screen, max_candidates=5)
    assert tried == [1, 3] and chosen.member == 3 and chosen.screen_passed
    assert load_smc_params(chosen.params).lambda_hdot_per_s == pytest.approx(0.8)
    note = json.loads(chosen.params.read_text(encoding="utf-8"))["_comment"]
    assert "passed the robustness screen" in note and "coordland reproduce" in note
    assert [s["member"] for s in chosen.screened] == [1, 3]


def test_when_no_candidate_passes_the_lowest_is_flown_and_marked_unshippable(tmp_path):
    tune = smc_front(tmp_path, [(True, 10, 10), (True, 1, 1), (True, 2, 2)])
    tried: list[int] = []

    def screen(i: int, params: Path) -> tuple[bool, dict[str, object]]:
        tried.append(i)
        return False, {}

    chosen = choose_screened("smc", tune, tmp_path / "smc_tuned.json", screen, max_candidates=2)
    assert tried == [1, 2]  # at most two candidates
    assert chosen.member == 1 and not chosen.screen_passed and chosen.feasible
    note = json.loads(chosen.params.read_text(encoding="utf-8"))["_comment"]
    assert "FAILED the robustness screen: not shippable" in note


def test_no_feasible_member_is_not_screened(tmp_path):
    tune = smc_front(tmp_path, [(False, 10, 10), (False, 1, 1)])
    chosen = choose_screened("smc", tune, tmp_path / "s.json", lambda i, p: (True, {}), 3)
    assert not chosen.feasible and not chosen.screen_passed and chosen.screened == ()


def test_conditions_are_valid_campaigns_and_paired_across_controllers():
    scenario = Path(__file__).resolve().parents[2] / "scripts/three_ship.toml"
    flyers = [Flyer("baseline", "baseline"), Flyer("smc_tuned", "smc", params="x.json")]
    for c in (*CAMPAIGN_CONDITIONS, TEACHER, TEACHER_OOD, SCREEN):
        spec = campaign_spec(c, flyers, 3, scenario)
        alone = campaign_spec(c, flyers[:1], 3, scenario)
        for k in range(3):  # the same draws whoever flies them
            assert draw_run(spec, k, VEHICLES) == draw_run(alone, k, VEHICLES)
    seeds = {c.name: c.seed for c in (CAMPAIGN_CONDITIONS[1], TEACHER, TEACHER_OOD, SCREEN)}
    assert len(set(seeds.values())) == len(seeds)  # no campaign draw is a training or screen draw
    assert [(f.kind, f.vehicle) for f in ELEVATOR_FAULT.faults] == [("elevator_stuck", "a2")]
    s = campaign_spec(SCREEN, flyers, 20, scenario)
    winds = [draw_run(s, k, VEHICLES).values["wind_kts"] for k in range(20)]
    assert 0.0 <= min(winds) and max(winds) <= 15.0
    assert draw_run(s, 0, VEHICLES).values["turbulence_severity"] == 3
