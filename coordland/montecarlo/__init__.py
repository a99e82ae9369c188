"""Monte Carlo campaigns: dispersions, faults, paired draws, exact resume, statistics.

Python API (docs/montecarlo.md)::

    from coordland.montecarlo import CampaignSpec, Distribution, FaultSpec, run_campaign
    spec = CampaignSpec("three_ship", ("smc", "baseline"), runs=30, seed=5,
                        dispersions={"wind_kts": Distribution.uniform(0, 15)},
                        faults=(FaultSpec("elevator_stuck", "a2", Distribution.fixed(60.0)),))
    result = run_campaign(spec, Path("runs/mc"), workers=2)   # resume=True after a kill
    result.summary["controllers"]["smc"]["landing_rate"]["ci95"]

Command line: ``coordland mc --campaign FILE --out DIR [--workers W] [--scheduler ADDR]
[--resume]`` (``coordland.montecarlo.command``).
"""

from coordland.montecarlo.campaign import CampaignResult, run_campaign
from coordland.montecarlo.draws import RunDraw, draw_run
from coordland.montecarlo.inject import atmosphere
from coordland.montecarlo.spec import (
    DISPERSIONS,
    FAULT_KINDS,
    CampaignSpec,
    Distribution,
    FaultSpec,
    campaign_from_toml,
    load_campaign,
)

__all__ = [
    "DISPERSIONS",
    "FAULT_KINDS",
    "CampaignResult",
    "CampaignSpec",
    "Distribution",
    "FaultSpec",
    "RunDraw",
    "atmosphere",
    "campaign_from_toml",
    "draw_run",
    "load_campaign",
    "run_campaign",
]
