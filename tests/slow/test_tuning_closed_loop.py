"""The real thing, small: NSGA-II over the SMC parameters flying the three-ship scenario.

A population of 4 for one generation (about a minute on 2 cores). Checks that every
evaluation flew and was scored from its MCAP log, and that knee.json, flown again the way
``coordland run --controller smc --params knee.json`` flies it, reproduces the objectives and
constraints the tuner recorded for it, bit for bit (same scenario, same seed).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.metrics import MetricsConfig, metrics_from_file
from coordland.runner import RunOptions, run_scenario
from coordland.scenario import load_scenario, resolve_scenario_path
from coordland.tuning.config import TuneConfig
from coordland.tuning.driver import tune
from coordland.tuning.evaluate import FAIL_G, closed_loop_constraint_names, score_metrics


@pytest.mark.slow
def test_closed_loop_tuning_and_the_knee_flies_again(scripts_dir: Path, tmp_path: Path) -> None:
    scenario_path = resolve_scenario_path(None, scripts_dir)
    config = TuneConfig("smc", scenario_path, seed=1, pop_size=4, n_gen=1)
    out = tmp_path / "tune"
    result = tune(config, out, workers=2, progress=None)
    records = [json.loads(line) for line in (out / "cache.jsonl").read_text().splitlines()]
    assert len(records) == 4 and all(r["ok"] for r in records), [r["error"] for r in records]
    # member 0 is the untuned default vector. The story: this read records[0], the first line
    # of the cache, which is the first evaluation to *finish* with two workers; a member that
    # crashed early (index 1 here) came first and the test failed though member 0 had landed
    member0 = next(r for r in records if r["index"] == 0)
    assert member0["end_reason"] == "landed"
    with (out / "front.csv").open() as f:
        knee_row = next(r for r in csv.DictReader(f) if r["knee"] == "1")
    assert (out / knee_row["log"]).is_file() and knee_row["log"].endswith(".mcap")

    scenario = load_scenario(scenario_path, scripts_dir)
    make = controller_factory("smc", ControllerOptions(params=out / "knee.json"))
    again = tmp_path / "again.mcap"
    run_scenario(scenario, make, "smc", RunOptions(again, seed=config.sim_seed))
    objectives, g = score_metrics(metrics_from_file(again, MetricsConfig(undefined_g=FAIL_G)))
    assert objectives == result.knee_objectives
    assert objectives == (float(knee_row["J1_elevator_deg2s"]), float(knee_row["J2_tvc_deg2s"]))
    assert [g[n] for n in closed_loop_constraint_names()] == [
        float(knee_row[n]) for n in closed_loop_constraint_names()
    ]
