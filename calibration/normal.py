"""Surface-normal measurement from n >= 3 calibrated beams (seed 001, Sect. 2), with fault checks.

Each reading puts a point ``Q_i = p_i + L_i u_i`` on the surface; the eigenvalue plane fit
(Eq. 1-15) of the points gives the normal, oriented toward the rangefinders.

Fault handling (``check=True``): to first order the perpendicular residuals of the fit are
``s = (I - H) e`` with ``H`` the projector onto the plane's parameters and ``e_i`` the
perpendicular error of point ``i`` (variance ``v_i = (n . u_i)^2 sigma^2`` plus the calibration
covariance of the beam mapped onto the normal). ``T = s^T [(I-H) V (I-H)]^+ s`` is
chi-square with ``n - 3`` degrees of freedom; ``T`` above its ``1 - alpha`` quantile means a
fault. With n = 4 (one redundant beam) a fault is *detected* but every beam's fault looks the
same, so :class:`drillrivet.errors.FaultyReadingError` is raised. With n >= 5 each beam is left
out in turn; if exactly one exclusion makes the others consistent, that beam is isolated and
excluded, otherwise the error is raised (several faults, or not isolable).

Uncertainty: the first-order covariance of the normal from the reading noise and every beam's
calibration covariance (eigenvector perturbation of the plane fit); ``uncertainty_deg`` is the
RMS angular error ``sqrt(trace)`` in degrees.

Example
-------
>>> import numpy as np
>>> from drillrivet.models.rig import load_rig
>>> from drillrivet.calibration.beams import readings
>>> rig = load_rig()
>>> L = readings(rig.origins, rig.directions, rig.datum_plane[None])[0]
>>> m = measure_normal(rig, L)
>>> np.round(m.normal, 3).tolist(), round(m.uncertainty_deg, 4)
([0.545, 0.446, 0.71], 0.0079)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

from drillrivet.calibration.planes import fit_plane_eigen
from drillrivet.calibration.surface import Curvature, fit_paraboloid, parse_curvature
from drillrivet.calibration.uncertainty import (normal_covariance, normal_gradients,  # noqa: F401
                                              point_covariances)
from drillrivet.errors import DrillrivetError, FaultyReadingError, MeasurementError, SurfaceModelError
from drillrivet.models.rig import Rig

__all__ = ["measure_normal", "NormalMeasurement", "tool_line", "normal_gradients", "ALPHA",
           "MAX_READING_MM", "NOT_PLANE"]

ALPHA = 1e-3
#: readings beyond this (mm) are refused: no rangefinder of a drilling head reads a kilometre
MAX_READING_MM = 1e6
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
        from drillrivet.display import num

        unc = ("uncertainty unknown (no reading noise)" if self.uncertainty_deg is None
               else f"±{num(self.uncertainty_deg)} deg RMS")
        used = int(np.count_nonzero(self.used))
        extra = f", excluded {', '.join(self.excluded)}" if self.excluded else ""
        test = ("" if self.statistic is None else
                f", fault test chi-square {self.statistic:.3g} {'<=' if self.statistic <= self.threshold else '>'} "
                f"{self.threshold:.3g} ({self.dof} dof)")
        return f"{unc}, {used} of {len(self.names)} beams{extra}, model {self.model}{test}"

    def __repr__(self) -> str:
        from drillrivet.display import vec

        return f"NormalMeasurement(normal={vec(self.normal, 6)}, {self._summary()})"

    def _repr_html_(self) -> str:
        from drillrivet.display import html_table, num, vec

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


def _unpack(rig):
    """(origins, directions, names, covariances or None, bases or None, sigma or None)."""
    from drillrivet.calibration.calibrate import CalibrationResult

    if isinstance(rig, CalibrationResult):
        return (np.array(rig.origins), np.array(rig.directions), rig.names, rig.covariances,
                rig.bases, rig.sigma)
    if isinstance(rig, Rig):
        return (np.array(rig.origins), np.array(rig.directions), rig.names, rig.covariances,
                rig.bases, rig.reading_sigma)
    try:
        o, u = rig
    except (TypeError, ValueError):
        raise MeasurementError("rig: expected a Rig, a calibration result or a pair "
                               "(origins, directions)") from None
    o, u = np.asarray(o, float), np.asarray(u, float)
    if o.ndim != 2 or o.shape[1] != 3 or u.shape != o.shape:
        raise MeasurementError(f"rig: expected two (N, 3) arrays, got {o.shape} and {u.shape}")
    if not (np.all(np.isfinite(o)) and np.all(np.isfinite(u))) or np.any(
            np.linalg.norm(u, axis=1) == 0):
        raise MeasurementError("rig: origins and directions must be finite, directions non-zero")
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    return o, u, tuple(f"L{i + 1}" for i in range(len(o))), None, None, None


def _fit(Q, orient):
    normal, d, _ = fit_plane_eigen(Q, orient=orient)
    return normal, d


def _test(Q, normal, d, Cq):
    """Chi-square statistic of the perpendicular residuals and its degrees of freedom."""
    m = len(Q)
    s = Q @ normal - d
    X = Q - Q.mean(axis=0)
    basis = np.linalg.svd(X, full_matrices=False)[2][:2]        # in-plane directions
    A = np.c_[np.ones(m), X @ basis.T]
    H = A @ np.linalg.pinv(A)
    R = np.eye(m) - H
    v = np.einsum("i,nij,j->n", normal, Cq, normal)
    S = R @ np.diag(v) @ R
    T = float(s @ np.linalg.pinv(S, rcond=1e-10, hermitian=True) @ s)
    return T, m - 3, s


def tool_line(rig, machine=None) -> tuple[np.ndarray, np.ndarray] | None:
    """The tool axis in the sensor-head frame ``(point, unit direction)`` from a rig's mounting
    (``None`` without one, or for a ``link:`` mounting whose tool axis needs the machine and
    its axes).

    The mounting maps the head frame into the upper effector's tool frame (origin at the tool
    tip); the tool axis there is the machine's ``tool_axes["upper"]`` (default machine: seed
    000's). For seed 001's rig the line runs through the foot of the datum plane, along minus
    its normal:

    >>> from drillrivet.models.rig import load_rig
    >>> p, a = tool_line(load_rig())
    >>> [round(float(v), 4) for v in a]
    [-0.545, -0.446, -0.71]
    """
    m = getattr(rig, "mounting", None)
    if m is None:
        return None
    if getattr(m, "link", None) is not None:
        # a link mounting (any machine): the tool axis is fixed in the link frame (origin at the
        # tool point, base axes at the zero pose) only when the link carries the whole tool
        # chain; otherwise it depends on the axes (adjust passes it at the current axes)
        if machine is None or m.link not in ("tool", *tuple(machine.tool_chain)[-1:]):
            return None
        R, t = np.asarray(m.R, float), np.asarray(m.t, float)
        return R.T @ (-t), R.T @ np.asarray(machine.tool_axis, float)
    axis = np.asarray(machine.tool_axes["upper"] if machine is not None
                      else _default_upper_tool_axis(), float)
    R, t = np.asarray(m.R, float), np.asarray(m.t, float)
    return R.T @ (-t), R.T @ axis


@lru_cache(maxsize=1)
def _default_upper_tool_axis() -> tuple[float, float, float]:
    """The default machine's upper tool axis (its tool frame), read once from the description
    (only the three numbers are kept; calibration does not import the IK runtime's machine cache)."""
    from drillrivet.models.machine import load_machine

    return tuple(float(v) for v in load_machine().tool_axes["upper"])


def _line(at, o, u, rig):
    """The ``at`` line (point, unit direction) in the head frame, validated or defaulted."""
    if at is None:
        line = tool_line(rig)
        if line is not None:
            return line
        d = u.mean(axis=0)
        return o.mean(axis=0), d / np.linalg.norm(d)
    try:
        p, d = at
        p = np.asarray(p, dtype=float).reshape(-1)
        d = np.asarray(d, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError):
        raise MeasurementError("at: expected (point, direction), two 3-vectors in the head frame (mm)") from None
    if p.shape != (3,) or d.shape != (3,) or not (np.all(np.isfinite(p)) and np.all(np.isfinite(d))) \
            or np.linalg.norm(d) == 0:
        raise MeasurementError("at: expected (point, direction), two finite 3-vectors, the direction non-zero")
    return p, d / np.linalg.norm(d)


def _check_sigma(sigma, rig_sigma):
    if sigma is not None:
        try:
            s = float(sigma)
        except (TypeError, ValueError, OverflowError):
            raise MeasurementError(f"sigma: expected a number (mm), got {sigma!r}") from None
        if not (math.isfinite(s) and 0 < s < MAX_READING_MM):
            raise MeasurementError(f"sigma: the reading noise must be a positive finite number (mm) "
                                   f"below {MAX_READING_MM:g}, got {s:g}")
        return s
    if rig_sigma is None:
        return None
    s = float(rig_sigma)
    if not (math.isfinite(s) and 0 < s < MAX_READING_MM):
        raise MeasurementError(f"the rig's reading_sigma must be a positive finite number (mm) below "
                               f"{MAX_READING_MM:g}, got {s:g}")
    return s


def _count_error(model, N):
    need = {"isotropic": (5, "one isotropic curvature: 4 parameters and a redundant reading"),
            "full": (7, "the full curvature k1, k2, d1: 6 parameters and a redundant reading")}[model]
    if N < need[0]:
        raise MeasurementError(f"curvature='fit' with {need[1]} needs at least {need[0]} beams, "
                               f"the rig has {N}" + ("" if model == "full" else
                                                     "; pass the curvature (k1, k2, d1 or radius) instead"))


def _line_plane(line, normal, d):
    a0, a = line
    c = float(normal @ a)
    if abs(c) < 1e-6:
        raise MeasurementError("at: the line is parallel to the measured plane")
    return a0 + (d - normal @ a0) / c * a


def measure_normal(rig, distances, *, sigma: float | None = None, curvature=None, at=None,
                   alpha: float = ALPHA, check: bool = True) -> NormalMeasurement:
    """Measure the surface normal from one reading per beam, at the point where the ``at`` line
    (the tool axis) meets the surface.

    Parameters
    ----------
    rig : Rig, CalibrationResult or (origins, directions)
        Beam geometry (mm; directions toward the surface). A calibration result or a rig with
        covariances adds the calibration uncertainty.
    distances : (N,) array
        Readings (mm), in the rig's beam order.
    sigma : float, optional
        Reading noise (mm, > 0); default: the rig's ``reading_sigma`` (or the calibration's
        sigma). Without any (a bare pair), the normal and points are returned without
        uncertainty and the fault test is skipped with a warning.
    curvature : None, mapping, "fit"
        ``None``: the plane through the spots (seed 001). ``{"k1": k1, "k2": k2, "d1": [x, y,
        z]}`` (1/mm, head frame; k > 0 where the surface bends away from the rangefinders) or
        ``{"radius": R}`` (a sphere, mm, modelled exactly): the osculating paraboloid at the
        tool point (:mod:`drillrivet.calibration.surface`; an optional ``"kn"`` adds its
        fourth-order term, ``kn = k1`` makes a cylinder exact). ``"fit"``: fitted from the readings, one
        isotropic curvature with 5 or 6 beams, the full (k1, k2, d1) with 7 or more
        (``"isotropic"`` forces the isotropic fit).
    at : (point, direction), optional
        The line in the head frame on which the normal is wanted. Default: the tool axis from
        the rig's mounting (:func:`tool_line`); without one, the line through the mean beam
        origin along the mean beam direction.
    alpha : float
        False-alarm probability of the fault test, in (0, 1).
    check : bool
        Run the fault test (when the model has redundant readings).

    Returns
    -------
    NormalMeasurement

    Examples
    --------
    See the module docstring. A gross error on one of 5 beams is isolated:

    >>> import numpy as np
    >>> o = np.array([[50, 0, 0], [-50, 0, 0], [0, 50, 0], [0, -50, 0], [30, 30, 0.]])
    >>> u = np.tile([0, 0, -1.0], (5, 1))
    >>> L = np.full(5, 40.0); L[2] += 1.0
    >>> m = measure_normal((o, u), L, sigma=0.01)
    >>> m.excluded, np.round(m.normal, 12).tolist()
    (('L3',), [0.0, 0.0, 1.0])

    On a sphere of radius 1 m with the curvature given, the normal where the line meets it:

    >>> from drillrivet.calibration.surface import paraboloid_readings
    >>> L = paraboloid_readings(o, u, [0, 0, -40], [0, 0.1, 0.995], 1e-3, 1e-3, [1, 0, 0], kn=1e-3)
    >>> m = measure_normal((o, u), L, sigma=0.01, curvature={"radius": 1000.0}, at=([0, 0, 0], [0, 0, -1]))
    >>> (np.round(m.normal * np.linalg.norm([0, 0.1, 0.995]), 9) + 0.0).tolist(), np.round(m.point, 9).tolist()
    ([0.0, 0.1, 0.995], [0.0, 0.0, -40.0])
    """
    import warnings

    o, u, names, cov, bases, rig_sigma = _unpack(rig)
    if np.iscomplexobj(distances):
        raise MeasurementError("distances: complex readings (expected real numbers, mm)")
    try:
        L = np.asarray(distances, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise MeasurementError("distances: expected one number (mm) per beam") from None
    if L.ndim > 1:
        raise MeasurementError(f"distances: expected one number (mm) per beam, got an array of "
                               f"shape {L.shape}")
    L = L.reshape(-1)
    N = len(o)
    if L.shape != (N,):
        raise MeasurementError(f"distances: expected {N} readings (one per beam: "
                               f"{', '.join(names)}), got {L.size}")
    bad = np.flatnonzero(~np.isfinite(L) | (L <= 0))
    if bad.size:
        raise MeasurementError(f"reading of beam '{names[bad[0]]}' is {L[bad[0]]!r}: a reading "
                               "must be a positive finite number (mm)")
    big = np.flatnonzero(L > MAX_READING_MM)
    if big.size:
        raise MeasurementError(f"reading of beam '{names[big[0]]}' is {L[big[0]]:.6g} mm: beyond "
                               f"{MAX_READING_MM:g} mm, not a rangefinder reading")
    if N < 3:
        raise MeasurementError(f"a normal needs at least 3 beams, the rig has {N}")
    sig = _check_sigma(sigma, rig_sigma)
    if not (isinstance(alpha, (int, float)) and 0 < alpha < 1):
        raise MeasurementError(f"alpha must be in (0, 1), got {alpha}")
    model, curv = parse_curvature(curvature)
    if model == "fit":
        model = "full" if N >= 7 else "isotropic"
    if model in ("isotropic", "full"):
        _count_error(model, N)
    line = _line(at, o, u, rig)
    if sig is None and check:
        warnings.warn("reading noise unknown (no sigma, no reading_sigma): the normal is returned "
                      "without uncertainty and the fault test is skipped", UserWarning, stacklevel=2)
        check = False
    Q = o + L[:, None] * u
    if model == "plane":
        return _measure_plane(o, u, L, Q, names, cov, bases, sig, alpha, check, line)
    return _measure_curved(o, u, L, Q, names, cov, bases, sig, alpha, check, line, model, curv)


def _measure_plane(o, u, L, Q, names, cov, bases, sig, alpha, check, line):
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

        T, dof, s = _test(Q, normal, d, Cq)
        thr = float(chi2.ppf(1 - alpha, dof))
        if T > thr:
            fault = True
            resid = "Perpendicular residuals (mm): " + ", ".join(
                f"{k} {v:+.4g}" for k, v in zip(names, s))
            head = f"chi-square {T:.4g} > {thr:.4g}, {dof} dof, alpha {alpha:g}"
            if N == 4:
                raise SurfaceModelError(
                    f"{NOT_PLANE} ({head}). If the surface is flat: faulty reading detected, and "
                    f"with 4 beams the faulty one cannot be isolated. {resid}. {CLI_HINT}", T, thr, s,
                    names)
            thr1 = float(chi2.ppf(1 - alpha, dof - 1))
            passing = []
            for j in range(N):
                keep = np.arange(N) != j
                nj, dj = _fit(Q[keep], orient)
                Tj, _, _ = _test(Q[keep], nj, dj, Cq[keep])
                if Tj <= thr1:
                    passing.append(j)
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
                what = ("more than one reading is faulty or the surface is not flat (no single "
                        "exclusion is consistent; a curved surface? pass curvature=)"
                        if not passing else
                        "the faulty reading cannot be isolated (excluding any of "
                        + ", ".join(names[j] for j in passing) + " gives a consistent fit)")
                raise FaultyReadingError(
                    f"faulty reading detected ({head}): {what}. {resid}", T, thr, s, names)
            used[passing[0]] = False
            normal, d = _fit(Q[used], orient)
            T, dof, _ = _test(Q[used], normal, d, Cq[used])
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


def _measure_curved(o, u, L, Q, names, cov, bases, sig, alpha, check, line, model, curv):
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
            resid = "Perpendicular residuals (mm): " + ", ".join(
                f"{k} {v:+.4g}" for k, v in zip(names, res.perpendicular))
            head = f"chi-square {T:.4g} > {thr:.4g}, {dof} dof, alpha {alpha:g}, {model} curvature model"
            if dof == 1:
                raise FaultyReadingError(
                    f"faulty reading detected ({head}): with {N} beams and {N - dof} model "
                    f"parameters the faulty one cannot be isolated. {resid}", T, thr,
                    res.perpendicular, names)
            thr1 = float(chi2.ppf(1 - alpha, dof - 1))
            passing, fits = [], {}
            for j in range(N):
                keep = np.arange(N) != j
                try:
                    fj = fit(keep)
                except MeasurementError:
                    continue
                if fj.statistic <= thr1:
                    passing.append(j)
                    fits[j] = fj
            if len(passing) != 1:
                what = ("more than one reading is faulty, or the curvature is wrong (no single "
                        "exclusion is consistent)" if not passing else
                        "the faulty reading cannot be isolated (excluding any of "
                        + ", ".join(names[j] for j in passing) + " gives a consistent fit)")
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
