"""The lockstep loop: one FGFDMExec per vehicle, all stepped together at the FDM rate, each
vehicle's controller stepped at the controller rate, everything written to one MCAP log."""

from __future__ import annotations

import contextlib
import functools
import gc
import json
import math
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import jsbsim
import numpy as np

from coordland import coordination as coordination_module
from coordland import geo
from coordland import props as P
from coordland import vehicle as V
from coordland.blas import single_blas_thread
from coordland.controllers import compiled
from coordland.controllers.allocation.allocator import (
    AllocatorConfig,
    PitchAllocator,
    compiled_step,
    control_moment,
)
from coordland.controllers.allocation.effectiveness import (
    pitch_effectiveness,
    pitch_effectiveness_pair,
)
from coordland.controllers.base import Controller, Observation, PitchCommand, References
from coordland.coordination import Coordinator, FlareTarget, Guidance
from coordland.errors import InputError
from coordland.flare import flare_command
from coordland.hooks import RunHooks
from coordland.live.options import LiveOptions
from coordland.log.background import LogWriter, open_run_log
from coordland.log.scene import GLIDE_SLOPE_DEG, THRESHOLD_CROSSING_HEIGHT_M
from coordland.log.writer import RowEncoder, RunLogWriter, RunwayDrawing
from coordland.metrics.config import TouchdownCriteria
from coordland.model import VehicleModel
from coordland.paths import jsbsim_root
from coordland.progress import Progress
from coordland.runinfo import run_metadata
from coordland.scenario import Scenario

if TYPE_CHECKING:
    from coordland.live.server import LiveServer

jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner on stdout

#: Ground speed under which a vehicle on its wheels counts as "landed and slowed".
SLOWED_KTS = 40.0
#: Continuous time on the wheels before a vehicle can count as landed (a bounce is not a landing).
ON_GROUND_S = 1.0
FIX_PERIOD_S = 0.2  # /V/fix at 5 Hz: enough for the Map panel
TF_PERIOD_S = 0.05  # /tf at 20 Hz: smooth 3D panel

STATUS_FLYING = "flying"
#: "off runway": on its wheels and slowed, but the touchdown or the roll-out left the paved lane
END_REASONS = ("landed", "crash", "off runway", "divergence", "envelope exit", "time limit")


@dataclass(frozen=True, slots=True)
class RunOptions:
    out_path: Path
    seed: int = 2
    parameters: str = ""  # parameter description stored in the metadata (JSON text)
    progress: bool = False
    duration_s: float | None = None  # overrides the scenario's time limit
    #: serve the run live over the Foxglove WebSocket protocol (coordland.live); None: no
    live: LiveOptions | None = None
    #: JSBSim properties set on every vehicle after trim (wind, turbulence of a Monte Carlo run);
    #: each must exist in the loaded model, else InputError
    properties: tuple[tuple[str, float], ...] = ()
    #: Per-run changes (dispersions, faults) at fixed points of the loop (coordland.hooks)
    hooks: RunHooks | None = None
    #: Write the log in this process (RunLogWriter) instead of a forked writer process
    #: (coordland.log.background): one core per run in total, what runs in parallel want (a
    #: Monte Carlo or tuning batch on every core: the writer's process then has no core of its
    #: own and only adds its pickling). The same bytes either way.
    log_in_process: bool = False


@dataclass(slots=True)
class Flight:
    """The run-time record of one vehicle."""

    vehicle: V.Vehicle
    controller: Controller
    status: str = STATUS_FLYING
    reason: str = ""
    touchdown_t_s: float | None = None
    off_runway: str = ""  # why the touchdown point was off the runway ("" on it)
    ground_since_s: float | None = None
    raw: list[float] = field(default_factory=list)  # the state read at the last controller step
    allocator: PitchAllocator | None = None
    #: the compiled allocation step (controllers/allocation/_wls.c) where it is built, else None
    allocation_step: Any = None
    command: tuple = ()  # the /V/command values of the last controller step
    coordination_encoder: RowEncoder | None = None
    #: a neighbour's name -> its index in the Coordinator (log_guidance; fixed in a run)
    coordination_index: dict[str, int] | None = None
    guidance: Guidance | None = None  # the coordination layer's last references (held)
    sense: Callable[[Observation], Observation] | None = None  # sensor model (coordland.hooks)
    thrust_commanded: bool = False  # the controller, not the autothrottle, sets the throttles
    telemetry_topic: str = ""  # /V/controller (made once, not per step)
    #: the compiled per-vehicle work (coordland/_loop.c) where it is built, else None
    loop_step: Any = None
    #: Vehicle.command_thrust, compiled where it is built (coordland/_loop.c Throttle)
    command_thrust: Callable[[float | None], object] | None = None
    #: the usual rest of the controller step after the controller (coordland/_loop.c Tail),
    #: made once the compiled allocation step exists (see _compiled_tail), else None
    tail: Any = None


@dataclass(frozen=True, slots=True)
class RunResult:
    path: Path
    end_reason: str
    statuses: dict[str, str] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    sim_time_s: float = 0.0


def jsbsim_seed(seed: int, index: int) -> int:
    """Per-vehicle JSBSim random seed, addressed directly by (seed, index); always >= 2
    (seeds 0, 1 and -1 gave the same turbulence, see pitfalls.md)."""
    state = np.random.SeedSequence(seed, spawn_key=(index,)).generate_state(1)[0]
    return int(state % 2_000_000_000) + 2


def references(
    raw: list[float],
    alpha_trim_deg: float,
    guidance: Guidance | None,
    flare_hdot_fps: float | None = None,
) -> References:
    """The longitudinal references of this step: the coordination layer's when it is on (the
    flare law of systems/ still overrides them in the flare), else the glide-slope guidance of
    systems/ (ap/hdot-cmd-fps)."""
    flare = raw[V.I_FLARE] > 0.5
    if guidance is None:
        hdot_cmd = raw[V.I_HDOT_CMD]
    elif flare:
        # the coordinated flare's command (coordinated_flare), once this vehicle latched its time
        hdot_cmd = raw[V.I_HDOT_CMD] if flare_hdot_fps is None else flare_hdot_fps
    else:
        hdot_cmd = guidance.hdot_cmd_fps
    return References(
        hdot_d_fps=hdot_cmd,
        # the path angle over the ground that ḣ_d makes at this ground speed, as JSBSim
        # measures gamma (flight-path/gamma-deg = atan(ḣ / V_g)); before 2026-12-17 this was
        # asin(ḣ_d / V_true), an air-path angle that in 15 kt of headwind asked for a path
        # 11-13 % shallower than the one ḣ_d flies (docs/controllers.md, "Tenth session")
        gamma_d_deg=math.degrees(math.atan2(hdot_cmd, raw[V.I_VG])),
        alpha_d_deg=alpha_trim_deg,
        speed_cmd_kts=raw[V.I_SPD_CMD] if guidance is None else guidance.speed_cmd_kts,
        flare=flare,
    )


def coordinated_flare(raw: list[float], target: FlareTarget) -> tuple[float, float]:
    """The coordinated flare at this step (coordland/flare.py): (altitude-rate command,
    height reference of the main gear above the runway)."""
    return flare_command(
        raw[V.I_T], target.t_td_s, raw[V.I_GEAR_H], target.tau_s, target.sink_td_fps,
        target.k_h_per_s, target.max_sink_fps, target.lead_s, target.entry_t_s,
        target.lead_ramp_s,
    )  # fmt: skip


def observation(raw: list[float], dt_s: float, refs: References) -> Observation:
    # positional, in Observation's field order (a dataclass built from keywords costs about
    # 3x; tests/unit/test_runner_observation.py checks the order against the field names)
    return Observation(
        raw[V.I_T], dt_s, raw[V.I_H_AGL], raw[V.I_HDOT], raw[V.I_ALPHA], raw[V.I_GAMMA],
        raw[V.I_THETA], raw[V.I_Q] * V.RAD_TO_DEG, raw[V.I_VC], raw[V.I_VT], raw[V.I_VG],
        raw[V.I_NZ], raw[V.I_QBAR], raw[V.I_THRUST], raw[V.I_ELEV], raw[V.I_TVC],
        raw[V.I_WOW] > 0.5, raw[V.I_X], raw[V.I_Y], refs,
    )  # fmt: skip


def state_values(
    raw: list[float], refs: References, h_ref_ft: float, t_s: float
) -> tuple[float | bool, ...]:
    """One /V/state message, in coordland.log.fields.STATE_FIELDS order."""
    return (
        t_s, raw[V.I_H_AGL], raw[V.I_H_SL], raw[V.I_HDOT], raw[V.I_ALPHA], raw[V.I_BETA],
        raw[V.I_GAMMA], raw[V.I_THETA], raw[V.I_PHI], raw[V.I_PSI], raw[V.I_Q] * V.RAD_TO_DEG,
        raw[V.I_VC], raw[V.I_VT], raw[V.I_NZ], raw[V.I_QBAR], raw[V.I_ELEV], raw[V.I_TVC],
        raw[V.I_THR], raw[V.I_THRUST], raw[V.I_WOW] > 0.5, raw[V.I_X], raw[V.I_Y], raw[V.I_LAT],
        raw[V.I_LON], h_ref_ft, refs.hdot_d_fps, refs.gamma_d_deg, refs.alpha_d_deg,
        refs.speed_cmd_kts, refs.flare,
    )  # fmt: skip


#: coordland/_loop.c (controllers/compiled.py LOOP_KERNEL_VERSION)
_loop_module, _loop_problem = compiled.load_loop()


def loop_step(vehicle: V.Vehicle, env: dict[str, float], dt_s: float) -> Any:
    """The compiled per-vehicle work (coordland/_loop.c) of one flight, or None where it is not
    built (one warning per process; the Python functions above fly). ``read()`` is
    :meth:`coordland.vehicle.Vehicle.raw_state` and the usual case of :func:`_check_state`,
    ``observe(raw, guidance, flare_hdot)`` is :func:`references` then :func:`observation`,
    ``state_row(raw, refs, h_ref, t_s)`` is :func:`state_values`: the same objects and bits
    (tests/unit/test_loop_kernel.py). The two specs below say, field by field, what those
    functions build."""
    mod = _loop_module
    if mod is None:
        compiled.warn_fallback(
            "loop step", _loop_problem, "a few us per vehicle-step",
            "the Python functions fly instead (the same bits",
        )  # fmt: skip
        return None
    raw, scaled, flag = mod.K_RAW, mod.K_RAW_SCALED, mod.K_RAW_BOOL
    ref = mod.K_REF_FIELD
    obs_spec = (
        ("t_s", raw, V.I_T), ("dt_s", mod.K_DT, 0), ("h_agl_ft", raw, V.I_H_AGL),
        ("hdot_fps", raw, V.I_HDOT), ("alpha_deg", raw, V.I_ALPHA), ("gamma_deg", raw, V.I_GAMMA),
        ("theta_deg", raw, V.I_THETA), ("q_dps", scaled, V.I_Q), ("vc_kts", raw, V.I_VC),
        ("vt_fps", raw, V.I_VT), ("vg_fps", raw, V.I_VG), ("nz_g", raw, V.I_NZ),
        ("qbar_psf", raw, V.I_QBAR), ("thrust_lbs", raw, V.I_THRUST),
        ("elevator_deg", raw, V.I_ELEV), ("tvc_deg", raw, V.I_TVC), ("wow", flag, V.I_WOW),
        ("x_m", raw, V.I_X), ("y_m", raw, V.I_Y), ("refs", mod.K_REFS, 0),
    )  # fmt: skip
    # state_values' order; the last five are References' hdot_d_fps, gamma_d_deg,
    # alpha_d_deg, speed_cmd_kts, flare
    row_spec = (
        (mod.K_T, 0), (raw, V.I_H_AGL), (raw, V.I_H_SL), (raw, V.I_HDOT), (raw, V.I_ALPHA),
        (raw, V.I_BETA), (raw, V.I_GAMMA), (raw, V.I_THETA), (raw, V.I_PHI), (raw, V.I_PSI),
        (scaled, V.I_Q), (raw, V.I_VC), (raw, V.I_VT), (raw, V.I_NZ), (raw, V.I_QBAR),
        (raw, V.I_ELEV), (raw, V.I_TVC), (raw, V.I_THR), (raw, V.I_THRUST), (flag, V.I_WOW),
        (raw, V.I_X), (raw, V.I_Y), (raw, V.I_LAT), (raw, V.I_LON), (mod.K_HREF, 0),
        (ref, 0), (ref, 1), (ref, 2), (ref, 3), (ref, 4),
    )  # fmt: skip
    limits = tuple(
        float(env[k])
        for k in ("max_bank_deg", "min_alpha_deg", "max_alpha_deg", "min_vc_kts_airborne",
                  "max_cross_track_m", "max_h_agl_ft")
    )  # fmt: skip
    indices = (V.I_PHI, V.I_ALPHA, V.I_VC, V.I_Y, V.I_H_AGL, V.I_WOW, V.I_VG, V.I_FLARE,
               V.I_HDOT_CMD, V.I_SPD_CMD)  # fmt: skip
    return mod.Step(
        *vehicle.readers(), limits, sum, Observation, References, obs_spec, row_spec, indices,
        float(vehicle.alpha_trim_deg), float(dt_s), V.RAD_TO_DEG,
    )  # fmt: skip


#: Simulated seconds between two progress updates (the bar redraws at most 4 times a second).
PROGRESS_PERIOD_S = 0.5


def _progress_status(flights: list[Flight], end: str | None = None) -> str:
    n = len(flights)
    down = sum(f.touchdown_t_s is not None for f in flights)
    landed = sum(f.status == "landed" for f in flights)
    text = f"touchdown {down}/{n} · landed {landed}/{n}"
    return f"{text} · end: {end}" if end else text


@contextlib.contextmanager
def _live_view(live: LiveOptions | None, name: str) -> Iterator[LiveServer | None]:
    """The live server of ``RunOptions.live`` (started before the log is opened, so a port in
    use costs no file), or None."""
    if live is None:
        yield None
        return
    from coordland.live.server import LiveServer, announce

    with LiveServer(live, name=f"coordland {name}") as server:
        announce(server)
        yield server


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Send the C-level stdout of JSBSim (script event notices, load warnings) to /dev/null
    while the run flies: the log has the events, and the CLI's own output stays readable."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def run_scenario(
    scenario: Scenario,
    make_controller: Callable[[], Controller],
    controller_name: str,
    options: RunOptions,
) -> RunResult:
    """Fly a scenario to its end and write its MCAP log to ``options.out_path``."""
    with _quiet_stdout(), single_blas_thread(), _heap_frozen():  # (coordland/blas.py: serial
        return _run_scenario(scenario, make_controller, controller_name, options)  # loop)


@contextlib.contextmanager
def _heap_frozen() -> Iterator[None]:
    """Keep the objects that exist before the run (the imported modules of numpy, pandas,
    scipy, JSBSim: about 90 000 tracked objects) out of the garbage collector's full
    collections while it flies (``gc.freeze``), and give them back afterwards. One full
    collection over them took 87 ms of a 2.6 s fuzzy mission (issue 11); in a forked batch
    child it would also copy every page it touches. A caller that froze its heap already
    keeps it frozen."""
    if gc.get_freeze_count():
        yield
        return
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()


def _run_scenario(
    scenario: Scenario,
    make_controller: Callable[[], Controller],
    controller_name: str,
    options: RunOptions,
) -> RunResult:
    root = jsbsim_root()
    if options.out_path.exists():
        raise InputError(f"{options.out_path} exists; refusing to overwrite it")
    fdm_dt = 1.0 / scenario.fdm_rate_hz
    ctrl_dt = 1.0 / scenario.controller_rate_hz
    lanes = scenario.lanes()
    flights: list[Flight] = []
    hooks = options.hooks
    for i, spec in enumerate(scenario.vehicles):
        prepare = functools.partial(hooks.prepare, i) if hooks is not None else None
        veh = V.Vehicle(
            spec.name, spec.script, root, lanes[spec.name], fdm_dt, jsbsim_seed(options.seed, i),
            prepare,
        )  # fmt: skip
        for name, value in options.properties:
            veh.set_existing(name, value)
        if hooks is not None:
            hooks.after_trim(i, veh)
        ctrl = make_controller()
        ctrl.reset(veh.model, options.seed)
        sense = functools.partial(hooks.sense, i) if hooks is not None else None
        flights.append(Flight(veh, ctrl, sense=sense, telemetry_topic=f"/{spec.name}/controller"))
    env = scenario.envelope
    for f in flights:
        f.loop_step = loop_step(f.vehicle, env, ctrl_dt)
        f.command_thrust = f.vehicle.command_thrust
        if f.loop_step is not None:  # the same operations (tests/unit/test_loop_kernel.py)
            f.command_thrust = _loop_module.Throttle(
                f.vehicle.throttle_trim_norm, f.vehicle.thrust_trim_lbs,
                *f.vehicle.throttle_setters(),
            )  # fmt: skip
    duration = options.duration_s if options.duration_s is not None else scenario.duration_s
    n_steps = int(round(duration * scenario.fdm_rate_hz))
    substeps = scenario.substeps
    # /fix and /tf on controller steps only, so they reuse the state read there
    fix_every = substeps * max(1, int(round(FIX_PERIOD_S * scenario.controller_rate_hz)))
    tf_every = substeps * max(1, int(round(TF_PERIOD_S * scenario.controller_rate_hz)))
    # coordination updates on controller steps (the loader checked the rates divide)
    coord_every = substeps * round(scenario.controller_rate_hz / scenario.coordination.rate_hz)
    ref_lat = scenario.runway.threshold_lat_deg
    ref_lon = scenario.runway.threshold_lon_deg
    metadata = run_metadata(scenario, controller_name, options.seed, options.parameters)
    identity = getattr(flights[0].controller, "identity", None) if flights else None
    if callable(identity):  # what flew (weights and spec hashes, augmentation), for every caller
        metadata["controller_identity"] = json.dumps(identity(), sort_keys=True)
    coordinator = None
    if scenario.coordination.enabled:
        names = tuple(f.vehicle.name for f in flights)
        coordinator = Coordinator(
            scenario.coordination, names, options.seed, 1.0 / scenario.coordination.rate_hz,
            flights[0].vehicle.get(P.FLARE_HEIGHT_FT) if flights else 30.0,
        )  # fmt: skip
        # 2: the coordination layer's command also in the flare (the baseline flies it too)
        source = 2.0 if scenario.coordination.flare == "coordinated" else 1.0
        for f in flights:
            f.vehicle.set(P.HDOT_SOURCE, source)
    progress = Progress(
        total=duration, description=f"run {controller_name}", unit="s", enabled=options.progress
    )
    next_progress_s = 0.0
    with (
        _live_view(options.live, scenario.name) as live,
        progress,
        # the live view needs the bytes here, in this process: the in-process writer (same file)
        (RunLogWriter if options.live is not None or options.log_in_process else open_run_log)(
            options.out_path,
            vehicles=[f.vehicle.name for f in flights],
            metadata=metadata,
            epoch_ns=scenario.epoch_ns,
            attachments={scenario.path.name: scenario.text.encode()},
        ) as log,
    ):
        if live is not None:  # the live view mirrors the log's channels and bytes
            assert isinstance(log, RunLogWriter)
            log.add_listener(live)
        log.scene(0.0, [_drawing(lane, ref_lat, ref_lon) for lane in lanes.values()])
        for f in flights:
            log.event(
                0.0,
                "INFO",
                f"start: {controller_name} on lane {f.vehicle.lane.name}",
                f.vehicle.name,
            )
        t_s = 0.0
        step_fdms = _step_fdms_python if _loop_module is None else _loop_module.step_fdms
        pose = None if _loop_module is None else _loop_module.pose
        pose_consts = (
            float(ref_lat), float(ref_lon), float(scenario.runway.elevation_ft),
            geo.EARTH_RADIUS_M, geo.FT_TO_M, V.I_LAT, V.I_LON, V.I_H_SL, V.I_PHI, V.I_THETA,
            V.I_PSI,
        )  # fmt: skip
        fdms: _Stepping | None = None
        k = 0
        while k <= n_steps:  # one controller step, then its FDM steps (k .. k + substeps - 1)
            t_s = k * fdm_dt
            active = [f for f in flights if f.status == STATUS_FLYING]
            if not active:
                break
            if hooks is not None:
                hooks.step(t_s, [f.vehicle for f in flights], log)
            _control_step(
                flights, active, coordinator, log, t_s, ctrl_dt, k % fix_every == 0, env,
                k % coord_every == 0,
            )  # fmt: skip
            # the FDM-rate work: one step and, until touchdown, one weight-on-wheels read
            stepping = [f for f in active if f.status == STATUS_FLYING]
            # a flight that stops flying never flies again, so the set changed iff its size did;
            # within it, touchdowns and ends are kept by _Stepping.run itself
            if fdms is None or len(fdms.flights) != len(stepping):
                fdms = _Stepping(stepping, step_fdms)
            n_sub = min(substeps, n_steps + 1 - k)
            # the cycle's FDM steps in one call; /tf of this controller step (its poses are of
            # the state read above) is logged after what the first sub-step logged and before
            # what the later ones log, as if logged between them (nothing runs in between)
            if k % tf_every != 0:
                poses = None
            elif pose is None:
                poses = [_pose(f, ref_lat, ref_lon, scenario.runway.elevation_ft) for f in flights]
            else:  # _pose in C (coordland/_loop.c pose)
                poses = [pose(f.vehicle.name, f.raw, pose_consts) for f in flights]
            fdms.run(0, n_sub, k, fdm_dt, env, log, t_s, poses)
            if t_s >= next_progress_s:
                next_progress_s = t_s + PROGRESS_PERIOD_S
                progress.update(completed=t_s, status=_progress_status(flights))
            t_s = (k + n_sub - 1) * fdm_dt
            k += substeps
        for f in flights:
            if f.status == STATUS_FLYING:
                _finish(f, "time limit", f"not landed after {duration:g} s", log, t_s)
        statuses = {f.vehicle.name: f.status for f in flights}
        end = _run_reason(flights)
        log.event(t_s, "INFO" if end == "landed" else "WARNING", f"end: {end}")
        # the run is over (all landed before the time limit, or the limit reached): 100 %
        progress.update(completed=duration, status=_progress_status(flights, end))
    return RunResult(
        options.out_path, end, statuses, {f.vehicle.name: f.reason for f in flights}, sim_time_s=t_s
    )


class _Stepping:
    """The FDM steps of one controller cycle for the flights in ``stepping``, in lockstep: at
    FDM step ``k + j`` each flight still flying steps once; a script that ends finishes its
    flight ("time limit"), and the first weight on wheels is its touchdown. ``step`` is
    coordland/_loop.c's ``step_fdms`` or :func:`_step_fdms_python` (the same)."""

    def __init__(self, stepping: list[Flight], step: Callable[..., Any]) -> None:
        self.flights = stepping
        self.step = step
        self.runs = tuple(f.vehicle.fdm.run for f in stepping)
        self.wows = tuple(f.vehicle.wow_value for f in stepping)
        self.watch = bytearray(f.touchdown_t_s is None for f in stepping)
        self.alive = bytearray([1] * len(stepping))

    def run(
        self,
        j0: int,
        j1: int,
        k: int,
        fdm_dt: float,
        env: dict[str, float],
        log: LogWriter,
        pose_t_s: float = 0.0,
        poses: list[tuple] | None = None,
    ) -> None:
        """FDM steps k + j0 .. k + j1 - 1; ``poses`` (if any) are logged as /tf at ``pose_t_s``
        right after what FDM step k logged (a touchdown, an end), before anything later."""
        n = len(self.flights)
        pos, end = j0 * n, j1 * n
        while True:
            event = self.step(self.runs, self.wows, self.watch, self.alive, pos, end)
            if poses is not None and (event is None or event[0] >= n):
                log.pose(pose_t_s, poses)
                poses = None
            if event is None:
                return
            pos, kind = event
            j, i = divmod(pos, n)
            f = self.flights[i]
            t_s = (k + j) * fdm_dt
            if kind == 0:
                _finish(f, "time limit", "the JSBSim script ended", log, t_s)
            else:  # touchdown, at the FDM rate
                _touchdown(f, env, log, t_s + fdm_dt)
            self.alive[i] = f.status == STATUS_FLYING
            self.watch[i] = f.touchdown_t_s is None
            pos += 1


def _step_fdms_python(
    runs: tuple[Callable[[], bool], ...],
    wows: tuple[Callable[[], float], ...],
    watch: bytearray,
    alive: bytearray,
    pos: int,
    end: int,
) -> tuple[int, int] | None:
    """coordland/_loop.c's ``step_fdms`` in Python (where it is not built): steps positions
    ``pos .. end - 1`` = (sub-step, vehicle) = divmod(position, len(runs)) of the vehicles
    still ``alive``; stops at a script that ended, (position, 0), or, where ``watch``, at the
    first weight on wheels, (position, 1)."""
    n = len(runs)
    for p in range(pos, end):
        i = p % n
        if not alive[i]:
            continue
        if not runs[i]():
            return p, 0
        if watch[i] and wows[i]() > 0.5:
            return p, 1
    return None


def _control_step(
    flights: list[Flight],
    active: list[Flight],
    coordinator: Coordinator | None,
    log: LogWriter,
    t_s: float,
    ctrl_dt: float,
    fix: bool,
    env: dict[str, float],
    coordinate: bool,
) -> None:
    """Read every vehicle and check it (finite, on the ground, inside the envelope), run the
    coordination layer, then each controller; log all of it. A non-finite state ends the
    vehicle's flight before anything of it is logged."""
    for f in active:
        step = f.loop_step
        if step is None:
            f.raw = raw = f.vehicle.raw_state()
            _check_state(f, raw, env, log, t_s)
            continue
        f.raw, ok = step.read()
        if ok:  # finite, off the wheels, inside the envelope: all _check_state would do is this
            f.ground_since_s = None
        else:
            _check_state(f, f.raw, env, log, t_s)
    if coordinator is not None and coordinate:  # at the coordination rate; held in between
        # a finished vehicle keeps broadcasting its last state
        if _coordination_inputs_c is None:
            inputs = _coordination_inputs(flights)
        else:  # the same lists (coordland/_coordination.c inputs)
            inputs = _coordination_inputs_c(flights, _INPUT_INDICES, STATUS_FLYING, math.nan, 0.5)
        guidance = coordinator.step(t_s, *inputs)
        for f, new in zip(flights, guidance, strict=True):
            f.guidance = new
            if f.status == STATUS_FLYING:
                f.vehicle.command_guidance(new.hdot_cmd_fps, new.speed_cmd_kts)
                log_guidance(log, f, t_s, new, coordinator)
    for f in flights:
        if f.status != STATUS_FLYING:
            continue
        veh, raw, g = f.vehicle, f.raw, f.guidance
        flare = (
            coordinated_flare(raw, g.flare)
            if g is not None and g.flare is not None and raw[V.I_FLARE] > 0.5
            else None
        )
        step = f.loop_step
        if step is None:
            refs = references(raw, veh.alpha_trim_deg, g, None if flare is None else flare[0])
            obs = observation(raw, ctrl_dt, refs)
        else:
            refs, obs = step.observe(raw, g, None if flare is None else flare[0])
        if flare is not None:  # the coordinated flare, at the controller rate
            veh.command_guidance(refs.hdot_d_fps, refs.speed_cmd_kts)
        if g is None:
            h_ref = raw[V.I_HREF]
        elif flare is not None:
            h_ref = flare[1]
        else:
            h_ref = g.h_cmd_ft
        cmd = f.controller.step(obs if f.sense is None else f.sense(obs))
        tail = f.tail
        if tail is not None and tail.run(cmd, t_s, raw, refs, h_ref):
            # the compiled form of everything below up to log.command, for the usual command
            if fix:
                log.fix(veh.name, t_s, raw[V.I_LAT], raw[V.I_LON], raw[V.I_H_SL] * geo.FT_TO_M)
            continue
        if not _finite_command(cmd):
            _finish(f, "divergence", f"controller returned a non-finite command {cmd}", log, t_s)
            continue
        _apply(f, cmd, raw, t_s, ctrl_dt)
        telemetry = f.controller.telemetry()
        if telemetry is not None:
            log.message(f.telemetry_topic, t_s, {"t_s": t_s, **telemetry},
                        "coordland.ControllerTelemetry", TELEMETRY_SCHEMA)  # fmt: skip
        name = veh.name
        log.state(
            name, t_s,
            state_values(raw, refs, h_ref, t_s) if step is None else step.state_row(raw, refs, h_ref, t_s),
        )  # fmt: skip
        log.command(name, t_s, f.command)
        if fix:
            log.fix(name, t_s, raw[V.I_LAT], raw[V.I_LON], raw[V.I_H_SL] * geo.FT_TO_M)
        if tail is None and f.allocation_step is not None and step is not None:
            f.tail = _compiled_tail(f, step, log, ctrl_dt)


def _coordination_inputs(flights: list[Flight]) -> tuple[list[Any], ...]:
    """Coordinator.step's inputs after t_s from each flight's last state read: heights, airspeeds,
    along-track positions, ground speeds along the lane (the glide slope's feed-forward),
    main-gear heights (NaN once it stopped flying), ground speeds along the lane again (the
    flare's) and the flare flags."""
    raws = [f.raw for f in flights]
    along = [r[V.I_VX] for r in raws]  # read-only in the coordinator: one list for both uses
    return (
        [r[V.I_H_AGL] for r in raws], [r[V.I_VC] for r in raws], [r[V.I_X] for r in raws], along,
        [r[V.I_GEAR_H] if f.status == STATUS_FLYING else math.nan for f, r in zip(flights, raws, strict=True)],
        along, [r[V.I_FLARE] > 0.5 for r in raws],
    )  # fmt: skip


#: _coordination_inputs in C where the coordination kernel is built, else None
_coordination_inputs_c = getattr(coordination_module._core_module, "inputs", None)
_INPUT_INDICES = (V.I_H_AGL, V.I_VC, V.I_X, V.I_VX, V.I_GEAR_H, V.I_VX, V.I_FLARE)


def log_guidance(
    log: LogWriter, f: Flight, t_s: float, g: Guidance, coordinator: Coordinator | None
) -> None:
    """/V/coordination: the consensus state and what this vehicle received from each neighbour."""
    assert coordinator is not None
    name = f.vehicle.name
    i = coordinator.names.index(name)
    encoder = f.coordination_encoder
    if encoder is None:
        fields: dict[str, type] = {
            "t_s": float, "xi_ft": float, "h_cmd_ft": float, "hdot_cmd_fps": float,
            "speed_cmd_kts": float, "on_glideslope": bool,
        }  # fmt: skip
        for nb in g.received:
            fields.update({f"{nb}_dropped": bool, f"{nb}_lost": int, f"{nb}_sent_t_s": float, f"{nb}_xi_ft": float,
                           f"{nb}_vc_kts": float, f"{nb}_x_m": float})  # fmt: skip
        fields["flare_t_td_s"] = float
        encoder = f.coordination_encoder = RowEncoder(fields)  # the keys are fixed in a run
    xi = coordinator.xi_ft[i] if coordinator.xi_ft is not None else math.nan
    lost = coordinator.lost[i]
    if coordinator.core is not None:  # _coordination_values in C (coordland/_coordination.c)
        index = f.coordination_index
        if index is None:
            index = f.coordination_index = {nb: coordinator.names.index(nb) for nb in g.received}
        values = coordinator.core.row(t_s, xi, g, lost, index, math.nan)
    else:
        values = _coordination_values(t_s, xi, g, lost, coordinator.names)
    target = g.flare
    values.append(math.nan if target is None else target.t_td_s)  # not latched (yet): null
    log.message_row(f"/{name}/coordination", t_s, encoder, values, "coordland.Coordination",
                        COORDINATION_SCHEMA)  # fmt: skip


def _coordination_values(
    t_s: float, xi: float, g: Guidance, lost: list[int], names: tuple[str, ...]
) -> list[object]:
    """The values of one /V/coordination row (coordland/_coordination.c ``row``'s reference)."""
    values: list[object] = [t_s, xi, g.h_cmd_ft, g.hdot_cmd_fps, g.speed_cmd_kts, g.on_glideslope]
    nan = math.nan
    for nb, msg in g.received.items():
        n_lost = lost[names.index(nb)]
        if msg is None:
            values += [nb in g.dropped, n_lost, nan, nan, nan, nan]  # nothing received yet: null
        else:
            values += [nb in g.dropped, n_lost, msg.t_s, msg.xi_ft, msg.vc_kts, msg.x_m]
    return values


TELEMETRY_SCHEMA: dict[str, object] = {
    "title": "coordland.ControllerTelemetry",
    "type": "object",
    "description": "A controller's internals at one step (its inputs, raw outputs, sliding "
    "surfaces, who is in command); the keys depend on the controller and stay fixed in a run.",
    "properties": {"t_s": {"type": "number"}},
    "additionalProperties": True,
}

COORDINATION_SCHEMA: dict[str, object] = {
    "title": "coordland.Coordination",
    "type": "object",
    "description": "Consensus state of one vehicle and the latest message it holds from each neighbour "
    "(NAME_sent_t_s: when that message was sent; NAME_dropped: this update's message from NAME "
    "was lost; NAME_lost: messages from NAME lost so far); flare_t_td_s: the touchdown time its "
    "coordinated flare flies to, its in-trail offset included (null until it latched).",
    "properties": {
        "t_s": {"type": "number"}, "xi_ft": {"type": "number"}, "h_cmd_ft": {"type": "number"},
        "hdot_cmd_fps": {"type": "number"}, "speed_cmd_kts": {"type": "number"},
        "on_glideslope": {"type": "boolean"}, "flare_t_td_s": {"type": ["number", "null"]},
    },
    "additionalProperties": True,
}  # fmt: skip


def _compiled_tail(f: Flight, step: Any, log: LogWriter, ctrl_dt: float) -> Any:
    """coordland/_loop.c's ``Tail`` of this flight: from the controller's command to the
    /V/command message of :func:`_control_step` (``_finite_command``, ``_apply`` through the
    compiled allocation step, the telemetry, state and command messages), in C for the usual
    command; it declines (does nothing) for anything else, and the Python lines, its
    reference, run (tests/sim/test_compiled_loop.py). None where the kernel is not built."""
    if _loop_module is None:
        return None
    return _loop_module.Tail(
        f, step, f.command_thrust or f.vehicle.command_thrust, f.controller.telemetry,
        log.message, log.state, log.command, f.telemetry_topic,
        "coordland.ControllerTelemetry", TELEMETRY_SCHEMA, f.vehicle.name, float(ctrl_dt),
        V.I_QBAR, V.I_THRUST, V.I_TVC,
    )  # fmt: skip


def _finite_command(cmd: PitchCommand) -> bool:
    for x in (cmd.elevator_deg, cmd.tvc_deg, cmd.dcm):
        if x is not None and not math.isfinite(x):
            return False
    return True


def _apply(f: Flight, cmd: PitchCommand, raw: list[float], t_s: float, dt_s: float) -> None:
    """Send a controller's request through the allocator to the actuators (baseline: to JSBSim's
    own autoland), and keep the /V/command record of what was asked and what was given."""
    veh = f.vehicle
    if cmd.thrust_lbs is not None or f.thrust_commanded:  # u = [F, M]: the engines (Eq. 16)
        (f.command_thrust or veh.command_thrust)(cmd.thrust_lbs)
        f.thrust_commanded = cmd.thrust_lbs is not None
    if cmd.elevator_deg is None or cmd.tvc_deg is None:
        veh.command_pitch(None, None)
        e, t = raw[V.I_ELEV], raw[V.I_TVC]
        f.command = (t_s, True, e, t, e, t, 0.0, 0.0, "")
        f.allocator = f.allocation_step = None
        return
    m = veh.model
    if f.allocator is None:
        f.allocator = PitchAllocator(allocator_config(m))
        f.allocator.reset(raw[V.I_ELEV], raw[V.I_TVC])
        pitch_effectiveness(  # InputError for a model the formula cannot use (area, arm <= 0)
            m.coefficients["Cm_de"], max(raw[V.I_QBAR], 1.0), m.wing_area_ft2, m.chord_ft,
            max(raw[V.I_THRUST], 0.0), m.nozzle_arm_ft, -m.nozzle_z_above_ft, math.radians(raw[V.I_TVC]),
        )  # fmt: skip
        f.allocation_step = compiled_step(
            f.allocator, m.coefficients["Cm_de"], m.wing_area_ft2, m.chord_ft, m.nozzle_arm_ft,
            -m.nozzle_z_above_ft, veh.pitch_setters(),
        )  # fmt: skip
    step = f.allocation_step
    if step is not None:  # the compiled step: the same numbers as the Python below, bit for bit
        row = step.apply(
            t_s, raw[V.I_QBAR], raw[V.I_THRUST], raw[V.I_TVC], cmd.elevator_deg, cmd.tvc_deg,
            cmd.dcm, dt_s,
        )  # fmt: skip
        if row is not None:  # it also wrote the commands (Vehicle.command_pitch)
            f.command = row
            return
        # an input it does not take: the checked Python path, from the same last deflections,
        # for the rest of this flight
        f.allocator.reset(*step.last)
        f.allocation_step = None
    # raw is finite (_check_state) and the model was checked when this flight's allocator was
    # made (the checked form above, once): the unchecked form, same numbers
    b = pitch_effectiveness_pair(
        m.coefficients["Cm_de"], max(raw[V.I_QBAR], 1.0), m.wing_area_ft2, m.chord_ft,
        max(raw[V.I_THRUST], 0.0), m.nozzle_arm_ft, -m.nozzle_z_above_ft, math.radians(raw[V.I_TVC]),
    )  # fmt: skip
    request = (cmd.elevator_deg, cmd.tvc_deg)
    if cmd.dcm is None:
        a = f.allocator.honour(request, b, dt_s)
    else:
        v = control_moment(b, *f.allocator.last_deg) + cmd.dcm
        a = f.allocator.allocate(b, v, request, dt_s)
    veh.command_pitch(a.elevator_deg, a.tvc_deg)
    f.command = (t_s, False, cmd.elevator_deg, cmd.tvc_deg, a.elevator_deg, a.tvc_deg, a.v_demand,
                 a.v_achieved, ",".join(a.active_limits))  # fmt: skip


def allocator_config(model: VehicleModel) -> AllocatorConfig:
    """The one allocator configuration: position and rate limits of the JSBSim actuators
    (paper Table 2: ±20 deg), read from the aircraft's system files; equal weights."""
    return AllocatorConfig(
        elevator_limits_deg=model.elevator_limits_deg, tvc_limits_deg=model.tvc_limits_deg,
        elevator_rate_dps=model.elevator_rate_dps, tvc_rate_dps=model.tvc_rate_dps,
    )  # fmt: skip


def _finish(f: Flight, status: str, reason: str, log: LogWriter, t_s: float) -> None:
    f.status = status
    f.reason = reason
    level = "INFO" if status == "landed" else "ERROR"
    log.event(t_s, level, f"end: {status}: {reason}", f.vehicle.name)


def _check_envelope(
    f: Flight, raw: list[float], env: dict[str, float], log: LogWriter, t_s: float
) -> None:
    airborne = raw[V.I_WOW] < 0.5
    if (
        abs(raw[V.I_PHI]) <= env["max_bank_deg"]
        and (
            not airborne
            or (
                env["min_alpha_deg"] <= raw[V.I_ALPHA] <= env["max_alpha_deg"]
                and raw[V.I_VC] >= env["min_vc_kts_airborne"]
            )
        )
        and abs(raw[V.I_Y]) <= env["max_cross_track_m"]
        and raw[V.I_H_AGL] <= env["max_h_agl_ft"]
    ):
        return  # inside the envelope (the usual case): no list, no messages
    problems = []
    if abs(raw[V.I_PHI]) > env["max_bank_deg"]:
        problems.append(f"bank {raw[V.I_PHI]:.1f} deg")
    if airborne and not env["min_alpha_deg"] <= raw[V.I_ALPHA] <= env["max_alpha_deg"]:
        problems.append(f"alpha {raw[V.I_ALPHA]:.1f} deg")
    if airborne and raw[V.I_VC] < env["min_vc_kts_airborne"]:
        problems.append(f"airspeed {raw[V.I_VC]:.1f} kt")
    if abs(raw[V.I_Y]) > env["max_cross_track_m"]:
        problems.append(f"cross-track {raw[V.I_Y]:.0f} m")
    if raw[V.I_H_AGL] > env["max_h_agl_ft"]:
        problems.append(f"height {raw[V.I_H_AGL]:.0f} ft")
    if problems:
        _finish(f, "envelope exit", ", ".join(problems), log, t_s)


def _check_state(
    f: Flight, raw: list[float], env: dict[str, float], log: LogWriter, t_s: float
) -> None:
    """End reasons visible in one state read: divergence, crash, landed, envelope exit."""
    if not math.isfinite(sum(raw)):  # a NaN or infinity anywhere makes the sum non-finite
        bad = [p for p, x in zip(V.STATE_PROPS, raw, strict=False) if not math.isfinite(x)]
        _finish(f, "divergence", f"non-finite state ({', '.join(bad[:3]) or 'thrust'})", log, t_s)
        return
    if f.vehicle.structure_contact():
        _finish(f, "crash", "structural contact with the ground", log, t_s)
        return
    if raw[V.I_WOW] < 0.5:
        f.ground_since_s = None
    else:
        if f.ground_since_s is None:
            f.ground_since_s = t_s
        if t_s - f.ground_since_s >= ON_GROUND_S and raw[V.I_VG] * V.FPS_TO_KTS < SLOWED_KTS:
            off = f.off_runway or geo.off_runway(f.vehicle.lane, raw[V.I_X], raw[V.I_Y])
            if off:  # never "landed: on the runway" for a touchdown in the grass
                _finish(f, "off runway", f"stopped below {SLOWED_KTS:g} kt, {off}", log, t_s)
            else:
                _finish(f, "landed", f"on the runway below {SLOWED_KTS:g} kt", log, t_s)
            return
    _check_envelope(f, raw, env, log, t_s)


def _touchdown(f: Flight, env: dict[str, float], log: LogWriter, t_s: float) -> None:
    """The first step with weight on wheels: /V/touchdown at the FDM rate; a hard one is a crash."""
    veh = f.vehicle
    f.touchdown_t_s = t_s
    raw = veh.raw_state()
    sink = -raw[V.I_HDOT]
    log.touchdown(
        veh.name, t_s, (t_s, sink, raw[V.I_X], raw[V.I_Y], raw[V.I_VC], raw[V.I_THETA], raw[V.I_NZ])
    )
    log.event(t_s, "INFO", f"touchdown: sink {sink:.2f} ft/s, {raw[V.I_X]:.0f} m past threshold, "
              f"{raw[V.I_Y]:+.1f} m from centreline", veh.name)  # fmt: skip
    off = geo.off_runway(veh.lane, raw[V.I_X], raw[V.I_Y])
    if off:
        f.off_runway = f"touched down {off}"
        log.event(t_s, "WARNING", f"touchdown off the runway: {off}", veh.name)
    if sink > env["max_sink_rate_fps"]:
        _finish(f, "crash", f"excessive sink rate {sink:.1f} ft/s at touchdown", log, t_s)


def _run_reason(flights: list[Flight]) -> str:
    statuses = [f.status for f in flights]
    if all(s == "landed" for s in statuses):
        return "landed"
    for reason in END_REASONS[1:]:
        names = [f.vehicle.name for f in flights if f.status == reason]
        if names:
            return f"{reason} ({', '.join(names)})"
    return "unknown"


def _pose(f: Flight, ref_lat: float, ref_lon: float, elevation_ft: float) -> tuple:
    raw = f.raw  # read at this controller step (or the vehicle's last one, once it has finished)
    north, east = geo.north_east_m(raw[V.I_LAT], raw[V.I_LON], ref_lat, ref_lon)
    up = (raw[V.I_H_SL] - elevation_ft) * geo.FT_TO_M
    return (f.vehicle.name, east, north, up, math.radians(raw[V.I_PHI]), math.radians(raw[V.I_THETA]),
            math.radians(raw[V.I_PSI]))  # fmt: skip


def _drawing(lane: geo.Lane, ref_lat: float, ref_lon: float) -> RunwayDrawing:
    north, east = geo.north_east_m(lane.threshold_lat_deg, lane.threshold_lon_deg, ref_lat, ref_lon)
    return RunwayDrawing(
        name=lane.name, threshold_east_m=east, threshold_north_m=north, heading_deg=lane.heading_deg,
        length_m=lane.length_m, width_m=lane.width_m, **_DRAWN_GUIDES,
    )  # fmt: skip


#: What the 3D panel draws beside each runway: the autoland's glide path and the touchdown box
#: of the landing criteria (coordland.metrics.TouchdownCriteria defaults).
_DRAWN_GUIDES: dict[str, Any] = {
    "glide_slope_deg": GLIDE_SLOPE_DEG,
    "threshold_crossing_height_m": THRESHOLD_CROSSING_HEIGHT_M,
    "touchdown_zone_m": (
        TouchdownCriteria().x_min_m,
        TouchdownCriteria().x_max_m,
        TouchdownCriteria().y_max_abs_m,
    ),
}
