"""What the allocator did to a controller's requests, read from a run log (docs/allocation.md).

* :func:`allocation_changes`: per vehicle, the share of controller steps where the allocated
  pair differs from the request and by how much (the honour mode of the fuzzy and rmnc
  controllers passes a feasible request unchanged; it changes one that leaves a position or a
  rate limit).
* :func:`moment_reallocation`: the counterfactual of allocating the *moment* of each logged
  request optimally instead (weighted least squares with the preferred point at trim elevator
  and nozzle 0, the same limits and rates), open loop on the logged flight: how much elevator
  and nozzle travel that split would have used. It is the figure behind keeping the map's own
  split (docs/allocation.md); the flight itself is not re-flown.

``python -m coordland.controllers.allocation.report RUN.mcap`` prints both.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from coordland.controllers.allocation.allocator import AllocatorConfig, PitchAllocator
from coordland.controllers.allocation.effectiveness import pitch_effectiveness
from coordland.model import VehicleModel

CHANGED_DEG = 1e-9  # a request counts as changed when either deflection moved more than this


def allocation_changes(path: Path) -> dict[str, dict[str, float]]:
    """Per vehicle: controller steps, share changed, mean and max change of each deflection."""
    from coordland.log.reader import read_run, read_topic

    out = {}
    for v in read_run(path).vehicles:
        c = read_topic(path, f"/{v}/command")
        c = c[~c["baseline"].astype(bool)]
        de = (c["elevator_cmd_deg"] - c["elevator_req_deg"]).abs().to_numpy()
        dt = (c["tvc_cmd_deg"] - c["tvc_req_deg"]).abs().to_numpy()
        changed = (de > CHANGED_DEG) | (dt > CHANGED_DEG)
        n = max(len(c), 1)
        out[v] = {
            "steps": float(len(c)),
            "changed_share": float(changed.sum() / n),
            "elevator_change_mean_deg": float(de[changed].mean()) if changed.any() else 0.0,
            "elevator_change_max_deg": float(de.max()) if len(de) else 0.0,
            "tvc_change_mean_deg": float(dt[changed].mean()) if changed.any() else 0.0,
            "tvc_change_max_deg": float(dt.max()) if len(dt) else 0.0,
            "on_a_limit_share": float((c["active_limits"].astype(str) != "").sum() / n),
        }
    return out


def moment_reallocation(
    path: Path, model: VehicleModel, config: AllocatorConfig
) -> dict[str, float]:
    """Team RMS about trim of the honoured split and of the optimal split of the same moments."""
    from coordland.log.reader import read_run, read_topic

    run = read_run(path)
    honoured_e, honoured_t, optimal_e, optimal_t = [], [], [], []
    for v in run.vehicles:
        c = read_topic(path, f"/{v}/command")
        s = read_topic(path, f"/{v}/state")
        frame = c.merge(s[["t_s", "qbar_psf", "thrust_lbs", "tvc_deg"]], on="t_s")
        frame = frame[~frame["baseline"].astype(bool)]
        if frame.empty:
            continue
        trim = float(frame["elevator_cmd_deg"].iloc[0])
        alloc = PitchAllocator(config)
        alloc.reset(trim, float(frame["tvc_cmd_deg"].iloc[0]))
        dt_s = float(np.median(np.diff(frame["t_s"].to_numpy()))) if len(frame) > 1 else 0.025
        e_opt, t_opt = [], []
        for row in frame.itertuples(index=False):
            b = pitch_effectiveness(
                model.coefficients["Cm_de"], max(row.qbar_psf, 1.0), model.wing_area_ft2,
                model.chord_ft, max(row.thrust_lbs, 0.0), model.nozzle_arm_ft,
                -model.nozzle_z_above_ft, math.radians(row.tvc_deg),
            )  # fmt: skip
            v_req = (b[0] * row.elevator_req_deg + b[1] * row.tvc_req_deg) * math.pi / 180.0
            a = alloc.allocate(b, v_req, (trim, 0.0), dt_s)
            e_opt.append(a.elevator_deg - trim)
            t_opt.append(a.tvc_deg)
        honoured_e.append(frame["elevator_cmd_deg"].to_numpy() - trim)
        honoured_t.append(frame["tvc_cmd_deg"].to_numpy())
        optimal_e.append(np.array(e_opt))
        optimal_t.append(np.array(t_opt))

    def rms(parts: list[np.ndarray]) -> float:
        return float(np.sqrt(np.mean(np.concatenate(parts) ** 2))) if parts else math.nan

    return {
        "honoured_elevator_rms_deg": rms(honoured_e),
        "honoured_tvc_rms_deg": rms(honoured_t),
        "optimal_elevator_rms_deg": rms(optimal_e),
        "optimal_tvc_rms_deg": rms(optimal_t),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m coordland.controllers.allocation.report")
    parser.add_argument("logs", nargs="+", type=Path)
    parser.add_argument("--counterfactual", action="store_true", help="also the moment split")
    args = parser.parse_args(argv)
    model = None
    for path in args.logs:
        for v, stats in allocation_changes(path).items():
            print(f"{path.name} {v}: " + ", ".join(f"{k} {x:.4g}" for k, x in stats.items()))
        if args.counterfactual:
            if model is None:
                model = _model()
            from coordland.runner import allocator_config

            cf = moment_reallocation(path, model, allocator_config(model))
            print(f"{path.name} team: " + ", ".join(f"{k} {x:.4g}" for k, x in cf.items()))
    return 0


def _model() -> VehicleModel:
    from coordland.paths import REPO_ROOT
    from coordland.runner import jsbsim_seed
    from coordland.scenario import load_scenario, resolve_scenario_path
    from coordland.vehicle import Vehicle

    scripts = REPO_ROOT / "scripts"
    sc = load_scenario(resolve_scenario_path(None, scripts), scripts)
    spec = sc.vehicles[0]
    veh = Vehicle(
        spec.name, spec.script, REPO_ROOT, sc.lanes()[spec.name], 1 / 120, jsbsim_seed(2, 0)
    )
    return veh.model


if __name__ == "__main__":
    raise SystemExit(main())
