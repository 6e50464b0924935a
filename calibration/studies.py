"""The Monte Carlo of the calibration (and the normal measured with its result), seeded.

:func:`monte_carlo` is the one simulation: each trial draws Gaussian reading noise on a
design, optionally noisy (and contaminated) points on each datum plane, calibrates with
:func:`drillrivet.calibration.calibrate` (Drake) and, with ``two_step``, also the two-step
estimate (fit each plane alone, then calibrate against the fits); then measures the normal of
each surface with :func:`drillrivet.calibration.measure_normal` from fresh readings, with the
calibrated and with the true rig. The predictions it is compared with come from
:mod:`drillrivet.calibration.identifiability` (parameters) and
:mod:`drillrivet.calibration.uncertainty` (the normal).

Example
-------
>>> from drillrivet.calibration.example import design_planes, true_rig
>>> out = monte_carlo(true_rig(), design_planes(), 0.01, trials=3, seed=1)
>>> out["axis_error_deg"].shape, out["param_error"].shape, out["failures"]
((3, 1), (3, 4, 5), 0)
"""

from __future__ import annotations

import math
import sys
from typing import Any

import numpy as np

from drillrivet.calibration.angles import angle_deg
from drillrivet.calibration.beams import readings, tangent_basis

__all__ = ["perturbed_start", "design_points", "noisy_points", "beam_errors", "monte_carlo"]

#: (x, y, z, tilt1, tilt2) from mm and rad to mm and degrees
TO_USER = np.array([1.0, 1.0, 1.0, 180 / math.pi, 180 / math.pi])


def perturbed_start(rng: np.random.Generator, origins, directions, mm: float = 3.0,
                    deg: float = 5.0) -> tuple[np.ndarray, np.ndarray]:
    """Origins ``mm`` and directions ``deg`` off, each in a random direction (seeded ``rng``):
    the nominal values of a calibration test or benchmark. Read-only inputs are fine.

    >>> o, u = perturbed_start(np.random.default_rng(0), [[0.0, 0, 0]], [[0.0, 0, -1]])
    >>> round(float(np.linalg.norm(o)), 12), round(angle_deg(u[0], [0, 0, -1]), 9)
    (3.0, 5.0)
    """
    from scipy.spatial.transform import Rotation

    origins, directions = np.array(origins, float), np.array(directions, float)
    d = rng.normal(size=origins.shape)
    o = origins + mm * d / np.linalg.norm(d, axis=1, keepdims=True)
    u = []
    for v in directions:
        ax = np.cross(v, rng.normal(size=3))
        u.append(Rotation.from_rotvec(math.radians(deg) * ax / np.linalg.norm(ax)).apply(v))
    return o, np.array(u)


def design_points(rig, planes, per_plane: int = 30, patch_mm: float = 80.0,
                  seed: int = 0) -> list[np.ndarray]:
    """Exact points (K arrays (per_plane, 3)) on each plane, uniform in a ``patch_mm`` square
    about where the mean beam meets it: where a probe would touch the datum plate.

    >>> from drillrivet.calibration.example import design_planes, true_rig
    >>> P = design_planes()
    >>> X = design_points(true_rig(), P, 5)
    >>> len(X), X[0].shape, bool(np.abs(X[3] @ P[3, :3] - P[3, 3]).max() < 1e-12)
    (11, (5, 3), True)
    """
    rng = np.random.default_rng(seed)
    o, u = np.array(rig.origins).mean(axis=0), np.array(rig.directions).mean(axis=0)
    out = []
    for plane in np.asarray(planes, float):
        n, d = plane[:3], plane[3]
        c = o + u * (d - n @ o) / (n @ u)
        out.append(c + rng.uniform(-patch_mm / 2, patch_mm / 2, (per_plane, 2)) @ tangent_basis(n))
    return out


def noisy_points(rng, points, planes, sigma_p: float, outlier_fraction: float = 0.0,
                 outlier_mm=(0.5, 3.0), outlier_rng=None
                 ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """``points`` with isotropic Gaussian noise ``sigma_p`` (mm) and a share of gross outliers
    moved off their plane by a uniform ``outlier_mm`` range, either sign; returns the points
    and the outlier masks. The outliers are drawn from ``outlier_rng`` (default ``rng``): with
    a separate generator the Gaussian noise is the same with and without outliers."""
    orng = rng if outlier_rng is None else outlier_rng
    out, masks = [], []
    for X, plane in zip(points, np.asarray(planes, float)):
        Y = X + rng.normal(0.0, sigma_p, X.shape)
        bad = np.zeros(len(X), bool)
        m = int(round(outlier_fraction * len(X)))
        if m:
            bad[orng.choice(len(X), m, replace=False)] = True
            Y[bad] += (orng.choice([-1.0, 1.0], m) * orng.uniform(*outlier_mm, m))[:, None] \
                * plane[:3]
        out.append(Y)
        masks.append(bad)
    return out, masks


def beam_errors(origins, directions, truth) -> np.ndarray:
    """(N, 5) errors of ``(x, y, z, tilt1, tilt2)`` in mm and degrees, tilts about
    ``tangent_basis`` of the true directions."""
    o, u = np.array(truth.origins), np.array(truth.directions)
    e = np.zeros((len(o), 5))
    e[:, :3] = np.asarray(origins) - o
    e[:, 3:] = np.einsum("nkj,nj->nk", tangent_basis(u).reshape(-1, 2, 3),
                         np.asarray(directions) - u)
    return e * TO_USER


def monte_carlo(rig, planes, sigma: float, trials: int = 500, seed: int = 0, *, nominal=None,
                surfaces=None, points=None, point_sigma: float | None = None,
                outlier_fraction: float = 0.0, outliers: str = "none", two_step: bool = False,
                measure: bool = True, progress: bool = False) -> dict[str, Any]:
    """Seeded Monte Carlo of calibration (plus normal measurement) on one design.

    Parameters
    ----------
    rig : Rig
        The truth.
    planes : (K, 4) array
        The datum-plane poses.
    sigma : float
        Reading noise (mm), given to the calibration.
    nominal : optional
        Starting values (default ``rig`` itself).
    surfaces : optional
        Where the normal is measured (default: the datum plane).
    points : K arrays (M_k, 3), optional
        Exact points on the planes (:func:`design_points`): each trial calibrates from them
        with noise ``point_sigma`` (given to the calibration) and ``outlier_fraction`` gross
        outliers (from their own generator, so that runs with and without outliers share the
        Gaussian noise), fitted with the ``outliers`` policy; without, from the exact planes.
    two_step : bool
        Also the two-step estimate (each plane fitted alone, then the beams against the fits).
    measure : bool
        Measure the normal on ``surfaces`` after each calibration.

    Returns
    -------
    dict with ``param_error`` (T, N, 5) in mm and deg (tilts about ``tangent_basis`` of the
    true directions), ``two_step_error`` (T, N, 5) or ``None``, ``axis_error_deg`` (T, S)
    with the calibrated rig, ``floor_error_deg`` (T, S) with the true rig, ``reported_deg``
    (T, S) the ``uncertainty_deg`` of each calibrated measurement, ``failures`` (trials
    whose calibration raised, skipped), ``trials``, ``sigma_mm``, ``seed``, ``surfaces``.
    """
    from tqdm import tqdm

    from drillrivet.calibration.calibrate import calibrate
    from drillrivet.calibration.design import surfaces_of
    from drillrivet.calibration.normal import measure_normal
    from drillrivet.calibration.planes import fit_plane
    from drillrivet.foundation.errors import DrillrivetError

    P = np.asarray(planes, float)
    S = surfaces_of(rig, surfaces)
    o, u = np.array(rig.origins), np.array(rig.directions)
    L0, Ls0 = readings(o, u, P), readings(o, u, S)
    rng = np.random.default_rng(seed)
    orng = np.random.default_rng([seed, 1])               # outliers: the noise stays paired
    start = rig if nominal is None else nominal
    opts = {"sigma": sigma, "accept_poor_fit": True}
    ax, fl, rep, perr, terr = [], [], [], [], []
    failures = 0
    for _ in tqdm(range(trials), file=sys.stderr, desc="Monte Carlo", disable=not progress):
        L = L0 + rng.normal(0.0, sigma, L0.shape)
        Ls = Ls0 + rng.normal(0.0, sigma, Ls0.shape)
        datum = P
        if points is not None:
            datum, _ = noisy_points(rng, points, P, point_sigma, outlier_fraction,
                                    outlier_rng=orng)
        try:
            if points is None:
                res = calibrate(P, L, start, **opts)
            else:
                res = calibrate(datum, L, start, point_sigma=point_sigma, outliers=outliers,
                                **opts)
            if two_step:
                fitted = np.array([fit_plane(X, outliers, orient=o.mean(axis=0)).plane
                                   for X in datum]) if points is not None else P
                two = calibrate(fitted, L, start, **opts)
        except DrillrivetError:
            failures += 1
            continue
        perr.append(beam_errors(res.origins, res.directions, rig))
        if two_step:
            terr.append(beam_errors(two.origins, two.directions, rig))
        if not measure:
            continue
        a, f, r = [], [], []
        for s, ls in zip(S, Ls):
            m = measure_normal(res, ls, sigma=sigma, check=False)
            a.append(angle_deg(m.normal, s[:3]))
            r.append(m.uncertainty_deg)
            f.append(angle_deg(measure_normal((o, u), ls, sigma=sigma, check=False).normal, s[:3]))
        ax.append(a)
        fl.append(f)
        rep.append(r)
    shape = (-1, len(S))
    return {"axis_error_deg": np.array(ax).reshape(shape),
            "floor_error_deg": np.array(fl).reshape(shape),
            "reported_deg": np.array(rep).reshape(shape),
            "param_error": np.array(perr).reshape(-1, len(o), 5),
            "two_step_error": np.array(terr).reshape(-1, len(o), 5) if two_step else None,
            "failures": failures, "trials": trials, "sigma_mm": float(sigma), "seed": seed,
            "surfaces": S}
