"""The coordination layer: consensus among the vehicles over a communication graph.

Every controller step each vehicle broadcasts a :class:`Shared` record (its consensus altitude
variable, speed and along-track position). Links may delay messages by a whole number of
controller steps and drop them (seeded Bernoulli per link and step); a receiver keeps the last
message it got from each neighbour. From what it received each vehicle updates

- its consensus altitude ``xi_ft``: ``d xi_i/dt = -kappa * sum_j a_ij (xi_i - xi_j)`` (clamped to
  ``max_xi_rate_fps``), started at its own altitude, so the team agrees on a common altitude
  (the average for the symmetric graphs, the leader's altitude for leader-follower);
- its altitude command ``h_cmd = min(h_glideslope(x_i), xi_i)``: the team altitude until the
  glide path comes down to it, then the glide path, so the team captures it together; the
  altitude-rate command ``ḣ_ff + k_h (h_cmd - h)`` is clamped and slew-limited
  (``max_hdot_accel_fps2``), so the capture is a smooth push-over, not a step;
- its touchdown time (``flare = "coordinated"``, the default): every vehicle broadcasts when it
  would touch down on the nominal profile (coordland.flare.predicted_touchdown_s, minus its
  in-trail offset); the first to reach the flare height latches the mean of the predictions it
  holds, the later ones adopt the latched value they receive, and each then flies
  coordland.flare's height profile ending at that time (plus its offset). ``flare = "own"``
  keeps each vehicle's own exponential flare of systems/autoland.xml;
- its speed command ``V_app + k_x * sum_j a_ij ((x_j - d_j) - (x_i - d_i)) + k_v * sum_j a_ij (v_j - v_i)``
  (clamped to ±``max_speed_delta_kts``), where ``d_i = -V_app * offset_s_i`` is the along-track
  slot of an in-trail offset, so times-to-threshold converge (or keep their offsets).

The vertical command goes to every controller as its ``hdot_d`` reference (and to the baseline
autoland through ``ap/ext/hdot-cmd-fps``, with ``ap/hdot-source = 2`` in a coordinated flare).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from coordland.controllers import compiled
from coordland.errors import InputError
from coordland.flare import flare_tau_s, predicted_touchdown_s, profile_tau_s

GRAPHS = ("all-to-all", "ring", "leader-follower")
FLARES = ("coordinated", "own")
KTS_TO_MPS = 1852.0 / 3600.0


@dataclass(frozen=True, slots=True)
class CoordinationConfig:
    """The [coordination] table of a scenario."""

    enabled: bool = True
    rate_hz: float = 10.0  # broadcast and update rate (a data link, not the control loop)
    graph: str = "all-to-all"
    leader: str = ""  # leader-follower only; default: the first vehicle
    delay_s: float = 0.0  # one-way message delay, rounded to whole controller steps
    drop_probability: float = 0.0
    approach_speed_kts: float = 115.0  # common approach speed, KCAS
    kappa_per_s: float = 0.03  # altitude consensus gain
    max_xi_rate_fps: float = 15.0  # limit on the consensus altitude's rate (about 900 ft/min)
    k_h_per_s: float = 0.1  # altitude error -> altitude-rate command
    max_climb_fps: float = 15.0
    max_descent_fps: float = 25.0
    k_x_kts_per_m: float = 0.04  # along-track disagreement -> speed
    k_v: float = 0.2  # speed disagreement -> speed
    max_speed_delta_kts: float = 15.0
    max_hdot_accel_fps2: float = 1.5  # slew limit of the altitude-rate command (~0.05 g)
    freeze_below_ft: float = 200.0  # no speed adjustment below this height (final approach)
    glideslope_deg: float = 3.0
    tch_ft: float = 50.0  # threshold crossing height of the glide path
    time_offsets_s: dict[str, float] = field(default_factory=dict)  # in-trail slots
    #: "coordinated": the team's touchdown time, coordland.flare; "own": systems/autoland.xml's
    flare: str = "coordinated"
    #: touchdown sink of the coordinated profile (|c|). 2.5 ft/s since 2026-12-16 (was 2.0):
    #: in `coordland mc --runs 10 --wind-max-kts 15 --turbulence 3` the fuzzy controller met
    #: issue 8's landing and 1.0 s spread criteria in 7 of 7 seeds (2 of 7 at 2.0), the R-MNC in
    #: 5 of 5 (1 of 5), largest sink 5.93 ft/s; docs/controllers.md, "Fifth session"
    flare_sink_td_fps: float = 2.5
    flare_k_h_per_s: float = 0.5  # height error -> sink-rate correction in the flare
    flare_max_sink_fps: float = 3.0  # catch-up sink bound at the ground (grows by h/tau above)
    flare_lead_s: float = 1.0  # the profile's rate this far ahead (the controllers' lag)
    #: the lead grows from 0 at flare entry to flare_lead_s over this time (0: at once), so
    #: the command is continuous at entry instead of stepping by the lead's share
    flare_lead_ramp_s: float = 0.0
    #: a neighbour's touchdown time further than this from the own prediction is not counted
    #: (a vehicle with a failed actuator, off its schedule or down, must not drag the team)
    flare_accept_s: float = 3.0

    def validate(self, names: tuple[str, ...]) -> None:
        if self.graph not in GRAPHS:
            raise InputError(
                f"[coordination] graph {self.graph!r} unknown; valid: {', '.join(GRAPHS)}"
            )
        if self.flare not in FLARES:
            raise InputError(
                f"[coordination] flare {self.flare!r} unknown; valid: {', '.join(FLARES)}"
            )
        if self.leader and self.leader not in names:
            raise InputError(
                f"[coordination] leader {self.leader!r} is not a vehicle ({', '.join(names)})"
            )
        if not 0.0 <= self.drop_probability < 1.0:
            raise InputError(
                f"[coordination] drop_probability must be in [0, 1), got {self.drop_probability}"
            )
        if self.delay_s < 0:
            raise InputError(f"[coordination] delay_s must be >= 0, got {self.delay_s}")
        unknown = set(self.time_offsets_s) - set(names)
        if unknown:
            raise InputError(
                f"[coordination] time_offsets_s names unknown vehicles: {', '.join(sorted(unknown))}"
            )
        for key in ("rate_hz", "approach_speed_kts", "max_xi_rate_fps", "k_h_per_s", "max_climb_fps", "max_descent_fps",
                    "max_speed_delta_kts", "max_hdot_accel_fps2", "flare_sink_td_fps",
                    "flare_k_h_per_s", "flare_max_sink_fps"):  # fmt: skip
            if not getattr(self, key) > 0:
                raise InputError(f"[coordination] {key} must be > 0, got {getattr(self, key)}")
        for key in (
            "kappa_per_s",
            "k_x_kts_per_m",
            "k_v",
            "freeze_below_ft",
            "flare_lead_s",
            "flare_lead_ramp_s",
            "flare_accept_s",
        ):
            if not getattr(self, key) >= 0:
                raise InputError(f"[coordination] {key} must be >= 0, got {getattr(self, key)}")


def coordination_from_table(table: dict[str, object], names: tuple[str, ...]) -> CoordinationConfig:
    """Build and validate a config from a parsed TOML table."""
    defaults = CoordinationConfig()
    kwargs: dict[str, object] = {}
    for key, value in table.items():
        if not hasattr(defaults, key):
            valid = ", ".join(CoordinationConfig.__dataclass_fields__)
            raise InputError(f"[coordination] unknown key {key!r}; valid: {valid}")
        default = getattr(defaults, key)
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise InputError(f"[coordination] {key} must be true or false, got {value!r}")
        elif isinstance(default, float):
            if (
                isinstance(value, bool)
                or not isinstance(value, int | float)
                or not math.isfinite(value)
            ):
                raise InputError(f"[coordination] {key} must be a finite number, got {value!r}")
            value = float(value)
        elif isinstance(default, str):
            if not isinstance(value, str):
                raise InputError(f"[coordination] {key} must be a string, got {value!r}")
        elif isinstance(default, dict):
            if not isinstance(value, dict) or not all(
                isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                for v in value.values()
            ):
                raise InputError(f"[coordination] {key} must map vehicle names to seconds")
            value = {k: float(v) for k, v in value.items()}
        kwargs[key] = value
    config = CoordinationConfig(**kwargs)  # type: ignore[arg-type]
    config.validate(names)
    return config


def adjacency(graph: str, names: tuple[str, ...], leader: str = "") -> np.ndarray:
    """a[i, j] = 1 when vehicle i receives from vehicle j."""
    n = len(names)
    a = np.zeros((n, n))
    if graph == "all-to-all":
        a[:] = 1.0
        np.fill_diagonal(a, 0.0)
    elif graph == "ring":
        for i in range(n):
            if n > 1:
                a[i, (i + 1) % n] = 1.0
                a[i, (i - 1) % n] = 1.0
        np.fill_diagonal(a, 0.0)
    elif graph == "leader-follower":
        lead = names.index(leader) if leader else 0
        for i in range(n):
            if i != lead:
                a[i, lead] = 1.0
    else:
        raise InputError(f"graph {graph!r} unknown; valid: {', '.join(GRAPHS)}")
    return a


@dataclass(frozen=True, slots=True)
class Shared:
    """What one vehicle broadcasts each controller step."""

    t_s: float
    xi_ft: float  # consensus altitude variable (AGL)
    vc_kts: float
    x_m: float  # along-track position on its own lane
    #: touchdown time in slot time (its in-trail offset removed): the latched team time once
    #: ``td_latched``, before that the sender's own prediction (NaN: no coordinated flare)
    t_td_s: float = math.nan
    td_latched: bool = False


@dataclass(frozen=True, slots=True)
class FlareTarget:
    """What a vehicle's coordinated flare flies to (coordland.flare.flare_hdot_cmd)."""

    t_td_s: float  # this vehicle's touchdown time (team time plus its in-trail offset)
    tau_s: float  # profile time constant, latched at flare entry
    sink_td_fps: float
    k_h_per_s: float
    max_sink_fps: float
    lead_s: float
    entry_t_s: float = -math.inf  # when this vehicle latched (flare entry), s
    lead_ramp_s: float = 0.0


@dataclass(frozen=True, slots=True)
class Guidance:
    """The references the coordination layer gives one vehicle this step."""

    h_cmd_ft: float
    hdot_cmd_fps: float
    speed_cmd_kts: float
    on_glideslope: bool
    received: dict[str, Shared | None]  # latest message from each neighbour (None: none yet)
    dropped: tuple[str, ...]  # neighbours whose message of this step was lost
    flare: FlareTarget | None = None  # set once this vehicle latched the team's touchdown time


class Coordinator:
    """Consensus state of the whole team; one :meth:`step` per controller step."""

    def __init__(
        self,
        config: CoordinationConfig,
        names: tuple[str, ...],
        seed: int,
        dt_s: float,
        flare_height_ft: float = 30.0,
    ):
        config.validate(names)
        self.config = config
        self.names = names
        self.dt_s = dt_s
        self.a = adjacency(config.graph, names, config.leader).tolist()  # plain floats in the loop
        self.delay_steps = int(round(config.delay_s / dt_s))
        n = len(names)
        self._rng = [
            [
                np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(1000 + i, j)))
                for j in range(n)
            ]
            for i in range(n)
        ]
        # per sender, the last delay_steps + 1 broadcasts: [0] is the one due for delivery
        self._sent: list[deque[Shared]] = [deque(maxlen=self.delay_steps + 1) for _ in range(n)]
        #: a[i][j] != 0 as lists of (j, a_ij, name_j): who vehicle i hears
        self._nbrs = [
            [(j, self.a[i][j], names[j]) for j in range(n) if self.a[i][j] != 0.0] for i in range(n)
        ]
        #: messages from j lost on their way to i so far
        self.lost = [[0] * n for _ in range(n)]
        self._latest: list[list[Shared | None]] = [[None] * n for _ in range(n)]
        self.xi_ft: list[float] | None = None
        self._hdot_cmd = [0.0] * n  # the team starts in level flight
        self._slot_m = [
            -config.approach_speed_kts * KTS_TO_MPS * config.time_offsets_s.get(name, 0.0)
            for name in names
        ]
        self._tan_gs = math.tan(math.radians(config.glideslope_deg))
        self.flare_height_ft = flare_height_ft  # systems/autoland.xml ap/flare/height-ft
        self._offset_s = [config.time_offsets_s.get(name, 0.0) for name in names]
        #: per vehicle, its latched flare target (None until it flares)
        self.flare_targets: list[FlareTarget | None] = [None] * n
        #: coordland/_coordination.c's Core: this update's bookkeeping after the touchdown
        #: predictions, and the /V/coordination rows' values, in C (the lines of step below
        #: are its reference); None where it is not built
        self.core: Any = _core(self)

    def glideslope_h_ft(self, x_m: float) -> float:
        """Glide-path height above the threshold at along-track position x (negative before it)."""
        return self.config.tch_ft - x_m * self._tan_gs / 0.3048

    def step(
        self,
        t_s: float,
        h_ft: list[float],
        vc_kts: list[float],
        x_m: list[float],
        ground_speed_fps: list[float],
        gear_h_ft: list[float] | None = None,
        along_speed_fps: list[float] | None = None,
        flaring: list[bool] | None = None,
    ) -> list[Guidance]:
        """One update. The last three (main-gear height above the runway, ground speed along
        the lane, the flare flag of systems/autoland.xml) feed the coordinated flare; without
        them there is none."""
        cfg = self.config
        coordinated = (
            cfg.flare == "coordinated"
            and gear_h_ft is not None
            and along_speed_fps is not None
            and flaring is not None
        )
        td = [math.nan] * len(self.names)
        if coordinated:
            assert gear_h_ft is not None and along_speed_fps is not None
            for i, target in enumerate(self.flare_targets):
                if target is not None:
                    td[i] = target.t_td_s - self._offset_s[i]
                elif not math.isfinite(gear_h_ft[i]):  # not flying any more: no schedule
                    td[i] = math.nan
                else:
                    td[i] = predicted_touchdown_s(
                        t_s, gear_h_ft[i], along_speed_fps[i], self._tan_gs,
                        self.flare_height_ft, cfg.flare_sink_td_fps,
                    ) - self._offset_s[i]  # fmt: skip
        if self.xi_ft is None:
            self.xi_ft = list(h_ft)
        if self.core is not None:  # what follows, in C (tests/unit/test_coordination_kernel.py)
            out = self.core.update(
                t_s,
                h_ft,
                vc_kts,
                x_m,
                ground_speed_fps,
                td,
                coordinated,
                gear_h_ft,
                along_speed_fps,
                flaring,
            )
            if out is not NotImplemented:
                return out  # type: ignore[no-any-return]
        xi = self.xi_ft
        delay = self.delay_steps
        p_drop = cfg.drop_probability
        sent = self._sent
        # broadcast, then deliver what is due (sent delay_steps ago) unless dropped
        for i, queue in enumerate(sent):
            latched = self.flare_targets[i] is not None
            queue.append(Shared(t_s, xi[i], vc_kts[i], x_m[i], td[i], latched))
        dropped: list[list[str]] = [[] for _ in self.names]
        for i, nbrs in enumerate(self._nbrs):
            latest = self._latest[i]
            for j, _, name_j in nbrs:
                if len(sent[j]) <= delay:
                    continue
                if p_drop > 0.0 and self._rng[i][j].random() < p_drop:
                    dropped[i].append(name_j)
                    self.lost[i][j] += 1
                    continue
                latest[j] = sent[j][0]  # the deque holds delay + 1 messages: [0] is due now
        out = []
        new_xi = list(xi)
        slot = self._slot_m
        step = cfg.max_hdot_accel_fps2 * self.dt_s
        for i, nbrs in enumerate(self._nbrs):
            d_xi = d_x = d_v = 0.0
            latest = self._latest[i]
            own = x_m[i] - slot[i]
            for j, a_ij, _ in nbrs:
                msg = latest[j]
                if msg is None:
                    continue
                d_xi += a_ij * (msg.xi_ft - xi[i])
                d_x += a_ij * ((msg.x_m - slot[j]) - own)
                d_v += a_ij * (msg.vc_kts - vc_kts[i])
            xi_rate = max(-cfg.max_xi_rate_fps, min(cfg.max_xi_rate_fps, cfg.kappa_per_s * d_xi))
            new_xi[i] = xi[i] + xi_rate * self.dt_s
            h_gs = self.glideslope_h_ft(x_m[i])
            on_gs = h_gs <= xi[i]
            if on_gs:
                h_cmd = h_gs
                # the glide slope is fixed over the ground: on it ḣ = -V_x tan γ_gs, V_x the
                # ground speed along the lane (as systems/autoland.xml's own glide-slope law);
                # before 2026-12-17 -V_true sin γ_gs, 1.3 ft/s too steep in 15 kt of headwind,
                # which k_h = 0.1 /s turned into a steady 13 ft below the glide slope
                ff = -ground_speed_fps[i] * self._tan_gs
            else:
                h_cmd = xi[i]
                ff = xi_rate
            hdot = ff + cfg.k_h_per_s * (h_cmd - h_ft[i])
            hdot = max(-cfg.max_descent_fps, min(cfg.max_climb_fps, hdot))
            hdot = max(self._hdot_cmd[i] - step, min(self._hdot_cmd[i] + step, hdot))
            self._hdot_cmd[i] = hdot
            if h_ft[i] < cfg.freeze_below_ft:
                speed = cfg.approach_speed_kts
            else:
                delta = cfg.k_x_kts_per_m * d_x + cfg.k_v * d_v
                delta = max(-cfg.max_speed_delta_kts, min(cfg.max_speed_delta_kts, delta))
                speed = cfg.approach_speed_kts + delta
            received = {name_j: latest[j] for j, _, name_j in nbrs}
            if (
                coordinated
                and self.flare_targets[i] is None
                and flaring
                and flaring[i]
                and math.isfinite(td[i])
            ):
                assert along_speed_fps is not None
                assert gear_h_ft is not None
                self.flare_targets[i] = self._latch(i, t_s, td[i], gear_h_ft[i], along_speed_fps[i])
            target = self.flare_targets[i]
            out.append(Guidance(h_cmd, hdot, speed, on_gs, received, tuple(dropped[i]), target))
        self.xi_ft = new_xi
        return out

    def _latch(
        self, i: int, t_s: float, own_td_s: float, gear_h_ft: float, along_speed_fps: float
    ) -> FlareTarget:
        """Vehicle i reaches the flare height: the team's touchdown time is the mean of the
        latched values it holds, or, when no neighbour has latched yet, the mean of its own
        prediction and its neighbours' (all in slot time), counting only values within
        ``flare_accept_s`` of its own prediction; its profile's time constant puts its present
        height on the profile at its present time to go."""
        cfg = self.config
        accept = cfg.flare_accept_s
        msgs = [
            m
            for m in self._latest[i]
            if m is not None and math.isfinite(m.t_td_s) and abs(m.t_td_s - own_td_s) <= accept
        ]  # a neighbour in trouble (far off its own schedule, or down) must not drag the team
        latched = [m.t_td_s for m in msgs if m.td_latched]
        values = latched if latched else [own_td_s] + [m.t_td_s for m in msgs]
        team_s = sum(values) / len(values)
        nominal = flare_tau_s(
            self.flare_height_ft, along_speed_fps, self._tan_gs, cfg.flare_sink_td_fps
        )
        t_td = team_s + self._offset_s[i]
        tau = profile_tau_s(
            max(gear_h_ft, 0.0), t_td - t_s, cfg.flare_sink_td_fps, 0.5 * nominal, 2.0 * nominal
        )
        return FlareTarget(
            t_td, tau, cfg.flare_sink_td_fps, cfg.flare_k_h_per_s,
            cfg.flare_max_sink_fps, cfg.flare_lead_s, t_s, cfg.flare_lead_ramp_s,
        )  # fmt: skip


#: coordland/_coordination.c (its KERNEL_VERSION)
COORDINATION_KERNEL_VERSION = 2
_core_module, _core_problem = compiled.load("coordland._coordination", COORDINATION_KERNEL_VERSION)


def _core(coordinator: Coordinator) -> Any:
    """The compiled bookkeeping of ``coordinator`` (coordland/_coordination.c ``Core``), or None
    where it is not built (one warning per process) or the coordinator is a subclass (whose
    methods the kernel would not call)."""
    if type(coordinator) is not Coordinator:
        return None
    if _core_module is None:
        compiled.warn_fallback(
            "coordination update", _core_problem, "about 20 us an update",
            "the Python lines fly instead (the same bits",
        )  # fmt: skip
        return None
    return _core_module.Core(coordinator, Shared, Guidance)
