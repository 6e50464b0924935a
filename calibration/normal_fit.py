"""The two fits of :func:`drillrivet.calibration.normal.measure_normal` and their result
:class:`NormalMeasurement`: the eigenvalue plane (seed 001, Eq. 1-15) and a curved surface
(:mod:`drillrivet.calibration.surface`), each with the fault isolation of
:mod:`drillrivet.calibration.faults`. Points and residuals in mm, covariances in rad^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from drillrivet.calibration.faults import leave_one_out, not_isolated, plane_statistic, residual_text
from drillrivet.calibration.planes import fit_plane_eigen
from drillrivet.calibration.surface import Curvature
from drillrivet.calibration.surface_fit import fit_paraboloid
from drillrivet.calibration.uncertainty import normal_covariance, point_covariances
from drillrivet.foundation.errors import DrillrivetError, FaultyReadingError, MeasurementError, SurfaceModelError

__all__ = ["NormalMeasurement", "NOT_PLANE", "measure_plane", "measure_curved"]

#: a plane-model misfit that a curved surface may explain starts with this
NOT_PLANE = "the readings fit no plane within the noise: a curved surface? pass curvature="
CLI_HINT = "(CLI: --radius R, --curvature K1 K2 D1X D1Y D1Z or --fit-curvature)"
#: an isotropic curvature offered as the explanation must have a radius of at least this many
#: times the largest spot distance from the tool axis (a skin, not a fault absorbed by a tiny sphere)
MIN_RADIUS_OVER_SPOT = 2.0


@dataclass(frozen=True)
class NormalMeasurement:
    """A measured normal (unit, toward the rangefinders) with its plane and diagnostics.

    ``points`` (N, 3) are the surface points of all beams, ``used`` marks those in the fit,
    ``excluded`` names an isolated faulty beam, ``residuals`` are the perpendicular distances
    (mm) of every point from the fitted plane (an excluded beam's shows the fault's size),
    ``statistic``/``threshold``/``dof`` the chi-square test (``None`` without redundancy or check),
    ``covariance`` the normal's 3x3 covariance (rad^2) and ``uncertainty_deg`` its RMS angle
    (both ``None`` when the reading noise is unknown), ``point`` the surface point on the ``at``
    line (the tool axis) where ``normal`` holds, ``model`` the surface model (``"plane"``,
    ``"given"``, ``"isotropic"``, ``"full"``) and ``curvature`` the curvature used (given, or
    fitted with its standard deviation).
    """

    normal: np.ndarray
    d: float
    points: np.ndarray
    names: tuple[str, ...]
    used: np.ndarray
    excluded: tuple[str, ...]
    fault_detected: bool
    residuals: np.ndarray
    statistic: float | None
    threshold: float | None
    dof: int
    covariance: np.ndarray | None
    uncertainty_deg: float | None
    sigma: float | None
    point: np.ndarray | None = None
    curvature: Curvature | None = None
    model: str = "plane"
    point_covariance: np.ndarray | None = None

    def _summary(self) -> str:
        from drillrivet.foundation.display import num

        unc = ("uncertainty unknown (no reading noise)" if self.uncertainty_deg is None
               else f"±{num(self.uncertainty_deg)} deg RMS")
        used = int(np.count_nonzero(self.used))
        extra = f", excluded {', '.join(self.excluded)}" if self.excluded else ""
        test = ("" if self.statistic is None else
                f", fault test chi-square {self.statistic:.3g} {'<=' if self.statistic <= self.threshold else '>'} "
                f"{self.threshold:.3g} ({self.dof} dof)")
        return f"{unc}, {used} of {len(self.names)} beams{extra}, model {self.model}{test}"

    def __repr__(self) -> str:
        from drillrivet.foundation.display import vec

        return f"NormalMeasurement(normal={vec(self.normal, 6)}, {self._summary()})"

    def _repr_html_(self) -> str:
        from drillrivet.foundation.display import html_table, num, vec

        at = "" if self.point is None else f" at {vec(self.point, 4)} mm"
        cap = f"normal {vec(self.normal, 6)}{at}: {self._summary()}"
        rows = [(n, vec(p, 4), num(r, 5), "yes" if u else "no")
                for n, p, r, u in zip(self.names, self.points, self.residuals, self.used)]
        return html_table(rows, ["beam", "surface point (mm)", "residual (mm)", "used"], cap)

    def to_dict(self) -> dict[str, Any]:
        return {"normal": self.normal.tolist(), "d_mm": self.d,
                "point_mm": None if self.point is None else self.point.tolist(),
                "model": self.model,
                "curvature": None if self.curvature is None else self.curvature.to_dict(),
                "uncertainty_deg": self.uncertainty_deg, "sigma_mm": self.sigma,
                "beams": [{"name": n, "point": p.tolist(), "residual_mm": float(r),
                           "used": bool(u)} for n, p, r, u in
                          zip(self.names, self.points, self.residuals, self.used)],
                "excluded": list(self.excluded), "fault_detected": self.fault_detected,
                "statistic": self.statistic, "threshold": self.threshold, "dof": self.dof}


def _fit(Q, orient):
    normal, d, _ = fit_plane_eigen(Q, orient=orient)
    return normal, d


def _line_plane(line, normal, d):
    a0, a = line
    c = float(normal @ a)
    if abs(c) < 1e-6:
        raise MeasurementError("at: the line is parallel to the measured plane")
    return a0 + (d - normal @ a0) / c * a


def measure_plane(o, u, L, Q, names, cov, bases, sig, alpha, check, line):
    N = len(o)
    orient = o.mean(axis=0)
    Cq = point_covariances(u, L, sig if sig is not None else 1.0, cov, bases)
    used = np.ones(N, bool)
    normal, d = _fit(Q, orient)
    T = thr = None
    dof = N - 3
    fault = False
    if check and N >= 4:
        from scipy.stats import chi2

        T, dof, s = plane_statistic(Q, normal, d, Cq)
        thr = float(chi2.ppf(1 - alpha, dof))
        if T > thr:
            fault = True
            resid = residual_text(names, s)
            head = f"chi-square {T:.4g} > {thr:.4g}, {dof} dof, alpha {alpha:g}"
            if N == 4:
                raise SurfaceModelError(
                    f"{NOT_PLANE} ({head}). If the surface is flat: faulty reading detected, and "
                    f"with 4 beams the faulty one cannot be isolated. {resid}. {CLI_HINT}", T, thr, s,
                    names)
            thr1 = float(chi2.ppf(1 - alpha, dof - 1))

            def plane_fit(keep):
                nj, dj = _fit(Q[keep], orient)
                return plane_statistic(Q[keep], nj, dj, Cq[keep])[0], None

            passing, _ = leave_one_out(N, plane_fit, thr1)
            # no single exclusion fits a plane: does one isotropic curvature explain the readings
            # (a sphere-like skin)? (When one exclusion does, the fault is isolated as in seed
            # 001's plane model: with 5 beams a single fault and a sphere can both fit.)
            curved = None
            if not passing:
                try:
                    fit = fit_paraboloid(o, u, L, line=line, model="isotropic", normal0=normal,
                                         sigma=sig, calibration=None if cov is None else (cov, bases))
                    if fit.statistic <= float(chi2.ppf(1 - alpha, fit.dof)):        # N >= 5: dof >= 1
                        curved = fit
                except MeasurementError:
                    pass
            if curved is not None:
                a0, a = line
                X = Q - a0
                spot = float(np.max(np.linalg.norm(X - np.outer(X @ a, a), axis=1)))
                if abs(curved.curvature.k1) * spot * MIN_RADIUS_OVER_SPOT > 1.0:
                    curved = None
            if curved is not None:
                R = curved.curvature.radius_mm
                raise SurfaceModelError(
                    f"{NOT_PLANE} ({head}): one isotropic curvature fits them (radius {R:.6g} mm; "
                    f"curvature='fit' or radius=). {resid}. {CLI_HINT}", T, thr, s, names)
            if len(passing) != 1:
                what = not_isolated(passing, names, "more than one reading is faulty or the surface is "
                                    "not flat (no single exclusion is consistent; a curved "
                                    "surface? pass curvature=)")
                raise FaultyReadingError(
                    f"faulty reading detected ({head}): {what}. {resid}", T, thr, s, names)
            used[passing[0]] = False
            normal, d = _fit(Q[used], orient)
            T, dof, _ = plane_statistic(Q[used], normal, d, Cq[used])
            thr = thr1
    if sig is not None:
        Cn = normal_covariance(o[used], u[used], L[used], sig, None if cov is None else cov[used],
                               None if bases is None else bases[used], normal=normal)
        unc = math.degrees(math.sqrt(max(float(np.trace(Cn)), 0.0)))
    else:
        Cn, unc = None, None
    point = _line_plane(line, normal, d)
    return NormalMeasurement(normal, float(d), Q, tuple(names), used,
                             tuple(n for n, k in zip(names, used) if not k), fault,
                             Q @ normal - d, T, thr, dof, Cn, unc, sig, point, None, "plane")


def measure_curved(o, u, L, Q, names, cov, bases, sig, alpha, check, line, model, curv):
    N = len(o)
    calib = None if cov is None or sig is None else (cov, bases)
    n_start = None
    try:
        n_start, _ = _fit(Q, o.mean(axis=0))
    except DrillrivetError:
        pass

    def fit(keep):
        return fit_paraboloid(o[keep], u[keep], L[keep], line=line, model=model, curvature=curv,
                              normal0=n_start, sigma=sig,
                              calibration=None if calib is None else (cov[keep], bases[keep]))

    used = np.ones(N, bool)
    res = fit(used)
    T = thr = None
    fault = False
    dof = res.dof
    if check and res.dof >= 1:
        from scipy.stats import chi2

        T = res.statistic
        thr = float(chi2.ppf(1 - alpha, dof))
        if T > thr:
            fault = True
            resid = residual_text(names, res.perpendicular)
            head = f"chi-square {T:.4g} > {thr:.4g}, {dof} dof, alpha {alpha:g}, {model} curvature model"
            if dof == 1:
                raise FaultyReadingError(
                    f"faulty reading detected ({head}): with {N} beams and {N - dof} model "
                    f"parameters the faulty one cannot be isolated. {resid}", T, thr,
                    res.perpendicular, names)
            thr1 = float(chi2.ppf(1 - alpha, dof - 1))

            def curved_fit(keep):
                fj = fit(keep)
                return fj.statistic, fj

            passing, fits = leave_one_out(N, curved_fit, thr1, skip=(MeasurementError,))
            if len(passing) != 1:
                what = not_isolated(passing, names, "more than one reading is faulty, or the curvature "
                                    "is wrong (no single exclusion is consistent)")
                raise FaultyReadingError(f"faulty reading detected ({head}): {what}. {resid}",
                                         T, thr, res.perpendicular, names)
            used[passing[0]] = False
            full_resid = res
            res = fits[passing[0]]
            T, dof, thr = res.statistic, res.dof, thr1
    # perpendicular residuals of every beam from the final surface (an excluded beam's shows its fault)
    perp = _perpendicular(o, u, L, res)
    unc = None if res.normal_covariance is None else math.degrees(
        math.sqrt(max(float(np.trace(res.normal_covariance)), 0.0)))
    d = float(res.normal @ res.point)
    return NormalMeasurement(res.normal, d, Q, tuple(names), used,
                             tuple(n for n, k in zip(names, used) if not k), fault, perp, T, thr,
                             dof, res.normal_covariance, unc, sig, res.point, res.curvature, model,
                             res.point_covariance)


def _perpendicular(o, u, L, res):
    """Signed distances (mm, along the normal's side) of the points from the fitted surface."""
    from drillrivet.calibration.surface import _gradients, _readings, principal_frame

    c = res.curvature
    E = principal_frame(res.normal, c.d1)
    K = np.diag([c.k1, c.k2])
    Lm, _ = _readings(o, u, res.point, res.normal, E, K, c.kn)
    _, grad = _gradients(o, u, L, res.point, res.normal, E, K, c.kn)
    return (L - Lm) * np.einsum("ni,ni->n", grad, u) / np.linalg.norm(grad, axis=1)
