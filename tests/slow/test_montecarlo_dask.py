"""A campaign on a Dask LocalCluster (loopback) writes the same logs and table as a local one."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from coordland.montecarlo import CampaignSpec, Distribution, run_campaign

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:  # fmt: skip
        yield cluster.scheduler_address


def test_dask_campaign_equals_the_local_one(scheduler: str, tmp_path: Path) -> None:
    spec = CampaignSpec("three_ship", ("smc", "baseline"), runs=2, seed=6, duration_s=15.0,
                        dispersions={"wind_kts": Distribution.uniform(0, 15), "turbulence_severity": 3,
                                     "alpha_noise_deg": 0.1})  # fmt: skip
    dask = run_campaign(spec, tmp_path / "dask", scheduler=scheduler, progress=False)
    local = run_campaign(spec, tmp_path / "local", workers=2, progress=False)
    assert dask.exit_status == local.exit_status == 0
    for name in (
        "mc_runs.csv",
        "mc_runs.parquet",
        "runs/smc/mc_0001.mcap",
        "runs/baseline/mc_0000.mcap",
    ):
        assert (tmp_path / "dask" / name).read_bytes() == (
            tmp_path / "local" / name
        ).read_bytes(), name
