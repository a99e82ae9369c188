"""Every departure of this testbed from the paper, named once, cited next to the claims it touches.

:func:`departures` writes the list from the files actually flown (the tuned fuzzy and SMC
parameter files: their map gains, augmentation and untuned SMC settings), so the report cannot
describe another loop than the one it measured. Keep the wording current when the
controllers, the guidance or the metrics change (docs/controllers.md, docs/coordination.md,
docs/metrics.md, docs/tuning.md are the sources; docs/reproduction.md prints the list).
"""

from __future__ import annotations

from pathlib import Path

#: Which departures bear on which claim.
CLAIM_DEPARTURES: dict[str, tuple[str, ...]] = {
    "a": ("D1", "D2", "D3", "D4", "D7", "D8", "D9"),
    "b": ("D1", "D2", "D3", "D4", "D7", "D8", "D9"),
    "c": ("D1", "D3", "D4", "D6", "D7", "D8", "D10"),
    "d": ("D1", "D2", "D3", "D4", "D7", "D9"),
    "e": ("D1", "D2", "D3", "D4", "D7", "D8", "D9"),
}


def _g(x: float) -> str:
    return f"{x:.3g}"


def _fuzzy_loop(fuzzy: Path | None) -> str:
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH
    from coordland.controllers.fuzzy.spec import FuzzySpec

    spec = FuzzySpec.load(fuzzy or DEFAULT_SPEC_PATH)
    a = spec.augmentation
    gin = ", ".join(_g(v) for v in spec.scaling.input_gain)
    gout = ", ".join(_g(v) for v in spec.scaling.output_gain)
    parts = []
    if a is not None and "damper" in a.enabled:
        parts.append(f"pitch-rate damper δe += {_g(a.kq_deg_per_dps)}·q (deg per deg/s, "
                     f"share bounded to ±{_g(a.damper_limit_deg)}°)")  # fmt: skip
    if a is not None and "integral" in a.enabled:
        parts.append(f"slow integral δe += {_g(a.ki_deg_per_ft)}·∫e_ḣ dt (deg/ft, bounded to "
                     f"±{_g(a.integral_limit_deg)}°)")  # fmt: skip
    if a is not None and "alpha_filter" in a.enabled:
        parts.append(f"α reference filter (α_d = α low-passed, τ = {_g(a.alpha_tau_s)} s, "
                     "instead of the trim α)")  # fmt: skip
    if a is not None and "lift" in a.enabled:
        parts.append(f"lift hold (α_d offset by {_g(a.lift_gain)}·(α_trim − α_0)(q̄_ref/q̄ − 1), "
                     f"q̄_ref = q̄ low-passed, τ = {_g(a.lift_tau_s)} s, bounded to "
                     f"±{_g(a.lift_limit_deg)}°)")  # fmt: skip
    helpers = "; ".join(parts) if parts else "none (the map alone)"
    return (f"map input gains (e_α, e_γ, e_ḣ) = ({gin}), output gains (δT, δe) = ({gout}); "
            f"augmentation: {helpers}")  # fmt: skip


def _smc_fixed(smc: Path | None) -> str:
    from coordland.controllers.smc.controller import DEFAULT_PARAMS, load_smc_params

    p = load_smc_params(smc or DEFAULT_PARAMS)
    return (f"speed surface δ_V = {_g(p.speed_delta_kts)} kt, ε_V = {_g(p.speed_epsilon_fps2)} ft/s², "
            f"drag observer τ = {_g(p.drag_tau_s)} s, bounds α_c {_g(p.alpha_min_deg)}…"
            f"{_g(p.alpha_max_deg)}°, |ḧ_c| ≤ {_g(p.hddot_max_fps2)} ft/s², |γ_c| ≤ "
            f"{_g(p.gamma_max_abs_deg)}°"
            + (f"; in the flare the SMC's flare loop (`flare_gamma_direct`): γ_c = "
               f"atan(ḣ_d/V_g) and the γ surface × {_g(p.flare_gamma_gain)} instead of the ḣ surface's integrated "
               "command (Eq. 18's cascade everywhere else)" if p.flare_gamma_direct else ""))  # fmt: skip


def departures(fuzzy: Path | None = None, smc: Path | None = None) -> dict[str, str]:
    """D1-D10 for the loop flown with the fuzzy file ``fuzzy`` and the SMC file ``smc``
    (default: the shipped ones)."""
    return {
        "D1": "Scenario. Three JSBSim 6-DOF Citation-class jets (aircraft/ce500tvc: elevator plus a "
        "TVC nozzle) start 12 km out at 1200, 1800 and 2400 ft and land on parallel runways "
        "(scripts/three_ship.toml). The paper names no vehicle, initial conditions, communication "
        "graph or landing geometry.",
        "D2": "Guidance and flare law. The references γ_d, α_d, ḣ_d and the speed command come from "
        "coordland's consensus layer (docs/coordination.md: altitude agreement, a joint glide-path "
        "capture, speed and timing agreement over the communication graph at 10 Hz) and, below the "
        "flare height, from the coordinated flare (coordland/flare.py: a height profile indexed by "
        "the time to go to the touchdown time the team agreed, flown by every controller, the "
        'baseline included). The paper gives no guidance or flare law; its "desired value of γ is '
        'approximately zero" (the level consensus segment) is one phase of ours. Touchdown time '
        "coordination is judged by the touchdown spread.",
        "D3": "Augmentation of the fuzzy teacher and of the R-MNC (controllers/error_map.py, "
        "docs/controllers.md). The elevator output is an increment on the trimmed elevator; the map "
        "carries its own input normalisation and output gains; helper loops the paper does not have "
        "are named and switchable (`--augmentation`). As flown here: " + _fuzzy_loop(fuzzy) + ". "
        "Their speed is held by the JSBSim autothrottle, lateral control by a JSBSim lateral hold; "
        "on the runway a JSBSim rollout law. Every limit and rate is enforced by the optimal "
        "elevator/TVC allocator (docs/allocation.md), not by the map.",
        "D4": "SMC reading (docs/controllers.md). Eq. 19's s ṡ = −ε s tanh(s − δ) is read as "
        "ṡ = −ε tanh(s/δ) (δ a boundary-layer width); the three surfaces of Eq. 18 as printed (the "
        "ḣ one on ḧ and ḣ) fly the pitching moment M in a cascade ḣ → γ → α (three surfaces, one "
        "moment: the paper's system is not square), the moment demand split between elevator and "
        "TVC by the allocator; F of Eq. 16 is the thrust of a fourth surface on the speed command "
        "(Eq. 17 has no speed error), sent to the engines with the autothrottle off. Not tuned "
        "(not among the paper's nine parameters): " + _smc_fixed(smc) + ".",
        "D5": 'Table 2 reading (docs/metrics.md). X_ḣ\'s "m" read as m/s; deviations over the whole '
        "mission from the first sample to the flare, against h_d = h(t0) + ∫ḣ_d dt (not the "
        "consensus altitude) and θ_d = asin(ḣ_d/V_true) + the phase's trim α (the air-path angle; γ "
        "against γ_d = atan(ḣ_d/V_g), the ground path JSBSim's γ measures); PO, TR and SSE measured on the "
        "coordination manoeuvre (PO beyond the reference's own peak, TR after the reference's, "
        "SSE relative to the step); touchdown criteria (sink ≤ 6 ft/s, 60.96–822.96 m past the "
        "threshold, ≤ 10 m off the centreline) added as constraints (docs/tuning.md).",
        "D6": "Table 3 reading (docs/tuning.md). M_p = 0.06 read as the per-variable mutation "
        "probability and P_m = 0.10 as the per-offspring one; SBX crossover probability 0.9 (not "
        "given); I_max counts the initial generation; J1 and J2 summed over the three vehicles, "
        "airborne part, each evaluation one calm-air flight (seed 2).",
        "D7": "Budget and member. NSGA-II ran the budget's population × generations, not 70 × 1000; "
        "the teacher flights, epochs, screens and Monte Carlo runs are this project's choice (the "
        "paper gives none). The member flown: the feasible front member with the lowest J1 + J2 "
        "(not the knee) that passes a robustness screen (wind 0–15 kt, Milspec severity 3: every "
        "vehicle inside the touchdown criteria and touchdown spread ≤ 1.0 s), the lowest-J1 + J2 "
        "one if none passes (then not shipped). The paper says neither which member it flew nor "
        "that it screened any.",
        "D8": "R-MNC (docs/rmnc.md). Trained offline by Levenberg–Marquardt (Eq. 10) as "
        "`coordland train` trains: on the tuned teacher's logged map inputs and outputs (airborne), "
        "inputs clipped to the teacher's input box, vehicle a2's whole flights held out (early "
        "stopping, in-distribution error), flights in a turbulence never trained on as the "
        "out-of-distribution test; it then flies alone (`rmnc`) inside the same augmentation as its "
        "teacher, clipping its inputs to the same box. The mimetic mode of Fig. 2 (`rmnc-mimetic`: "
        "the teacher in command until the network's error stays under 2 % for 10 s) flies calm "
        "air and is reported, but the claims judge the network alone. Hidden rough neurons with "
        "averaged upper/lower outputs, their number the budget's (the paper gives no size).",
        "D9": 'Claim readings. (a) "oscillation" is the oscillation index of measures.py (RMS about '
        'a centred 2-s moving average, start to flare) of q and of h; (b) "load factor lower" is '
        'the peak airborne |n_z − 1| of a3; (d) "γ lower" is a lower mean |γ| over the airborne '
        'flight; (e) "adaptability" is the share landed inside the criteria under moderate '
        "turbulence and with a2's elevator stuck, else the rise of the altitude-tracking error from "
        "calm, taken over coordland.metrics' Table 2 window, which since issue 8 starts at the first "
        "sample: h − h_ref then holds the consensus manoeuvre, whose tens of feet are the "
        "coordination layer's and common to every controller, so that fallback compares small "
        "differences on a large shared level. The conditions are this project's (the paper names none).",
        "D10": "Fuzzy teacher (docs/fuzzy.md). Seven Gaussian sets per input; the TVC rule base "
        "holds Table 1's ten rules verbatim and completes the rest by index sums; the elevator "
        'rule base (the paper: "similar to Table 1") is this project\'s; NSGA-II tunes the 78 '
        "set centres and widths and the map's input and output gains (the paper tunes the "
        "membership functions; it does not say whether gains are part of them).",
    }


#: The departures for the shipped files (the report uses the files it flew).
DEPARTURES: dict[str, str] = {}


def default_departures() -> dict[str, str]:
    """:func:`departures` of the shipped parameter files (cached in :data:`DEPARTURES`)."""
    if not DEPARTURES:
        DEPARTURES.update(departures())
    return DEPARTURES
