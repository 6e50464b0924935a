"""Curved skins: the fit of the osculating paraboloid (:mod:`drillrivet.calibration.surface`) to
the readings.

:func:`fit_paraboloid` finds the point on a given line (the tool axis), the normal and, if
asked, the curvature, by weighted least squares of the readings (Gauss-Newton on the normal's
tangent increments, Levenberg damping when a step does not lower the cost); the parameters'
covariance is ``(J^T W J)^-1`` at the solution, the chi-square of the weighted residuals has
``n - p`` degrees of freedom.

Example
-------
>>> import numpy as np
>>> from drillrivet.calibration.surface import paraboloid_readings     # a sphere: kn = k
>>> o = np.array([[30.0, 0, 50], [-30, 0, 50], [0, 30, 50], [0, -30, 50], [20, 20, 50]])
>>> u = np.tile([0, 0, -1.0], (5, 1))
>>> L = paraboloid_readings(o, u, [0, 0, 0], [0, 0, 1], 1 / 500, 1 / 500, [1, 0, 0], kn=1 / 500)
>>> fit = fit_paraboloid(o, u, L, line=([0, 0, 10.0], [0, 0, 1.0]), model="isotropic")
>>> round(fit.curvature.radius_mm, 6), round(abs(float(fit.point[2])), 9)     # the vertex on the line
(500.0, 0.0)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillrivet.calibration.beams import tangent_basis
from drillrivet.calibration.surface import MODELS, Curvature, _gradients, _readings, principal_frame
from drillrivet.calibration.uncertainty import point_jacobians
from drillrivet.foundation.errors import MeasurementError

__all__ = ["ParaboloidFit", "fit_paraboloid"]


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
