"""Campaign specifications: what a Monte Carlo campaign flies, validated key by key.

A campaign is a TOML file (``scripts/campaigns/*.toml`` are examples) or a :class:`CampaignSpec` built
in code. Every error is an :class:`~coordland.errors.InputError` naming the file and the key.

A dispersion value is a number (fixed), ``{ uniform = [lo, hi] }``, ``{ normal = [mean, sd] }``
or ``{ choice = [a, b, ...] }``; ``DISPERSIONS`` lists the keys, their units, whether each is
drawn per run or per vehicle, and the values allowed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

from coordland.errors import InputError

FAULT_KINDS = ("elevator_stuck", "elevator_hardover", "tvc_stuck", "engine_out", "sensor_bias")
SENSORS = ("alpha", "gamma", "hdot", "h")  # deg, deg, ft/s, ft
DISTRIBUTIONS = ("uniform", "normal", "choice")


@dataclass(frozen=True, slots=True)
class DispersionKey:
    """One dispersion: its unit, where it is drawn, and the values it may take."""

    name: str
    per_vehicle: bool
    lo: float = -math.inf  # allowed range of a drawn value (inclusive)
    hi: float = math.inf
    integer: bool = False
    help: str = ""


_K = DispersionKey
#: Every dispersion a campaign may set; absent keys take the scenario's nominal value.
DISPERSIONS: dict[str, DispersionKey] = {
    k.name: k
    for k in (
        _K("wind_kts", False, 0.0, 100.0, help="steady wind speed, kt"),
        _K("wind_from_deg", False, help="direction the steady wind blows from, deg true"),
        _K("turbulence_severity", False, 0, 7, True, "Milspec turbulence severity 0 (off) .. 7"),
        _K(
            "turbulence_wind_kts",
            False,
            0.0,
            100.0,
            help="wind at 20 ft scaling the turbulence, kt",
        ),
        _K("gust_kts", False, 0.0, 100.0, help="1-cosine gust, horizontal amplitude, kt"),
        _K(
            "gust_from_deg",
            False,
            help="direction the gust blows from, deg true (default: the wind's)",
        ),
        _K(
            "gust_vertical_kts",
            False,
            -100.0,
            100.0,
            help="1-cosine gust, vertical amplitude, kt (+ down)",
        ),
        _K("gust_start_s", False, 0.0, help="time the gust starts, s"),
        _K("gust_length_s", False, 0.1, 120.0, help="gust duration (ramp up + ramp down), s"),
        _K("comm_delay_s", False, 0.0, 10.0, help="one-way delay of the coordination data link, s"),
        _K(
            "comm_drop_probability",
            False,
            0.0,
            0.99,
            help="probability a coordination message is lost",
        ),
        _K("gross_weight_delta_lbs", True, -900.0, 2000.0, help="gross weight change (fuel), lbs"),
        _K("cg_x_delta_in", True, -20.0, 20.0, help="CG shift, inches, + aft"),
        _K("altitude_offset_ft", True, -500.0, 500.0, help="initial altitude offset, ft"),
        _K(
            "along_track_offset_m",
            True,
            -3000.0,
            3000.0,
            help="initial position offset, m, + farther out",
        ),
        _K("speed_offset_kts", True, -20.0, 20.0, help="initial airspeed offset, kt"),
        _K("alpha_noise_deg", True, 0.0, 10.0, help="white noise (sd) on the measured alpha, deg"),
        _K("alpha_bias_deg", True, -10.0, 10.0, help="bias on the measured alpha, deg"),
        _K("gamma_noise_deg", True, 0.0, 10.0, help="white noise (sd) on the measured gamma, deg"),
        _K("gamma_bias_deg", True, -10.0, 10.0, help="bias on the measured gamma, deg"),
        _K("hdot_noise_fps", True, 0.0, 20.0, help="white noise (sd) on the measured hdot, ft/s"),
        _K("hdot_bias_fps", True, -20.0, 20.0, help="bias on the measured hdot, ft/s"),
        _K("h_noise_ft", True, 0.0, 100.0, help="white noise (sd) on the measured height, ft"),
        _K("h_bias_ft", True, -100.0, 100.0, help="bias on the measured height, ft"),
        _K("elevator_lag_factor", True, 0.1, 20.0, help="elevator actuator time constant x this"),
        _K("elevator_rate_factor", True, 0.01, 1.0, help="elevator actuator rate limit x this"),
        _K("tvc_lag_factor", True, 0.1, 20.0, help="TVC actuator time constant x this"),
        _K("tvc_rate_factor", True, 0.01, 1.0, help="TVC actuator rate limit x this"),
    )
}


@dataclass(frozen=True, slots=True)
class Distribution:
    """A fixed value or a distribution to draw from: kind in fixed, uniform, normal, choice."""

    kind: str
    args: tuple[float, ...]

    @staticmethod
    def fixed(value: float) -> Distribution:
        return Distribution("fixed", (float(value),))

    @staticmethod
    def uniform(lo: float, hi: float) -> Distribution:
        return Distribution("uniform", (float(lo), float(hi)))

    @staticmethod
    def normal(mean: float, sd: float) -> Distribution:
        return Distribution("normal", (float(mean), float(sd)))

    @staticmethod
    def choice(*values: float) -> Distribution:
        return Distribution("choice", tuple(float(v) for v in values))

    def draw(self, rng: np.random.Generator) -> float:
        if self.kind == "fixed":
            return self.args[0]
        if self.kind == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.kind == "normal":
            return float(rng.normal(self.args[0], self.args[1]))
        return self.args[int(rng.integers(len(self.args)))]

    def support(self) -> tuple[float, float]:
        if self.kind == "normal":
            return (-math.inf, math.inf) if self.args[1] > 0 else (self.args[0], self.args[0])
        return min(self.args), max(self.args)

    def to_toml_value(self) -> object:
        return self.args[0] if self.kind == "fixed" else {self.kind: list(self.args)}


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def parse_distribution(value: object, where: str) -> Distribution:
    """A number or a one-key table ``{uniform|normal|choice = [...]}``; InputError otherwise."""
    if isinstance(value, Distribution):
        return value
    if _is_number(value):
        return Distribution.fixed(float(value))  # type: ignore[arg-type]
    if not isinstance(value, Mapping) or len(value) != 1:
        raise InputError(
            f"{where}: must be a number or one of {{ uniform = [lo, hi] }}, "
            f"{{ normal = [mean, sd] }}, {{ choice = [a, b, ...] }}; got {value!r}"
        )
    ((kind, args),) = value.items()
    if kind not in DISTRIBUTIONS:
        raise InputError(
            f"{where}: unknown distribution {kind!r}; valid: {', '.join(DISTRIBUTIONS)}"
        )
    if not isinstance(args, list | tuple) or not all(_is_number(a) for a in args):
        raise InputError(f"{where}: {kind} needs a list of finite numbers, got {args!r}")
    nums = tuple(float(a) for a in args)
    if kind == "uniform":
        if len(nums) != 2 or nums[0] > nums[1]:
            raise InputError(f"{where}: uniform needs [lo, hi] with lo <= hi, got {list(nums)}")
    elif kind == "normal":
        if len(nums) != 2 or nums[1] < 0:
            raise InputError(f"{where}: normal needs [mean, sd] with sd >= 0, got {list(nums)}")
    elif not nums:
        raise InputError(f"{where}: choice needs at least one value")
    return Distribution(kind, nums)


def check_dispersion(name: str, dist: Distribution, where: str) -> None:
    key = DISPERSIONS.get(name)
    if key is None:
        raise InputError(f"{where}: unknown dispersion {name!r}; valid: {', '.join(DISPERSIONS)}")
    lo, hi = dist.support()
    if lo < key.lo or hi > key.hi:
        shown = f"[{key.lo:g}, {key.hi:g}]"
        extra = (
            " (a normal distribution is unbounded: use uniform or choice)"
            if dist.kind == "normal"
            else ""
        )
        raise InputError(
            f"{where}.{name}: values must lie in {shown}, got {dist.to_toml_value()!r}{extra}"
        )
    if key.integer and not all(float(a).is_integer() for a in dist.args):
        raise InputError(f"{where}.{name}: must be whole numbers, got {dist.to_toml_value()!r}")
    if key.integer and dist.kind not in ("fixed", "choice"):
        raise InputError(f"{where}.{name}: a whole number or {{ choice = [...] }}, got {dist.kind}")


@dataclass(frozen=True, slots=True)
class FaultSpec:
    """One fault, injected in JSBSim at ``t_s`` on ``vehicle`` (identical for every controller).

    ``engine`` is the engine index of ``engine_out``; ``sensor`` and ``bias`` (deg, deg, ft/s,
    ft) belong to ``sensor_bias``. ``t_s`` may be a distribution (drawn per run).
    """

    kind: str
    vehicle: str
    t_s: Distribution
    engine: int = 0
    sensor: str = ""
    bias: float = 0.0

    def label(self, t_s: float) -> str:
        detail = {
            "engine_out": f" engine {self.engine}",
            "sensor_bias": f" {self.sensor} {self.bias:+g}",
        }
        return f"{self.kind}{detail.get(self.kind, '')} @ {t_s:g} s"

    def to_dict(self) -> dict[str, object]:
        out: dict[str, object] = {
            "kind": self.kind,
            "vehicle": self.vehicle,
            "t_s": self.t_s.to_toml_value(),
        }
        if self.kind == "engine_out":
            out["engine"] = self.engine
        if self.kind == "sensor_bias":
            out.update(sensor=self.sensor, bias=self.bias)
        return out


_FAULT_KEYS = {
    "elevator_stuck": set(), "elevator_hardover": set(), "tvc_stuck": set(),
    "engine_out": {"engine"}, "sensor_bias": {"sensor", "bias"},
}  # fmt: skip


def parse_fault(table: object, where: str) -> FaultSpec:
    if not isinstance(table, Mapping):
        raise InputError(f"{where}: must be a table")
    kind = table.get("kind")
    if kind not in FAULT_KINDS:
        raise InputError(f"{where}.kind: must be one of {', '.join(FAULT_KINDS)}, got {kind!r}")
    allowed = {"kind", "vehicle", "t_s"} | _FAULT_KEYS[kind]
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise InputError(
            f"{where}: unknown key(s) {', '.join(unknown)} for {kind}; valid: {', '.join(sorted(allowed))}"
        )
    vehicle = table.get("vehicle")
    if not isinstance(vehicle, str) or not vehicle:
        raise InputError(f"{where}.vehicle: must be a vehicle name, got {vehicle!r}")
    if "t_s" not in table:
        raise InputError(f"{where}: missing 't_s' (when the fault happens, s)")
    t = parse_distribution(table["t_s"], f"{where}.t_s")
    if t.support()[0] < 0:
        raise InputError(f"{where}.t_s: must be >= 0 (a normal distribution is unbounded)")
    engine = table.get("engine", 0)
    if isinstance(engine, bool) or not isinstance(engine, int) or engine < 0:
        raise InputError(f"{where}.engine: must be an engine index >= 0, got {engine!r}")
    sensor, bias = "", 0.0
    if kind == "sensor_bias":
        sensor = table.get("sensor", "")
        if sensor not in SENSORS:
            raise InputError(f"{where}.sensor: must be one of {', '.join(SENSORS)}, got {sensor!r}")
        if not _is_number(table.get("bias")):
            raise InputError(f"{where}.bias: must be a finite number, got {table.get('bias')!r}")
        bias = float(table["bias"])
    return FaultSpec(kind, vehicle, t, engine, sensor, bias)


@dataclass(frozen=True)
class CampaignSpec:
    """A Monte Carlo campaign: every controller flies the same ``runs`` draws.

    Parameters
    ----------
    scenario
        Scenario name in scripts/ or a path to its TOML.
    controllers
        Controller names (``coordland.controllers.registry``); each flies every run.
    runs
        Number of draws; run k uses ``SeedSequence(seed, spawn_key=(k, ...))``.
    seed
        Campaign seed (>= 0).
    dispersions
        Key (``DISPERSIONS``) -> Distribution, or a number, or a ``{kind: [...]}`` mapping.
    faults
        Faults injected in every run.
    timeout_s
        Wall-time limit of one run (its process is killed beyond it and the run is failed).
    duration_s
        Overrides the scenario's time limit.
    params, weights
        Controller name -> parameter / weights file.
    source
        Where the spec came from (a file name), used in error messages.

    Examples
    --------
    >>> spec = CampaignSpec("three_ship", ("smc", "baseline"), runs=2, seed=5,
    ...                     dispersions={"wind_kts": Distribution.uniform(0, 15)})
    """

    scenario: str
    controllers: tuple[str, ...]
    runs: int
    seed: int = 2
    dispersions: Mapping[str, Any] = field(default_factory=dict)
    faults: tuple[FaultSpec, ...] = ()
    timeout_s: float = 900.0
    duration_s: float | None = None
    params: Mapping[str, str] = field(default_factory=dict)
    weights: Mapping[str, str] = field(default_factory=dict)
    source: str = "campaign"

    def __post_init__(self) -> None:
        w = self.source
        controllers = tuple(self.controllers)
        if not controllers or not all(isinstance(c, str) and c for c in controllers):
            raise InputError(f"{w} [campaign].controllers: a non-empty list of controller names")
        if len(set(controllers)) != len(controllers):
            raise InputError(f"{w} [campaign].controllers: names repeat: {', '.join(controllers)}")
        object.__setattr__(self, "controllers", controllers)
        if isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1:
            raise InputError(f"{w} [campaign].runs: must be an integer >= 1, got {self.runs!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"{w} [campaign].seed: must be an integer >= 0, got {self.seed!r}")
        if not _is_number(self.timeout_s) or self.timeout_s <= 0:
            raise InputError(f"{w} [campaign].timeout_s: must be > 0, got {self.timeout_s!r}")
        if self.duration_s is not None and (
            not _is_number(self.duration_s) or self.duration_s <= 0
        ):
            raise InputError(f"{w} [campaign].duration_s: must be > 0, got {self.duration_s!r}")
        disp = {}
        for name, value in dict(self.dispersions).items():
            dist = parse_distribution(value, f"{w} [dispersions].{name}")
            check_dispersion(name, dist, f"{w} [dispersions]")
            disp[name] = dist
        object.__setattr__(self, "dispersions", dict(sorted(disp.items())))
        object.__setattr__(self, "faults", tuple(self.faults))
        for attr in ("params", "weights"):
            table = dict(getattr(self, attr))
            for name, path in table.items():
                if name not in controllers:
                    raise InputError(f"{w} [campaign].{attr}.{name}: not one of the controllers")
                if not isinstance(path, str | Path):
                    raise InputError(f"{w} [campaign].{attr}.{name}: must be a file path")
            object.__setattr__(self, attr, {k: str(v) for k, v in sorted(table.items())})

    def to_dict(self) -> dict[str, object]:
        """The spec as plain data (stored in DIR/campaign.json; resume compares it)."""
        return {
            "scenario": self.scenario, "controllers": list(self.controllers), "runs": self.runs,
            "seed": self.seed, "timeout_s": self.timeout_s, "duration_s": self.duration_s,
            "dispersions": {k: d.to_toml_value() for k, d in self.dispersions.items()},
            "faults": [f.to_dict() for f in self.faults],
            "params": dict(self.params), "weights": dict(self.weights),
        }  # fmt: skip


_CAMPAIGN_KEYS = {
    "scenario",
    "controllers",
    "runs",
    "seed",
    "timeout_s",
    "duration_s",
    "params",
    "weights",
}


def campaign_from_toml(text: str, source: str, base_dir: Path) -> CampaignSpec:
    """Parse and validate campaign TOML; relative params/weights paths are taken from base_dir."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{source}: malformed TOML: {exc}") from None
    unknown = sorted(set(data) - {"campaign", "dispersions", "faults"})
    if unknown:
        raise InputError(
            f"{source}: unknown table(s) {', '.join(unknown)}; valid: campaign, dispersions, faults"
        )
    camp = data.get("campaign")
    if not isinstance(camp, dict):
        raise InputError(f"{source}: missing [campaign] table")
    bad = sorted(set(camp) - _CAMPAIGN_KEYS)
    if bad:
        raise InputError(
            f"{source} [campaign]: unknown key(s) {', '.join(bad)}; valid: {', '.join(sorted(_CAMPAIGN_KEYS))}"
        )
    for key in ("scenario", "controllers", "runs"):
        if key not in camp:
            raise InputError(f"{source} [campaign]: missing '{key}'")
    if not isinstance(camp["scenario"], str) or not camp["scenario"]:
        raise InputError(f"{source} [campaign].scenario: must be a scenario name or path")
    controllers = camp["controllers"]
    if isinstance(controllers, str):
        controllers = [controllers]
    if not isinstance(controllers, list) or not all(isinstance(c, str) for c in controllers):
        raise InputError(
            f"{source} [campaign].controllers: must be a list of names, got {controllers!r}"
        )
    for key in ("runs", "seed"):
        if key in camp and (isinstance(camp[key], bool) or not isinstance(camp[key], int)):
            raise InputError(f"{source} [campaign].{key}: must be an integer, got {camp[key]!r}")
    for key in ("timeout_s", "duration_s"):
        if key in camp and not _is_number(camp[key]):
            raise InputError(
                f"{source} [campaign].{key}: must be a finite number, got {camp[key]!r}"
            )
    files: dict[str, dict[str, str]] = {}
    for key in ("params", "weights"):
        table = camp.get(key, {})
        if not isinstance(table, dict) or not all(isinstance(v, str) for v in table.values()):
            raise InputError(f"{source} [campaign].{key}: must map controller names to files")
        resolved = {}
        for name, value in table.items():
            path = Path(value) if Path(value).is_absolute() else base_dir / value
            if not path.is_file():
                raise InputError(f"{source} [campaign].{key}.{name}: file {value} not found")
            resolved[name] = str(path.resolve())
        files[key] = resolved
    disp = data.get("dispersions", {})
    if not isinstance(disp, dict):
        raise InputError(f"{source}: [dispersions] must be a table")
    faults_raw = data.get("faults", [])
    if not isinstance(faults_raw, list):
        raise InputError(f"{source}: faults must be [[faults]] tables")
    faults = tuple(
        parse_fault(f, f"{source} [[faults]] #{i + 1}") for i, f in enumerate(faults_raw)
    )
    scenario = camp["scenario"]
    if not Path(scenario).is_absolute() and (base_dir / scenario).is_file():
        scenario = str((base_dir / scenario).resolve())
    return CampaignSpec(
        scenario=scenario, controllers=tuple(controllers), runs=camp["runs"],
        seed=camp.get("seed", 2), dispersions=disp, faults=faults,
        timeout_s=float(camp.get("timeout_s", 900.0)),
        duration_s=float(camp["duration_s"]) if "duration_s" in camp else None,
        params=files["params"], weights=files["weights"], source=source,
    )  # fmt: skip


def load_campaign(path: Path) -> CampaignSpec:
    """Read a campaign TOML file (see the module docstring)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"campaign {path}: cannot read it: {exc}") from None
    return campaign_from_toml(text, str(path), Path(path).resolve().parent)
