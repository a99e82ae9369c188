"""report.md from synthetic inputs; the chosen tuning member; budgets; directory safety of
`coordland reproduce` (no flights: everything here is pure or touches only tmp_path)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from coordland.errors import InputError
from coordland.reproduce.budget import BUDGETS, Budget, budget
from coordland.reproduce.claims import evaluate_claims
from coordland.reproduce.measures import oscillation_index, table2_rows
from coordland.reproduce.pipeline import CONTROLLERS, Settings, prepare
from coordland.reproduce.report import FIGURE_TITLES, ReportInputs, readme_table, write_report
from coordland.reproduce.tuning_stage import choose

pytestmark = pytest.mark.unit


def synthetic_rows(rng: np.random.Generator) -> pd.DataFrame:
    out = []
    for cond, runs in (("calm", 1), ("turbulence", 4), ("elevator_stuck", 4)):
        for k in range(runs):
            for c in CONTROLLERS:
                for v in ("a1", "a2", "a3"):
                    row = {"condition": cond, "controller": c, "run": k, "vehicle": v,
                           "landed": bool(rng.random() < 0.8), "sink_rate_fps": rng.uniform(1, 5),
                           "touchdown_x_m": rng.uniform(200, 500), "nz_dev_peak_g": rng.uniform(0.05, 0.3),
                           "j1_deg2s": rng.uniform(900, 1100), "j2_deg2s": rng.uniform(0, 300),
                           "q_osc_dps": rng.uniform(0, 1), "h_osc_ft": rng.uniform(0, 1),
                           "gamma_abs_mean_deg": rng.uniform(2, 3), "h_track_rms_ft": rng.uniform(0, 2),
                           "touchdown_spread_s": rng.uniform(0, 1)}  # fmt: skip
                    for name, _, _ in table2_rows():
                        row[f"G_{name}"] = rng.uniform(-1, 0.5)
                    out.append(row)
    rows = pd.DataFrame(out)
    rows.loc[rows.controller == "baseline", "G_PO_theta"] = -1.0  # no step: "no step"
    rows.loc[rows.controller == "rmnc", "G_X_q"] = 1e6  # undefined metric
    return rows


def inputs(rows: pd.DataFrame) -> ReportInputs:
    return ReportInputs(
        budget=BUDGETS["smoke"].to_dict(), command="coordland reproduce --budget smoke", workers=2,
        scheduler=None, stage_walls={"tune_fuzzy": 61.0, "train": 3700.0}, stage_loads={"train": 7.5}, resumed=["train"],
        tuning={"fuzzy": {"evaluations": 8, "generations": 2, "eval_per_s": 0.1, "front_size": 3,
                          "j1": 1.0, "j2": 2.0, "feasible": True, "untuned_j1": 3.0, "untuned_j2": 4.0,
                          "member": 2, "screen_passed": False,
                          "screened": [{"member": 2, "J1": 1.0, "J2": 2.0, "passed": False,
                                        "why": "5/6 vehicles inside the criteria"}]}},
        training={"in_distribution": {"n_samples": 10, "rms_deg": [0.1, 0.2], "rms_frac": [0.01, 0.02],
                                      "max_abs_deg": [0.5, 0.6]},
                  "out_of_distribution": {"n_samples": 5, "rms_deg": [0.3, 0.4], "rms_frac": [0.03, 0.04],
                                          "max_abs_deg": [0.9, 1.1]},
                  "train_flights": ["a", "b"], "ood_flights": ["c"], "holdout_vehicle": "a2",
                  "screen_passed": True, "screen": {"why": "6/6 vehicles inside the criteria"}},
        rows=rows, controllers=CONTROLLERS, conditions={"calm": "calm air", "turbulence": "t", "elevator_stuck": "f"},
        verdicts=evaluate_claims(rows), figures={k: f"{k}.png" for k, _ in FIGURE_TITLES},
        table2=table2_rows(), projection={"workers": 64, "s_per_eval": 7.0, "hours": 4.2, "explain": "x"},
    )  # fmt: skip


def test_report_has_every_claim_row_figure_and_constraint(tmp_path):
    rows = synthetic_rows(np.random.default_rng(1))
    text = write_report(inputs(rows), tmp_path / "report.md").read_text(encoding="utf-8")
    for letter in "abcde":
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| ({letter}) |"))
        assert re.search(r"\*\*(reproduced|refuted|inconclusive)\*\*", line), line
    for key, _ in FIGURE_TITLES:
        assert f"]({key}.png)" in text
    table2 = [ln for ln in text.splitlines() if re.match(r"\| (X_|delta_|PO_|SSE_|TR_)", ln)]
    assert len(table2) == len(table2_rows()) == 30
    assert all(ln.count("|") == len(CONTROLLERS) + 3 for ln in table2)
    assert "no step" in next(ln for ln in table2 if ln.startswith("| PO_theta |"))
    assert "undefined ✗" in next(ln for ln in table2 if ln.startswith("| X_q |"))
    assert "| X_hdot | 0.5 m/s |" in text
    assert (
        "| train | 1 h 01 min 40 s (finished in a resumed session: that session's time) | 7.5 |"
        in text
    )
    claims = [ln for ln in text.splitlines() if ln.startswith("| (")]
    assert all(ln.count(" | ") == 5 for ln in claims)  # no bare | inside a cell
    assert "0.0114 %" in text  # 8 of the paper's 70 000 evaluations
    assert "D3" in text and "Augmentation" in text
    # the held-out and the never-trained-on errors are both reported
    assert "In distribution (vehicle a2's whole flights" in text and "δT 0.3 deg (3 % of" in text
    # a member that failed its screen is flown but named unfit to ship; the network whose
    # teacher failed is not shippable either, even though it passed its own screen
    assert "member 2 (J1 + J2 3): failed, 5/6 vehicles inside the criteria" in text
    assert "`fuzzy_tuned.json`, `rmnc.json` did not pass it" in text


def test_report_table2_value_is_the_worst_vehicle(tmp_path):
    rows = synthetic_rows(np.random.default_rng(2))
    calm = (rows.condition == "calm") & (rows.controller == "smc_tuned")
    rows.loc[calm, "G_delta_E"] = [-0.5, 0.25, -0.9]  # worst 0.25 -> 25 deg, violated
    text = write_report(inputs(rows), tmp_path / "r.md").read_text(encoding="utf-8")
    line = next(ln for ln in text.splitlines() if ln.startswith("| delta_E |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[2 + CONTROLLERS.index("smc_tuned")] == "25 ✗"


def front(rows):
    return [{"member": str(i), "knee": k, "feasible": f, "J1_elevator_deg2s": str(j1), "J2_tvc_deg2s": str(j2)}
            for i, (k, f, j1, j2) in enumerate(rows)]  # fmt: skip


def test_chosen_member_is_the_feasible_one_with_least_total_effort():
    rows = front(
        [
            ("1", "1", 1.0, 100.0),
            ("0", "1", 30.0, 30.0),
            ("0", "0", 1.0, 1.0),
            ("0", "1", 40.0, 20.0),
        ]
    )
    assert choose(rows) == 1  # 60 < 101; the infeasible 2 is never chosen
    tie = front([("0", "1", 20.0, 40.0), ("0", "1", 30.0, 30.0)])
    assert choose(tie) == 0  # equal sums: the lower J1
    assert (
        choose(front([("0", "0", 5.0, 5.0), ("1", "0", 9.0, 9.0)])) == 1
    )  # none feasible: the knee
    with pytest.raises(InputError):
        choose([])


def test_budgets_are_checked_and_ordered():
    assert budget("paper").tune_pop == 70 and budget("paper").tune_generations == 1000
    assert (
        budget("smoke").tune_evaluations
        < budget("default").tune_evaluations
        < budget("paper").tune_evaluations
    )
    with pytest.raises(InputError, match="valid: smoke, default, paper"):
        budget("huge")
    with pytest.raises(InputError, match="screen_runs must be >= 1"):
        Budget("x", 4, 2, 2, 1, 10, 4, 1, 1, 0, 1)
    with pytest.raises(InputError, match="tune_pop must be >= 4"):
        Budget("x", 3, 2, 2, 1, 10, 4, 1, 1, 1, 1)


def settings(out: Path, resume: bool = False, name: str = "smoke") -> Settings:
    scenario = out.parent / "scenario.toml"
    if not scenario.exists():
        scenario.write_text("[scenario]\n", encoding="utf-8")
    return Settings(out, budget(name), scenario, resume=resume)


def test_directory_rules(tmp_path):
    out = tmp_path / "rep"
    with pytest.raises(InputError, match="holds no reproduction"):
        prepare(settings(out, resume=True))
    assert not out.exists()  # nothing written by a refused resume
    prepare(settings(out))
    identity = json.loads((out / "reproduce.json").read_text(encoding="utf-8"))["identity"]
    assert identity["budget"]["name"] == "smoke"
    with pytest.raises(InputError, match="already holds a reproduction"):
        prepare(settings(out))
    before = (out / "reproduce.json").read_bytes()
    with pytest.raises(InputError, match="another budget"):
        prepare(settings(out, resume=True, name="default"))
    assert (out / "reproduce.json").read_bytes() == before
    prepare(settings(out, resume=True))  # the same problem: accepted
    busy = tmp_path / "busy"
    (busy / "tune_fuzzy").mkdir(parents=True)
    with pytest.raises(InputError, match="holds tune_fuzzy"):
        prepare(settings(busy))
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(InputError, match="not a directory"):
        prepare(settings(f))


def test_oscillation_index_sees_fast_content_not_manoeuvres():
    t = np.arange(0.0, 60.0, 1 / 40)
    slow = 5.0 * np.sin(2 * np.pi * t / 60.0)  # a manoeuvre: one cycle a minute
    fast = 0.3 * np.sin(2 * np.pi * 5.0 * t)  # chattering at 5 Hz
    assert oscillation_index(t, slow) < 0.01
    assert oscillation_index(t, slow + fast) == pytest.approx(0.3 / np.sqrt(2), rel=0.05)
    assert np.isnan(oscillation_index(t[:10], slow[:10]))


def test_table2_rows_are_the_metrics_constraints():
    # The report's Table 2 lists every constraint the tuner and the metrics use, in their order.
    from coordland.metrics import CONSTRAINT_NAMES

    assert tuple(name for name, _, _ in table2_rows()) == tuple(CONSTRAINT_NAMES)


def test_readme_table_is_run_0_of_calm_air():
    rows = synthetic_rows(np.random.default_rng(3))
    calm = (rows.condition == "calm") & (rows.controller == "smc_tuned")
    rows.loc[calm, "landed"] = [True, False, True]
    rows.loc[calm, "sink_rate_fps"] = [1.0, 2.0, 3.0]
    rows.loc[calm, "touchdown_y_m"] = [-0.3, 0.1, 0.2]
    rows.loc[calm, "j1_deg2s"] = [100.0, 200.0, 300.0]
    rows.loc[calm, "j2_deg2s"] = [1.0, 2.0, 3.4]
    rows.loc[calm, "touchdown_spread_s"] = 0.25
    rows.loc[rows.condition != "calm", "sink_rate_fps"] = 99.0  # never read
    line = next(ln for ln in readme_table(rows, CONTROLLERS) if ln.startswith("| smc (tuned) |"))
    assert (
        line
        == "| smc (tuned) | 2/3 | 2.00 | " + line.split(" | ")[3] + " | 0.20 | 0.25 | 600 / 6 |"
    )
