"""Beam model: a rangefinder beam as a ray, its reading on a plane, and the point it measures.

A beam has an origin ``p`` (its zero point, mm) and a unit direction ``u`` pointing toward the
surface. On the plane ``n . x = d`` (unit ``n``) the ray ``p + t u`` (Eq. 17) meets the plane at
``Q = p + L u`` (Eq. 18, corrected) with the reading (Eq. 19)

    L = (d - n . p) / (n . u).

Seed 001 writes Eq. (18)-(19) with an un-normalised direction ``(m, n, q)`` and the absolute
value ``L = |P Q|``; :func:`seed_reading` implements that form. It is homogeneous of degree 0
in ``(m, n, q)``: scaling the direction does not change ``L``, which is why the seed's 6x6 Newton
system (Eq. 20-21) is singular (see :mod:`drillrivet.calibration.calibrate`).

Example
-------
>>> import numpy as np
>>> p, u = np.array([0.0, 0, 50]), np.array([0.0, 0, -1])
>>> plane = np.array([0.0, 0, 1, 10])              # z = 10
>>> float(readings(p[None], u[None], plane[None])[0, 0])
40.0
>>> surface_points(p[None], u[None], [40.0]).tolist()
[[0.0, 0.0, 10.0]]
"""

from __future__ import annotations

import numpy as np

from drillrivet.foundation.errors import MeasurementError
from drillrivet.foundation.rotations import tangent_basis  # noqa: F401  (one tangent basis, re-exported)

#: |n| - 1 tolerance of a datum plane's normal
PLANE_UNIT_TOL = 1e-6
#: smallest |n . u| accepted (beam at most ~89.9 deg from the plane normal)
MIN_INCIDENCE = 1e-3


def as_planes(planes, tol: float = PLANE_UNIT_TOL) -> np.ndarray:
    """Validate a (K, 4) array of planes ``[a, b, c, d]`` with unit normals (rows named 0-based)."""
    if np.iscomplexobj(planes):
        raise MeasurementError("planes: a complex array; expected real numbers [a, b, c, d]")
    try:
        P = np.asarray(planes, dtype=float)
    except (TypeError, ValueError):
        raise MeasurementError("planes: expected a (K, 4) array of numbers [a, b, c, d]") from None
    if P.ndim != 2 or P.shape[1] != 4:
        raise MeasurementError(f"planes: expected a (K, 4) array [a, b, c, d], got shape {P.shape}")
    if len(P) == 0:
        raise MeasurementError("planes: no datum-plane poses (a (0, 4) array)")
    bad = ~np.all(np.isfinite(P), axis=1)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise MeasurementError(f"plane {k}: not finite: {P[k].tolist()}")
    norm = np.linalg.norm(P[:, :3], axis=1)
    bad = np.abs(norm - 1.0) > tol
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise MeasurementError(f"plane {k}: normal (a, b, c) is not a unit vector "
                               f"(norm {norm[k]:.9g}, tolerance {tol:g})")
    return P


def readings(origins, directions, planes, *, check: bool = True) -> np.ndarray:
    """Readings ``L[k, i] = (d_k - n_k . p_i) / (n_k . u_i)`` of N beams on K planes (mm).

    With ``check`` a beam (nearly) parallel to a plane or a plane behind a beam (``L <= 0``)
    raises :class:`MeasurementError`.
    """
    P = as_planes(planes)
    o = np.atleast_2d(np.asarray(origins, float))
    u = np.atleast_2d(np.asarray(directions, float))
    cos = P[:, :3] @ u.T                                 # (K, N)
    if check and np.any(np.abs(cos) < MIN_INCIDENCE):
        k, i = np.argwhere(np.abs(cos) < MIN_INCIDENCE)[0]
        raise MeasurementError(f"beam {i} is parallel to plane {k} (n . u = {cos[k, i]:.3g})")
    L = (P[:, 3:4] - P[:, :3] @ o.T) / cos
    if check and np.any(L <= 0):
        k, i = np.argwhere(L <= 0)[0]
        raise MeasurementError(f"plane {k} is behind beam {i} (reading {L[k, i]:.6g} mm)")
    return L


def intersect(origin, direction, plane) -> np.ndarray:
    """Point where the beam ray meets the plane, Eq. (17)-(18) (all three coordinates).

    >>> intersect([0, 0, 50], [0, 0.6, -0.8], [0, 0, 1, 10]).tolist()
    [0.0, 30.0, 10.0]
    """
    p, u = np.asarray(origin, float), np.asarray(direction, float)
    n, d = np.asarray(plane, float)[:3], float(np.asarray(plane, float)[3])
    return p + u * (d - n @ p) / (n @ u)


def length(origin, point) -> float:
    """Distance ``|P Q|`` from the beam's zero point to the point it hits, Eq. (19)."""
    return float(np.linalg.norm(np.asarray(point, float) - np.asarray(origin, float)))


def seed_reading(origin, mnq, plane) -> float:
    """Seed 001's reading, Eq. (18)-(19) as printed: un-normalised ``(m, n, q)``, ``L = |P Q|``.

    Homogeneous of degree 0 in ``mnq``:

    >>> seed_reading([0, 0, 50], [0, 0, -1], [0, 0, 1, 10]) == seed_reading([0, 0, 50], [0, 0, -7], [0, 0, 1, 10])
    True
    """
    return length(origin, intersect(origin, mnq, plane))


def surface_points(origins, directions, distances) -> np.ndarray:
    """The points ``p_i + L_i u_i`` that readings put on the surface, (N, 3)."""
    o = np.atleast_2d(np.asarray(origins, float))
    u = np.atleast_2d(np.asarray(directions, float))
    return o + np.asarray(distances, float).reshape(-1, 1) * u


def reading_jacobians(origins, directions, planes, bases=None) -> np.ndarray:
    """(N, K, 5) reading Jacobians of N beams on K planes w.r.t. each beam's 5 parameters.

    Parameters: the origin (3, mm) and two small rotations ``t1, t2`` (rad) of the direction,
    ``u(t) = (u + t1 e1 + t2 e2) / |...|`` with ``(e1, e2) = bases[i]`` (default
    :func:`tangent_basis`). ``dL/dp = -n / (n . u)`` and ``dL/dt_j = -L (n . e_j) / (n . u)``.
    """
    P = np.asarray(planes, float)
    o = np.atleast_2d(np.asarray(origins, float))
    u = np.atleast_2d(np.asarray(directions, float))
    E = tangent_basis(u) if bases is None else np.asarray(bases, float).reshape(len(u), 2, 3)
    n = P[:, :3]
    cos = n @ u.T                                         # (K, N)
    L = (P[:, 3:4] - n @ o.T) / cos
    nE = np.einsum("kj,ntj->nkt", n, E)                   # (N, K, 2)
    return np.concatenate([-n[None, :, :] / cos.T[:, :, None],
                           -(L / cos).T[:, :, None] * nE], axis=2)


def reading_jacobian(origin, direction, planes, basis=None) -> np.ndarray:
    """Jacobian (K, 5) of one beam's readings on K planes (:func:`reading_jacobians`)."""
    return reading_jacobians(origin, direction, planes,
                             None if basis is None else np.asarray(basis, float)[None])[0]


def as_beams(nominal, what: str = "nominal") -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """``(origins, unit directions, names)`` of a Rig, a calibration result or a pair
    ``(origins, directions)`` of (N, 3) arrays (copies: read-only inputs are fine)."""
    if hasattr(nominal, "origins") and hasattr(nominal, "directions"):
        return (np.array(nominal.origins, float), np.array(nominal.directions, float),
                tuple(nominal.names))
    try:
        o, u = nominal
        o, u = np.array(o, dtype=float), np.array(u, dtype=float)
    except (TypeError, ValueError):
        raise MeasurementError(f"{what}: expected a Rig or a pair (origins, directions) of "
                               "(N, 3) arrays") from None
    if o.ndim != 2 or o.shape[1] != 3 or u.shape != o.shape:
        raise MeasurementError(f"{what}: expected two (N, 3) arrays, got {o.shape}, {u.shape}")
    if not (np.all(np.isfinite(o)) and np.all(np.isfinite(u))):
        raise MeasurementError(f"{what}: origins and directions must be finite")
    nu = np.linalg.norm(u, axis=1)
    if np.any(nu == 0):
        raise MeasurementError(f"{what}: direction {int(np.argmin(nu))} is zero")
    return o, u / nu[:, None], tuple(f"L{i + 1}" for i in range(len(o)))
