"""Every JSBSim property name that Python reads or writes, in one place.

A test (tests/sim/test_props.py) loads the aircraft and checks that each name exists, because
JSBSim silently creates a misspelled property on write and returns 0.0 for it on read.
Units follow JSBSim: ft, fps, deg, rad, kts, lbs, psf, norm (0..1 or -1..1).
"""

from __future__ import annotations

# --- read: vehicle state -------------------------------------------------------------------
H_AGL_FT = "position/h-agl-ft"
H_SL_FT = "position/h-sl-ft"
LAT_DEG = "position/lat-geod-deg"
LON_DEG = "position/long-gc-deg"
HDOT_FPS = "velocities/h-dot-fps"
VC_KTS = "velocities/vc-kts"
VT_FPS = "velocities/vt-fps"
VG_FPS = "velocities/vg-fps"
ALPHA_DEG = "aero/alpha-deg"
BETA_DEG = "aero/beta-deg"
GAMMA_DEG = "flight-path/gamma-deg"
THETA_DEG = "attitude/theta-deg"
PHI_DEG = "attitude/phi-deg"
PSI_DEG = "attitude/psi-deg"
P_RAD_SEC = "velocities/p-rad_sec"
Q_RAD_SEC = "velocities/q-rad_sec"
R_RAD_SEC = "velocities/r-rad_sec"
NZ_G = "accelerations/Nz"
QBAR_PSF = "aero/qbar-psf"
WOW = "gear/wow"
SIM_TIME_S = "simulation/sim-time-sec"
SIM_DT_S = "simulation/dt"

# --- read: actuator positions (outputs of the actuator components in systems/) -------------
ELEVATOR_POS_DEG = "fcs/elevator-pos-deg"
TVC_POS_DEG = "fcs/tvc-pos-deg"
THROTTLE_POS_NORM = "fcs/throttle-pos-norm"


def thrust_lbs(engine: int) -> str:
    return f"propulsion/engine[{engine}]/thrust-lbs"


# --- read: runway-relative position computed in systems/ (single source of the geometry) ---
ALONG_TRACK_M = "ap/runway/along-track-m"  # along the lane from its threshold, + past it
CROSS_TRACK_M = "ap/runway/cross-track-m"  # from the lane centreline, + to the right
GEAR_HEIGHT_FT = "ap/runway/gear-height-ft"  # main-gear contact points above the runway
ALONG_SPEED_FPS = "ap/runway/along-speed-fps"  # ground speed along the lane

# --- write: runway / lane definition (set per vehicle from the scenario) --------------------
RWY_LAT_DEG = "ap/runway/threshold-lat-deg"
RWY_LON_DEG = "ap/runway/threshold-lon-deg"
RWY_HDG_DEG = "ap/runway/heading-deg"
RWY_ELEV_FT = "ap/runway/elevation-ft"

# --- write: mode and command interface ------------------------------------------------------
AUTOLAND_ENGAGE = "ap/autoland-engage"  # 1: autothrottle, lateral hold and autoland active
PITCH_MODE = "ap/pitch-mode"  # 0: JSBSim baseline drives the pitch actuators; 1: external
EXT_ELEVATOR_CMD_DEG = "fcs/ext/elevator-cmd-deg"  # used when pitch-mode = 1
EXT_TVC_CMD_DEG = "fcs/ext/tvc-cmd-deg"  # used when pitch-mode = 1
SPEED_CMD_KTS = "ap/speed-cmd-kts"  # autothrottle target, calibrated airspeed
THROTTLE_MODE = "ap/throttle-mode"  # 0: autothrottle / pilot throttle; 1: external
EXT_THROTTLE_CMD_NORM = "fcs/ext/throttle-cmd-norm"  # both throttles when throttle-mode = 1
THROTTLE_TRIM_NORM = "fcs/throttle-cmd-norm[0]"  # engine 0's trimmed (pilot) throttle
HDOT_SOURCE = "ap/hdot-source"  # 0: internal glide-slope guidance; 1: external ap/ext/...
#   outside the flare; 2: external everywhere (the coordinated flare, coordland/flare.py)
EXT_HDOT_CMD_FPS = "ap/ext/hdot-cmd-fps"

# --- read: guidance outputs of the baseline autoland ----------------------------------------
HDOT_CMD_FPS = "ap/hdot-cmd-fps"
GS_H_FT = "ap/glideslope-h-ft"
FLARE_ACTIVE = "ap/flare-active"
FLARE_HEIGHT_FT = "ap/flare/height-ft"
