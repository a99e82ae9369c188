"""One JSBSim aircraft of a run: its own FGFDMExec, loaded from its script, placed on its lane.

All property access goes through nodes cached once (see coordland.props); a new FGFDMExec is
made per vehicle per run (loading twice into one segfaults at destruction, see pitfalls.md).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import jsbsim

from coordland import props as P
from coordland.errors import InputError
from coordland.geo import Lane
from coordland.jsbsim_inputs import ScriptFiles, validate_script
from coordland.jsbsim_load import load_script
from coordland.model import VehicleModel, vehicle_model

RAD_TO_DEG = 180.0 / math.pi


@dataclass(frozen=True, slots=True)
class AircraftInfo:
    """Facts read from the aircraft XML (the single source of truth for the vehicle)."""

    name: str
    path: Path
    n_engines: int
    structure_contacts: tuple[int, ...]  # gear/unit indices of STRUCTURE contact points


def read_aircraft_info(files: ScriptFiles) -> AircraftInfo:
    root = ET.parse(files.aircraft).getroot()
    engines = root.findall("propulsion/engine")
    contacts = root.findall("ground_reactions/contact")
    structure = tuple(
        i for i, c in enumerate(contacts) if (c.get("type") or "").upper() == "STRUCTURE"
    )
    return AircraftInfo(files.aircraft_name, files.aircraft, len(engines), structure)


class Vehicle:
    """A loaded, trimmed JSBSim aircraft with cached property nodes."""

    def __init__(
        self,
        name: str,
        script: Path,
        root_dir: Path,
        lane: Lane,
        fdm_dt_s: float,
        jsbsim_seed: int,
        prepare: Callable[[jsbsim.FGFDMExec], None] | None = None,
    ):
        self.name = name
        self.lane = lane
        self.files = validate_script(script, root_dir)
        self.info = read_aircraft_info(self.files)
        fdm = jsbsim.FGFDMExec(str(root_dir), None)
        fdm.set_debug_level(0)
        self.fdm = fdm
        load_script(fdm, name, self.files)  # JSBSim's own exceptions: one line naming the file
        dt = fdm.get_delta_t()
        if abs(dt - fdm_dt_s) > 1e-9:
            raise InputError(
                f"vehicle {name}: script {script.name} runs at dt={dt:g} s, the scenario at {fdm_dt_s:g} s"
            )
        pm = fdm.get_property_manager()
        self._pm = pm
        missing = [p for p in ALL_PROPERTIES if not pm.hasNode(p)]
        missing += [
            P.thrust_lbs(i) for i in range(self.info.n_engines) if not pm.hasNode(P.thrust_lbs(i))
        ]
        if missing:
            raise InputError(
                f"vehicle {name}: aircraft {self.info.name} lacks properties {', '.join(missing)}"
            )
        self._set(P.RWY_LAT_DEG, lane.threshold_lat_deg)
        self._set(P.RWY_LON_DEG, lane.threshold_lon_deg)
        self._set(P.RWY_HDG_DEG, lane.heading_deg)
        self._set(P.RWY_ELEV_FT, lane.elevation_ft)
        fdm["simulation/randomseed"] = jsbsim_seed
        if prepare is not None:  # before the IC is applied: offsets, mass (coordland.hooks)
            prepare(fdm)
        try:
            fdm.run_ic()
            fdm.do_trim(1)
        except jsbsim.BaseError as exc:
            raise InputError(
                f"vehicle {name}: JSBSim could not trim the initial condition of {script.name}: {exc}"
            ) from None
        self.alpha_trim_deg = fdm[P.ALPHA_DEG]
        self.model: VehicleModel = vehicle_model(fdm, name, self.files.aircraft, root_dir)
        n = self._node
        self._state_nodes = tuple(n(p) for p in STATE_PROPS)
        self._thrust_nodes = tuple(n(P.thrust_lbs(i)) for i in range(self.info.n_engines))
        self._wow = n(P.WOW)
        # JSBSim names structural contact points contact/unit[i] (gear/unit[i] are the bogeys)
        self._structure = tuple(n(f"contact/unit[{i}]/WOW") for i in self.info.structure_contacts)
        self._pitch_mode = n(P.PITCH_MODE)
        self._ext_elev = n(P.EXT_ELEVATOR_CMD_DEG)
        self._ext_tvc = n(P.EXT_TVC_CMD_DEG)
        self._ext_hdot = n(P.EXT_HDOT_CMD_FPS)
        self._speed_cmd = n(P.SPEED_CMD_KTS)
        self._throttle_mode = n(P.THROTTLE_MODE)
        self._ext_throttle = n(P.EXT_THROTTLE_CMD_NORM)
        # the trimmed point calibrates the thrust -> throttle map of command_thrust
        self.throttle_trim_norm = n(P.THROTTLE_TRIM_NORM).get_double_value()
        self.thrust_trim_lbs = sum(node.get_double_value() for node in self._thrust_nodes)
        # bound readers of the cached nodes, for the per-step calls (no attribute look-up)
        self._state_getters = tuple(node.get_double_value for node in self._state_nodes)
        self._thrust_getters = tuple(node.get_double_value for node in self._thrust_nodes)
        self._structure_getters = tuple(node.get_double_value for node in self._structure)
        #: ``wow_value() > 0.5`` is :meth:`wow`, without a Python call in between (FDM rate)
        self.wow_value = self._wow.get_double_value

    def _node(self, name: str) -> jsbsim.FGPropertyNode:
        node = self._pm.get_node(name)
        if node is None:
            raise InputError(
                f"vehicle {self.name}: aircraft {self.info.name} has no property {name}"
            )
        return node

    def _set(self, name: str, value: float) -> None:
        self._node(name).set_double_value(float(value))

    def get(self, name: str) -> float:
        """Read a property that exists."""
        return float(self._node(name).get_double_value())

    def set(self, name: str, value: float) -> None:
        """Write a property that exists (a typo would silently create a new one)."""
        if not self._pm.hasNode(name):
            raise KeyError(name)
        self._set(name, value)

    def set_existing(self, name: str, value: float) -> None:
        """set() for user input: a name the model lacks is an InputError, not a new property."""
        if not self._pm.hasNode(name):
            raise InputError(f"vehicle {self.name}: no JSBSim property {name!r} to set")
        if not math.isfinite(value):
            raise InputError(f"vehicle {self.name}: {name} = {value} is not finite")
        self._set(name, value)

    # --- the per-step API --------------------------------------------------------------------
    def step(self) -> bool:
        """One FDM step; False when the script has ended."""
        return bool(self.fdm.run())

    def wow(self) -> bool:
        return self._wow.get_double_value() > 0.5

    def structure_contact(self) -> bool:
        for get in self._structure_getters:
            if get() > 0.5:
                return True
        return False

    def raw_state(self) -> list[float]:
        """The values of STATE_PROPS, then total thrust."""
        values = [get() for get in self._state_getters]
        values.append(sum([get() for get in self._thrust_getters]))
        return values

    def command_guidance(self, hdot_cmd_fps: float, speed_cmd_kts: float) -> None:
        """Vertical and speed commands of the coordination layer (ap/hdot-source = 1)."""
        self._ext_hdot.set_double_value(hdot_cmd_fps)
        self._speed_cmd.set_double_value(speed_cmd_kts)

    def command_pitch(self, elevator_deg: float | None, tvc_deg: float | None) -> None:
        """External pitch commands, or None for the JSBSim-native baseline autoland."""
        if elevator_deg is None or tvc_deg is None:
            self._pitch_mode.set_double_value(0.0)
        else:
            self._pitch_mode.set_double_value(1.0)
            self._ext_elev.set_double_value(elevator_deg)
            self._ext_tvc.set_double_value(tvc_deg)

    def readers(self) -> tuple[tuple[Callable[[], float], ...], ...]:
        """The bound readers :meth:`raw_state` and :meth:`structure_contact` call, in their
        order (state, engines' thrust, structural contacts): for the compiled loop step."""
        return self._state_getters, self._thrust_getters, self._structure_getters

    def pitch_setters(self) -> tuple[Callable[[float], object], ...]:
        """The bound writers :meth:`command_pitch` uses for external commands, in its order
        (``ap/pitch-mode``, elevator, nozzle): for the compiled allocation step."""
        return (
            self._pitch_mode.set_double_value,
            self._ext_elev.set_double_value,
            self._ext_tvc.set_double_value,
        )

    def throttle_setters(self) -> tuple[Callable[[float], object], ...]:
        """The bound writers :meth:`command_thrust` uses (``ap/throttle-mode``, the external
        throttle): for the compiled loop's throttle."""
        return self._throttle_mode.set_double_value, self._ext_throttle.set_double_value

    def command_thrust(self, thrust_lbs: float | None) -> None:
        """A total-thrust command of a controller that commands the engines, or None for the
        autothrottle. The throttle comes from JSBSim's turbine law at steady state, thrust
        growing with the square of the normalised N2 that follows the throttle
        (FGTurbine: T = T_idle + (T_mil - T_idle) N2_norm^2), calibrated at the trimmed point
        with idle thrust neglected: throttle = throttle_trim * sqrt(F / T_trim). The controller
        closes its own loop on what that gives (the map is not exact)."""
        if thrust_lbs is None:
            self._throttle_mode.set_double_value(0.0)
            return
        ratio = max(thrust_lbs, 0.0) / max(self.thrust_trim_lbs, 1.0)
        throttle = min(1.0, self.throttle_trim_norm * math.sqrt(ratio))
        self._throttle_mode.set_double_value(1.0)
        self._ext_throttle.set_double_value(throttle)


FPS_TO_KTS = 3600.0 / 6076.11549  # 1 kt = 1852 m/h = 6076.115 ft/h

#: The properties read every controller step, in this order (see Vehicle.raw_state).
STATE_PROPS: tuple[str, ...] = (
    P.SIM_TIME_S,
    P.H_AGL_FT,
    P.H_SL_FT,
    P.HDOT_FPS,
    P.ALPHA_DEG,
    P.BETA_DEG,
    P.GAMMA_DEG,
    P.THETA_DEG,
    P.PHI_DEG,
    P.PSI_DEG,
    P.Q_RAD_SEC,
    P.VC_KTS,
    P.VT_FPS,
    P.NZ_G,
    P.QBAR_PSF,
    P.ELEVATOR_POS_DEG,
    P.TVC_POS_DEG,
    P.THROTTLE_POS_NORM,
    P.WOW,
    P.ALONG_TRACK_M,
    P.CROSS_TRACK_M,
    P.LAT_DEG,
    P.LON_DEG,
    P.GS_H_FT,
    P.HDOT_CMD_FPS,
    P.SPEED_CMD_KTS,
    P.FLARE_ACTIVE,
    P.VG_FPS,
    P.GEAR_HEIGHT_FT,
    P.ALONG_SPEED_FPS,
)
(
    I_T,
    I_H_AGL,
    I_H_SL,
    I_HDOT,
    I_ALPHA,
    I_BETA,
    I_GAMMA,
    I_THETA,
    I_PHI,
    I_PSI,
    I_Q,
    I_VC,
    I_VT,
    I_NZ,
    I_QBAR,
    I_ELEV,
    I_TVC,
    I_THR,
    I_WOW,
    I_X,
    I_Y,
    I_LAT,
    I_LON,
    I_HREF,
    I_HDOT_CMD,
    I_SPD_CMD,
    I_FLARE,
    I_VG,
    I_GEAR_H,
    I_VX,
    I_THRUST,
) = range(len(STATE_PROPS) + 1)

ALL_PROPERTIES: tuple[str, ...] = tuple(
    getattr(P, k) for k in dir(P) if k.isupper() and isinstance(getattr(P, k), str)
)
