"""The SMC's linear loop model (controllers/smc/loop_model.py).

The model has to be the controller's cascade: without actuator lag, rate filter and sampling,
and with the γ loop far slower than the α loop, its poles are the four the parameters
design. And it has to agree with what was flown: the flare γ gain 3 fell into a limit cycle
(docs/controllers.md, "Eighth session"), while the shipped file flies.
"""

from __future__ import annotations

from dataclasses import replace

import pytest

from coordland.controllers.smc.controller import DEFAULT_PARAMS, load_smc_params
from coordland.controllers.smc.loop_model import LoopGains, least_damped, loop_poles, main

pytestmark = pytest.mark.unit


def test_with_the_loops_far_apart_and_no_lags_the_poles_are_the_designed_ones() -> None:
    # the law drops α̈_c and the γ̈ part of α̈ (α̈ ≈ q̇), so the cascade is triangular only in
    # the limit of a γ loop much slower than the α loop
    k = LoopGains(lambda_alpha=5.0, k_alpha=10.0, lambda_gamma=0.2, k_gamma=0.3)
    poles = loop_poles(k, actuator_rad_s=1e4, dt_s=1e-4, diff_tau_s=1e-6)
    real = sorted(-p.real for p in poles if abs(p.imag) < 1e-3 and p.natural_rad_s < 100)
    assert real[:2] == pytest.approx([0.2, 0.3], rel=0.02)
    assert real[2:4] == pytest.approx([5.0, 10.0], rel=0.15)


def test_the_flare_loop_loses_its_damping_to_the_rate_filter_and_the_actuator() -> None:
    k = LoopGains.of(load_smc_params(DEFAULT_PARAMS), flare=True)
    ideal = least_damped(loop_poles(k, actuator_rad_s=1e4, dt_s=1e-4, diff_tau_s=1e-6))
    filtered = least_damped(loop_poles(k, actuator_rad_s=1e4))
    both = least_damped(loop_poles(k))
    assert ideal.damping > 0.5
    assert both.damping < filtered.damping < ideal.damping


def test_the_shipped_flare_loop_is_the_least_damped_and_stable() -> None:
    p = load_smc_params(DEFAULT_PARAMS)
    cruise = least_damped(loop_poles(LoopGains.of(p, flare=False)))
    flare = least_damped(loop_poles(LoopGains.of(p, flare=True)))
    assert 0.0 < flare.damping < 0.25 < cruise.damping
    assert 5.0 < flare.natural_rad_s < 12.0


def test_the_flare_gain_flown_into_a_limit_cycle_is_unstable_here() -> None:
    p = load_smc_params(DEFAULT_PARAMS)
    gain3 = least_damped(loop_poles(LoopGains.of(replace(p, flare_gamma_gain=3.0), flare=True)))
    assert gain3.damping < 0.0


def test_the_flare_gain_applies_only_with_the_flare_loop_on() -> None:
    p = load_smc_params(DEFAULT_PARAMS)
    cascade = replace(p, flare_gamma_direct=False)
    assert LoopGains.of(cascade, flare=True) == LoopGains.of(p, flare=False)
    flare = LoopGains.of(p, flare=True)
    assert flare.lambda_gamma == p.lambda_gamma_per_s * p.flare_gamma_gain
    assert flare.k_gamma == p.epsilon_gamma_dps2 * p.flare_gamma_gain / p.delta_gamma_dps


def test_a_slower_actuator_takes_damping_away() -> None:
    k = LoopGains.of(load_smc_params(DEFAULT_PARAMS), flare=True)
    fast = least_damped(loop_poles(k, actuator_rad_s=40.0))
    slow = least_damped(loop_poles(k, actuator_rad_s=10.0))
    assert slow.damping < fast.damping


def test_the_cli_reports_both_phases_and_refuses_a_bad_file(
    tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main([]) == 0
    out = capsys.readouterr().out
    assert "cruise" in out and "flare" in out and "least damped" in out
    bad = tmp_path / "p.json"
    bad.write_text("{not json", encoding="utf-8")
    assert main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "malformed JSON" in err and err.count("\n") == 1
