"""Identifiability of the beam parameters from a datum-plane design: rank and condition of
the reading Jacobians, the design checks, and the Cramér-Rao bound.

Identifiability (5 parameters per beam, not 6)
----------------------------------------------
The seed parameterises a beam by ``(x, y, z, m, n, q)`` with an un-normalised direction; its
reading ``|m| |d - n.p| / |n . m|`` (Eq. 18-19) does not change when ``(m, n, q)`` is scaled, so
``(0, 0, 0, m, n, q)`` is in the null space of every row of the 6x6 Newton matrix of Eq. (21):
the system is singular for *every* set of planes. What readings on known planes determine is
the origin (3) and the direction's two angles: with ``u(t) = (u + t1 e1 + t2 e2)/|...|``

    dL/dp = -n / (n . u),        dL/dt_j = -L (n . e_j) / (n . u).

Moving the origin along the beam, ``p -> p + s u``, changes *every* reading by ``-s``; with
absolute readings (known zero point) this is seen, so the origin's position along the beam is
identifiable. It is lost only if each rangefinder's zero is re-set (an unknown reading offset
``c``: ``(p + s u, c + s)`` gives the same readings, see ``tests/calibration/test_calibration.py``).

The 5-column Jacobian of a beam loses rank when

* there are fewer than 5 plane poses (rank <= K);
* the normals do not span 3-D (all normals orthogonal to some ``v``: moving ``p`` along ``v``
  is invisible; rank <= 4);
* the poses are pure translations of one plane (all normals equal; rank <= 2);
* all planes pass through one point of the beam (the readings are then all equal and
  rotating the beam about that point is invisible; rank 3).

:func:`check_design` tests these before solving and raises
:class:`drillrivet.foundation.errors.DesignNotIdentifiableError` naming what is lacking and the rank.

Example
-------
>>> from drillrivet.calibration.example import design_planes, true_rig
>>> C, E, rank, cond = parameter_crb(true_rig(), design_planes(), 0.01)
>>> rank.tolist(), round(float(np.sqrt(C[0, 1, 1])), 4)          # LR1 y, mm
([5, 5, 5, 5], 0.07)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from drillrivet.calibration.beams import (MIN_INCIDENCE, as_beams, as_planes, reading_jacobians,
                                          readings)
from drillrivet.foundation.errors import DesignNotIdentifiableError, MeasurementError, NotIdentifiableError

__all__ = ["RANK_TOL", "rank_condition", "check_design", "parameter_crb", "joint_crb",
           "diagnose", "as_distances"]

#: relative singular-value tolerance of every rank decision (column-normalised matrices)
RANK_TOL = 1e-8


def rank_condition(J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rank (relative tolerance :data:`RANK_TOL` on the column-normalised matrix), raw and
    column-scaled condition numbers (``inf`` when rank-deficient or wide) of a matrix (R, C)
    or a stack (..., R, C); scalars for one matrix.

    >>> r, c, cs = rank_condition(np.diag([1.0, 10.0]))
    >>> int(r), float(c), float(cs)
    (2, 10.0, 1.0)
    """
    J = np.asarray(J, float)
    cn = np.linalg.norm(J, axis=-2, keepdims=True)
    ss = np.linalg.svd(J / np.where(cn > 0, cn, 1.0), compute_uv=False)
    rank = np.where(ss[..., 0] > 0, np.sum(ss > RANK_TOL * ss[..., :1], axis=-1), 0)
    sr = np.linalg.svd(J, compute_uv=False)
    full = (J.shape[-2] >= J.shape[-1]) & (rank == J.shape[-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(full, sr[..., 0] / sr[..., -1], math.inf)
        cond_s = np.where(full, ss[..., 0] / ss[..., -1], math.inf)
    return rank.astype(int), cond, cond_s


def as_distances(distances, K: int, N: int) -> np.ndarray:
    """Validate the (K, N) readings: finite and positive (mm)."""
    if np.iscomplexobj(distances):      # numpy would drop the imaginary part
        raise MeasurementError("distances: a complex array; expected real readings (mm)")
    try:
        L = np.array(distances, dtype=float)
    except (TypeError, ValueError):
        raise MeasurementError("distances: expected a (K, N) array of numbers") from None
    if L.shape != (K, N):
        raise MeasurementError(f"distances: expected shape (K, N) = ({K}, {N}), got {L.shape}")
    bad = np.argwhere(~np.isfinite(L) | (L <= 0))
    if len(bad):
        k, i = bad[0]
        raise MeasurementError(f"distances[{k}, {i}] = {float(L[k, i])!r}: a reading must be a "
                               "positive finite number (mm)")
    return L


def check_design(planes, distances, nominal) -> None:
    """Raise :class:`DesignNotIdentifiableError` if the design cannot determine the beams.

    Checks, in order: fewer than 5 poses; pure translations of one plane; normals not spanning
    3-D; all planes through one point of a beam (planes concurrent and that beam's readings
    all equal); and, as a catch-all, each beam's Jacobian rank at the nominal values.
    """
    P = as_planes(planes)
    o, u, names = as_beams(nominal)
    L = as_distances(distances, len(P), len(o))
    K = len(P)
    cos = P[:, :3] @ u.T
    if np.any(np.abs(cos) < MIN_INCIDENCE):
        k, i = np.argwhere(np.abs(cos) < MIN_INCIDENCE)[0]
        raise MeasurementError(f"nominal beam '{names[i]}' is parallel to plane {k} "
                               f"(n . u = {cos[k, i]:.3g})")
    ranks = rank_condition(reading_jacobians(o, u, P))[0].tolist()
    worst = int(np.argmin(ranks))
    if K < 5:
        raise DesignNotIdentifiableError(
            f"fewer than 5 datum-plane poses ({K} given; each beam has 5 parameters)",
            ranks[worst], beam=None)
    nrank = int(rank_condition(P[:, :3].T)[0])            # rank of the normals (rows)
    if nrank == 1:
        raise DesignNotIdentifiableError(
            f"the {K} poses are pure translations of one plane (all normals parallel; tilt the "
            "datum plane about two axes)", ranks[worst])
    if nrank == 2:
        v = np.linalg.svd(P[:, :3])[2][-1]
        raise DesignNotIdentifiableError(
            f"the plane normals do not span 3-D (all orthogonal to {np.round(v, 6).tolist()}; "
            "an origin shift along it is invisible)", ranks[worst])
    scale = max(1.0, float(np.max(np.abs(P[:, 3]))))
    aug = np.c_[P[:, :3], -P[:, 3] / scale]
    if int(rank_condition(aug.T)[0]) <= 3:                # the planes share a point c
        c = np.linalg.lstsq(P[:, :3], P[:, 3], rcond=None)[0]
        for i in range(len(o)):
            spread = float(np.ptp(L[:, i]))
            if spread <= 1e-9 * (1.0 + float(np.max(L[:, i]))):
                through = c - float(np.mean(L[:, i])) * u[i]
                r = int(rank_condition(reading_jacobians(through, u[i], P)[0])[0])
                raise DesignNotIdentifiableError(
                    f"all {K} planes pass through one point {np.round(c, 4).tolist()} of the "
                    f"beam (its readings are all {np.mean(L[:, i]):.6g} mm; rotations about that "
                    "point are invisible)", r, beam=names[i])
    for i, r in enumerate(ranks):
        if r < 5:
            raise DesignNotIdentifiableError("the planes do not constrain every parameter at the "
                                             "nominal values", r, beam=names[i])


def parameter_crb(rig, planes, sigma: float):
    """Per-beam Cramér-Rao covariances (N, 5, 5) of ``(x, y, z, tilt1, tilt2)`` (mm, rad) on
    exactly known ``planes``, tilts about ``tangent_basis`` of each true direction, with those
    bases (N, 2, 3), the ranks (N,) and raw condition numbers (N,) of the K x 5 Jacobians.

    ``sigma^2 (J^T J)^-1`` with ``J`` the reading Jacobian at the truth; ``inf`` on the
    diagonal of a beam the design does not identify.
    """
    from drillrivet.calibration.beams import tangent_basis

    o, u, _ = as_beams(rig)
    E = tangent_basis(u).reshape(-1, 2, 3)
    J = reading_jacobians(o, u, np.asarray(planes, float), E)
    rank, cond, _ = rank_condition(J)
    C = np.tile(np.diag(np.full(5, math.inf)), (len(o), 1, 1))
    ok = rank == 5
    if ok.any():
        C[ok] = sigma ** 2 * np.linalg.inv(np.einsum("nki,nkj->nij", J[ok], J[ok]))
    return C, E, rank, cond


def joint_crb(rig, planes, points, sigma: float, point_sigma: float):
    """Cramér-Rao covariances (N, 5, 5) of the beams (mm, rad; tilts about ``tangent_basis`` of
    the true directions) when the K planes are estimated with them from ``points`` (K arrays
    (M_k, 3) on the planes) with point noise ``point_sigma`` and reading noise ``sigma`` (mm):
    the beam blocks of ``sigma^2 (J^T J)^-1``, ``J`` the joint Jacobian of
    :func:`drillrivet.calibration.program.residuals` at the truth. Returns (C, bases)."""
    from drillrivet.calibration.beams import tangent_basis
    from drillrivet.calibration.program import Problem, residuals

    o, u, _ = as_beams(rig)
    P = as_planes(planes)
    pb = Problem(readings(o, u, P), o, u, P, tuple(np.asarray(X, float) for X in points),
                 sigma / point_sigma)
    J = residuals(pb, np.zeros(pb.size))[1]
    full = sigma ** 2 * np.linalg.inv(J.T @ J)
    N = len(o)
    return (np.array([full[5 * i:5 * i + 5, 5 * i:5 * i + 5] for i in range(N)]),
            tangent_basis(u).reshape(N, 2, 3))


def diagnose(rig, planes) -> dict[str, Any]:
    """What :func:`check_design` says of a design on noise-free readings, beside the rank of
    each beam's Jacobian at the truth.

    Returns ``identifiable`` (bool), ``message`` (the error's text, or ``"identifiable"``),
    ``rank_reported`` (the rank the error names, or 5) and ``ranks`` (N,) at the truth.

    >>> from drillrivet.calibration.design import make_design
    >>> d = diagnose(None, make_design(6, 0.0, 10.0))
    >>> d["identifiable"], d["ranks"].tolist()
    (False, [2, 2, 2, 2])
    """
    from drillrivet.calibration.example import true_rig

    rig = rig or true_rig()
    P = np.asarray(planes, float)
    o, u, _ = as_beams(rig)
    ranks = rank_condition(reading_jacobians(o, u, P))[0]
    try:
        check_design(P, readings(o, u, P), rig)
    except NotIdentifiableError as exc:
        return {"identifiable": False, "message": str(exc),
                "rank_reported": getattr(exc, "rank", None), "ranks": ranks}
    return {"identifiable": True, "message": "identifiable", "rank_reported": 5, "ranks": ranks}
