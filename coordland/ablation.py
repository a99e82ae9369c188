"""The ablation of the fuzzy / rmnc controllers: each helper loop on and off, measured from logs.

``python -m coordland.ablation --out DIR [--controller fuzzy|rmnc] [--seed N]`` flies the default
scenario (calm air, coordinated) once per configuration, the full augmentation, each part
switched off alone, none at all, and the map alone with the bare-map file, and prints one
markdown row per flight: vehicles landed inside the criteria, mean touchdown sink, team J1 and
J2, and each part's share of the elevator and nozzle motion about trim (RMS of the part's
logged contribution over the RMS of the request minus trim, airborne steps, all vehicles).
docs/controllers.md carries the table this prints.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coordland.controllers.error_map import AUGMENTATIONS
from coordland.controllers.registry import BARE_SPEC_PATH, BARE_WEIGHTS_PATH


@dataclass(frozen=True, slots=True)
class Config:
    label: str
    augmentation: tuple[str, ...]
    bare_file: bool = False


def configs() -> list[Config]:
    out = [Config("all (default)", AUGMENTATIONS)]
    for part in AUGMENTATIONS:
        out.append(Config(f"all but {part}", tuple(a for a in AUGMENTATIONS if a != part)))
    out.append(Config("none (default gains)", ()))
    out.append(Config("none (fuzzy_bare.json)", (), bare_file=True))
    return out


def shares(path: Path) -> dict[str, float]:
    """RMS of each part's elevator contribution over the RMS of (request - trim); nozzle: map."""
    from coordland.log.reader import read_run, read_topic

    run = read_run(path)
    parts: dict[str, list[np.ndarray]] = {
        k: [] for k in ("map_e", "damper", "integral", "tot_e", "map_t")
    }
    for v in run.vehicles:
        c = read_topic(path, f"/{v}/controller")
        c = c[~c["on_ground"].astype(bool)]
        parts["map_e"].append(c["u_elevator_deg"].to_numpy())
        parts["damper"].append(c["damper_deg"].to_numpy())
        parts["integral"].append(c["integral_deg"].to_numpy())
        parts["tot_e"].append(
            (c["u_elevator_deg"] + c["damper_deg"] + c["integral_deg"]).to_numpy()
        )
        parts["map_t"].append(c["u_tvc_deg"].to_numpy())
    rms = {k: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) for k, v in parts.items()}
    tot = rms["tot_e"] or math.nan
    return {
        "elevator_rms_deg": rms["tot_e"],
        "map_share_e": rms["map_e"] / tot,
        "damper_share_e": rms["damper"] / tot,
        "integral_share_e": rms["integral"] / tot,
        "tvc_rms_deg": rms["map_t"],
    }


def fly(controller: str, config: Config, out_dir: Path, seed: int) -> dict[str, object]:
    from coordland.controllers.registry import ControllerOptions, controller_factory
    from coordland.log.reader import read_run
    from coordland.metrics import compute_metrics
    from coordland.paths import jsbsim_root
    from coordland.runner import RunOptions, run_scenario
    from coordland.scenario import load_scenario, resolve_scenario_path

    root = jsbsim_root()
    scenario = load_scenario(resolve_scenario_path(None, root / "scripts"), root / "scripts")
    from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH
    from coordland.controllers.rmnc.controller import DEFAULT_WEIGHTS

    # the files named explicitly: `--augmentation none` alone would fly the bare files
    params = BARE_SPEC_PATH if config.bare_file else DEFAULT_SPEC_PATH
    weights = (
        (BARE_WEIGHTS_PATH if config.bare_file else DEFAULT_WEIGHTS)
        if controller == "rmnc"
        else None
    )
    make = controller_factory(controller, ControllerOptions(params, weights, config.augmentation))
    name = config.label.replace(" ", "_").replace("(", "").replace(")", "").replace(".", "_")
    path = out_dir / f"{controller}_{name}_s{seed}.mcap"
    run_scenario(scenario, make, controller, RunOptions(path, seed=seed))
    m = compute_metrics(read_run(path))
    sinks = [v.touchdown.sink_rate_fps for v in m.vehicles.values() if v.touchdown.touched_down]
    row: dict[str, object] = {
        "config": config.label,
        "landed": sum(v.landed for v in m.vehicles.values()),
        "sink_fps": float(np.mean(sinks)) if sinks else math.nan,
        "j1": sum(v.j1_elevator_deg2s for v in m.vehicles.values()),
        "j2": sum(v.j2_tvc_deg2s for v in m.vehicles.values()),
        "end": ", ".join(sorted({v.end_reason or "" for v in m.vehicles.values()})),
    }
    row.update(shares(path))
    return row


def format_rows(rows: list[dict[str, object]]) -> str:
    head = (
        "| configuration | landed | sink (ft/s) | J1 / J2 (deg²·s) | elevator RMS about trim (deg) "
        "| map / damper / integral share of it | nozzle RMS (deg, all map) |\n"
        "| --- | --- | --- | --- | --- | --- | --- |"
    )
    lines = [head]
    for r in rows:
        lines.append(
            f"| {r['config']} | {r['landed']}/3 | {float(r['sink_fps']):.2f} | "  # type: ignore[arg-type]
            f"{float(r['j1']):.0f} / {float(r['j2']):.0f} | {float(r['elevator_rms_deg']):.3f} | "  # type: ignore[arg-type]
            f"{float(r['map_share_e']):.2f} / {float(r['damper_share_e']):.2f} / "  # type: ignore[arg-type]
            f"{float(r['integral_share_e']):.2f} | {float(r['tvc_rms_deg']):.3f} |"  # type: ignore[arg-type]
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m coordland.ablation")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--controller", choices=("fuzzy", "rmnc"), default="fuzzy")
    parser.add_argument("--seed", type=int, default=2)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for config in configs():
        rows.append(fly(args.controller, config, args.out, args.seed))
        print(rows[-1], flush=True)
    print(format_rows(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
