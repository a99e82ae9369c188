"""The coordinated flare: each vehicle flares onto a height profile that ends at the team's
touchdown time.

The own flare of systems/autoland.xml is a rate law, ``hdot_cmd = -h/tau + hdot_td``: the time
it takes to reach the ground integrates every tracking error, and its tail (the last few feet at
1.5-2 ft/s) is where a gust or a balloon moves the touchdown by seconds. In 10 Monte Carlo runs
with wind up to 15 kt and Milspec severity 3 the touchdown spread of the SMC team reached 2.5 s,
all of it made in the flare (the three crossed the threshold within 0.3 s and touched down
140 m apart).

The coordinated flare is a height reference indexed by time to go, ``s = T_td - t``, where T_td
is the touchdown time the team agreed (coordland.coordination: the mean of the vehicles'
predictions, latched by the first vehicle to flare and adopted by the others):

    H(s)    = |c| tau (e^(s/tau) - 1)        s >= 0  (the exponential flare with bias c, run
    Hdot(s) = -|c| e^(s/tau)                          backwards from the ground)
    H(s)    = |c| s,  Hdot = -|c|           s < 0   (past T_td: keep sinking at |c|)

with c the touchdown sink (``flare_sink_td_fps``). The nominal time constant
tau = h_f / (V_x tan(gamma_gs) - |c|) makes Hdot continuous with the glide path at the flare
height h_f (the same tau as systems/autoland.xml); at its flare entry each vehicle gets the
tau that puts its present height on the profile at its present time to go
(:func:`profile_tau_s`, within half to twice the nominal), so an early or late arrival at
the flare height is absorbed by a gentler or steeper flare, not left to the feedback. The
command is

    hdot_cmd = clamp(Hdot(s - L) + k (H(s) - h),  -(sink_max + h/tau),  0)

where the lead L (``flare_lead_s``) asks for the profile's sink rate that long ahead, because
every controller's sink rate lags its command by about that much as the command falls;

so a height error becomes a sink-rate correction instead of a touchdown-time error; the upper
clamp never asks for a climb (a vehicle early at the flare height holds it), the lower one
bounds the catch-up sink near the ground to ``flare_max_sink_fps``. All heights are of the main
gear above the runway (ap/runway/gear-height-ft).
"""

from __future__ import annotations

import math

#: e^(s/tau) is evaluated for s/tau up to this; beyond it the reference is far above the
#: vehicle and the upper clamp (level flight) holds anyway.
_MAX_EXPONENT = 20.0


def flare_tau_s(
    flare_height_ft: float, along_speed_fps: float, tan_gs: float, sink_td_fps: float
) -> float:
    """The flare time constant: Hdot continuous with the glide path at the flare height."""
    return flare_height_ft / max(1.0, along_speed_fps * tan_gs - sink_td_fps)


def flare_duration_s(flare_height_ft: float, tau_s: float, sink_td_fps: float) -> float:
    """Time from the flare height to the ground on the nominal profile: H(T) = h_f."""
    return tau_s * math.log1p(flare_height_ft / (sink_td_fps * tau_s))


def flare_reference(s: float, tau_s: float, sink_td_fps: float) -> tuple[float, float]:
    """(H, Hdot) of the profile at time to go s (ft, ft/s); sink_td_fps > 0."""
    if s < 0.0:
        return sink_td_fps * s, -sink_td_fps
    e = math.exp(min(s / tau_s, _MAX_EXPONENT))
    return sink_td_fps * tau_s * (e - 1.0), -sink_td_fps * e


def flare_hdot_cmd(
    t_s: float,
    t_td_s: float,
    gear_h_ft: float,
    tau_s: float,
    sink_td_fps: float,
    k_h_per_s: float,
    max_sink_fps: float,
    lead_s: float = 0.0,
    entry_t_s: float = -math.inf,
    lead_ramp_s: float = 0.0,
) -> float:
    """The altitude-rate command of the coordinated flare at time t (see the module doc)."""
    return flare_command(
        t_s, t_td_s, gear_h_ft, tau_s, sink_td_fps, k_h_per_s, max_sink_fps, lead_s,
        entry_t_s, lead_ramp_s,
    )[0]  # fmt: skip


def flare_command(
    t_s: float,
    t_td_s: float,
    gear_h_ft: float,
    tau_s: float,
    sink_td_fps: float,
    k_h_per_s: float,
    max_sink_fps: float,
    lead_s: float = 0.0,
    entry_t_s: float = -math.inf,
    lead_ramp_s: float = 0.0,
) -> tuple[float, float]:
    """(altitude-rate command, height reference H(s)) of the coordinated flare at time t: the
    command of :func:`flare_hdot_cmd` and the reference it was formed from (logged as
    ``h_ref_ft``), computed once."""
    s = t_td_s - t_s
    if lead_ramp_s > 0.0:  # the lead fades in from the flare entry
        lead_s *= min(1.0, max(0.0, (t_s - entry_t_s) / lead_ramp_s))
    h_ref = flare_reference(s, tau_s, sink_td_fps)[0]
    hdot_ref = flare_reference(s - lead_s, tau_s, sink_td_fps)[1]
    h = max(0.0, gear_h_ft)
    cmd = hdot_ref + k_h_per_s * (h_ref - h)
    return max(-(max_sink_fps + h / tau_s), min(0.0, cmd)), h_ref


def profile_tau_s(
    h_ft: float, s: float, sink_td_fps: float, tau_min_s: float, tau_max_s: float
) -> float:
    """The time constant of the profile through height h at time to go s:
    |c| tau (e^(s/tau) - 1) = h, solved by bisection (the left side falls with tau, from
    infinity to |c| s), clamped to [tau_min, tau_max]. A vehicle that reaches the flare height
    early gets a longer, gentler flare and a late one a shorter one, so each starts its flare
    on its own profile and all end at the same time."""
    if s <= 0.0 or sink_td_fps * s >= h_ft:  # cannot make it by then even at the bias sink
        return tau_min_s if s <= 0.0 else tau_max_s

    def height(tau: float) -> float:
        return sink_td_fps * tau * math.expm1(min(s / tau, _MAX_EXPONENT))

    lo, hi = tau_min_s, tau_max_s
    if height(lo) <= h_ft:
        return lo
    if height(hi) >= h_ft:
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if height(mid) > h_ft:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def predicted_touchdown_s(
    t_s: float,
    gear_h_ft: float,
    along_speed_fps: float,
    tan_gs: float,
    flare_height_ft: float,
    sink_td_fps: float,
) -> float:
    """When this vehicle would touch down on the nominal profile: the glide path down to the
    flare height at its present along-track speed, then the flare."""
    descent_fps = max(1.0, along_speed_fps * tan_gs)
    tau = flare_tau_s(flare_height_ft, along_speed_fps, tan_gs, sink_td_fps)
    to_flare = max(0.0, gear_h_ft - flare_height_ft) / descent_fps
    return t_s + to_flare + flare_duration_s(flare_height_ft, tau, sink_td_fps)
