"""The field lists of the per-vehicle log messages: the contract between the runner, the MCAP
writer, the reader, the metrics and Foxglove users. Units in the names (JSBSim units: ft, fps,
deg, kts, lbs, psf; runway frame in metres)."""

from __future__ import annotations

# /V/state, at the controller rate. bool fields are JSON booleans, the rest JSON numbers.
STATE_FIELDS: dict[str, type] = {
    "t_s": float,  # simulated time
    "h_agl_ft": float,
    "h_sl_ft": float,
    "hdot_fps": float,
    "alpha_deg": float,
    "beta_deg": float,
    "gamma_deg": float,
    "theta_deg": float,
    "phi_deg": float,
    "psi_deg": float,
    "q_dps": float,
    "vc_kts": float,
    "vt_fps": float,
    "nz_g": float,
    "qbar_psf": float,
    "elevator_deg": float,  # actuator position
    "tvc_deg": float,  # actuator position (nozzle pitch angle)
    "throttle_norm": float,
    "thrust_lbs": float,  # sum over engines
    "wow": bool,  # any gear on ground
    "x_m": float,  # along the lane from its threshold, + past it
    "y_m": float,  # from the lane centreline, + right
    "lat_deg": float,
    "lon_deg": float,
    # references the longitudinal loop was given at this step
    "h_ref_ft": float,  # altitude reference (glide slope, consensus altitude or flare law), AGL
    "hdot_cmd_fps": float,
    "gamma_d_deg": float,
    "alpha_d_deg": float,
    "speed_cmd_kts": float,
    "flare": bool,
}

# /V/command, at the controller rate: what the controller asked for and what was applied.
COMMAND_FIELDS: dict[str, type] = {
    "t_s": float,
    "baseline": bool,  # True: the JSBSim-native autoland drove the pitch actuators
    "elevator_req_deg": float,  # controller request (NaN-free: equals applied under baseline)
    "tvc_req_deg": float,
    "elevator_cmd_deg": float,  # after allocation, sent to the actuator
    "tvc_cmd_deg": float,
    "v_demand": float,  # allocator's demanded virtual command (pitching-moment coefficient)
    "v_achieved": float,
    "active_limits": str,  # e.g. "" or "elevator_max,tvc_rate"
}

# /V/touchdown, once, captured at the FDM rate on the first step with weight on wheels.
TOUCHDOWN_FIELDS: dict[str, type] = {
    "t_s": float,
    "sink_rate_fps": float,  # -hdot at the contact step (positive down)
    "x_m": float,
    "y_m": float,
    "vc_kts": float,
    "theta_deg": float,
    "nz_g": float,
}

# /V/fault, once per fault, when a Monte Carlo fault is injected (coordland.montecarlo.inject).
FAULT_FIELDS: dict[str, type] = {
    "t_s": float,
    "kind": str,  # elevator_stuck, elevator_hardover, tvc_stuck, engine_out, sensor_bias
    "description": str,  # e.g. "elevator_stuck @ 60 s"
    "property": str,  # the JSBSim property set ("" for sensor_bias: applied to the observation)
    "value": float,  # the value it was set to (sensor_bias: the bias)
    "position_deg": float,  # the actuator position when it failed (NaN for other kinds)
}
