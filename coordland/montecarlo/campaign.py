"""``run_campaign``: fly a :class:`CampaignSpec`, resumably, and write its table, summary, figures.

Order of work (each step before the next writes anything):

1. check the spec against the scenario, the controllers and the output folder (InputError);
2. contact the scheduler (``--scheduler``; InputError within 5 s if unreachable);
3. create DIR, write ``DIR/campaign.json`` (the spec; ``--resume`` requires the same one);
4. fly every (run, controller) job not yet done, each in its own process; as each finishes its
   log is renamed to ``runs/<controller>/mc_KKKK.mcap`` and its rows are written atomically to
   ``runs/<controller>/mc_KKKK.rows.json`` (a job is done when that file exists);
5. assemble ``mc_runs.csv`` / ``mc_runs.parquet`` from the row files, then ``mc_summary.json``
   and the figures.

A batch child dies with its supervisor (``coordland.batch.die_with_parent``), so after a
SIGKILL no orphan writes into the folder; ``--resume`` deletes what an unfinished job left
(its own-named log, a final log without rows) and flies that job again, which gives the same
bytes. A job whose process died (JSBSim abort, timeout) is recorded as failed and not retried
on resume (delete its ``.rows.json`` to retry it).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coordland.batch import BatchRunner, Outcome
from coordland.errors import InputError
from coordland.montecarlo.draws import RunDraw, draw_run
from coordland.montecarlo.fly import STORAGE_ERRNOS, FlyJob, fly_one
from coordland.montecarlo.spec import CampaignSpec
from coordland.montecarlo.table import (
    atomic_write_text,
    normalise,
    read_rows,
    write_rows,
    write_table,
)
from coordland.montecarlo.watch import LiveWatch
from coordland.progress import Progress

CAMPAIGN_FILE = "campaign.json"
RUNS_DIR = "runs"
CSV_FILE = "mc_runs.csv"
PARQUET_FILE = "mc_runs.parquet"
SUMMARY_FILE = "mc_summary.json"
TOUCHDOWNS_PNG = "mc_touchdowns.png"
SINK_PNG = "mc_sink_histograms.png"
MARKERS = (CAMPAIGN_FILE, RUNS_DIR, CSV_FILE, PARQUET_FILE, SUMMARY_FILE)
CAMPAIGN_FORMAT = "coordland-campaign/1"
PRELOAD = (
    "jsbsim", "pandas", "coordland.runner", "coordland.metrics", "coordland.log.reader",
    "coordland.montecarlo.fly", "coordland.montecarlo.inject", "coordland.controllers.registry",
)  # fmt: skip


@dataclass(frozen=True)
class CampaignResult:
    """What a campaign produced. ``failed`` lists (controller, run, error) of runs not flown."""

    out_dir: Path
    summary: dict[str, Any]
    flown: int  # jobs flown by this call
    resumed: int  # jobs found done in DIR
    failed: tuple[tuple[str, int, str], ...]
    wall_s: float
    csv_path: Path
    parquet_path: Path
    summary_path: Path
    figures: tuple[Path, ...] = field(default=())

    @property
    def exit_status(self) -> int:
        """0 when every run was flown (whatever it scored), 1 when some could not be."""
        return 1 if self.failed else 0


@dataclass(frozen=True)
class _Prepared:
    spec: CampaignSpec
    scenario_path: Path
    vehicles: tuple[str, ...]
    identity: dict[str, Any]


def _sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def prepare(spec: CampaignSpec) -> _Prepared:
    """Check the spec against the scenario, aircraft and controllers (nothing is written)."""
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.jsbsim_inputs import validate_script
    from coordland.paths import jsbsim_root
    from coordland.preflight import check_jsbsim_files
    from coordland.scenario import load_scenario, resolve_scenario_path
    from coordland.vehicle import read_aircraft_info

    root = jsbsim_root()
    path = resolve_scenario_path(spec.scenario, root / "scripts")
    scenario = load_scenario(path, root / "scripts")
    check_jsbsim_files(scenario, root)  # a broken aircraft file: one line here, not per child
    names = tuple(v.name for v in scenario.vehicles)
    for i, f in enumerate(spec.faults):
        where = f"{spec.source} [[faults]] #{i + 1}"
        if f.vehicle not in names:
            raise InputError(
                f"{where}.vehicle: {f.vehicle!r} is not a vehicle of {path.name} ({', '.join(names)})"
            )
        if f.kind == "engine_out":
            vspec = scenario.vehicles[names.index(f.vehicle)]
            n = read_aircraft_info(validate_script(vspec.script, root)).n_engines
            if f.engine >= n:
                raise InputError(
                    f"{where}.engine: {f.engine} but {f.vehicle} has {n} engines (0..{n - 1})"
                )
    for c in spec.controllers:
        p, w = spec.params.get(c), spec.weights.get(c)
        for label, file in (("params", p), ("weights", w)):
            if file is not None and not Path(file).is_file():
                raise InputError(f"{spec.source} [campaign].{label}.{c}: file {file} not found")
        controller_factory(c, ControllerOptions(Path(p) if p else None, Path(w) if w else None))
    identity = {
        "format": CAMPAIGN_FORMAT, "spec": {**spec.to_dict(), "scenario": str(path)},
        "scenario_sha256": _sha256(path),
        "params_sha256": {c: _sha256(Path(p)) for c, p in spec.params.items()},
        "weights_sha256": {c: _sha256(Path(w)) for c, w in spec.weights.items()},
    }  # fmt: skip
    return _Prepared(spec, path, names, json.loads(json.dumps(identity)))


def _first_difference(a: Any, b: Any, where: str = "") -> str | None:
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            d = _first_difference(a.get(k), b.get(k), f"{where}.{k}" if where else k)
            if d:
                return d
        return None
    return None if a == b else f"{where}: {a!r} there, {b!r} here"


def _check_out_dir(out_dir: Path, resume: bool, identity: dict[str, Any]) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"--out {out_dir}: exists and is not a directory")
    present = [m for m in MARKERS if (out_dir / m).exists()]
    if not resume:
        if present:
            raise InputError(f"--out {out_dir}: already holds a campaign ({present[0]}); refusing to "
                             "overwrite it (add --resume to continue it, or choose another --out)")  # fmt: skip
        parent = out_dir
        while not parent.exists():
            parent = parent.parent
        if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
            raise InputError(f"--out {out_dir}: {parent} is not a writable folder")
        return
    stored_path = out_dir / CAMPAIGN_FILE
    if not stored_path.is_file():
        raise InputError(f"--resume: {out_dir} holds no campaign ({CAMPAIGN_FILE} missing)")
    try:
        stored = json.loads(stored_path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        raise InputError(f"--resume: {stored_path} is unreadable or malformed") from None
    diff = _first_difference(stored, identity)
    if diff is not None:
        raise InputError(f"--resume: {out_dir} holds another campaign ({diff})")


def _storage_error(exc: OSError, what: str) -> InputError:
    return InputError(
        f"{what}: cannot write {exc.filename or ''}: {exc.strerror}".replace(" : ", ": ")
    )


def log_name(run: int) -> str:
    return f"mc_{run:04d}.mcap"


def rows_name(run: int) -> str:
    return f"mc_{run:04d}.rows.json"


class _Campaign:
    """The resumable part of ``run_campaign`` (one instance per call)."""

    def __init__(self, prep: _Prepared, out_dir: Path, watch: LiveWatch | None = None):
        self.prep = prep
        self.watch = watch
        self.spec = prep.spec
        self.out_dir = out_dir
        self.runs_dir = out_dir / RUNS_DIR
        self.token = uuid.uuid4().hex[:10]
        self.failed: list[tuple[str, int, str]] = []
        self.flown = 0
        self.resumed = 0

    def folder(self, controller: str) -> Path:
        return self.runs_dir / controller

    def pending(self) -> Iterator[tuple[RunDraw, str]]:
        for run in range(self.spec.runs):
            draw: RunDraw | None = None
            for c in self.spec.controllers:
                folder = self.folder(c)
                if (folder / rows_name(run)).exists():
                    self.resumed += 1
                    if self.watch is not None and self.watch.wants(run, c) is not None:
                        sys.stderr.write(f"live view: run {run} ({c}) was flown before this "
                                         "--resume; nothing is served\n")  # fmt: skip
                    continue
                (folder / log_name(run)).unlink(missing_ok=True)  # flown, but its rows were lost
                draw = draw or draw_run(self.spec, run, self.prep.vehicles)
                yield draw, c

    def job(self, draw: RunDraw, controller: str) -> FlyJob:
        tmp = self.folder(controller) / f".mc_{draw.run:04d}.{self.token}.mcap"
        return FlyJob(controller, draw, str(self.prep.scenario_path), str(tmp),
                      self.spec.params.get(controller), self.spec.weights.get(controller),
                      self.spec.duration_s,
                      self.watch.wants(draw.run, controller) if self.watch else None)  # fmt: skip

    def base_rows(self, job: FlyJob) -> dict[str, Any]:
        d = job.draw
        return {"run": d.run, "controller": job.controller, "seed": d.seed, **d.values}

    def record(self, job: FlyJob, outcome: Outcome[list[dict[str, object]]]) -> None:
        tmp = Path(job.out_path)
        folder = tmp.parent
        run = job.draw.run
        if outcome.ok and outcome.result is not None:
            final = folder / log_name(run)
            os.replace(tmp, final)
            rel = str(final.relative_to(self.out_dir))
            rows = [{**self.base_rows(job), **job.draw.vehicles[r["vehicle"]], **r,  # type: ignore[index]
                     "process_ok": True, "fault": job.draw.fault_label(str(r["vehicle"])), "log": rel}
                    for r in outcome.result]  # fmt: skip
        else:
            if "StorageError" in outcome.error:
                detail = outcome.error.split(": ", 1)[-1].split(";")[0].split(" (at ")[0]
                raise InputError(f"{folder}: cannot write the run log: {detail}")
            for stale in folder.glob(f".mc_{run:04d}.{self.token}.mcap*"):
                stale.unlink()
            first = outcome.error.splitlines()[0] if outcome.error else "failed"
            self.failed.append((job.controller, run, first))
            rows = [{**self.base_rows(job), **job.draw.vehicles[v], "vehicle": v, "process_ok": False,
                     "landed": False, "end_reason": f"run failed: {first}", "fault": job.draw.fault_label(v)}
                    for v in self.prep.vehicles]  # fmt: skip
        write_rows(folder / rows_name(run), rows)
        self.flown += 1

    def all_rows(self) -> Iterator[dict[str, Any]]:
        for run in range(self.spec.runs):
            for c in self.spec.controllers:
                yield from read_rows(self.folder(c) / rows_name(run))

    def failed_on_disk(self) -> list[tuple[str, int, str]]:
        """Failed runs of earlier calls (a resumed campaign reports them too)."""
        out = []
        for run in range(self.spec.runs):
            for c in self.spec.controllers:
                rows = read_rows(self.folder(c) / rows_name(run))
                if rows and not rows[0]["process_ok"]:
                    out.append((c, run, str(rows[0]["end_reason"]).removeprefix("run failed: ")))
        return out


def run_campaign(
    spec: CampaignSpec,
    out_dir: Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    chunk: int | None = None,
    watch: LiveWatch | None = None,
) -> CampaignResult:
    """Fly ``spec`` into ``out_dir`` (see the module docstring) and return what it produced.

    ``watch`` (``mc --live``) names the one run whose child serves it live
    (:mod:`coordland.montecarlo.watch`); its log is the same as unwatched.

    Raises
    ------
    InputError
        Bad spec, controller, scenario or output folder, an unreachable scheduler, a folder
        holding another campaign (or, with ``resume``, none), or an output that cannot be
        written (full disk, read-only folder): raised before anything is written or, for the
        last, with everything complete so far left valid.
    """
    t0 = time.perf_counter()
    out_dir = Path(out_dir).absolute()
    prep = prepare(spec)
    _check_out_dir(out_dir, resume, prep.identity)
    camp = _Campaign(prep, out_dir, watch)
    total = spec.runs * len(spec.controllers)
    size = chunk or max(32, 8 * workers)
    with BatchRunner(workers, scheduler, spec.timeout_s, PRELOAD) as runner:  # contacts Dask
        try:
            for c in spec.controllers:
                camp.folder(c).mkdir(parents=True, exist_ok=True)
            if not (out_dir / CAMPAIGN_FILE).exists():
                atomic_write_text(
                    out_dir / CAMPAIGN_FILE, json.dumps(prep.identity, indent=2) + "\n"
                )
            for c in spec.controllers:
                for stale in camp.folder(c).glob(".mc_*"):  # an unfinished job's own log
                    stale.unlink()
                for stale in camp.folder(c).glob("*.partial"):
                    stale.unlink()
            pending = camp.pending()
            t_fly = time.perf_counter()
            what = f"mc {','.join(spec.controllers)}"
            landed = [0, 0]  # vehicles landed, vehicles flown (this call)
            with Progress(total=total, description=what, unit="run", enabled=progress) as bar:
                done_before = None
                while True:
                    batch = [camp.job(d, c) for d, c in _take(pending, size)]
                    if done_before is None:
                        done_before = camp.resumed
                        if done_before:
                            bar.update(advance=done_before, status="resumed")
                    if not batch:
                        break

                    def on_outcome(o: Outcome[Any], batch: list[FlyJob] = batch) -> None:
                        camp.record(batch[o.index], o)
                        rate = camp.flown / max(time.perf_counter() - t_fly, 1e-9)
                        rows = o.result if o.ok and o.result is not None else []
                        landed[0] += sum(bool(r.get("landed")) for r in rows)
                        landed[1] += len(rows) if rows else len(camp.prep.vehicles)
                        bar.update(advance=1, status=f"landed {landed[0]}/{landed[1]} vehicles · "
                                   f"{len(camp.failed)} failed · {rate:.3f} run/s")  # fmt: skip

                    try:
                        runner.run(fly_one, batch, on_outcome)
                    except InputError:
                        # bad input is the one line on stderr: no closing progress line (plain mode)
                        if getattr(bar, "_rich", None) is None:
                            bar.enabled = False
                        raise
            return _finish(camp, t0)
        except OSError as exc:
            if exc.errno in STORAGE_ERRNOS or isinstance(
                exc, NotADirectoryError | FileNotFoundError
            ):
                raise _storage_error(exc, f"--out {out_dir}") from None
            raise


def _take(it: Iterator[Any], n: int) -> list[Any]:
    out = []
    for item in it:
        out.append(item)
        if len(out) >= n:
            break
    return out


def _finish(camp: _Campaign, t0: float) -> CampaignResult:
    from coordland.metrics.campaign import campaign_summary
    from coordland.montecarlo.figures import write_figures

    out = camp.out_dir
    for c in camp.spec.controllers:
        for stale in camp.folder(c).glob(".mc_*"):
            # every job of this call renamed or removed its own log; what is left was written
            # by a child of a killed earlier call that outlived the cleanup at the start
            stale.unlink(missing_ok=True)
    csv_path, pq_path = out / CSV_FILE, out / PARQUET_FILE
    write_table(camp.all_rows(), csv_path, pq_path)
    failed = camp.failed_on_disk()
    wall = time.perf_counter() - t0
    summary = campaign_summary(pq_path, camp.spec, camp.prep.vehicles)
    summary["runs_failed"] = [{"controller": c, "run": r, "error": e} for c, r, e in failed]
    summary["wall_s_this_call"] = wall
    summary["jobs_flown_this_call"] = camp.flown
    summary["jobs_resumed"] = camp.resumed
    summary = clean_json(summary)
    atomic_write_text(
        out / SUMMARY_FILE,
        json.dumps(clean_json(summary), indent=2, default=_json_default, allow_nan=False) + "\n",
    )
    figures = write_figures(pq_path, out / TOUCHDOWNS_PNG, out / SINK_PNG, camp.spec.controllers)
    return CampaignResult(out, summary, camp.flown, camp.resumed, tuple(failed), wall, csv_path, pq_path,
                          out / SUMMARY_FILE, figures)  # fmt: skip


def _json_default(value: object) -> object:
    return str(value)


def clean_json(value: Any) -> Any:
    """NaN/inf -> None, recursively (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: clean_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean_json(v) for v in value]
    return value


__all__ = ["CampaignResult", "run_campaign", "prepare", "normalise"]
