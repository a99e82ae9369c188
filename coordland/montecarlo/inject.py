"""A run's draws applied to JSBSim: :class:`CampaignHooks`, the ``RunOptions.hooks`` of a run.

Where each dispersion and fault acts (all in JSBSim except the sensor models):

* before the trim (``prepare``): initial altitude, airspeed and along-track position (the
  ``ic/`` properties; the position moves along the lane, + farther out), gross weight (the fuel
  of ``propulsion/tank[0]``, frozen for the run by systems/constant_mass.xml) and CG station
  (the tank's station is moved so that ``inertia/cg-x-in`` moves by the drawn shift: the
  CG's response to the tank station is measured by two ``run_ic`` probes, so no factor is
  assumed; probing leaves the run identical to one without it);
* after the trim (``after_trim``): steady wind, Milspec turbulence, actuator lag and rate
  (``fcs/elevator/lag-rad_sec`` ... in systems/actuators.xml; the allocator keeps the nominal
  rates: the controller does not know its actuator degraded);
* at the controller steps (``step``): the 1-cosine gust (JSBSim's ``atmosphere/cosine-gust/``,
  local frame) and the faults, announced on ``/log`` and ``/V/fault``:
  ``elevator_stuck`` / ``tvc_stuck`` set ``fcs/<actuator>/malfunction/fail_stuck`` (the
  actuator holds its position), ``elevator_hardover`` sets ``fail_hardover`` (to its limit),
  ``engine_out`` cuts engine ``i`` off (``propulsion/active_engine`` = i,
  ``propulsion/cutoff_cmd`` = 1);
* in the observation (``sense``): white noise and bias on the alpha, gamma, hdot and height
  the controller measures, and the ``sensor_bias`` fault. The JSBSim-native baseline autoland
  reads JSBSim's own properties, so sensor dispersions and ``sensor_bias`` do not reach it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from coordland import geo
from coordland.errors import InputError
from coordland.log import schemas
from coordland.montecarlo.draws import FaultDraw, RunDraw

if TYPE_CHECKING:
    from coordland.controllers.base import Observation
    from coordland.log.background import LogWriter
    from coordland.vehicle import Vehicle

KTS_TO_FPS = 6076.11549 / 3600.0
MILSPEC = 3.0  # atmosphere/turb-type: 3 = Milspec Dryden (JSBSim FGWinds)
GUST_FRAME_LOCAL = 3.0  # atmosphere/cosine-gust/frame: 1 body, 2 wind, 3 local (NED)
TANK = "propulsion/tank[0]"
CG_PROBE_IN = 100.0  # tank station step of the CG probe, inches
FAULT_PROPERTY = {
    "elevator_stuck": "fcs/elevator/actuator/malfunction/fail_stuck",
    "elevator_hardover": "fcs/elevator/actuator/malfunction/fail_hardover",
    "tvc_stuck": "fcs/tvc/actuator/malfunction/fail_stuck",
    "engine_out": "propulsion/cutoff_cmd",
    "sensor_bias": "",
}
POSITION_PROPERTY = {"elevator": "fcs/elevator-pos-deg", "tvc": "fcs/tvc-pos-deg"}
SENSOR_FIELDS = (
    ("alpha", "alpha_deg"),
    ("gamma", "gamma_deg"),
    ("hdot", "hdot_fps"),
    ("h", "h_agl_ft"),
)
_NOISE_KEYS = {"alpha": ("alpha_noise_deg", "alpha_bias_deg"), "gamma": ("gamma_noise_deg", "gamma_bias_deg"),
               "hdot": ("hdot_noise_fps", "hdot_bias_fps"), "h": ("h_noise_ft", "h_bias_ft")}  # fmt: skip


def wind_ned_fps(speed_kts: float, from_deg: float) -> tuple[float, float]:
    """North and east components of a wind blowing *from* ``from_deg`` (JSBSim's wind vector
    points where the air goes)."""
    speed = speed_kts * KTS_TO_FPS
    to = math.radians(from_deg + 180.0)
    return speed * math.cos(to), speed * math.sin(to)


def atmosphere(values: dict[str, float]) -> tuple[tuple[str, float], ...]:
    """JSBSim properties of a run's steady wind and Milspec turbulence."""
    north, east = wind_ned_fps(values["wind_kts"], values["wind_from_deg"])
    props = [("atmosphere/wind-north-fps", north), ("atmosphere/wind-east-fps", east)]
    severity = values["turbulence_severity"]
    if severity > 0:
        props += [
            ("atmosphere/turb-type", MILSPEC),
            ("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps",
             values["turbulence_wind_kts"] * KTS_TO_FPS),
            ("atmosphere/turbulence/milspec/severity", float(severity)),
        ]  # fmt: skip
    return tuple(props)


class CampaignHooks:
    """The :class:`coordland.hooks.RunHooks` of one run (see the module docstring)."""

    def __init__(self, draw: RunDraw, vehicles: Sequence[str], lane_headings_deg: Sequence[float]):
        self.draw = draw
        self.names = tuple(vehicles)
        self.headings = tuple(lane_headings_deg)
        self.pending: list[FaultDraw] = sorted(
            draw.faults, key=lambda f: (f.t_s, self.names.index(f.spec.vehicle))
        )
        self.gust_done = not (draw.values["gust_kts"] or draw.values["gust_vertical_kts"])
        self.sensor_bias: list[dict[str, float]] = [
            dict.fromkeys(_NOISE_KEYS, 0.0) for _ in self.names
        ]
        self.noise: list[np.random.Generator] = [
            np.random.default_rng(draw.noise_seed(i)) for i in range(len(self.names))
        ]
        self.sensing = [self._has_sensor_model(i) for i in range(len(self.names))]

    def _vehicle_values(self, index: int) -> dict[str, float]:
        return self.draw.vehicles[self.names[index]]

    def _has_sensor_model(self, index: int) -> bool:
        v = self._vehicle_values(index)
        return any(v[k] != 0.0 for pair in _NOISE_KEYS.values() for k in pair) or any(
            f.spec.kind == "sensor_bias" and f.spec.vehicle == self.names[index]
            for f in self.draw.faults
        )

    # --- before the trim ----------------------------------------------------------------------
    def prepare(self, index: int, fdm: Any) -> None:
        v = self._vehicle_values(index)
        if v["along_track_offset_m"]:
            lat, lon = geo.lane_offset(fdm["ic/lat-geod-deg"], fdm["ic/long-gc-deg"], self.headings[index], 0.0,
                                       -v["along_track_offset_m"])  # fmt: skip
            fdm["ic/lat-geod-deg"] = lat
            fdm["ic/long-gc-deg"] = lon
        if v["altitude_offset_ft"]:
            fdm["ic/h-agl-ft"] = fdm["ic/h-agl-ft"] + v["altitude_offset_ft"]
        if v["speed_offset_kts"]:
            fdm["ic/vc-kts"] = fdm["ic/vc-kts"] + v["speed_offset_kts"]
        if v["gross_weight_delta_lbs"] or v["cg_x_delta_in"]:
            self._mass(fdm, v["gross_weight_delta_lbs"], v["cg_x_delta_in"])

    def _mass(self, fdm: Any, dw_lbs: float, dcg_in: float) -> None:
        pm = fdm.get_property_manager()
        if not pm.hasNode(f"{TANK}/contents-lbs"):
            raise InputError("gross weight / CG dispersion: the aircraft has no propulsion/tank[0]")
        contents = fdm[f"{TANK}/contents-lbs"] + dw_lbs
        if contents < 1.0:
            raise InputError(
                f"gross_weight_delta_lbs {dw_lbs:g}: leaves {contents:g} lbs of fuel in the tank"
            )
        fdm[f"{TANK}/contents-lbs"] = contents
        if dcg_in:
            x0 = fdm[f"{TANK}/x-position"]
            fdm.run_ic()
            cg0 = fdm["inertia/cg-x-in"]
            fdm[f"{TANK}/x-position"] = x0 + CG_PROBE_IN
            fdm.run_ic()
            slope = (fdm["inertia/cg-x-in"] - cg0) / CG_PROBE_IN
            if not slope > 0:
                raise InputError("cg_x_delta_in: moving the tank does not move the CG")
            fdm[f"{TANK}/x-position"] = x0 + dcg_in / slope

    # --- after the trim -----------------------------------------------------------------------
    def after_trim(self, index: int, vehicle: Vehicle) -> None:
        for name, value in atmosphere(self.draw.values):
            vehicle.set_existing(name, value)
        v = self._vehicle_values(index)
        for act in ("elevator", "tvc"):
            lag, rate = v[f"{act}_lag_factor"], v[f"{act}_rate_factor"]
            if lag != 1.0:
                prop = f"fcs/{act}/lag-rad_sec"
                vehicle.set_existing(prop, vehicle.fdm[prop] / lag)  # time constant x lag
            if rate != 1.0:
                prop = f"fcs/{act}/rate-limit-dps"
                vehicle.set_existing(prop, vehicle.fdm[prop] * rate)

    # --- timed events -------------------------------------------------------------------------
    def step(self, t_s: float, vehicles: Sequence[Vehicle], log: LogWriter) -> None:
        if not self.gust_done and t_s >= self.draw.values["gust_start_s"]:
            self.gust_done = True
            self._gust(t_s, vehicles, log)
        while self.pending and t_s >= self.pending[0].t_s:
            fault = self.pending.pop(0)
            self._inject(fault, t_s, vehicles[self.names.index(fault.spec.vehicle)], log)

    def _gust(self, t_s: float, vehicles: Sequence[Vehicle], log: LogWriter) -> None:
        d = self.draw.values
        from_deg = d["gust_from_deg"] if math.isfinite(d["gust_from_deg"]) else d["wind_from_deg"]
        north, east = wind_ned_fps(d["gust_kts"], from_deg)
        down = d["gust_vertical_kts"] * KTS_TO_FPS
        magnitude = math.sqrt(north**2 + east**2 + down**2)
        half = d["gust_length_s"] / 2.0
        for veh in vehicles:
            g = "atmosphere/cosine-gust/"
            for name, value in (("frame", GUST_FRAME_LOCAL), ("startup-duration-sec", half),
                                ("steady-duration-sec", 0.0), ("end-duration-sec", half),
                                ("magnitude-ft_sec", magnitude), ("X-velocity-ft_sec", north),
                                ("Y-velocity-ft_sec", east), ("Z-velocity-ft_sec", down),
                                ("start", 1.0)):  # fmt: skip
                veh.set_existing(g + name, value)
        log.event(t_s, "INFO", f"gust: 1-cosine, {d['gust_kts']:.1f} kt from {from_deg:.0f} deg, "
                  f"{d['gust_vertical_kts']:+.1f} kt vertical, {d['gust_length_s']:g} s")  # fmt: skip

    def _inject(self, fault: FaultDraw, t_s: float, vehicle: Vehicle, log: LogWriter) -> None:
        spec = fault.spec
        prop = FAULT_PROPERTY[spec.kind]
        value = 1.0
        position = math.nan
        if spec.kind == "engine_out":
            if spec.engine >= vehicle.info.n_engines:
                raise InputError(
                    f"engine_out engine {spec.engine}: {vehicle.name} has {vehicle.info.n_engines} engines"
                )
            vehicle.set_existing("propulsion/active_engine", float(spec.engine))
            vehicle.set_existing(prop, 1.0)
            vehicle.set_existing("propulsion/active_engine", -1.0)
        elif spec.kind == "sensor_bias":
            value = spec.bias
            self.sensor_bias[self.names.index(vehicle.name)][spec.sensor] += spec.bias
        else:
            position = vehicle.fdm[POSITION_PROPERTY[spec.kind.split("_")[0]]]
            vehicle.set_existing(prop, 1.0)
        text = f"fault: {fault.label}" + (
            f" (held at {position:.2f} deg)" if spec.kind.endswith("stuck") else ""
        )
        log.event(t_s, "WARNING", text, vehicle.name)
        log.message(
            f"/{vehicle.name}/fault", t_s,
            {"t_s": t_s, "kind": spec.kind, "description": fault.label, "property": prop, "value": value,
             "position_deg": position},
            "coordland.Fault", schemas.FAULT,
        )  # fmt: skip

    # --- sensors ------------------------------------------------------------------------------
    def sense(self, index: int, observation: Observation) -> Observation:
        if not self.sensing[index]:
            return observation
        v = self._vehicle_values(index)
        noise = self.noise[index].standard_normal(len(SENSOR_FIELDS))  # one draw per step, always
        changes = {}
        for (sensor, field_name), n in zip(SENSOR_FIELDS, noise, strict=True):
            sd_key, bias_key = _NOISE_KEYS[sensor]
            delta = v[bias_key] + v[sd_key] * float(n) + self.sensor_bias[index][sensor]
            if delta:
                changes[field_name] = getattr(observation, field_name) + delta
        return replace(observation, **changes) if changes else observation
