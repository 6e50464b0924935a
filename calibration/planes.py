"""Plane fitting: the eigenvalue method of seed 001, Eq. (1)-(15), and three outlier policies.

The plane is ``a x + b y + c z = d`` with a unit normal ``(a, b, c)``. The best fit in the
least-squares sense of perpendicular distances (Eq. 3) passes through the centroid (Eq. 6) and
its normal is the eigenvector of the smallest eigenvalue of the centred scatter matrix
``A`` (Eq. 10-15); that eigenvalue is the sum of squared distances (Eq. 13).

Outlier policies (:func:`fit_plane`, ``policy=``):

``"none"``
    one eigen fit on all points.
``"seed"``
    the loop of seed 001, Sect. 1.1 steps (1)-(6), exactly as printed: ``d_i`` are the
    *absolute* distances (Eq. 8), ``sigma`` is their standard deviation about their own mean
    (Eq. 16, ``n - 1``), points with ``d_i > 2 sigma`` are dropped, and the fit is repeated
    until no point is dropped. Because ``d_i >= 0`` is compared with twice the spread of the
    ``d_i`` (not with their RMS), this loop drops about 23 % of *clean* Gaussian points in its
    first round and keeps eroding the set (docs/seed001.md has the numbers).
``"ksigma"``
    the conventional reading: signed residuals, ``sigma`` = RMS residual with ``n - 3``
    degrees of freedom, drop ``|r_i| > k sigma`` (default ``k = 3``), repeat until none dropped.
``"ransac"``
    RANSAC over 3-point samples (seeded), inlier threshold ``k`` times a robust scale from the
    least-median-of-squares sample unless ``threshold`` is given, then an eigen refit on the
    consensus set.

Too few points (< 3), collinear or coincident points and a loop that would leave fewer than 3
points raise :class:`drillrivet.foundation.errors.DegenerateFitError`.

Example
-------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> xy = rng.uniform(-50, 50, (200, 2))
>>> pts = np.c_[xy, 10 + 0.1 * xy[:, 0]]          # z = 10 + 0.1 x
>>> fit = fit_plane(pts)
>>> (np.round(fit.plane, 6) + 0.0).tolist()
[-0.099504, 0.0, 0.995037, 9.950372]
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from math import comb

import numpy as np

from drillrivet.foundation.errors import DegenerateFitError, MeasurementError

POLICIES = ("none", "seed", "ksigma", "ransac")
#: relative tolerances of the degeneracy tests (on lengths, not squared lengths)
COLLINEAR_TOL = 1e-7
COINCIDENT_TOL = 1e-10


@dataclass(frozen=True)
class PlaneFit:
    """Result of a plane fit.

    ``normal`` (unit) and ``d`` with ``normal . x = d``; ``inliers`` is the boolean mask of the
    points kept; ``rounds`` the number of rejection rounds that removed points; ``rms`` the
    RMS perpendicular residual of the inliers (mm); ``eigenvalues`` of the final scatter
    matrix, ascending (Eq. 14); for RANSAC ``sampling`` is ``"exhaustive"`` (every 3-point
    subset) or ``"random"``, ``samples`` the number of 3-point samples drawn and ``threshold``
    the inlier distance used (mm; ``None`` for the other policies).
    """

    normal: np.ndarray
    d: float
    inliers: np.ndarray
    rounds: int
    policy: str
    rms: float
    eigenvalues: np.ndarray
    sampling: str | None = None
    samples: int | None = None
    threshold: float | None = None

    @property
    def plane(self) -> np.ndarray:
        """``[a, b, c, d]``."""
        return np.r_[self.normal, self.d]

    @property
    def n_inliers(self) -> int:
        return int(np.count_nonzero(self.inliers))

    @property
    def n_rejected(self) -> int:
        return int(self.inliers.size - self.n_inliers)


def _as_points(points) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise DegenerateFitError(f"expected an (n, 3) array of points, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(p), axis=1))[0])
        raise DegenerateFitError(f"point {bad} is not finite: {p[bad].tolist()}")
    if len(p) < 3:
        raise DegenerateFitError(f"a plane needs at least 3 points, got {len(p)}")
    return p


def fit_plane_eigen(points, orient=None) -> tuple[np.ndarray, float, np.ndarray]:
    """Eigenvalue plane fit, Eq. (1)-(15): ``(normal, d, eigenvalues)``.

    The normal is oriented so that ``d >= 0`` (the seed's convention; for a plane through the
    origin, ``d = 0``, so that its largest component is positive), or, if ``orient`` (a point)
    is given, so that the normal points from the plane toward ``orient`` (by the first rule
    when ``orient`` lies on the plane).

    >>> n, d, lam = fit_plane_eigen([[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1]])
    >>> n.tolist(), d
    ([0.0, 0.0, 1.0], 1.0)
    """
    p = _as_points(points)
    centroid = p.mean(axis=0)                           # Eq. (6): the plane holds the centroid
    delta = p - centroid                                # Eq. (7)-(8)
    lam, vec = np.linalg.eigh(delta.T @ delta)          # Eq. (10)-(14), ascending
    scale = max(1.0, float(np.max(np.abs(p)))) * np.sqrt(len(p))
    if np.sqrt(max(lam[2], 0.0)) <= COINCIDENT_TOL * scale:
        raise DegenerateFitError(f"the {len(p)} points coincide: no plane is determined")
    if np.sqrt(max(lam[1], 0.0)) <= COLLINEAR_TOL * np.sqrt(lam[2]):
        raise DegenerateFitError(f"the {len(p)} points are collinear: no plane is determined")
    normal = vec[:, 0]                                  # Eq. (15)
    d = float(normal @ centroid)
    side = 0.0 if orient is None else float(normal @ np.asarray(orient, float) - d)
    if side < 0 or (side == 0 and (d < 0 or (d == 0 and normal[np.argmax(np.abs(normal))] < 0))):
        normal, d = -normal, -d
    return normal, d, lam


def plane_residuals(plane, points) -> np.ndarray:
    """Signed distances ``n . x - d`` of ``points`` (n, 3) from ``plane = [a, b, c, d]``."""
    plane = np.asarray(plane, float)
    return np.asarray(points, float) @ plane[:3] - plane[3]


def _result(p, mask, rounds, policy, orient, sampling=None, samples=None,
            threshold=None) -> PlaneFit:
    normal, d, lam = fit_plane_eigen(p[mask], orient)
    r = plane_residuals(np.r_[normal, d], p[mask])
    return PlaneFit(normal, d, mask, rounds, policy, float(np.sqrt(np.mean(r ** 2))), lam,
                    sampling, samples, threshold)


def fit_plane_seed_loop(points, *, factor: float = 2.0, orient=None) -> PlaneFit:
    """Seed 001's outlier loop, steps (1)-(6) with Eq. (16), exactly as printed.

    ``d_i = |a dx_i + b dy_i + c dz_i|`` (Eq. 8); ``sigma = sqrt(sum (d_i - mean d)^2/(n-1))``
    (Eq. 16); drop every point with ``d_i > factor * sigma``; refit; stop when none is dropped.

    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> pts = np.c_[rng.uniform(-50, 50, (1000, 2)), rng.normal(0, 0.01, 1000)]
    >>> fit_plane_seed_loop(pts)      # clean data, yet the loop eats every point
    Traceback (most recent call last):
    ...
    drillrivet.foundation.errors.DegenerateFitError: the printed outlier loop (Eq. 16) would leave 2 of 1000 points after round 13: no plane is determined
    """
    p = _as_points(points)
    mask = np.ones(len(p), bool)
    rounds = 0
    while True:
        normal, d, _ = fit_plane_eigen(p[mask])
        di = np.abs(plane_residuals(np.r_[normal, d], p[mask]))
        sigma = float(np.std(di, ddof=1))
        drop = di > factor * sigma
        if not drop.any():
            return _result(p, mask, rounds, "seed", orient)
        if mask.sum() - drop.sum() < 3:
            err = DegenerateFitError(
                f"the printed outlier loop (Eq. 16) would leave {mask.sum() - drop.sum()} of "
                f"{len(p)} points after round {rounds + 1}: no plane is determined")
            err.rounds = rounds + 1
            raise err
        idx = np.flatnonzero(mask)
        mask[idx[drop]] = False
        rounds += 1


def fit_plane_ksigma(points, *, k: float = 3.0, orient=None) -> PlaneFit:
    """Conventional k-sigma rejection: signed residuals, RMS sigma (n - 3 dof), ``|r| > k sigma``.

    >>> import numpy as np
    >>> rng = np.random.default_rng(1)
    >>> pts = np.c_[rng.uniform(-50, 50, (1000, 2)), rng.normal(0, 0.01, 1000)]
    >>> pts[:5, 2] += 1.0                       # five gross outliers
    >>> fit = fit_plane_ksigma(pts)
    >>> bool(fit.inliers[:5].any()), fit.n_rejected < 20
    (False, True)
    """
    if k <= 0:
        raise DegenerateFitError(f"k must be positive, got {k}")
    p = _as_points(points)
    mask = np.ones(len(p), bool)
    rounds = 0
    while mask.sum() > 3:
        normal, d, _ = fit_plane_eigen(p[mask])
        r = plane_residuals(np.r_[normal, d], p[mask])
        sigma = float(np.sqrt(r @ r / (mask.sum() - 3)))
        drop = np.abs(r) > k * sigma
        if not drop.any():
            break
        if mask.sum() - drop.sum() < 3:
            raise DegenerateFitError(
                f"{k:g}-sigma rejection would leave {mask.sum() - drop.sum()} of {len(p)} "
                f"points after round {rounds + 1}: no plane is determined")
        idx = np.flatnonzero(mask)
        mask[idx[drop]] = False
        rounds += 1
    return _result(p, mask, rounds, "ksigma", orient)


def _sample_planes(p: np.ndarray, samples: np.ndarray):
    """Planes ``(normals, d)`` through the non-degenerate 3-point samples (S, 3) of ``p``, and
    the mask (S,) of those samples (a sample is collinear when the area of its triangle is at
    most ``COLLINEAR_TOL`` times its longest edge from the first point squared)."""
    a, b, c = p[samples[:, 0]], p[samples[:, 1]], p[samples[:, 2]]
    nrm = np.cross(b - a, c - a)
    size = np.linalg.norm(nrm, axis=1)
    span = np.maximum(np.linalg.norm(b - a, axis=1), np.linalg.norm(c - a, axis=1))
    ok = size > COLLINEAR_TOL * span ** 2
    nrm = nrm[ok] / size[ok, None]
    return nrm, np.einsum("ij,ij->i", nrm, a[ok]), ok


def fit_plane_ransac(points, *, k: float = 3.0, threshold: float | None = None,
                     iterations: int = 300, seed: int = 0, orient=None) -> PlaneFit:
    """RANSAC on 3-point samples, then an eigen refit on the consensus set.

    ``threshold`` (mm) is the inlier distance (inclusive); if ``None`` it is ``k`` times the
    reweighted robust scale of the least-median-of-squares sample (Rousseeuw: ``s0 = 1.4826
    (1 + 5/(n-3)) sqrt(median r^2)``, then the RMS of the residuals within ``2.5 s0`` with
    ``m - 3`` degrees of freedom), and at least ``1e-9 max(1, max |x|)`` (exact data). All
    3-point subsets are tried when there are at most ``iterations`` of them, otherwise
    ``iterations`` random ones (3 distinct points each) from ``numpy.random.default_rng(seed)``.
    The consensus set is the sample's with the most inliers, then the least sum of their
    squared distances.

    >>> import numpy as np
    >>> rng = np.random.default_rng(2)
    >>> pts = np.c_[rng.uniform(-50, 50, (100, 2)), rng.normal(0, 0.01, 100)]
    >>> pts[:30, 2] += rng.uniform(1, 5, 30)      # 30 % gross outliers
    >>> fit = fit_plane_ransac(pts)
    >>> bool(fit.inliers[:30].any()), bool(abs(fit.normal[2]) > 1 - 1e-6)
    (False, True)
    """
    if not k > 0:
        raise DegenerateFitError(f"k must be positive, got {k}")
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) \
            or iterations < 1:
        raise DegenerateFitError(f"iterations must be a positive integer, got {iterations!r}")
    p = _as_points(points)
    fit_plane_eigen(p)                                   # coincident / collinear sets
    n = len(p)
    exhaustive = comb(n, 3) <= iterations
    if exhaustive:
        samples = np.array(list(combinations(range(n), 3)))
    else:
        rng = np.random.default_rng(seed)
        samples = np.array([rng.choice(n, 3, replace=False) for _ in range(iterations)])
    nrm, dd, ok = _sample_planes(p, samples)
    if not ok.any():
        raise DegenerateFitError(f"every 3-point sample of the {n} points is collinear: "
                                 "no plane is determined")
    res = np.abs(p @ nrm.T - dd)                        # (n, S)
    scale = max(1.0, float(np.max(np.abs(p))))
    if threshold is None:
        med = np.median(res ** 2, axis=0)
        best = int(np.argmin(med))
        s0 = 1.4826 * (1.0 + 5.0 / max(n - 3, 1)) * np.sqrt(med[best])
        w = res[:, best] <= 2.5 * s0                      # Rousseeuw's reweighted scale
        robust = np.sqrt(np.sum(res[w, best] ** 2) / max(int(w.sum()) - 3, 1))
        threshold = max(k * robust, 1e-9 * scale)
    elif not threshold > 0:
        raise DegenerateFitError(f"threshold must be positive, got {threshold}")
    inl = res <= threshold
    count = inl.sum(axis=0)
    sse = np.where(inl, res ** 2, 0.0).sum(axis=0)
    best = int(np.lexsort((sse, -count))[0])             # most inliers, then least error
    mask = inl[:, best].copy()
    if mask.sum() < 3:
        raise DegenerateFitError(f"RANSAC found only {mask.sum()} inliers within "
                                 f"{threshold:.3g} mm: no plane is determined")
    return _result(p, mask, 1 if (~mask).any() else 0, "ransac", orient,
                   "exhaustive" if exhaustive else "random", len(samples), float(threshold))


def fit_plane(points, policy: str = "none", *, k: float | None = None, orient=None,
              **kwargs) -> PlaneFit:
    """Fit a plane with one of :data:`POLICIES` (see the module docstring).

    ``k`` is the rejection factor (``"seed"``: 2 as printed; ``"ksigma"``/``"ransac"``: 3).

    >>> fit_plane([[0, 0, 0], [1, 0, 0], [0, 1, 0]]).normal.tolist()
    [0.0, 0.0, 1.0]
    """
    if policy == "none":
        p = _as_points(points)
        return _result(p, np.ones(len(p), bool), 0, "none", orient)
    if policy == "seed":
        return fit_plane_seed_loop(points, factor=2.0 if k is None else k, orient=orient)
    if policy == "ksigma":
        return fit_plane_ksigma(points, k=3.0 if k is None else k, orient=orient)
    if policy == "ransac":
        return fit_plane_ransac(points, k=3.0 if k is None else k, orient=orient, **kwargs)
    raise DegenerateFitError(f"unknown outlier policy {policy!r} (known: {', '.join(POLICIES)})")


def as_point_sets(datum):
    """The K (M_k, 3) point arrays of a datum given as points (a sequence of (M_k, 3) arrays or
    one (K, M, 3) array), or ``None`` for anything else (planes)."""
    if isinstance(datum, np.ndarray):
        if datum.ndim == 3 and datum.shape[2] == 3:
            return [np.array(d, float) for d in datum]
        return None
    if isinstance(datum, (list, tuple)) and datum and np.ndim(datum[0]) == 2:
        out = []
        for k, d in enumerate(datum):
            try:
                X = np.array(d, dtype=float)
            except (TypeError, ValueError):
                raise MeasurementError(f"datum pose {k}: expected an (M, 3) array of points") \
                    from None
            if X.ndim != 2 or X.shape[1] != 3:
                raise MeasurementError(f"datum pose {k}: expected an (M, 3) array of points, "
                                       f"got shape {X.shape}")
            out.append(X)
        return out
    return None


def fit_planes(point_sets, poses, policy: str = "none", orient=None) -> list[PlaneFit]:
    """:func:`fit_plane` of each pose's points; a degenerate pose is named in the error."""
    fits = []
    for k, X in enumerate(point_sets):
        try:
            fits.append(fit_plane(X, policy, orient=orient))
        except DegenerateFitError as exc:
            raise DegenerateFitError(f"datum pose {poses[k]}: {exc}") from None
    return fits
