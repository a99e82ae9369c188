"""``coordland mc``: a campaign file, or today's flags as a one-controller campaign."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from coordland.errors import InputError
from coordland.montecarlo.spec import CampaignSpec, Distribution, load_campaign
from coordland.montecarlo.watch import watch_from_args


def _duration_s(spec: CampaignSpec) -> float:
    """Simulated seconds of each run: the campaign's duration_s, else the scenario's."""
    if spec.duration_s is not None:
        return float(spec.duration_s)
    from coordland.paths import jsbsim_root
    from coordland.scenario import load_scenario, resolve_scenario_path

    root = jsbsim_root()
    return load_scenario(
        resolve_scenario_path(spec.scenario, root / "scripts"), root / "scripts"
    ).duration_s


def spec_from_flags(args: argparse.Namespace) -> CampaignSpec:
    """The shortcut flags (--runs, --controller, --wind-max-kts, --turbulence ...) as a spec."""
    from coordland.paths import jsbsim_root
    from coordland.scenario import load_scenario, resolve_scenario_path

    if args.runs is None:
        raise InputError("mc: give --campaign FILE, or --runs N (with the shortcut flags)")
    root = jsbsim_root()
    scenario_path = resolve_scenario_path(args.scenario, root / "scripts")
    controller = args.controller or load_scenario(scenario_path, root / "scripts").controller
    files = {}
    for flag in ("params", "weights"):
        value = getattr(args, flag)
        if value is not None:
            if not Path(value).is_file():
                raise InputError(f"--{flag} {value}: file not found")
            files[flag] = {controller: str(Path(value).resolve())}
    disp: dict[str, object] = {
        "wind_kts": Distribution.uniform(0.0, args.wind_max_kts),
        "wind_from_deg": Distribution.uniform(0.0, 360.0),
    }
    if args.turbulence:
        if not 0 <= args.turbulence <= 7:
            raise InputError(f"--turbulence must be a Milspec severity 0..7, got {args.turbulence}")
        disp["turbulence_severity"] = args.turbulence
        disp["turbulence_wind_kts"] = args.turbulence_wind_kts
    return CampaignSpec(
        str(scenario_path), (controller,), args.runs, args.seed, disp,
        params=files.get("params", {}), weights=files.get("weights", {}), source="mc",
    )  # fmt: skip


def mc_main(args: argparse.Namespace) -> int:
    from coordland.metrics.campaign import format_summary
    from coordland.montecarlo.campaign import run_campaign

    if args.campaign is not None:
        shortcuts = [
            f
            for f in ("runs", "controller", "params", "weights", "scenario")
            if getattr(args, f) is not None
        ]
        if shortcuts:
            raise InputError(f"mc: --campaign sets the campaign; drop --{shortcuts[0]}")
        spec = load_campaign(Path(args.campaign))
    else:
        spec = spec_from_flags(args)
    watch = watch_from_args(args, spec, _duration_s(spec)) if args.live else None
    result = run_campaign(spec, Path(args.out), workers=args.workers, scheduler=args.scheduler,
                          resume=args.resume, progress=not args.no_progress, watch=watch)  # fmt: skip
    print(format_summary(result.summary))
    print(f"wrote {result.csv_path}, {result.parquet_path.name}, {result.summary_path.name} and "
          f"{', '.join(p.name for p in result.figures)} ({result.flown} runs flown, {result.resumed} resumed, "
          f"{result.wall_s:.1f} s)")  # fmt: skip
    if result.failed:
        print(f"coordland: error: mc: {len(result.failed)} run(s) could not be flown:",
              file=sys.stderr)  # fmt: skip
        for c, run, err in result.failed:
            print(f"  {c} run {run}: {err}", file=sys.stderr)
    return result.exit_status
