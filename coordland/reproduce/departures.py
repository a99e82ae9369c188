"""Every departure of this testbed from the paper, named once, cited next to the claims it touches.

Keep this list current when the controllers, the guidance or the metrics change: the report
prints it verbatim (docs/reproduction.md is a report of this list too).
"""

from __future__ import annotations

DEPARTURES: dict[str, str] = {
    "D1": "Scenario. Three JSBSim 6-DOF Citation-class jets (aircraft/ce500tvc, elevator plus a "
    "TVC nozzle) start 12 km out at 1200, 1800 and 2400 ft and land on parallel runways "
    "(scripts/three_ship.toml). The paper does not name its vehicle, its initial conditions, "
    "its communication graph or its landing geometry.",
    "D2": "Guidance and flare law. The references γ_d, α_d, ḣ_d and the speed command come from "
    "coordland's consensus layer (docs/coordination.md: altitude, speed and timing agreement "
    "over an all-to-all graph at 10 Hz, then a glide slope and an exponential flare). The "
    'paper gives no guidance or flare law; its "desired value of γ is approximately zero" '
    "(level consensus segment) is one phase of ours.",
    "D3": "Augmentation. The fuzzy and R-MNC maps fly inside a loop the paper does not have "
    "(controllers/error_map.py MapLoop: trim elevator, output gains 0.4 (δe) and 1.0 (δT), "
    "pitch damper 0.3 deg per deg/s, slow integral of the ḣ error, α_d low-passed); the bare "
    "map drove the short period unstable on this aircraft. Speed is held by the JSBSim "
    "autothrottle for every controller; lateral control by a JSBSim lateral hold.",
    "D4": "SMC reading. Eq. 19's s ṡ = -ε s tanh(s - δ) is read as ṡ = -ε tanh(s/δ) (a boundary "
    "layer of width δ) and the three surfaces of Eq. 18 as a cascade ḣ → γ → α → pitching "
    "moment, whose demand the allocator splits between elevator and TVC (docs/controllers.md).",
    "D5": 'Table 2 reading. X_ḣ\'s "m" read as m/s; SSE ≤ 0.02 relative to the step; PO ≤ 10 %; '
    "deviations over the steady-descent window (glide-path capture to flare); step metrics "
    "of the tracking errors; touchdown criteria (sink ≤ 6 ft/s, 60-823 m past the threshold, "
    "≤ 10 m off the centreline) added as constraints (docs/metrics.md, docs/tuning.md).",
    "D6": "Table 3 reading. M_p = 0.06 read as the per-variable mutation probability and "
    "P_m = 0.10 as the per-offspring one; SBX crossover probability 0.9 (not given); I_max "
    "counts the initial generation; J1 and J2 summed over the three vehicles (docs/tuning.md).",
    "D7": "Budget. NSGA-II ran the population × generations of the budget, not 70 × 1000; the "
    "teacher flights, epochs and Monte Carlo runs are this project's choice (the paper gives "
    "none). The member flown is the feasible front member with the lowest J1 + J2 (the paper "
    "does not say which member it flew).",
    "D8": "R-MNC. The network is trained offline by Levenberg-Marquardt on whole teacher flights "
    "(held-out flights test it) and then flies alone (`rmnc`); the mimetic mode of Fig. 2 "
    "(`rmnc-mimetic`: teacher in command until the network's error stays under 2 % for 10 s) "
    "is flown and reported too, but the claims are judged on the network flying alone. "
    "12 hidden rough neurons with averaged upper/lower outputs (the paper gives no size).",
    "D9": 'Claim readings. (a) "oscillation" is the oscillation index of measures.py (RMS '
    'about a 2-s moving average); (b) "load factor lower" is the peak airborne |n_z - 1|; '
    '(d) "γ lower" is a lower mean |γ| over the airborne flight; (e) "adaptability" is the '
    "share landed inside the criteria under moderate turbulence and a stuck TVC nozzle, then "
    "the rise of the altitude-tracking error from calm. The conditions are this project's "
    "(the paper names none).",
}

#: Which departures bear on which claim.
CLAIM_DEPARTURES: dict[str, tuple[str, ...]] = {
    "a": ("D1", "D2", "D3", "D4", "D7", "D8", "D9"),
    "b": ("D1", "D2", "D3", "D4", "D7", "D8", "D9"),
    "c": ("D1", "D3", "D4", "D6", "D7", "D8"),
    "d": ("D1", "D2", "D3", "D4", "D7", "D9"),
    "e": ("D1", "D2", "D3", "D4", "D7", "D8", "D9"),
}
