"""Curved skins: the osculating-paraboloid model of the surface at the tool point.

Near the point ``P`` where the tool axis meets the skin, with ``n`` the unit normal there
(toward the rangefinders) and ``e1, e2`` the principal directions, the surface is to second
order the paraboloid

    n . (x - P) = -1/2 (k1 (e1 . (x - P))^2 + k2 (e2 . (x - P))^2)        (1)

optionally with the term ``-1/2 kn (n . (x - P))^2`` on the right: it is of fourth order in the
distance from ``P`` (it leaves the osculation unchanged) and with ``kn = k`` makes (1) *exactly*
a sphere of curvature k (k1 = k2 = k) or a circular cylinder (k1 = k, k2 = 0): ``{"radius": R}``
and the isotropic fit use it (a sphere); ``{"k1", "k2", "d1"}`` is the pure paraboloid unless
``"kn"`` is given.

Sign: ``k > 0`` where the surface bends away from the rangefinders (the outside of a fuselage
seen from outside: a sphere of radius R seen from outside has k1 = k2 = 1/R).

A beam ``o + L u`` meets (1) where ``g(L) = A L^2 + B L + C = 0`` with, for ``X0 = o - P``,
``h = n . X0``, ``w = E X0`` and ``E = (e1, e2)``, ``K = diag(k1, k2)`` (or the full symmetric
2x2 form in a tangent basis):

    A = 1/2 (E u)^T K (E u),   B = n . u + (E u)^T K w,   C = h + 1/2 w^T K w.        (2)

The reading is the root nearest the tangent plane's ``-C/B``: ``L = -2C / (B + sign(B) sqrt(B^2 -
4AC))`` (the numerically stable form; ``A = 0`` gives the plane).

:func:`fit_paraboloid` finds the point on a given line (the tool axis), the normal and, if
asked, the curvature, by weighted least squares of the readings (scipy's Levenberg-Marquardt);
the parameters' covariance is ``(J^T W J)^-1`` at the solution, the chi-square of the weighted
residuals has ``n - p`` degrees of freedom.

Example
-------
>>> import numpy as np
>>> o = np.array([[30.0, 0, 50], [-30, 0, 50], [0, 30, 50], [0, -30, 50]])
>>> u = np.tile([0, 0, -1.0], (4, 1))
>>> L = paraboloid_readings(o, u, [0, 0, 0], [0, 0, 1], 1 / 500, 1 / 500, [1, 0, 0])
>>> np.round(L, 4).tolist()                        # sagitta 30^2 / (2 * 500) = 0.9 mm
[50.9, 50.9, 50.9, 50.9]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillrivet.calibration.beams import tangent_basis
from drillrivet.calibration.uncertainty import point_jacobians
from drillrivet.foundation.errors import MeasurementError

__all__ = ["Curvature", "parse_curvature", "principal_frame", "paraboloid_readings",
           "ParaboloidFit", "fit_paraboloid", "MODELS", "model_parameters"]

#: surface models: number of parameters (point on the line 1, normal 2, curvature 0/1/3)
MODELS = {"plane": 3, "given": 3, "isotropic": 4, "full": 6}


@dataclass(frozen=True)
class Curvature:
    """Principal curvatures (1/mm) at the tool point and the unit direction of ``k1`` (head
    frame). ``std_k1``/``std_k2``/``std_d1_deg`` are set when fitted; ``source`` is ``"given"``,
    ``"isotropic"`` (one fitted curvature) or ``"full"`` (fitted k1, k2, d1)."""

    k1: float
    k2: float
    d1: np.ndarray
    source: str = "given"
    std_k1: float | None = None
    std_k2: float | None = None
    std_d1_deg: float | None = None
    kn: float = 0.0

    @property
    def radius_mm(self) -> float | None:
        """1/k of an isotropic curvature (a sphere), ``inf`` for k = 0, else ``None``."""
        if self.k1 != self.k2:
            return None
        return math.inf if self.k1 == 0 else 1.0 / self.k1

    @property
    def std_radius_mm(self) -> float | None:
        """Standard deviation of :attr:`radius_mm` (first order, ``std_k / k^2``)."""
        if self.radius_mm is None or self.std_k1 is None or self.k1 == 0:
            return None
        return self.std_k1 / self.k1 ** 2

    def to_dict(self) -> dict[str, Any]:
        return {"k1_per_mm": self.k1, "k2_per_mm": self.k2, "d1": [float(v) for v in self.d1],
                "kn_per_mm": self.kn,
                "source": self.source, "std_k1_per_mm": self.std_k1, "std_k2_per_mm": self.std_k2,
                "std_d1_deg": self.std_d1_deg,
                "radius_mm": None if self.radius_mm is None or math.isinf(self.radius_mm) else self.radius_mm,
                "std_radius_mm": self.std_radius_mm}


def _finite(x, what: str) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError, OverflowError):
        raise MeasurementError(f"curvature: {what} must be a number, got {x!r}") from None
    if not math.isfinite(v):
        raise MeasurementError(f"curvature: {what} must be finite, got {v!r}")
    return v


def parse_curvature(spec) -> tuple[str, Curvature | None]:
    """The surface model of a ``curvature=`` argument: ``(model, Curvature or None)``.

    ``None`` -> ``"plane"``; ``{"k1", "k2", "d1"}`` or ``{"radius": R}`` (a sphere, mm, sign as
    k) or a :class:`Curvature` -> ``"given"``; ``"fit"`` -> ``"fit"`` (isotropic or full by the
    beam count, decided by the caller); ``"isotropic"`` / ``"full"`` force that fit.

    >>> parse_curvature({"radius": 1000.0})[1].k1
    0.001
    >>> parse_curvature("fit")
    ('fit', None)
    """
    if spec is None:
        return "plane", None
    if isinstance(spec, Curvature):
        return "given", spec
    if isinstance(spec, str):
        if spec in ("fit", "isotropic", "full"):
            return spec, None
        raise MeasurementError(f"curvature: expected None, a mapping {{k1, k2, d1}} or {{radius}}, "
                               f"or 'fit' / 'isotropic' / 'full', got {spec!r}")
    if not isinstance(spec, dict):
        raise MeasurementError(f"curvature: expected a mapping {{k1, k2, d1}} or {{radius}}, "
                               f"got {type(spec).__name__}")
    if set(spec) == {"radius"}:
        R = _finite(spec["radius"], "radius (mm)")
        if R == 0:
            raise MeasurementError("curvature: radius 0 mm is no surface (use None for a plane)")
        return "given", Curvature(1.0 / R, 1.0 / R, np.array([1.0, 0.0, 0.0]), kn=1.0 / R)
    unknown = set(spec) - {"k1", "k2", "d1", "kn"}
    missing = {"k1", "k2", "d1"} - set(spec)
    if unknown or missing:
        raise MeasurementError("curvature: expected the keys k1, k2 (1/mm) and d1 (unit direction "
                               "of k1, head frame) or the key radius (mm); "
                               + (f"unknown {sorted(unknown)}" if unknown else f"missing {sorted(missing)}"))
    k1, k2 = _finite(spec["k1"], "k1 (1/mm)"), _finite(spec["k2"], "k2 (1/mm)")
    try:
        d1 = np.asarray(spec["d1"], dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise MeasurementError(f"curvature: d1 must be 3 numbers, got {spec['d1']!r}") from None
    if d1.shape != (3,) or not np.all(np.isfinite(d1)) or np.linalg.norm(d1) == 0:
        raise MeasurementError(f"curvature: d1 must be 3 finite numbers, not all zero, got {spec['d1']!r}")
    kn = _finite(spec.get("kn", 0.0), "kn (1/mm)")
    return "given", Curvature(k1, k2, d1 / np.linalg.norm(d1), kn=kn)


def principal_frame(normal, d1) -> np.ndarray:
    """Orthonormal tangent basis ``(e1, e2)`` (2, 3): ``e1`` is ``d1`` with its component along
    the unit ``normal`` removed, ``e2 = normal x e1``. A ``d1`` (nearly) along the normal is an error.

    >>> principal_frame([0, 0, 1.0], [1, 0, 0.5]).tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    """
    n = np.asarray(normal, float)
    r = np.asarray(d1, float)
    e1 = r - (r @ n) * n
    norm = np.linalg.norm(e1)
    if norm < 1e-6 * max(np.linalg.norm(r), 1e-300):
        raise MeasurementError("curvature: d1 is along the surface normal (it must have a tangent "
                               "component: the direction of k1 in the surface)")
    e1 = e1 / norm
    e2 = np.array([n[1] * e1[2] - n[2] * e1[1], n[2] * e1[0] - n[0] * e1[2],
                   n[0] * e1[1] - n[1] * e1[0]])                      # n x e1
    return np.array([e1, e2])


def _readings(o, u, P, n, E, K, kn):
    """Readings (N,) of beams (o, u) on the quadric (P, n, E, K, kn) (2x2 symmetric K)."""
    X0 = o - P
    h = X0 @ n
    hu = u @ n
    w = X0 @ E.T
    wu = u @ E.T
    A = 0.5 * np.einsum("ni,ij,nj->n", wu, K, wu) + 0.5 * kn * hu * hu
    B = hu + np.einsum("ni,ij,nj->n", wu, K, w) + kn * h * hu
    C = h + 0.5 * np.einsum("ni,ij,nj->n", w, K, w) + 0.5 * kn * h * h
    disc = B * B - 4 * A * C
    with np.errstate(invalid="ignore", divide="ignore"):
        L = -2 * C / (B + np.copysign(np.sqrt(np.maximum(disc, 0.0)), B))
    return L, disc


def paraboloid_readings(origins, directions, point, normal, k1, k2, d1, kn: float = 0.0) -> np.ndarray:
    """Readings (mm) of beams on the paraboloid (1) with vertex ``point`` and unit ``normal``
    (toward the beams), principal curvatures ``k1, k2`` (1/mm) and the direction ``d1`` of k1.

    A beam that misses the paraboloid or meets it behind its origin raises
    :class:`MeasurementError`.
    """
    o = np.atleast_2d(np.asarray(origins, float))
    u = np.atleast_2d(np.asarray(directions, float))
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    E = principal_frame(n, d1)
    L, disc = _readings(o, u, np.asarray(point, float), n, E, np.diag([k1, k2]), kn)
    bad = np.flatnonzero((disc < 0) | ~np.isfinite(L) | (L <= 0))
    if bad.size:
        raise MeasurementError(f"beam {bad[0]} does not meet the surface in front of it")
    return L


def model_parameters(model: str) -> int:
    """Number of fitted parameters of a surface model (see :data:`MODELS`)."""
    return MODELS[model]


@dataclass(frozen=True)
class ParaboloidFit:
    """Result of :func:`fit_paraboloid` (head frame, mm, rad)."""

    point: np.ndarray          # surface point on the line
    normal: np.ndarray         # unit normal there, toward the beams
    curvature: Curvature
    residuals: np.ndarray      # reading residuals L - L_model (mm)
    perpendicular: np.ndarray  # residuals as distances from the surface (mm)
    statistic: float | None    # sum r^2 / v (None without variances)
    dof: int
    normal_covariance: np.ndarray | None   # 3x3, rad^2
    point_covariance: np.ndarray | None    # 3x3, mm^2
    theta_covariance: np.ndarray | None


def _unpack_theta(theta, model, n0, b, r0, line, curv):
    """(P, n, E, K, kn) of the parameters ``theta``."""
    a0, a = line
    P = a0 + theta[0] * a
    n = n0 + theta[1] * b[0] + theta[2] * b[1]
    n = n / np.linalg.norm(n)
    E = principal_frame(n, r0)
    if model in ("given", "plane"):
        K = np.diag([curv.k1, curv.k2]) if curv is not None else np.zeros((2, 2))
        kn = curv.kn if curv is not None else 0.0
    elif model == "isotropic":                   # a sphere: exact with kn = k
        K = theta[3] * np.eye(2)
        kn = theta[3]
    else:                                        # the full osculating paraboloid
        K = np.array([[theta[3], theta[4]], [theta[4], theta[5]]])
        kn = 0.0
    return P, n, E, K, kn


def _gradients(o, u, L, P, n, E, K, kn):
    """The measured points and the quadric's gradient there."""
    Q = o + L[:, None] * u
    w = (Q - P) @ E.T
    h = (Q - P) @ n
    grad = n[None, :] * (1.0 + kn * h)[:, None] + (w @ K) @ E
    return Q, grad


def fit_paraboloid(origins, directions, distances, *, line, model: str, curvature: Curvature | None = None,
                   normal0=None, variances=None, calibration=None, sigma: float | None = None,
                   curvature0: float = 0.0) -> ParaboloidFit:
    """Weighted least squares of the readings on the paraboloid (1).

    Parameters
    ----------
    origins, directions : (N, 3)
        Beams (head frame; unit directions toward the surface).
    distances : (N,)
        Readings (mm).
    line : (point, unit direction)
        The line (tool axis) on which the surface point is sought.
    model : "plane", "given", "isotropic" or "full"
        ``"plane"``: no curvature (the fit's ``curvature`` is ``None``); ``"given"``:
        ``curvature`` known; ``"isotropic"``: one fitted curvature (N >= 4); ``"full"``: the
        quadratic form (k1, k2, d1) fitted (N >= 6).
    normal0 : (3,), optional
        Starting normal (toward the beams); default minus the mean beam direction.
    calibration : (covariances (N, 5, 5), bases (N, 2, 3)) or None
        Beam calibration covariances, mapped to an equivalent reading variance per beam.
    sigma : float or None
        Reading noise (mm). ``None``: unweighted fit, no covariance and no statistic.
    """
    o = np.asarray(origins, float)
    u = np.asarray(directions, float)
    L = np.asarray(distances, float)
    N = len(o)
    if model not in MODELS:
        raise MeasurementError(f"surface model: expected one of {', '.join(MODELS)}, got {model!r}")
    p = MODELS[model]
    if N < p:
        raise MeasurementError(f"the {model} surface model has {p} parameters, the rig has {N} beams")
    a0, a = (np.asarray(v, float) for v in line)
    a = a / np.linalg.norm(a)
    n = -u.mean(axis=0) if normal0 is None else np.asarray(normal0, float)
    n = n / np.linalg.norm(n)
    r0 = curvature.d1 if model == "given" else np.eye(3)[np.argmin(np.abs(n))]
    # start: the tangent plane through the mean point, its intersection with the line
    Q = o + L[:, None] * u
    theta = np.zeros(p)
    theta[0] = float(((Q.mean(axis=0) - a0) @ n) / (a @ n))
    if model == "isotropic":
        theta[3] = curvature0
    elif model == "full":
        theta[3] = theta[5] = curvature0

    def model_L(th, n_ref, b, r):
        P, nn, E, K, kn = _unpack_theta(th, model, n_ref, b, r, (a0, a), curvature)
        return _readings(o, u, P, nn, E, K, kn)

    def equivalent_var(th, n_ref, b, r):
        if sigma is None:
            return np.ones(N)
        P, nn, E, K, kn = _unpack_theta(th, model, n_ref, b, r, (a0, a), curvature)
        _, grad = _gradients(o, u, L, P, nn, E, K, kn)
        gu = np.einsum("ni,ni->n", grad, u)
        v = np.full(N, sigma ** 2)
        if calibration is not None:
            # a beam's calibration error moves its point by B_i dbeam (uncertainty.point_jacobians);
            # the model reading then moves by -grad . dQ / (grad . u): an equivalent reading error
            cov, bases = calibration
            j = -np.einsum("ni,nia->na", grad, point_jacobians(L, bases)) / gu[:, None]
            v = v + np.einsum("na,nab,nb->n", j, np.asarray(cov, float), j)
        return v

    steps = np.r_[1e-6, 1e-7, 1e-7, np.full(p - 3, 1e-10)]

    def jacobian(th, n_ref, b, r):
        J = np.empty((N, p))
        for k in range(p):
            tp, tm = th.copy(), th.copy()
            h = steps[k] * (max(1.0, abs(th[0])) if k == 0 else 1.0)
            tp[k] += h
            tm[k] -= h
            J[:, k] = (model_L(tp, n_ref, b, r)[0] - model_L(tm, n_ref, b, r)[0]) / (2 * h)
        return J

    def cost(th, n_ref, b, r, w):
        Lm, disc = model_L(th, n_ref, b, r)
        if np.any(disc < 0) or not np.all(np.isfinite(Lm)):
            return math.inf
        return float(np.sum(((L - Lm) * w) ** 2))

    # Gauss-Newton on the manifold: re-centre the normal's increments (and the tangent basis of
    # the fitted quadratic form) on the current estimate at every step; Levenberg damping when a
    # step does not lower the cost
    lam = 0.0
    for _ in range(100):
        b = tangent_basis(n)
        if model == "full":
            E = principal_frame(n, r0)
            r0 = E[0]
        w = 1.0 / np.sqrt(equivalent_var(theta, n, b, r0))
        Lm, _ = model_L(theta, n, b, r0)
        r = (L - Lm) * w
        c0 = float(r @ r)
        J = jacobian(theta, n, b, r0) * w[:, None]
        if not np.all(np.isfinite(J)):
            raise MeasurementError("the surface model is singular at the readings (a beam grazes "
                                   "the surface)")
        A = J.T @ J
        g = J.T @ r
        scale = np.sqrt(np.maximum(np.diag(A), 1e-300))
        while True:
            M = A + lam * np.diag(scale ** 2)
            try:
                delta = np.linalg.solve(M, g)
            except np.linalg.LinAlgError:
                raise MeasurementError("the beams do not determine the surface model (its normal "
                                       "equations are singular: beams too few or badly placed)") from None
            c1 = cost(theta + delta, n, b, r0, w)
            if c1 <= c0 or c0 < 1e-28:
                lam = lam / 10 if lam > 1e-12 else 0.0
                break
            lam = max(lam * 10, 1e-6)
            if lam > 1e12:
                delta = np.zeros(p)
                break
        theta = theta + delta
        P, n, E, K, _ = _unpack_theta(theta, model, n, b, r0, (a0, a), curvature)
        if model == "full":
            theta[3:] = (K[0, 0], K[0, 1], K[1, 1])
            r0 = E[0]
        theta[1:3] = 0.0
        # converged when the step moves no whitened residual by more than 1e-9
        if np.all(np.abs(delta * scale) <= 1e-9) or np.max(np.abs(delta[:3])) < 1e-14:
            break
    b = tangent_basis(n)
    P, n, E, K, kn = _unpack_theta(theta, model, n, b, r0, (a0, a), curvature)
    Lm, disc = model_L(theta, n, b, r0)
    if np.any(disc < 0) or not np.all(np.isfinite(Lm)):
        raise MeasurementError("the surface model does not fit the readings: a beam misses the "
                               "fitted surface (readings far from any paraboloid at the tool point)")
    resid = L - Lm
    _, grad = _gradients(o, u, L, P, n, E, K, kn)
    perp = resid * np.einsum("ni,ni->n", grad, u) / np.linalg.norm(grad, axis=1)
    v = equivalent_var(theta, n, b, r0)
    J = jacobian(theta, n, b, r0)
    if not np.all(np.isfinite(J)):
        raise MeasurementError("the surface model is singular at the readings (a beam grazes the "
                               "fitted surface)")
    Ct = Cn = Cp = None
    T = None
    if sigma is not None:
        JW = J / np.sqrt(v)[:, None]
        try:
            Ct = np.linalg.inv(JW.T @ JW)
        except np.linalg.LinAlgError:
            raise MeasurementError("the beams do not determine the surface model (its normal "
                                   "equations are singular: beams too few or badly placed)") from None
        Bm = np.c_[np.zeros(3), b.T]                          # dn/dtheta[:3]
        Cn = Bm @ Ct[:3, :3] @ Bm.T
        Cn = 0.5 * (Cn + Cn.T)
        Cp = Ct[0, 0] * np.outer(a, a)
        T = float(np.sum(resid ** 2 / v))
    curv = _curvature_out(model, K, E, Ct, curvature)
    return ParaboloidFit(P, n, curv, resid, perp, T, N - p, Cn, Cp, Ct)


def _curvature_out(model, K, E, Ct, given):
    if model in ("given", "plane"):
        return given                                           # None for the plane
    if model == "isotropic":
        std = None if Ct is None else float(math.sqrt(max(Ct[3, 3], 0.0)))
        k = float(K[0, 0])
        return Curvature(k, k, E[0].copy(), "isotropic", std, std, None, kn=k)
    lam, vec = np.linalg.eigh(K)
    order = np.argsort(-lam)                                   # k1 >= k2
    lam, vec = lam[order], vec[:, order]
    d1 = vec[:, 0] @ E
    std1 = std2 = stdd = None
    if Ct is not None:
        Ck = Ct[3:, 3:]                                        # (c11, c12, c22)
        g = [np.array([v[0] ** 2, 2 * v[0] * v[1], v[1] ** 2]) for v in vec.T]
        std1, std2 = (float(math.sqrt(max(gi @ Ck @ gi, 0.0))) for gi in g)
        if abs(lam[0] - lam[1]) > 0:
            # d(angle of v1) = v2^T dK v1 / (l1 - l2)
            v1, v2 = vec[:, 0], vec[:, 1]
            ga = np.array([v2[0] * v1[0], v2[0] * v1[1] + v2[1] * v1[0], v2[1] * v1[1]]) / (lam[0] - lam[1])
            stdd = float(math.degrees(math.sqrt(max(ga @ Ck @ ga, 0.0))))
    return Curvature(float(lam[0]), float(lam[1]), d1, "full", std1, std2, stdd)
