"""The runner builds Observation and References positionally (issue 11: a dataclass built from
keywords costs about 3x); every field must still get its own value."""

from __future__ import annotations

import math

import pytest

from coordland import vehicle as V
from coordland.controllers.base import Observation, References
from coordland.runner import observation, references

pytestmark = pytest.mark.unit


def distinct_raw() -> list[float]:
    """A state read whose every entry differs from every other (and from its negation)."""
    raw = [100.0 + 7.0 * i + 0.25 for i in range(len(V.STATE_PROPS) + 1)]
    raw[V.I_WOW] = 1.0
    raw[V.I_FLARE] = 1.0
    raw[V.I_VT] = 250.0
    raw[V.I_HDOT_CMD] = -12.5
    return raw


def test_observation_fields_by_name() -> None:
    raw = distinct_raw()
    refs = References(1.0, 2.0, 3.0, 4.0, True)
    expected = Observation(
        t_s=raw[V.I_T], dt_s=0.025, h_agl_ft=raw[V.I_H_AGL], hdot_fps=raw[V.I_HDOT],
        alpha_deg=raw[V.I_ALPHA], gamma_deg=raw[V.I_GAMMA], theta_deg=raw[V.I_THETA],
        q_dps=raw[V.I_Q] * V.RAD_TO_DEG, vc_kts=raw[V.I_VC], vt_fps=raw[V.I_VT],
        vg_fps=raw[V.I_VG], nz_g=raw[V.I_NZ], qbar_psf=raw[V.I_QBAR], thrust_lbs=raw[V.I_THRUST],
        elevator_deg=raw[V.I_ELEV], tvc_deg=raw[V.I_TVC], wow=True, x_m=raw[V.I_X],
        y_m=raw[V.I_Y], refs=refs,
    )  # fmt: skip
    got = observation(raw, 0.025, refs)
    assert got == expected
    assert got.refs is refs


def test_references_fields_by_name() -> None:
    raw = distinct_raw()
    got = references(raw, 2.75, None)
    gamma = math.degrees(math.atan2(raw[V.I_HDOT_CMD], raw[V.I_VG]))
    assert got == References(
        hdot_d_fps=raw[V.I_HDOT_CMD], gamma_d_deg=gamma, alpha_d_deg=2.75,
        speed_cmd_kts=raw[V.I_SPD_CMD], flare=True,
    )  # fmt: skip
