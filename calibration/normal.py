"""Surface-normal measurement from n >= 3 calibrated beams (seed 001, Sect. 2), with fault checks.

Each reading puts a point ``Q_i = p_i + L_i u_i`` on the surface; the eigenvalue plane fit
(Eq. 1-15) of the points gives the normal, oriented toward the rangefinders.

Fault handling (``check=True``): to first order the perpendicular residuals of the fit are
``s = (I - H) e`` with ``H`` the projector onto the plane's parameters and ``e_i`` the
perpendicular error of point ``i`` (variance ``v_i = (n . u_i)^2 sigma^2`` plus the calibration
covariance of the beam mapped onto the normal). ``T = s^T [(I-H) V (I-H)]^+ s`` is
chi-square with ``n - 3`` degrees of freedom; ``T`` above its ``1 - alpha`` quantile means a
fault. With n = 4 (one redundant beam) a fault is *detected* but every beam's fault looks the
same, so :class:`drillrivet.foundation.errors.FaultyReadingError` is raised. With n >= 5 each beam is left
out in turn; if exactly one exclusion makes the others consistent, that beam is isolated and
excluded, otherwise the error is raised (several faults, or not isolable).
The two fits (plane, curved) and their result live in :mod:`drillrivet.calibration.normal_fit`,
the one leave-one-out isolation both use in :mod:`drillrivet.calibration.faults`.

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
from functools import lru_cache

import numpy as np

from drillrivet.calibration.normal_fit import NormalMeasurement, measure_curved, measure_plane
from drillrivet.calibration.surface import parse_curvature
from drillrivet.calibration.uncertainty import normal_gradients  # noqa: F401
from drillrivet.foundation.errors import MeasurementError
from drillrivet.models.rig import Rig

__all__ = ["measure_normal", "tool_line", "normal_gradients", "ALPHA", "MAX_READING_MM"]

ALPHA = 1e-3
#: readings beyond this (mm) are refused: no rangefinder of a drilling head reads a kilometre
MAX_READING_MM = 1e6


def _unpack(rig):
    """(origins, directions, names, covariances or None, bases or None, sigma or None)."""
    from drillrivet.calibration.result import CalibrationResult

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
        return measure_plane(o, u, L, Q, names, cov, bases, sig, alpha, check, line)
    return measure_curved(o, u, L, Q, names, cov, bases, sig, alpha, check, line, model, curv)
