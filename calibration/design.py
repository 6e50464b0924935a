"""Datum-plane designs for rangefinder calibration and what they deliver on the drilling axis.

The posture adjustment turns the end effector until the drilling axis is along the measured
surface normal, so the drilling-axis (perpendicularity) error of a hole is the angle between
the measured and the true normal. To first order it is a zero-mean 2-D Gaussian vector in the
tangent plane with covariance ``C = C_meas + C_cal`` (:mod:`drillrivet.calibration.uncertainty`):
``C_meas`` from the reading noise of the one measurement, ``C_cal`` from the calibration, each
beam's 5 parameters carrying the Cramér-Rao bound of the design
(:func:`drillrivet.calibration.identifiability.parameter_crb`). Both scale with the reading
noise ``sigma``, so the design that minimises the error does not depend on ``sigma``. The
objective is the ``quantile`` (default 95 %) of the angle
(:func:`drillrivet.calibration.angles.angle_quantile_deg`).

Designs (:func:`make_design`): ``n_poses`` poses of a flat plate about the point ``c0`` where
the mean beam meets the rig's datum plane (:func:`drillrivet.calibration.example.datum_point`):
``n_poses // 2`` tilt axes evenly spread in azimuth, the plate tilted by ``tilt_deg`` about each
and set at ``-offset_mm`` and ``+offset_mm`` along the tilted normal; an odd ``n_poses`` adds the
untilted datum plane. Feasibility (:func:`feasibility`): every reading inside the rangefinders'
measuring range and every beam within ``max_incidence_deg`` of the plate normal.
:func:`envelope` lists surfaces tilted and shifted about the datum plane (where the head may
measure before an adjustment); :mod:`drillrivet.calibration.optimise` searches the family.

Assumptions: the datum-plane poses are known exactly here (the joint calibration from measured
points, :func:`drillrivet.calibration.calibrate`, reports their share), the reading noise is
white Gaussian with one ``sigma`` (mm), and the spindle is aligned with the measuring head.

Example
-------
>>> from drillrivet.calibration.example import true_rig
>>> rig = true_rig()
>>> planes = make_design(11, tilt_deg=10.0, offset_mm=10.0, rig=rig)
>>> m = design_metrics(rig, planes, sigma=0.01)
>>> m.rank.tolist(), m.axis_error_deg > m.floor_max_deg
([5, 5, 5, 5], True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drillrivet.calibration.angles import QUANTILE, angle_quantile_deg, quantiles_2x2
from drillrivet.calibration.beams import reading_jacobians, readings, tangent_basis
from drillrivet.calibration.identifiability import parameter_crb, rank_condition
from drillrivet.calibration.uncertainty import normal_covariance, normal_sensitivities
from drillrivet.foundation.errors import DescriptionError, OptionError

__all__ = ["DEFAULT_READING_RANGE", "DEFAULT_MAX_INCIDENCE_DEG", "PERPENDICULARITY_DEG",
           "make_design", "feasibility", "envelope", "normal_covariances", "DesignMetrics",
           "design_metrics", "axis_error_deg", "max_sigma_for", "surfaces_of"]

#: assumed measuring range of the rangefinders (mm): the seed-001 example design reads 10.6-57.6
DEFAULT_READING_RANGE = (10.0, 60.0)
#: assumed largest angle between a beam and the plate normal the rangefinders accept (deg)
DEFAULT_MAX_INCIDENCE_DEG = 30.0
#: perpendicularity requirement common in aircraft drilling (deg)
PERPENDICULARITY_DEG = 0.5


def make_design(n_poses: int, tilt_deg: float, offset_mm: float, rig=None,
                azimuth0_deg: float = 0.0) -> np.ndarray:
    """Datum-plane poses ``[a, b, c, d]`` (K, 4) of the design family (module docstring).

    Parameters
    ----------
    n_poses : int
        Number of poses K (>= 1). ``K // 2`` tilt axes at azimuths
        ``azimuth0_deg + 360 j / (K // 2)`` (from ``tangent_basis(n0)[0]``), each tilt at
        ``-offset_mm`` and ``+offset_mm``; an odd K adds the untilted datum plane.
    tilt_deg : float
        Tilt of the plate from the datum normal ``n0`` (deg).
    offset_mm : float
        Shift of the plate along its own normal, both signs (mm); positive is toward the
        rangefinders (shorter readings).
    rig : Rig, optional
        The rig whose ``datum_plane`` and mean beam fix ``n0`` and the pivot ``c0``
        (default: seed 001's Table 1 rig).

    Returns
    -------
    (K, 4) ndarray, unit normals oriented like ``n0`` (toward the rangefinders).

    Examples
    --------
    >>> P = make_design(5, 10.0, 5.0)
    >>> P.shape, bool(np.allclose(np.linalg.norm(P[:, :3], axis=1), 1))
    ((5, 4), True)
    >>> from drillrivet.calibration.example import true_rig
    >>> from drillrivet.calibration.angles import angle_deg
    >>> n0 = true_rig().datum_plane[:3]
    >>> [round(angle_deg(n, n0), 9) for n in P[:, :3]]
    [10.0, 10.0, 10.0, 10.0, 0.0]
    """
    from scipy.spatial.transform import Rotation

    from drillrivet.calibration.example import datum_point, true_rig

    if int(n_poses) != n_poses or n_poses < 1:
        raise OptionError("n_poses", f"must be a positive integer, got {n_poses!r}")
    rig = rig or true_rig()
    if rig.datum_plane is None:
        raise DescriptionError("datum_plane", "the rig has none to design the poses around", getattr(rig, "source", None))
    n0 = np.array(rig.datum_plane[:3], float)
    c0 = datum_point(rig)
    E = tangent_basis(n0)
    m = int(n_poses) // 2
    planes = []
    for j in range(m):
        az = math.radians(azimuth0_deg) + 2 * math.pi * j / m
        axis = math.cos(az) * E[0] + math.sin(az) * E[1]
        n = Rotation.from_rotvec(math.radians(tilt_deg) * axis).apply(n0)
        planes += [np.r_[n, n @ c0 - offset_mm], np.r_[n, n @ c0 + offset_mm]]
    if n_poses % 2:
        planes.append(np.r_[n0, n0 @ c0])
    return np.array(planes)


def feasibility(rig, planes, reading_range=DEFAULT_READING_RANGE,
                max_incidence_deg: float = DEFAULT_MAX_INCIDENCE_DEG) -> dict[str, float]:
    """Readings and incidence of a design against the rangefinders' limits.

    Returns ``min_reading_mm``, ``max_reading_mm``, ``max_incidence_deg`` and ``margin``: the
    smallest of ``L - lo``, ``hi - L`` (mm) and ``max_incidence - incidence`` (deg) over all
    beams and poses; the design is feasible when ``margin >= 0``.

    >>> from drillrivet.calibration.example import design_planes, true_rig
    >>> f = feasibility(true_rig(), design_planes())
    >>> round(f["min_reading_mm"], 1), round(f["max_reading_mm"], 1), f["margin"] > 0
    (10.6, 57.6, True)
    """
    P = np.asarray(planes, float)
    o, u = np.array(rig.origins), np.array(rig.directions)
    cos = np.abs(P[:, :3] @ u.T)
    inc = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    L = readings(o, u, P, check=False)
    lo, hi = reading_range
    margin = min(float(np.min(L - lo)), float(np.min(hi - L)),
                 float(max_incidence_deg - np.max(inc)))
    return {"min_reading_mm": float(np.min(L)), "max_reading_mm": float(np.max(L)),
            "max_incidence_deg": float(np.max(inc)), "margin": margin}

def envelope(rig=None, tilt_deg: float = 5.0, standoff_mm: float = 5.0,
             azimuths: int = 8) -> np.ndarray:
    """Surfaces (S, 4) the head may measure before the posture adjustment: the datum plane
    shifted by ``-standoff_mm, 0, +standoff_mm`` along its normal and the same three tilted by
    ``tilt_deg`` about ``azimuths`` axes through the pivot ``c0`` (row 0 is the datum plane).

    >>> S = envelope()
    >>> S.shape
    (27, 4)
    >>> from drillrivet.calibration.example import true_rig
    >>> bool(np.allclose(S[0], true_rig().datum_plane))
    True
    """
    from drillrivet.calibration.example import true_rig

    rig = rig or true_rig()
    flat = make_design(3, 0.0, standoff_mm, rig)              # -s, +s, datum
    out = [flat[2], flat[0], flat[1]]
    if tilt_deg > 0 and azimuths > 0:
        t = make_design(2 * azimuths, tilt_deg, standoff_mm, rig)
        t0 = make_design(2 * azimuths, tilt_deg, 0.0, rig)
        for j in range(azimuths):
            out += [t0[2 * j], t[2 * j], t[2 * j + 1]]
    return np.array(out)



def surfaces_of(rig, surfaces) -> np.ndarray:
    """``surfaces`` as (S, 4); ``None``: the rig's datum plane."""
    if surfaces is None:
        return np.array(rig.datum_plane, float)[None]
    S = np.asarray(surfaces, float)
    return S[None] if S.ndim == 1 else S


def normal_covariances(rig, cov, bases, sigma: float, surface=None) -> tuple[np.ndarray, np.ndarray]:
    """``(C_meas, C_cal)`` (3x3, rad^2) of the normal measured with ``rig`` on ``surface``
    (default: the datum plane), :func:`drillrivet.calibration.uncertainty.normal_covariance`
    at the noise-free readings."""
    o, u = np.array(rig.origins), np.array(rig.directions)
    plane = np.asarray(rig.datum_plane if surface is None else surface, float)
    L = readings(o, u, plane[None])[0]
    return normal_covariance(o, u, L, sigma, cov, bases, split=True)


@dataclass(frozen=True)
class DesignMetrics:
    """What a datum-plane design delivers (mm, degrees).

    Per beam, of its K x 5 Jacobian at the truth: ``rank``, ``condition`` (raw, columns in
    mm/mm and mm/rad, as :attr:`CalibrationResult.condition`) and ``condition_scaled``
    (column-normalised); ``param_std`` (N, 5): CRB standard deviations of
    ``(x, y, z, tilt1, tilt2)`` in mm and deg.

    Per measured surface (S,): ``normal_rms_deg`` ``sqrt(trace(C_meas + C_cal))``, ``axis_deg``
    the ``quantile`` of the drilling-axis error, ``floor_deg`` the same with a perfect
    calibration (reading noise of the measurement only), ``cal_deg`` the quantile of the
    calibration part alone (the fixed error one calibration leaves, over calibrations).
    ``axis_error_deg``, ``floor_max_deg`` and ``worst_surface`` summarise the worst surface.
    """

    n_poses: int
    sigma_mm: float
    quantile: float
    rank: np.ndarray
    condition: np.ndarray
    condition_scaled: np.ndarray
    param_std: np.ndarray
    surfaces: np.ndarray = field(repr=False)
    normal_rms_deg: np.ndarray = field(repr=False)
    axis_deg: np.ndarray = field(repr=False)
    floor_deg: np.ndarray = field(repr=False)
    cal_deg: np.ndarray = field(repr=False)
    param_cov: np.ndarray = field(repr=False)
    bases: np.ndarray = field(repr=False)

    @property
    def identifiable(self) -> bool:
        return bool(np.all(self.rank == 5))

    @property
    def worst_surface(self) -> int:
        return int(np.argmax(self.axis_deg))

    @property
    def axis_error_deg(self) -> float:
        """The objective: the largest drilling-axis error quantile over the surfaces."""
        return float(np.max(self.axis_deg))

    @property
    def floor_max_deg(self) -> float:
        return float(np.max(self.floor_deg))

    def as_row(self) -> dict[str, Any]:
        """A flat dict for :func:`drillrivet.reports.notebook.table` (mm, degrees)."""
        q = f"p{100 * self.quantile:g}"
        return {"poses": self.n_poses, "min rank": int(self.rank.min()),
                "max condition": float(self.condition.max()),
                "max origin std (mm)": float(self.param_std[:, :3].max()),
                "max tilt std (deg)": float(self.param_std[:, 3:].max()),
                "normal RMS (deg)": float(self.normal_rms_deg[self.worst_surface]),
                f"axis error {q} (deg)": self.axis_error_deg,
                f"perfect calibration {q} (deg)": self.floor_max_deg}


def design_metrics(rig, planes, sigma: float, *, quantile: float = QUANTILE,
                   surfaces=None) -> DesignMetrics:
    """Rank, condition number, CRB of the parameters and of the normal, and the drilling-axis
    error quantile of a datum-plane design (first order).

    Parameters
    ----------
    rig : Rig
        The true rig (the CRB is evaluated at the truth).
    planes : (K, 4) array
        The design's datum-plane poses.
    sigma : float
        Reading noise (mm), of the calibration readings and of the measurement.
    quantile : float
        Quantile of the drilling-axis error.
    surfaces : (4,) or (S, 4) array, optional
        Where the normal is measured (default: the rig's datum plane; see :func:`envelope`).

    Returns
    -------
    DesignMetrics (a non-identifiable design has ``inf`` errors and condition).

    Examples
    --------
    >>> from drillrivet.calibration.example import design_planes, true_rig
    >>> m = design_metrics(true_rig(), design_planes(), 0.01)
    >>> round(float(m.normal_rms_deg[0]), 4)               # docs/seed001.md Sect. 8
    0.0084
    >>> design_metrics(true_rig(), make_design(6, 0.0, 10.0), 0.01).rank.tolist()   # no tilt
    [2, 2, 2, 2]
    """
    P = np.asarray(planes, float)
    S = surfaces_of(rig, surfaces)
    cov, bases, _, _ = parameter_crb(rig, P, sigma)
    rank, cond, cond_s = rank_condition(reading_jacobians(rig.origins, rig.directions, P, bases))
    to_user = np.array([1, 1, 1, 180 / math.pi, 180 / math.pi])
    std = np.sqrt(np.einsum("nii->ni", cov)) * to_user
    ok = bool(np.all(rank == 5))
    B, Cm1 = _sensitivities(rig, S)                         # (S, N, 2, 5), (S, 2, 2) at sigma 1
    Cm = sigma ** 2 * Cm1
    floor = quantiles_2x2(Cm, quantile)
    if ok:
        Cc = np.einsum("snak,nkl,snbl->sab", B, cov, B)
        axis = quantiles_2x2(Cm + Cc, quantile)
        cal = quantiles_2x2(Cc, quantile)
        rms = np.degrees(np.sqrt(np.trace(Cm + Cc, axis1=1, axis2=2)))
    else:
        axis, cal, rms = (np.full(len(S), math.inf) for _ in range(3))
    return DesignMetrics(len(P), float(sigma), quantile, rank, cond, cond_s, std, S, rms, axis,
                         floor, cal, cov, bases)


_SENS_CACHE: dict = {}


def _sensitivities(rig, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per surface, in a tangent basis ``T`` of the measured normal: ``B[s, i] = T dn/dbeam_i``
    (2 x 5) and the reading-noise covariance at sigma = 1 mm (2 x 2), from
    :func:`drillrivet.calibration.uncertainty.normal_sensitivities`. They do not depend on the
    design, so they are cached."""
    o, u = np.array(rig.origins), np.array(rig.directions)
    key = (o.tobytes(), u.tobytes(), S.tobytes())
    if key not in _SENS_CACHE:
        L = readings(o, u, S)                                # (S, N)
        B = np.zeros((len(S), len(o), 2, 5))
        Cm = np.zeros((len(S), 2, 2))
        for k in range(len(S)):
            n, Gu, Bk = normal_sensitivities(o, u, L[k])
            T = tangent_basis(n)
            Gu = Gu @ T.T
            Cm[k] = Gu.T @ Gu
            B[k] = np.einsum("aj,njk->nak", T, Bk)
        if len(_SENS_CACHE) > 32:
            _SENS_CACHE.clear()
        _SENS_CACHE[key] = (B, Cm)
    return _SENS_CACHE[key]


def axis_error_deg(rig, planes, sigma: float, *, quantile: float = QUANTILE, surface=None,
                   bias=None) -> float:
    """The ``quantile`` (deg) of the drilling-axis error on one ``surface`` (default: the
    datum plane): the angle between the normal measured with the rig calibrated on ``planes``
    (``None``: a perfect calibration) and the true normal, at reading noise ``sigma`` (mm).
    ``bias`` (rad, 3-vector) adds a fixed error, e.g. :func:`nominal_bias`.

    >>> from drillrivet.calibration.example import design_planes, true_rig
    >>> a = axis_error_deg(true_rig(), design_planes(), 0.01)
    >>> round(axis_error_deg(true_rig(), design_planes(), 0.02) / a, 6)   # linear in sigma
    2.0
    >>> axis_error_deg(true_rig(), None, 0.01) < a                      # perfect calibration
    True
    """
    cov = bases = None
    if planes is not None:
        cov, bases, _, _ = parameter_crb(rig, planes, sigma)
        if not np.all(np.isfinite(cov)):
            return math.inf
    Cm, Cc = normal_covariances(rig, cov, bases, sigma, surface)
    return angle_quantile_deg(Cm + Cc, quantile, bias)


def max_sigma_for(rig, planes, target_deg: float = PERPENDICULARITY_DEG, *,
                  quantile: float = QUANTILE, surfaces=None) -> float:
    """The largest reading noise (mm) for which the drilling-axis error quantile meets
    ``target_deg`` on every surface (``planes=None``: a perfect calibration). Exact, since
    the first-order error is proportional to sigma.

    >>> from drillrivet.calibration.example import true_rig
    >>> s = max_sigma_for(true_rig(), None)
    >>> round(axis_error_deg(true_rig(), None, s), 9)
    0.5
    """
    e = max(axis_error_deg(rig, planes, 1.0, quantile=quantile, surface=s)
            for s in surfaces_of(rig, surfaces))
    return target_deg / e


