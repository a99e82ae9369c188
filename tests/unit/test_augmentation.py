"""The helper loops around the fuzzy / neural map are explicit, named and switchable, and the
controllers hand their raw request to the allocator (no clipping before check_controller looks).

Story: the review of issue 8 found that the loop around the map (a pitch damper, an ḣ integral,
an α reference filter and output gains of 0.4) flew the aircraft while the paper's map barely
acted; none of it could be switched off, and the controllers clipped their requests to ±20° so
check_controller's limit check could never fail for them.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import pytest

from coordland.controllers.base import Observation, References
from coordland.controllers.check import ControllerCheckError, check_controller, sample_observations
from coordland.controllers.error_map import AUGMENTATIONS, Augmentation, parse_augmentation
from coordland.controllers.fuzzy.controller import FuzzyController
from coordland.controllers.fuzzy.engine import DEFAULT_SPEC_PATH, load_default_spec
from coordland.controllers.fuzzy.spec import FuzzySpec, Scaling
from coordland.controllers.registry import ControllerOptions, controller_factory
from coordland.errors import InputError
from coordland.model import VehicleModel
from coordland.paths import REPO_ROOT

pytestmark = pytest.mark.unit


class _Model:
    """check_controller only hands the model through to reset(); the lift loop reads two
    numbers of it (the ce500tvc's CL0 and CL_alpha)."""

    def coeff(self, name: str) -> float:
        return {"CL0": 0.55, "CL_alpha": 5.16}[name]


MODEL = _Model()


def _obs(**kw: float) -> Observation:
    base = dict(
        t_s=0.0, dt_s=0.025, h_agl_ft=1500.0, hdot_fps=-10.0, alpha_deg=4.0, gamma_deg=-3.0,
        theta_deg=1.0, q_dps=0.0, vc_kts=115.0, vt_fps=195.0, vg_fps=194.7, nz_g=1.0,
        qbar_psf=44.0,
        thrust_lbs=1500.0, elevator_deg=-2.0, tvc_deg=0.0, wow=False, x_m=-8000.0, y_m=0.0,
    )  # fmt: skip
    base.update(kw)
    refs = References(hdot_d_fps=-10.0, gamma_d_deg=-3.0, alpha_d_deg=4.0, speed_cmd_kts=115.0)
    return Observation(**base, refs=refs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("text", "expect"),
    [
        ("none", ()),
        ("all", AUGMENTATIONS),
        ("integral,damper", ("damper", "integral")),
        ("alpha_filter", ("alpha_filter",)),
    ],
)
def test_parse_augmentation(text: str, expect: tuple[str, ...]) -> None:
    assert parse_augmentation(text) == expect


@pytest.mark.parametrize("text", ["", "dampr", "none,damper", "all,integral"])
def test_parse_augmentation_rejects_unknown_names_listing_the_valid_ones(text: str) -> None:
    with pytest.raises(InputError, match="valid: none, all"):
        parse_augmentation(text)


def test_augmentation_validates_its_fields() -> None:
    with pytest.raises(InputError, match="enabled"):
        Augmentation(enabled=("damper", "damper"))
    with pytest.raises(InputError, match="kq_deg_per_dps"):
        Augmentation(kq_deg_per_dps=-1.0)
    with pytest.raises(InputError, match="alpha_tau_s"):
        Augmentation(alpha_tau_s=0.0)


def _run(aug: Augmentation, observations: list[Observation]) -> list[dict]:
    ctrl = FuzzyController(load_default_spec(), aug)
    ctrl.reset(MODEL, 1)  # type: ignore[arg-type]
    out = []
    for obs in observations:
        cmd = ctrl.step(obs)
        tel = ctrl.telemetry()
        assert tel is not None
        out.append({**tel, "elevator": cmd.elevator_deg, "tvc": cmd.tvc_deg})
    return out


def test_each_part_acts_only_when_enabled_and_its_share_is_logged() -> None:
    obs = [_obs(t_s=0.025 * k, q_dps=2.0, hdot_fps=-6.0, alpha_deg=4.5) for k in range(40)]
    full = Augmentation(enabled=AUGMENTATIONS)
    bare = _run(full.with_enabled(()), obs)
    assert all(r["damper_deg"] == 0.0 and r["integral_deg"] == 0.0 for r in bare)
    assert all(r["alpha_d_deg"] == 4.0 for r in bare)  # the reference, unfiltered
    # bare: the request is the trim plus the map output, nothing else
    assert bare[-1]["elevator"] == bare[-1]["trim_elevator_deg"] + bare[-1]["u_elevator_deg"]
    damped = _run(full.with_enabled(("damper",)), obs)
    assert damped[-1]["damper_deg"] == pytest.approx(full.kq_deg_per_dps * 2.0)
    assert damped[-1]["integral_deg"] == 0.0
    integ = _run(full.with_enabled(("integral",)), obs)
    assert integ[-1]["integral_deg"] == pytest.approx(full.ki_deg_per_ft * 4.0 * 0.025 * 40)
    filt = _run(full.with_enabled(("alpha_filter",)), obs)
    assert 4.0 < filt[-1]["alpha_d_deg"] < 4.5  # α_d moves toward α
    assert filt[-1]["e_alpha_deg"] < bare[-1]["e_alpha_deg"]


def test_damper_and_integral_shares_are_bounded() -> None:
    aug = Augmentation(enabled=("damper", "integral"), damper_limit_deg=1.5, integral_limit_deg=0.5)
    rows = _run(aug, [_obs(t_s=0.025 * k, q_dps=40.0, hdot_fps=30.0) for k in range(200)])
    assert rows[-1]["damper_deg"] == 1.5 and rows[-1]["integral_deg"] == 0.5


def test_shipped_fuzzy_passes_check_controller_with_and_without_augmentation() -> None:
    spec = load_default_spec()
    for enabled in ((), AUGMENTATIONS):
        aug = (spec.augmentation or Augmentation()).with_enabled(enabled)
        check_controller(lambda a=aug: FuzzyController(spec, a), MODEL)  # type: ignore[arg-type]


def test_check_controller_catches_an_out_of_limit_fuzzy_request() -> None:
    # the controller no longer clips: with output gains three times the shipped ones the map's
    # request leaves ±20 deg on the far-off samples and the check says so
    spec = load_default_spec()
    big = dataclasses.replace(
        spec,
        scaling=Scaling(spec.scaling.input_gain, tuple(3 * g for g in spec.scaling.output_gain)),  # type: ignore[arg-type]
    )
    with pytest.raises(ControllerCheckError, match="outside ±20"):
        check_controller(lambda: FuzzyController(big, Augmentation()), MODEL)  # type: ignore[arg-type]


def test_registry_applies_the_cli_choice_over_the_file(tmp_path: Path) -> None:
    make = controller_factory("fuzzy", ControllerOptions(augmentation=("damper",)))
    ctrl = make()
    assert ctrl.augmentation.enabled == ("damper",)  # type: ignore[attr-defined]
    spec = FuzzySpec.load(DEFAULT_SPEC_PATH)
    assert spec.augmentation is not None
    default = controller_factory("fuzzy", ControllerOptions())()
    assert default.augmentation == spec.augmentation  # type: ignore[attr-defined]
    with pytest.raises(InputError, match="smc"):
        controller_factory("smc", ControllerOptions(augmentation=()))


def test_augmentation_block_round_trips_and_is_checked(tmp_path: Path) -> None:
    spec = load_default_spec()
    path = tmp_path / "f.json"
    spec.save(path)
    assert FuzzySpec.load(path) == spec
    raw = json.loads(path.read_text())
    raw["augmentation"]["enabled"] = ["damper", "wings"]
    path.write_text(json.dumps(raw))
    with pytest.raises(InputError, match="augmentation"):
        FuzzySpec.load(path)
    raw["augmentation"]["enabled"] = []
    raw["scaling"]["output_gain"] = [1.0, -1.0]
    path.write_text(json.dumps(raw))
    with pytest.raises(InputError, match="output_gain"):
        FuzzySpec.load(path)


def test_sample_model_is_unused() -> None:
    assert not isinstance(MODEL, VehicleModel)  # the check hands it through only
    assert len(sample_observations()) == 400


def test_augmentation_none_alone_flies_the_bare_files() -> None:
    # Story: `coordland run --controller fuzzy --augmentation none` flew the default file's map
    # gains, which were chosen with the helper loops on: all three vehicles left the envelope
    # at alpha about -16 deg. The map's own shipped gains are the bare files; a parameter file
    # the user names still wins.
    from coordland.controllers.fuzzy.controller import spec_sha256
    from coordland.controllers.registry import BARE_SPEC_PATH, BARE_WEIGHTS_PATH

    def sha(path: Path) -> str:
        return spec_sha256(FuzzySpec.load(path))

    bare = controller_factory("fuzzy", ControllerOptions(augmentation=()))()
    assert bare.identity()["fuzzy_spec_sha256"] == sha(BARE_SPEC_PATH)  # type: ignore[attr-defined]
    assert bare.augmentation.enabled == ()  # type: ignore[attr-defined]
    named = controller_factory(
        "fuzzy", ControllerOptions(params=DEFAULT_SPEC_PATH, augmentation=())
    )()
    assert named.identity()["fuzzy_spec_sha256"] == sha(DEFAULT_SPEC_PATH)  # type: ignore[attr-defined]
    net = controller_factory("rmnc", ControllerOptions(augmentation=()))()
    assert net.identity()["weights_file"] == "controllers/data/rmnc_bare.json"  # type: ignore[attr-defined]
    assert BARE_WEIGHTS_PATH.samefile(REPO_ROOT / net.identity()["weights_file"])  # type: ignore[attr-defined]


def test_the_lift_loop_lowers_alpha_d_when_a_gust_raises_the_dynamic_pressure() -> None:
    """The story (eighth session): in `coordland mc --wind-max-kts 15 --turbulence 3` the
    fuzzy team's floats and dives in the last seconds came with horizontal gusts (airspeed up
    10 kt: the lift follows and the vehicle stops sinking; then down: it drops). ``lift``
    offsets α_d by (α_ref - α_0)(q̄_ref / q̄ - 1) so the lift holds while the path loops catch up."""
    full = Augmentation(enabled=AUGMENTATIONS)
    alpha0 = -math.degrees(0.55 / 5.16)  # _Model's CL0 / CL_alpha: the ce500tvc's
    steady = [_obs(t_s=0.025 * k) for k in range(40)]
    gust = [_obs(t_s=1.0 + 0.025 * k, qbar_psf=44.0 * 1.21) for k in range(2)]  # +10 % airspeed
    on = _run(full.with_enabled(("lift",)), steady + gust)
    off = _run(full.with_enabled(()), steady + gust)
    assert all(r["lift_alpha_deg"] == 0.0 for r in off)  # logged, zero, when the part is off
    assert all(r["lift_alpha_deg"] == 0.0 for r in on[:40])  # steady q̄: no offset
    ratio = 44.0 / (44.0 * 1.21)
    dt, tau = 0.025, full.lift_tau_s
    q_ref = 44.0 + (44.0 * 1.21 - 44.0) * dt / (tau + dt)  # one step of the low-pass
    expect = (4.0 - alpha0) * (q_ref / (44.0 * 1.21) - 1.0)
    assert on[40]["lift_alpha_deg"] == pytest.approx(expect, rel=1e-12)
    assert -1.8 < expect < -1.7 and ratio < 1.0  # about 1.7 deg less α for 21 % more q̄
    assert on[40]["alpha_d_deg"] == pytest.approx(4.0 + expect, rel=1e-12)
    assert on[40]["e_alpha_deg"] > off[40]["e_alpha_deg"]  # the map sees α above its reference
    # bounded: a q̄ that halves asks at most lift_limit_deg more α
    drop = _run(Augmentation(enabled=("lift",), lift_limit_deg=2.0),
                steady + [_obs(t_s=1.0, qbar_psf=22.0)])  # fmt: skip
    assert drop[-1]["lift_alpha_deg"] == 2.0
    with pytest.raises(InputError, match="lift_tau_s"):
        Augmentation(lift_tau_s=0.0)
    with pytest.raises(InputError, match="lift_gain"):
        Augmentation(lift_gain=-1.0)
    with pytest.raises(InputError, match="lift_limit_deg"):
        Augmentation(lift_limit_deg=-0.5)


def test_a_parameter_file_from_before_the_lift_loop_still_loads(tmp_path: Path) -> None:
    """Files written before the eighth session have no lift keys (and no "lift" in enabled):
    they load with the dataclass defaults and fly without the part."""
    data = json.loads(DEFAULT_SPEC_PATH.read_text())
    block = data["augmentation"]
    for key in ("lift_tau_s", "lift_gain", "lift_limit_deg"):
        del block[key]
    block["enabled"] = [n for n in block["enabled"] if n != "lift"]
    path = tmp_path / "old.json"
    path.write_text(json.dumps(data))
    aug = FuzzySpec.load(path).augmentation
    assert aug is not None and not aug.on("lift")
    assert (aug.lift_tau_s, aug.lift_gain, aug.lift_limit_deg) == (3.0, 1.0, 5.0)
    block["lift_gain"] = "one"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError, match="lift_gain"):
        FuzzySpec.load(path)
