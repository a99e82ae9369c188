"""tune(): exact resume, cache, crashes, checkpoint identity, progress, outputs, directory safety.

The closed loop is replaced by coordland.tuning.synthetic.SyntheticEvaluator (ZDT1 of the
normalised vector, written to and scored from a fake log; optionally os.abort()). Every run
here is a real NSGA-II run through real batch child processes.
"""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from coordland.batch import BatchRunner
from coordland.controllers.fuzzy.spec import FuzzySpec
from coordland.controllers.smc.controller import load_smc_params
from coordland.errors import InputError
from coordland.tuning.cache import EvalCache, context_digest
from coordland.tuning.config import TuneConfig
from coordland.tuning.driver import GenerationStats, tune
from coordland.tuning.evaluate import FAIL_F, FAIL_G
from coordland.tuning.front import hypervolume, knee_index
from coordland.tuning.problem import Dispatcher
from coordland.tuning.space import parameter_space
from coordland.tuning.synthetic import SyntheticEvaluator


class Stop(Exception):
    """Raised by a progress callback: the run stops after that generation's checkpoint."""


def _scenario(tmp_path: Path) -> Path:
    path = tmp_path / "synthetic_scenario.toml"
    if not path.exists():
        path.write_text("# stands in for a scenario: only its hash matters here\n")
    return path


def _config(tmp_path: Path, **changes: object) -> TuneConfig:
    base = TuneConfig("smc", _scenario(tmp_path), seed=7, pop_size=8, n_gen=3)
    return replace(base, **changes)  # type: ignore[arg-type]


def _evaluator(controller: str = "smc", abort_below: float | None = None) -> SyntheticEvaluator:
    space = parameter_space(controller)
    return SyntheticEvaluator(tuple(space.lower), tuple(space.upper), abort_below)


def _stop_after(generation: int) -> object:
    def progress(stats: GenerationStats) -> None:
        if stats.generation == generation:
            raise Stop

    return progress


def _snapshot(directory: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(directory)): p.read_bytes() for p in directory.rglob("*") if p.is_file()
    }


@pytest.mark.unit
def test_stopped_and_resumed_run_ends_with_the_uninterrupted_front(tmp_path: Path) -> None:
    config = _config(tmp_path)
    whole = tune(config, tmp_path / "whole", evaluate=_evaluator(), workers=2, progress=None)
    part = tmp_path / "part"
    with pytest.raises(Stop):
        tune(config, part, evaluate=_evaluator(), workers=1, progress=_stop_after(1))
    assert not (part / "front.csv").exists()
    # what a kill during generation 2 leaves behind: a half-written log of an unfinished job
    (part / "logs" / "g0002_i0003.mcap.partial").write_bytes(b"\x89MCAP0\r\n")
    seen: list[GenerationStats] = []
    resumed = tune(
        config, part, evaluate=_evaluator(), resume=True, workers=2, progress=seen.append
    )
    assert [s.generation for s in seen] == [2, 3]
    for name in ("front.csv", "knee.json"):
        text = (part / name).read_text().replace(str(part), "DIR")
        assert text == (tmp_path / "whole" / name).read_text().replace(
            str(tmp_path / "whole"), "DIR"
        )
    assert resumed.knee == whole.knee and resumed.evaluations == whole.evaluations
    assert [s.hv for s in resumed.history] == [s.hv for s in whole.history]


KILL_SCRIPT = """
import sys
from pathlib import Path
from coordland.tuning.config import TuneConfig
from coordland.tuning.driver import tune
from coordland.tuning.space import parameter_space
from coordland.tuning.synthetic import SyntheticEvaluator
if __name__ == "__main__":
    s = parameter_space("smc")
    ev = SyntheticEvaluator(tuple(s.lower), tuple(s.upper), None, 0.25)
    cfg = TuneConfig("smc", Path(sys.argv[1]), seed=7, pop_size=8, n_gen=3)
    tune(cfg, Path(sys.argv[2]), evaluate=ev, workers=2, progress=None)
"""


@pytest.mark.unit
def test_sigkilled_run_resumes_to_the_uninterrupted_front(tmp_path: Path) -> None:
    """A real kill -9 of the driver (and its batch children) in the middle of generation 2."""
    config = _config(tmp_path)
    out = tmp_path / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-c", KILL_SCRIPT, str(config.scenario), str(out)], start_new_session=True
    )
    try:
        deadline = time.monotonic() + 60.0
        history = out / "history.csv"
        while not (history.exists() and len(history.read_text().splitlines()) >= 2):
            assert proc.poll() is None and time.monotonic() < deadline, "generation 1 never ended"
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGKILL)  # the driver's own session: it and its children
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL and not (out / "front.csv").exists()
    resumed = tune(config, out, evaluate=_evaluator(), resume=True, workers=2, progress=None)
    whole = tune(config, tmp_path / "whole", evaluate=_evaluator(), workers=2, progress=None)
    assert resumed.knee == whole.knee
    rows = lambda d: list(csv.reader((d / "front.csv").open()))  # noqa: E731
    assert rows(out) == rows(tmp_path / "whole")


@pytest.mark.unit
def test_cache_answers_repeats_and_resume_extends_without_redoing(tmp_path: Path) -> None:
    config = _config(tmp_path, n_gen=2)
    out = tmp_path / "run"
    first = tune(config, out, evaluate=_evaluator(), workers=2, progress=None)
    again = tune(config, out, evaluate=_evaluator(), resume=True, workers=2, progress=None)
    assert again.history == first.history  # finished: nothing asked, nothing flown
    seen: list[GenerationStats] = []
    longer = tune(
        replace(config, n_gen=3), out, evaluate=_evaluator(), resume=True, progress=seen.append
    )
    assert [s.generation for s in seen] == [3] and seen[0].evaluated > 0
    straight = tune(
        replace(config, n_gen=3), tmp_path / "straight", evaluate=_evaluator(), progress=None
    )
    assert longer.knee == straight.knee and longer.evaluations == straight.evaluations
    lines = (out / "cache.jsonl").read_text().splitlines()
    assert len(lines) == len({json.loads(line)["key"] for line in lines}) == longer.evaluations


@pytest.mark.unit
def test_dispatcher_evaluates_each_distinct_vector_once(tmp_path: Path) -> None:
    config = _config(tmp_path)
    space = parameter_space("smc")
    cache = EvalCache(tmp_path / "cache.jsonl")
    ev = _evaluator()
    with BatchRunner(workers=2, timeout_s=30.0) as runner:
        d = Dispatcher(ev, config, space, tmp_path, cache, runner, context_digest({"t": 1}))
        a, b = space.lower + 0.25 * (space.upper - space.lower), space.default
        F, G = d.evaluate(np.array([a, a, b]), generation=1)
        assert (d.last.evaluated, d.last.cached) == (2, 1)
        assert F[0].tobytes() == F[1].tobytes() and G.shape == (3, 2)
        F2, _ = d.evaluate(np.array([b, a]), generation=2)
        assert (d.last.evaluated, d.last.cached) == (0, 2)
        assert F2[0].tobytes() == F[2].tobytes()
    reloaded = EvalCache(tmp_path / "cache.jsonl")
    assert reloaded.records == cache.records  # floats read back bit-exact


@pytest.mark.unit
def test_torn_cache_line_is_dropped(tmp_path: Path) -> None:
    path = tmp_path / "cache.jsonl"
    good = {"key": "k", "x": [0.1], "F": [1.0, 2.0], "G": [-1.0], "ok": True, "error": "",
            "log": None, "generation": 1, "index": 0}  # fmt: skip
    path.write_text(json.dumps(good) + "\n" + '{"key": "half')
    cache = EvalCache(path)
    assert list(cache.records) == ["k"] and path.read_text().endswith("}\n")
    path.write_text('{"key": "bad"}\n' + json.dumps(good) + "\n")
    with pytest.raises(InputError, match="line 1 is malformed"):
        EvalCache(path)


@pytest.mark.unit
def test_aborting_evaluations_are_infeasible_and_the_run_goes_on(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = tune(
        _config(tmp_path), out, evaluate=_evaluator(abort_below=0.3), workers=2, progress=None
    )
    records = [json.loads(line) for line in (out / "cache.jsonl").read_text().splitlines()]
    crashed = [r for r in records if not r["ok"]]
    assert crashed and len(crashed) < len(records)
    for r in crashed:
        assert "SIGABRT" in r["error"] and r["G"] == [FAIL_G, FAIL_G] and r["F"] == [FAIL_F] * 2
    assert sum(s.failed for s in result.history) == len(crashed)
    assert result.feasible and all(r["x"] != list(result.knee.values()) for r in crashed)


@pytest.mark.unit
def test_checkpoint_of_another_problem_is_refused_and_nothing_changes(tmp_path: Path) -> None:
    config = _config(tmp_path)
    out = tmp_path / "run"
    with pytest.raises(Stop):
        tune(config, out, evaluate=_evaluator(), progress=_stop_after(1))
    before = _snapshot(out)
    bounds = tmp_path / "narrow.json"
    data = json.loads(Path(parameter_space("smc").bounds_source).read_text())
    data["bounds"]["lambda_gamma_per_s"] = [0.5, 2.0]
    bounds.write_text(json.dumps(data))
    other_scenario = tmp_path / "other.toml"
    other_scenario.write_text("# a different scenario\n")
    cases = [
        (replace(config, seed=8), r"settings\.seed: 7 there, 8 here"),
        (replace(config, pop_size=10), r"settings\.pop_size: 8 there, 10 here"),
        (replace(config, bounds=bounds), "bounds_sha256: '[0-9a-f]{64}' there"),
        (replace(config, scenario=other_scenario), "scenario_sha256: "),
        (replace(config, mutation_eta=20.0), r"settings\.mutation_eta: 15\.0 there, 20\.0 here"),
    ]
    for changed, diff in cases:
        with pytest.raises(InputError, match=rf"holds a run of another problem \({diff}") as err:
            tune(changed, out, evaluate=_evaluator(), resume=True, progress=None)
        assert "\n" not in str(err.value) and len(str(err.value)) < 300
    with pytest.raises(InputError, match="evaluator"):
        tune(config, out, evaluate=_evaluator(abort_below=0.1), resume=True, progress=None)
    assert _snapshot(out) == before
    foreign = tmp_path / "foreign"  # a checkpoint of another seed, copied into this run
    with pytest.raises(Stop):
        tune(replace(config, seed=8), foreign, evaluate=_evaluator(), progress=_stop_after(1))
    (out / "checkpoint.pkl").write_bytes((foreign / "checkpoint.pkl").read_bytes())
    with pytest.raises(InputError, match=r"checkpoint .* is from another problem \(settings\.seed"):
        tune(config, out, evaluate=_evaluator(), resume=True, progress=None)


@pytest.mark.unit
def test_directory_safety(tmp_path: Path) -> None:
    config = _config(tmp_path, n_gen=1)
    out = tmp_path / "run"
    tune(config, out, evaluate=_evaluator(), progress=None)
    before = _snapshot(out)
    with pytest.raises(InputError, match="already holds a tuning run.*--resume"):
        tune(config, out, evaluate=_evaluator(), progress=None)
    with pytest.raises(InputError, match="already holds a tuning run"):
        tune(replace(config, controller="fuzzy"), out, evaluate=_evaluator("fuzzy"), progress=None)
    assert _snapshot(out) == before
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "front.csv").write_text("somebody else's\n")
    with pytest.raises(InputError, match=r"already holds a tuning run \(front.csv\)"):
        tune(config, stray, evaluate=_evaluator(), progress=None)
    assert (stray / "front.csv").read_text() == "somebody else's\n"
    with pytest.raises(InputError, match="holds no tuning run"):
        tune(config, tmp_path / "empty", evaluate=_evaluator(), resume=True, progress=None)
    a_file = tmp_path / "file"
    a_file.write_text("x")
    with pytest.raises(InputError, match="not a directory"):
        tune(config, a_file, evaluate=_evaluator(), progress=None)


@pytest.mark.unit
def test_unreachable_scheduler_fails_before_the_directory_is_made(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with pytest.raises(InputError, match=r"scheduler tcp://127\.0\.0\.1:9: cannot connect"):
        tune(_config(tmp_path), out, evaluate=_evaluator(), scheduler="tcp://127.0.0.1:9")
    assert not out.exists()


@pytest.mark.unit
def test_progress_line_format(tmp_path: Path) -> None:
    seen: list[GenerationStats] = []
    tune(_config(tmp_path, n_gen=2), tmp_path / "run", evaluate=_evaluator(), progress=seen.append)
    pattern = (
        r"gen (\d+)/2 \| (\d+) new \+ (\d+) cached, (\d+) failed \| [\d.]+ eval/s \| "
        r"feasible (\d+)/8 \| (?:best J1 \S+ J2 \S+|best: none feasible yet) \| HV \S+ "
        r"ref \(\S+, \S+\)"
    )
    for i, stats in enumerate(seen, start=1):
        m = re.fullmatch(pattern, stats.line())
        assert m, stats.line()
        assert int(m.group(1)) == i and int(m.group(2)) + int(m.group(3)) == 8
    nothing = replace(seen[0], feasible=0, best_j1=float("nan"), best_j2=float("nan"),
                      hv=0.0, hv_ref_j1=float("nan"), hv_ref_j2=float("nan"))  # fmt: skip
    # no dash where a number is due: the line says there is no feasible member
    assert "best: none feasible yet | HV 0.0000e+00 ref unset" in nothing.line()


@pytest.mark.unit
def test_outputs_front_knee_plot_logs(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = tune(_config(tmp_path), out, evaluate=_evaluator(), workers=2, progress=None)
    space = parameter_space("smc")
    with (out / "front.csv").open() as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0])
    assert header[3 : 3 + 9] == list(space.names)
    assert header[12:16] == ["J1_elevator_deg2s", "J2_tvc_deg2s", "c_mean", "landed"]
    F = np.array([[float(r["J1_elevator_deg2s"]), float(r["J2_tvc_deg2s"])] for r in rows])
    for i, fi in enumerate(F):  # mutually non-dominated, all feasible
        assert not any(np.all(fj <= fi) and np.any(fj < fi) for j, fj in enumerate(F) if j != i)
    assert all(r["feasible"] == "1" and float(r["c_mean"]) <= 0 for r in rows)
    knee_rows = [r for r in rows if r["knee"] == "1"]
    assert len(knee_rows) == 1 and int(knee_rows[0]["member"]) == knee_index(F)
    knee = load_smc_params(out / "knee.json")  # what `coordland run --params knee.json` loads
    assert knee.vector() == [float(knee_rows[0][n]) for n in space.names]
    assert knee.vector() == list(result.knee.values())
    assert (out / "front.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for r in rows:
        assert (out / r["log"]).is_file() and re.fullmatch(r"logs/g\d{4}_i\d{4}\..*", r["log"])
    assert len(list((out / "logs").iterdir())) <= 8  # the final population's logs only
    history = list(csv.DictReader((out / "history.csv").open()))
    assert [int(h["generation"]) for h in history] == [1, 2, 3]
    run = json.loads((out / "run.json").read_text())
    assert run["header"]["controller"] == "smc" and run["seeded_with_base_vector"] is True


@pytest.mark.unit
def test_fuzzy_tuning_writes_a_loadable_spec(tmp_path: Path) -> None:
    out = tmp_path / "run"
    config = _config(tmp_path, controller="fuzzy", pop_size=6, n_gen=2)
    result = tune(config, out, evaluate=_evaluator("fuzzy"), workers=2, progress=None)
    spec = FuzzySpec.load(out / "knee.json")
    assert list(spec.parameter_vector()) == list(result.knee.values())
    assert len(result.knee) == parameter_space("fuzzy").n_var


@pytest.mark.unit
def test_knee_and_hypervolume_rules() -> None:
    F = np.array([[0.0, 1.0], [0.2, 0.2], [1.0, 0.0]])
    assert knee_index(F) == 1
    assert knee_index(F[:1]) == 0
    assert hypervolume(np.array([[1.0, 1.0]]), (2.0, 2.0)) == pytest.approx(1.0)
    assert hypervolume(np.array([[0.0, 1.0], [1.0, 0.0]]), (2.0, 2.0)) == pytest.approx(3.0)
    assert hypervolume(np.array([[3.0, 0.0]]), (2.0, 2.0)) == 0.0  # outside the reference box
    assert hypervolume(F, None) == 0.0


def _running(pid: int) -> bool:
    """Alive and not a zombie (a killed orphan waits as a zombie until init reaps it)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[0] != "Z"


def wait_dead(pids: list[int], timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while any(_running(p) for p in pids):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


ORPHAN_SCRIPT = """
import sys
from pathlib import Path
from coordland.tuning.config import TuneConfig
from coordland.tuning.driver import tune
from coordland.tuning.space import parameter_space
from coordland.tuning.synthetic import SyntheticEvaluator
if __name__ == "__main__":
    s = parameter_space("smc")
    ev = SyntheticEvaluator(tuple(s.lower), tuple(s.upper), None, float(sys.argv[3]))
    cfg = TuneConfig("smc", Path(sys.argv[1]), seed=7, pop_size=8, n_gen=3)
    tune(cfg, Path(sys.argv[2]), evaluate=ev, workers=2, progress=None)
"""


@pytest.mark.unit
def test_parent_alone_sigkilled_and_resumed_at_once(tmp_path: Path) -> None:
    """Issue 9: SIGKILL of the driver alone (its children were mid-evaluation) and an immediate
    --resume. Before, the orphaned evaluations went on, renamed their logs over the names the
    resumed run had just started writing, so the resumed evaluations failed ("appeared while
    writing") and were cached as infeasible for good; and the evaluations finished before the
    kill were flown again, because the cache was written only at the end of a generation."""
    config = _config(tmp_path)
    out = tmp_path / "killed"
    delay = 2.0  # each evaluation holds its .partial this long before renaming it
    proc = subprocess.Popen(
        [sys.executable, "-c", ORPHAN_SCRIPT, str(config.scenario), str(out), str(delay)]
    )
    cache = out / "cache.jsonl"
    try:
        deadline = time.monotonic() + 90.0
        # generation 1 (8) plus two evaluations of generation 2 are cached, two more in flight
        while not (cache.exists() and len(cache.read_text().splitlines()) >= 10):
            assert proc.poll() is None and time.monotonic() < deadline, "never reached generation 2"
            time.sleep(0.01)
        time.sleep(0.3)  # the next two children are writing their .partial now
        in_flight = list((out / "logs").glob("*.partial"))
        os.kill(proc.pid, signal.SIGKILL)  # the parent alone
    finally:
        proc.wait(timeout=30)
    pids = [json.loads(p.read_text())["pid"] for p in in_flight]
    assert pids, "no evaluation was in flight at the kill"
    # they had ~1.7 s of their delay left: still running after 0.8 s means they outlived the kill
    assert wait_dead(pids, 0.8), f"orphaned evaluations still running: {pids}"
    before = [json.loads(line)["key"] for line in cache.read_text().splitlines()]
    space = parameter_space("smc")
    ev = SyntheticEvaluator(tuple(space.lower), tuple(space.upper), None, delay)
    resumed = tune(config, out, evaluate=ev, resume=True, workers=2, progress=None)
    records = [json.loads(line) for line in cache.read_text().splitlines()]
    assert all(r["ok"] for r in records), [r["error"] for r in records if not r["ok"]]
    keys = [r["key"] for r in records]
    assert len(keys) == len(set(keys)), "an evaluation finished before the kill was flown again"
    assert keys[: len(before)] == before
    whole = tune(config, tmp_path / "whole", evaluate=_evaluator(), workers=2, progress=None)
    assert resumed.knee == whole.knee
    rows = lambda d: list(csv.reader((d / "front.csv").open()))  # noqa: E731
    assert rows(out) == rows(tmp_path / "whole")
