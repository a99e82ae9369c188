"""Pitch control effectiveness of the elevator and the thrust-vectoring nozzle.

The allocator needs ``B = [dCm/d(delta_e), dCm/d(delta_T)]`` (per radian), re-linearised every
controller step about the current nozzle angle. This module computes it from numbers the caller
reads from the vehicle (JSBSim properties or the aircraft file); it has no JSBSim dependency.

Sign conventions (JSBSim body axes: x forward, y right, z down; pitching moment positive nose up)
-------------------------------------------------------------------------------------------------
* Elevator ``delta_e`` positive = trailing edge down, which pitches the nose down, so
  ``Cm_delta_e < 0`` (JSBSim's ``fcs/elevator-pos-rad`` convention).
* Nozzle ``delta_T`` is JSBSim's ``propulsion/engine[i]/pitch-angle-rad``. JSBSim's thruster is an
  ``FGForce`` with a custom transform: ``FGForce::UpdateCustomTransformMatrix`` builds the
  native-to-body matrix whose first column is ``(cos p cos y, cos p sin y, -sin p)``, and
  ``GetBodyForces`` applies it to the native force ``(T, 0, 0)``. With zero yaw the body force is
  ``F = T (cos delta_T, 0, -sin delta_T)``: a positive angle tilts the thrust vector nose up
  (its z component points up, -z). At a nozzle aft of the CG that upward force pitches the nose
  *down*, the same sense as a positive elevator.
* Geometry: ``nozzle_arm_ft`` = ``l`` > 0 is how far the nozzle sits *aft* of the CG;
  ``nozzle_z_ft`` = ``z_e`` is the nozzle's body-z offset from the CG, positive *below* the CG
  (a thrust line below the CG gives a nose-up moment).

Derivation
----------
The nozzle is at ``r = (-l, 0, z_e)`` from the CG. ``M = (r x F)_y = z_e F_x - x F_z``, so

    M_T = T z_e cos(delta_T) - (-l)(-T sin(delta_T)) = -T l sin(delta_T) + T z_e cos(delta_T)

and its local slope is ``dM_T/d(delta_T) = -T (l cos(delta_T) + z_e sin(delta_T))``. Dividing by
``qbar S cbar`` gives the coefficient form ``dCm/d(delta_T)``. Both formulas were checked against
JSBSim 1.3.3 itself (``moments/m-prop-lbsft`` of the shipped T37 with ``pitch-angle-rad`` set; see
``tests/unit/test_allocator.py::test_tvc_moment_matches_jsbsim``).
"""

from __future__ import annotations

import math

import numpy as np

from coordland.errors import InputError


def _finite(name: str, value: float) -> float:
    x = float(value)
    if not math.isfinite(x):
        raise InputError(f"{name}: must be a finite number, got {value!r}")
    return x


def _positive(name: str, value: float) -> float:
    x = _finite(name, value)
    if x <= 0.0:
        raise InputError(f"{name}: must be > 0, got {value!r}")
    return x


def tvc_pitch_moment_lbsft(
    thrust_lbs: float, nozzle_arm_ft: float, nozzle_z_ft: float, tvc_rad: float
) -> float:
    """Pitching moment of the vectored thrust about the CG (lbf*ft, positive nose up).

    ``M_T = -T l sin(delta_T) + T z_e cos(delta_T)``; see the module docstring for the signs.
    """
    t = _finite("thrust_lbs", thrust_lbs)
    arm = _positive("nozzle_arm_ft", nozzle_arm_ft)
    z_e = _finite("nozzle_z_ft", nozzle_z_ft)
    d = _finite("tvc_rad", tvc_rad)
    return tvc_pitch_moment_unchecked(t, arm, z_e, d)


def tvc_pitch_moment_unchecked(
    thrust_lbs: float, nozzle_arm_ft: float, nozzle_z_ft: float, tvc_rad: float
) -> float:
    """:func:`tvc_pitch_moment_lbsft` **without its input checks**, for a caller whose inputs
    are finite floats with ``nozzle_arm_ft`` > 0 (as :func:`pitch_effectiveness_pair`)."""
    return -thrust_lbs * nozzle_arm_ft * math.sin(tvc_rad) + thrust_lbs * nozzle_z_ft * math.cos(
        tvc_rad
    )


def pitch_effectiveness(
    cm_de_per_rad: float,
    qbar_psf: float,
    wing_area_ft2: float,
    chord_ft: float,
    thrust_lbs: float,
    nozzle_arm_ft: float,
    nozzle_z_ft: float,
    tvc_rad: float,
) -> np.ndarray:
    """Effectiveness row ``B = [dCm/d(delta_e), dCm/d(delta_T)]`` per radian, shape (2,).

    Parameters
    ----------
    cm_de_per_rad
        Elevator pitching-moment derivative ``Cm_delta_e`` (negative for a conventional tail).
    qbar_psf
        Dynamic pressure; must be > 0 (the coefficient form is undefined at rest).
    wing_area_ft2, chord_ft
        Reference area ``S`` and mean aerodynamic chord ``cbar`` of the Cm coefficients.
    thrust_lbs
        Total thrust through the vectored nozzle(s); 0 gives a TVC column of exactly 0.
    nozzle_arm_ft
        ``l`` > 0: distance of the nozzle aft of the CG.
    nozzle_z_ft
        ``z_e``: nozzle offset along body z from the CG, positive below the CG.
    tvc_rad
        Current nozzle angle (JSBSim ``pitch-angle-rad``), the linearisation point.

    Returns
    -------
    numpy.ndarray
        ``[cm_de_per_rad, -T (l cos(delta_T) + z_e sin(delta_T)) / (qbar S cbar)]``.

    Examples
    --------
    >>> b = pitch_effectiveness(-1.553, 80.0, 260.5, 6.634, 2000.0, 20.0, 0.0, 0.0)
    >>> round(float(b[1]), 6)
    -0.289326
    """
    cm_de = _finite("cm_de_per_rad", cm_de_per_rad)
    qbar = _positive("qbar_psf", qbar_psf)
    area = _positive("wing_area_ft2", wing_area_ft2)
    chord = _positive("chord_ft", chord_ft)
    t = _finite("thrust_lbs", thrust_lbs)
    arm = _positive("nozzle_arm_ft", nozzle_arm_ft)
    z_e = _finite("nozzle_z_ft", nozzle_z_ft)
    d = _finite("tvc_rad", tvc_rad)
    return np.array(pitch_effectiveness_pair(cm_de, qbar, area, chord, t, arm, z_e, d), dtype=float)


def pitch_effectiveness_pair(
    cm_de_per_rad: float,
    qbar_psf: float,
    wing_area_ft2: float,
    chord_ft: float,
    thrust_lbs: float,
    nozzle_arm_ft: float,
    nozzle_z_ft: float,
    tvc_rad: float,
) -> tuple[float, float]:
    """:func:`pitch_effectiveness` as two floats, **without its input checks**: for a caller
    whose inputs are floats already known to be finite, with ``qbar_psf``, ``wing_area_ft2``,
    ``chord_ft`` and ``nozzle_arm_ft`` > 0 (the runner: the model is checked when loaded and
    the state every step). The same formula, so the same numbers; about a fifth of the cost."""
    dm_dtvc_lbsft = -thrust_lbs * (
        nozzle_arm_ft * math.cos(tvc_rad) + nozzle_z_ft * math.sin(tvc_rad)
    )
    return cm_de_per_rad, dm_dtvc_lbsft / (qbar_psf * wing_area_ft2 * chord_ft)
