"""Campaign files are validated key by key; draws are addressed by (seed, run) and paired."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from coordland.cli import main
from coordland.errors import InputError
from coordland.montecarlo import CampaignSpec, Distribution, FaultSpec, draw_run, load_campaign
from coordland.montecarlo.inject import atmosphere
from coordland.paths import jsbsim_root

pytestmark = pytest.mark.unit
SCRIPTS = jsbsim_root() / "scripts" / "campaigns"
V3 = ("a1", "a2", "a3")


def test_the_issue_example_parses_as_written() -> None:
    spec = load_campaign(SCRIPTS / "mc_issue9_example.toml")
    assert spec.controllers == ("smc", "baseline") and spec.runs == 2 and spec.seed == 5
    assert spec.dispersions["wind_kts"] == Distribution.uniform(0.0, 15.0)
    assert spec.dispersions["turbulence_severity"] == Distribution.fixed(3)
    assert spec.faults == (FaultSpec("elevator_stuck", "a2", Distribution.fixed(60.0)),)


@pytest.mark.parametrize("name", sorted(p.name for p in SCRIPTS.glob("*.toml")))
def test_every_shipped_campaign_loads(name: str) -> None:
    assert load_campaign(SCRIPTS / name).runs >= 1


BAD = [
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\nspeed=3\n", "[campaign]: unknown key(s) speed"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns='2'\n", "[campaign].runs: must be an integer"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[dispersions]\nwind_kts={gauss=[0,1]}\n",
     "[dispersions].wind_kts: unknown distribution 'gauss'"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[dispersions]\nwind_kts={uniform=[5,1]}\n",
     "uniform needs [lo, hi] with lo <= hi"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[dispersions]\nwind_kts={normal=[5,1]}\n",
     "a normal distribution is unbounded"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[dispersions]\nturbulence_severity=2.5\n",
     "turbulence_severity: must be whole numbers"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[dispersions]\nwind_speed=3\n",
     "unknown dispersion 'wind_speed'"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[[faults]]\nkind='wing_off'\nvehicle='a1'\nt_s=1\n",
     "[[faults]] #1.kind: must be one of"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[[faults]]\nkind='elevator_stuck'\nvehicle='a1'\nt_s=1\nbias=2\n",
     "unknown key(s) bias for elevator_stuck"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[[faults]]\nkind='elevator_stuck'\nvehicle='a9'\nt_s=1\n",
     "[[faults]] #1.vehicle: 'a9' is not a vehicle"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc']\nruns=2\n[[faults]]\nkind='engine_out'\nvehicle='a1'\nengine=2\nt_s=1\n",
     "[[faults]] #1.engine: 2 but a1 has 2 engines"),
    ("[campaign]\nscenario='three_ship'\ncontrollers=['smc', 'nope']\nruns=2\n", "unknown controller"),
    ("[campaign\n", "malformed TOML"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_campaign_is_one_line_naming_file_and_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["mc", "--campaign", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and message in err, err
    if "unknown controller" not in message:
        assert str(path) in err
    assert not out.exists()  # nothing written


def test_draws_are_paired_and_addressed_by_seed_and_run() -> None:
    disp = {"wind_kts": Distribution.uniform(0, 20), "wind_from_deg": Distribution.uniform(0, 360),
            "altitude_offset_ft": Distribution.uniform(-50, 50)}  # fmt: skip
    a = CampaignSpec("three_ship", ("smc", "baseline"), runs=5, seed=7, dispersions=disp)
    b = CampaignSpec("three_ship", ("fuzzy",), runs=3, seed=7, dispersions=disp)
    for k in range(3):
        assert draw_run(a, k, V3) == draw_run(b, k, V3)  # the controllers and N do not matter
    # a key of its own stream: adding a dispersion does not move the others
    c = CampaignSpec("three_ship", ("smc",), runs=3, seed=7,
                     dispersions={**disp, "gust_kts": Distribution.uniform(0, 10)})  # fmt: skip
    assert draw_run(c, 1, V3).values["wind_kts"] == draw_run(a, 1, V3).values["wind_kts"]
    assert draw_run(c, 1, V3).vehicles == draw_run(a, 1, V3).vehicles
    d = CampaignSpec("three_ship", ("smc",), runs=3, seed=8, dispersions=disp)
    assert draw_run(d, 0, V3).values["wind_kts"] != draw_run(a, 0, V3).values["wind_kts"]
    offsets = [draw_run(a, 0, V3).vehicles[v]["altitude_offset_ft"] for v in V3]
    assert len(set(offsets)) == 3 and all(-50 <= o <= 50 for o in offsets)  # per vehicle
    winds = np.array([draw_run(a, k, V3).values["wind_kts"] for k in range(5)])
    assert ((winds >= 0) & (winds <= 20)).all() and all(
        draw_run(a, k, V3).seed >= 2 for k in range(5)
    )


def test_wind_blows_from_its_direction() -> None:
    values = {
        "wind_kts": 10.0,
        "wind_from_deg": 0.0,
        "turbulence_severity": 3.0,
        "turbulence_wind_kts": 15.0,
    }
    props = dict(atmosphere(values))
    assert props["atmosphere/wind-north-fps"] == pytest.approx(-16.878, abs=1e-3)  # air moves south
    assert abs(props["atmosphere/wind-east-fps"]) < 1e-9
    assert (
        props["atmosphere/turb-type"] == 3.0
        and props["atmosphere/turbulence/milspec/severity"] == 3.0
    )


def test_spec_in_code_normalises_numbers_and_tables() -> None:
    spec = CampaignSpec(
        "three_ship", ["smc"], runs=1, dispersions={"wind_kts": 5, "gust_kts": {"choice": [0, 5]}}
    )  # type: ignore[arg-type]
    assert spec.dispersions["wind_kts"] == Distribution.fixed(5.0)
    assert spec.dispersions["gust_kts"] == Distribution.choice(0, 5)
    with pytest.raises(InputError, match="runs"):
        CampaignSpec("three_ship", ("smc",), runs=0)
    with pytest.raises(InputError, match="names repeat"):
        CampaignSpec("three_ship", ("smc", "smc"), runs=1)
