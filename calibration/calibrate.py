"""Rangefinder self-calibration: beams (and datum planes) from readings, one program in Drake.

Data: K datum-plane poses and the K x N readings of N beams. A pose is either an exact plane
``[a, b, c, d]`` (unit normal, sensor-head frame) or the points measured on it (seed 001,
Sect. 1.1). Model (Eq. 17-19, corrected): ``L_ki = (d_k - n_k . p_i) / (n_k . u_i)``.

With exact planes, :func:`calibrate` minimises ``sum_ki (L_ki - L_ki(p_i, u_i))^2`` over all
origins ``p_i`` and unit directions ``u_i``. With points, the planes are estimated *with* the
beams: one nonlinear least squares over the beams and the K planes, residuals the readings
over ``sigma`` and the point-to-plane distances over ``sigma_p``, started from the eigenvalue
fit of each plane (after the chosen outlier policy) and the closed-form beam start. Both are
the one program of :mod:`drillrivet.calibration.program`, solved by SNOPT (default) or IPOPT.

Covariance
----------
``sigma^2 (J^T J)^-1`` of the joint Jacobian ``J`` of the weighted residuals at the optimum,
per beam on ``(x, y, z, tilt1, tilt2)`` (mm, rad, tilts about the result's ``bases``), so
with points the beams' covariances include the planes' uncertainty; ``plane_std`` (K, 4) are
the planes' standard deviations of ``[a, b, c, d]``. ``sigma`` is the given reading noise;
without one, the pooled residual RMS (``R - P`` degrees of freedom: residuals minus parameters)
is *estimated* and reported with its degrees of freedom and chi-square interval
(:class:`SigmaEstimate`), but the nominal rig's ``reading_sigma`` is kept (for the covariance,
the result and :meth:`CalibrationResult.to_rig`) unless ``adopt_estimated_sigma=True``
(``--adopt-estimated-sigma``): an estimate from a few degrees of freedom is uncertain (11 dof:
+-21 %), and adopting it silently makes every later uncertainty as uncertain. Without a nominal
``reading_sigma`` the estimate is the only noise known and is used (and said so).

Goodness of fit
---------------
The chi-square test of :mod:`drillrivet.calibration.goodness`: a failure raises
:class:`drillrivet.foundation.errors.PoorFitError` naming the worst beam and pose and the statistic, and
nothing is returned (or written, at the CLI), unless ``accept_poor_fit=True``;
:attr:`CalibrationResult.fit` always holds the test. When a noise is estimated, the weight of
the points against the readings is re-estimated from the residuals (variance components) and
the program re-solved from its last optimum until the weight settles to 1 %.

Example
-------
>>> import numpy as np
>>> from drillrivet.calibration.example import design_planes
>>> from drillrivet.calibration.beams import readings
>>> from drillrivet.models.rig import load_rig
>>> rig = load_rig()
>>> planes = design_planes()
>>> L = readings(rig.origins, rig.directions, planes)
>>> res = calibrate(planes, L, (rig.origins + 1.0, rig.directions))
>>> bool(np.abs(res.origins - rig.origins).max() < 1e-6), res.rank.tolist()
(True, [5, 5, 5, 5])
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

from drillrivet.calibration.beams import (MIN_INCIDENCE, as_beams, as_planes, reading_jacobians,
                                          tangent_basis)
from drillrivet.calibration.identifiability import as_distances, check_design, rank_condition
from drillrivet.calibration.goodness import FitTest, fit_test, variance_components
from drillrivet.calibration.planes import POLICIES, as_point_sets, fit_planes
from drillrivet.calibration.program import (SOLVERS, Problem, closed_form_start, hat_diagonal,
                                           residuals, solve)
from drillrivet.calibration.result import CalibrationResult, SigmaEstimate
from drillrivet.foundation.errors import (ConvergenceError, DesignNotIdentifiableError, MeasurementError,
                                          PoorFitError)

__all__ = ["CalibrationOptions", "FitTest", "calibrate", "check_design"]

STARTS = ("closed-form", "nominal")
#: a solution is accepted when the Gauss-Newton step left from it is below these (mm, rad) or
#: below STEP_TOL_STD standard deviations of the parameter (statistically negligible)
STEP_TOL_MM = 1e-7
STEP_TOL_RAD = 1e-9
STEP_TOL_STD = 1e-3
#: re-weightings of readings against points when a noise is estimated, and their stop (relative)
VC_ITERATIONS = 10
VC_TOL = 0.01


@dataclass(frozen=True, kw_only=True)
class CalibrationOptions:
    """How :func:`calibrate` runs (every field can also be passed to it as a keyword).

    ``sigma`` / ``point_sigma``: known reading / point noise (mm; default estimated);
    ``outliers``: the plane-fit policy for measured points (:data:`POLICIES`); ``solver``;
    ``start``: ``"closed-form"`` (:func:`closed_form_start`, default) or ``"nominal"`` (the
    given values); ``alpha``: false-alarm rate of the goodness-of-fit test;
    ``accept_poor_fit``: return a result that fails it; ``check``: :func:`check_design` first;
    ``adopt_estimated_sigma``: without ``sigma``, use the noise estimated from the residuals
    instead of the nominal rig's ``reading_sigma`` (default: keep the nominal one).
    """

    sigma: float | None = None
    point_sigma: float | None = None
    outliers: str = "none"
    solver: str = "snopt"
    start: str = "closed-form"
    alpha: float = 1e-3
    accept_poor_fit: bool = False
    check: bool = True
    adopt_estimated_sigma: bool = False

    def __post_init__(self):
        for what, value, known in (("solver", self.solver, SOLVERS), ("start", self.start, STARTS),
                                   ("outliers", self.outliers, POLICIES)):
            if value not in known:
                raise MeasurementError(f"unknown {what} {value!r} (known: {', '.join(known)})")
        for what in ("sigma", "point_sigma"):
            v = getattr(self, what)
            if v is None:
                continue
            try:
                fv = float(v)
            except (TypeError, ValueError, OverflowError):
                fv = math.nan
            if isinstance(v, (bool, complex)) or not (math.isfinite(fv) and fv > 0):
                raise MeasurementError(f"{what} must be a positive noise in mm, got {v!r}")
            object.__setattr__(self, what, fv)
        if not 0 < self.alpha < 1:
            raise MeasurementError(f"alpha must be in (0, 1), got {self.alpha!r}")




def _options(options, kw) -> CalibrationOptions:
    known = {f.name for f in fields(CalibrationOptions)}
    unknown = sorted(set(kw) - known)
    if unknown:
        raise MeasurementError(f"unknown option {unknown[0]!r} (known: {', '.join(sorted(known))})")
    base = options if options is not None else CalibrationOptions()
    if not isinstance(base, CalibrationOptions):
        raise MeasurementError(f"options: expected CalibrationOptions, got {type(base).__name__}")
    return replace(base, **kw) if kw else base


def start_weight(L, origins, directions, planes, fits, opt: CalibrationOptions) -> float:
    """The first weight ``w = s0 / sp0`` of the points against the readings (the variance
    components then refine it): ``s0`` the given reading noise or the RMS reading residual at
    ``(origins, directions)`` (the closed-form start) with ``N (K - 5)`` degrees of freedom,
    ``sp0`` the given point noise or the pooled RMS of the plane ``fits`` with
    ``sum (M_k - 3)`` (each at least 1); both noises at least ``1e-12 max(1, max L)``, ``w`` clipped to [1e-6, 1e6].
    """
    K, N = L.shape
    dof_p = sum(f.n_inliers - 3 for f in fits)
    sp0 = opt.point_sigma or math.sqrt(sum(f.rms ** 2 * f.n_inliers for f in fits)
                                       / max(dof_p, 1))
    pb0 = Problem(L, origins, directions, planes)
    with np.errstate(all="ignore"):                    # reading noise seen at the closed form
        r0 = residuals(pb0, np.zeros(pb0.size), jacobian=False)[0]
    s0 = opt.sigma or math.sqrt(float(r0 @ r0) / max(N * (K - 5), 1))
    floor = 1e-12 * max(1.0, float(np.max(L)))
    return float(np.clip(max(s0, floor) / max(sp0, floor), 1e-6, 1e6))


def next_log_weight(x: float, g: float, last: tuple[float, float] | None) -> float:
    """One step of the variance-component loop on ``x = log w``: ``g = log f(w) - x`` is the
    gap to the fixed point ``w = f(w)``. The first step is ``x + g``; then a secant step
    through the last ``(x, g)`` (exact when ``g`` is linear in ``x``), clipped to 3 ``|g|``,
    unless the two gaps are within 1e-12.

    >>> next_log_weight(0.0, 0.5, None), next_log_weight(0.5, 0.25, (0.0, 0.5))
    (0.5, 1.0)
    """
    step = g
    if last is not None and abs(g - last[1]) > 1e-12:
        step = float(np.clip(-g * (x - last[0]) / (g - last[1]), -3 * abs(g), 3 * abs(g)))
    return x + step


def calibrate(datum, distances, nominal, options: CalibrationOptions | None = None, *,
              poses=None, **kw) -> CalibrationResult:
    """Calibrate every beam's origin and direction (and, from points, the datum planes).

    Parameters
    ----------
    datum : (K, 4) array, or K arrays (M_k, 3)
        Exact datum-plane poses ``[a, b, c, d]`` (unit normals, sensor-head frame, mm), or the
        points measured on each pose (at least 3 non-collinear per pose).
    distances : (K, N) array
        Readings of the N beams on each pose (mm), in the nominal rig's beam order.
    nominal : Rig, CalibrationResult or (origins, directions)
        Starting values; (N, 3) arrays in mm, directions toward the surface. A rig's
        ``reading_sigma`` is the noise the goodness-of-fit test assumes when ``sigma`` is
        estimated.
    options : CalibrationOptions, optional
        Any of its fields may be given as keywords instead (``sigma=0.01``, ...).
    poses : sequence of str, optional
        Pose labels for messages (default ``0 .. K-1``).

    Returns
    -------
    CalibrationResult
        ``solve_time`` is the time of the Drake ``Solve`` call alone (s).

    Raises
    ------
    PoorFitError
        The residuals fail the goodness-of-fit test (and ``accept_poor_fit`` is false).
    """
    opt = _options(options, kw)
    o_n, u_n, names = as_beams(nominal)
    point_sets = as_point_sets(datum)
    K = len(point_sets) if point_sets is not None else len(as_planes(datum))
    poses = tuple(str(p) for p in poses) if poses is not None else tuple(map(str, range(K)))
    if len(poses) != K:
        raise MeasurementError(f"poses: expected {K} labels, got {len(poses)}")
    fits = None
    if point_sets is None:
        P0 = as_planes(datum)
    else:
        fits = fit_planes(point_sets, poses, opt.outliers, o_n.mean(axis=0))
        P0 = np.array([f.plane for f in fits])
    L = as_distances(distances, K, len(o_n))
    N = len(o_n)
    if opt.check:
        check_design(P0, L, nominal)
    o0, u0 = (closed_form_start(P0, L, o_n, u_n)[:2] if opt.start == "closed-form"
              else (o_n, u_n))
    if fits is None:
        inl, pb = None, Problem(L, o0, u0, P0)
    else:
        inl = tuple(X[f.inliers] for X, f in zip(point_sets, fits))
        oc, uc = (o0, u0) if opt.start == "closed-form" else closed_form_start(P0, L, o_n, u_n)[:2]
        pb = Problem(L, o0, u0, P0, inl, start_weight(L, oc, uc, P0, fits, opt))
    o, u, P, status, elapsed, _ = solve(pb, opt.solver)
    last = None                                       # (log w, log f(w) - log w): secant
    for _ in range(VC_ITERATIONS if inl is not None and not (opt.sigma and opt.point_sigma)
                   else 0):
        x = math.log(pb.w_p)
        g = math.log(variance_components(pb.recentred(o, u, P), opt, K * N)) - x
        if abs(g) < VC_TOL:
            break
        w = math.exp(next_log_weight(x, g, last))
        last = (x, g)
        pb = Problem(L, o, u, P, inl, w)               # re-weighted, from the last optimum
        o, u, P, status, t, _ = solve(pb, opt.solver)
        elapsed += t
    if np.any(np.abs(P[:, :3] @ u.T) < MIN_INCIDENCE):
        raise ConvergenceError(f"{opt.solver} returned beams parallel to a datum plane "
                               f"({status})", solver=opt.solver, status=status)
    bases = tangent_basis(u).reshape(N, 2, 3)
    r, J = residuals(pb.recentred(o, u, P), np.zeros(pb.size))
    KN = K * N
    resid = r[:KN].reshape(K, N)
    Jb = reading_jacobians(o, u, P, bases)
    rank, cond, _ = rank_condition(Jb)
    for i in range(N):
        if rank[i] < 5:
            raise DesignNotIdentifiableError("the planes do not constrain every parameter at the "
                                             "optimum", int(rank[i]), beam=names[i])
    dof = len(r) - pb.size
    nominal_sigma = getattr(nominal, "reading_sigma", None)
    estimate = None
    if opt.sigma is not None:
        sig, src = float(opt.sigma), "given"
    elif dof > 0:
        est = float(np.sqrt(r @ r / dof))
        adopt = opt.adopt_estimated_sigma or not nominal_sigma
        estimate = SigmaEstimate.of(est, dof, adopted=adopt, nominal=nominal_sigma or None)
        if adopt:
            sig, src = est, "residuals"
        else:
            sig, src = float(nominal_sigma), "nominal (the rig's reading_sigma; estimate not adopted)"
    else:
        sig, src = None, "unknown (K = 5 leaves no residual degrees of freedom)"
    inv = np.linalg.inv(J.T @ J)
    step = inv @ (J.T @ r)                                 # the Gauss-Newton step left
    tol = np.r_[np.tile([STEP_TOL_MM] * 3 + [STEP_TOL_RAD] * 2, N),
                np.tile([STEP_TOL_RAD] * 2 + [STEP_TOL_MM], K if inl else 0)]
    # statistically negligible against the scatter seen (the estimate when there is one)
    sig_step = estimate.value if estimate is not None else sig
    if sig_step is not None:
        tol = np.maximum(tol, STEP_TOL_STD * sig_step * np.sqrt(np.diag(inv)))
    short = np.flatnonzero(np.abs(step) > tol)
    if len(short):
        j = int(short[0])
        who = (f"beam '{names[j // 5]}'" if j < 5 * N else f"plane of pose {poses[(j - 5 * N) // 3]}")
        raise ConvergenceError(f"{opt.solver} stopped short of the optimum for {who}: status "
                               f"{status}, Gauss-Newton step left {abs(step[j]):.3g} (mm or rad)",
                               solver=opt.solver, status=status)
    cov = plane_std = None
    if sig is not None:
        full = sig ** 2 * inv
        cov = np.array([full[5 * i:5 * i + 5, 5 * i:5 * i + 5] for i in range(N)])
        if inl is not None:
            F = tangent_basis(P[:, :3]).reshape(K, 2, 3)
            plane_std = np.zeros((K, 4))
            for k in range(K):
                j = 5 * N + 3 * k                          # plane k's (s1, s2, dd)
                plane_std[k, :3] = np.sqrt(np.einsum("ti,ts,si->i", F[k], full[j:j + 2, j:j + 2],
                                                     F[k]))
                plane_std[k, 3] = math.sqrt(full[j + 2, j + 2])
    point_sigma = None
    if inl is not None:
        # the point noise follows the reading noise the weight was estimated with
        sig_w = estimate.value if estimate is not None else sig
        point_sigma = opt.point_sigma or (sig_w / pb.w_p if sig_w else None)
    fit = fit_test(opt, getattr(nominal, "reading_sigma", None), r, hat_diagonal(J, inv), KN,
                   names, poses, N, opt.point_sigma is not None)
    if fit.passed is False and not opt.accept_poor_fit:
        raise PoorFitError("calibration rejected: the residuals are inconsistent with the "
                           f"reading noise. {fit.describe()}. Check the measurements, or pass "
                           "accept_poor_fit=True (--accept-poor-fit) to keep it", fit)
    return CalibrationResult(tuple(names), o, u, bases, cov, sig, src, resid, rank, cond,
                             opt.solver, status, elapsed, step[:5 * N].reshape(N, 5), P, Jb, fit,
                             poses, plane_std, point_sigma,
                             None if fits is None else tuple(f.inliers for f in fits),
                             getattr(nominal, "datum_plane", None),
                             getattr(nominal, "mounting", None), estimate)
