"""Angle statistics: the angle between a Gaussian-perturbed unit vector and the truth.

To first order the error of a measured normal is a zero-mean 2-D Gaussian vector in the
tangent plane (covariance from :mod:`drillrivet.calibration.uncertainty`); its length, the
angle, has a Hoyt distribution (Rice with a known bias). :func:`angle_cdf` integrates it
exactly in polar coordinates and :func:`angle_quantile_deg` inverts it;
:func:`quantile_interval` gives a distribution-free interval for an empirical quantile.

Example
-------
>>> round(angle_quantile_deg(np.diag([1e-4, 1e-4, 0.0]), 0.95)
...       / math.degrees(0.01 * math.sqrt(-2 * math.log(0.05))), 9)   # Rayleigh
1.0
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from drillrivet.foundation.errors import MeasurementError

__all__ = ["QUANTILE", "angle_deg", "angle_cdf", "angle_quantile_deg", "quantiles_2x2",
           "quantile_interval"]

#: default quantile of the drilling-axis error
QUANTILE = 0.95
_THETA = 256                      # trapezoid nodes of the polar integral (periodic: spectral)


def angle_deg(a, b) -> float:
    """Angle between two vectors, degrees (robust for tiny angles).

    >>> round(angle_deg((0.545, 0.446, 0.710), (0.555, 0.453, 0.698)), 3)
    0.981
    """
    a = np.asarray(a, float) / np.linalg.norm(a)
    b = np.asarray(b, float) / np.linalg.norm(b)
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), float(a @ b)))


def _tangent_gaussian(cov, bias=None) -> tuple[np.ndarray, np.ndarray]:
    """Variances (2,) and bias (2,) of a normal error in its principal tangent coordinates.

    ``cov`` is 2x2, or 3x3 of rank 2 (a first-order normal error is orthogonal to the normal,
    whose direction is then the eigenvector of the smallest eigenvalue).
    """
    C = np.asarray(cov, float)
    C = 0.5 * (C + C.T)
    lam, V = np.linalg.eigh(C)
    if C.shape == (3, 3):
        lam, V = lam[1:], V[:, 1:]
    elif C.shape != (2, 2):
        raise MeasurementError(f"cov must be 2x2 or 3x3, got {C.shape}")
    lam = np.maximum(lam, 0.0)
    b = np.zeros(2) if bias is None else V.T @ np.asarray(bias, float)
    return lam, b


def angle_cdf(r, cov, bias=None) -> np.ndarray:
    """``P(|b + x| <= r)`` for ``x ~ N(0, cov)`` in a tangent plane (``r``, ``cov``, ``bias`` in
    consistent units, e.g. rad and rad^2).

    Exact up to quadrature: in polar coordinates the radial integral has a closed form
    (Gaussian times ``rho``), the angular one is a periodic trapezoid rule.

    >>> round(float(angle_cdf(1.0, np.eye(2))), 12) == round(1 - math.exp(-0.5), 12)  # Rayleigh
    True
    """
    from scipy.special import erf

    lam, b = _tangent_gaussian(cov, bias)
    r_in = np.asarray(r, float)
    r = np.atleast_1d(r_in)
    if lam[1] <= 0:
        raise MeasurementError("the covariance is zero: the angle has no distribution")
    lam = np.maximum(lam, lam[1] * 1e-8)             # a degenerate direction: near-line limit
    # the integrand's angular features are ~ sqrt(lam0/lam1) and ~ sqrt(lam0)/|b| wide
    nodes = int(min(2 ** 19, max(_THETA, 32 * math.sqrt(lam[1] / lam[0]),
                                 32 * float(np.linalg.norm(b)) / math.sqrt(lam[0]))))
    th = 2 * math.pi * np.arange(nodes) / nodes
    e = np.c_[np.cos(th), np.sin(th)]
    a = (e ** 2 / lam).sum(axis=1)                   # e^T C^-1 e
    beta = (e * b / lam).sum(axis=1)                 # e^T C^-1 b
    gamma = float((b ** 2 / lam).sum())
    mu = beta / a
    k = np.exp(-0.5 * (gamma - beta ** 2 / a))       # completes the square
    norm = 1.0 / (2 * math.pi * math.sqrt(lam[0] * lam[1]))
    out = []
    for rr in r:
        s0, s1 = -mu, rr - mu                        # rho in [0, r] -> s = rho - mu
        g = np.sqrt(a / 2)
        radial = ((np.exp(-a * s0 ** 2 / 2) - np.exp(-a * s1 ** 2 / 2)) / a
                  + mu * np.sqrt(math.pi / (2 * a)) * (erf(s1 * g) - erf(s0 * g)))
        out.append(norm * float(np.mean(k * radial)) * 2 * math.pi)
    return np.clip(np.array(out), 0.0, 1.0).reshape(r_in.shape)


def _quantile_exact(cov, q: float, bias=None) -> float:
    """The ``q`` quantile (rad) of ``|b + x|`` by root finding on :func:`angle_cdf`."""
    from scipy.optimize import brentq

    lam, b = _tangent_gaussian(cov, bias)
    hi = float(np.linalg.norm(b) + 10 * math.sqrt(lam.sum()) + 1e-300)
    return brentq(lambda x: float(angle_cdf(x, cov, bias)) - q, 0.0, hi, xtol=1e-14 * hi,
                  rtol=1e-13)


@lru_cache(maxsize=16)
def _hoyt_table(q: float) -> tuple[np.ndarray, np.ndarray]:
    """Quantile ``g(s)`` of ``|x|``, ``x ~ N(0, diag(s^2, 1))``, on a grid of ``s`` in [0, 1]."""
    from scipy.stats import norm

    s = np.linspace(0.0, 1.0, 257)
    g = np.array([norm.ppf(0.5 + q / 2)]                        # s = 0: half-normal
                 + [_quantile_exact(np.diag([v ** 2, 1.0]), q) for v in s[1:]])
    return s, g


def angle_quantile_deg(cov, q: float = QUANTILE, bias=None, *, exact: bool = False) -> float:
    """The ``q`` quantile (deg) of the angle ``|b + x|``, ``x ~ N(0, cov)`` (rad^2, rad).

    Without a bias it is ``sqrt(lambda_max) g(sqrt(lambda_min / lambda_max))``, with ``g``
    tabulated once per ``q`` from the exact CDF and interpolated (relative error < 1e-5);
    ``exact=True`` or a bias solves ``angle_cdf(r) = q`` directly.

    Parameters
    ----------
    cov : (2, 2) or (3, 3) array
        Covariance of the normal's error (rad^2); 3x3 of rank 2 as from :func:`normal_covariances`.
    q : float
        Quantile in (0, 1).
    bias : (2,) or (3,) array, optional
        A fixed error of the normal (rad), e.g. from uncalibrated nominal values.

    Examples
    --------
    >>> s = 0.01                                   # rad, isotropic: Rayleigh quantile
    >>> round(angle_quantile_deg(s ** 2 * np.eye(2), 0.5) / math.degrees(s * math.sqrt(2 * math.log(2))), 9)
    1.0
    """
    if not 0 < q < 1:
        raise MeasurementError(f"q must be in (0, 1), got {q}")
    C = np.asarray(cov, float)
    if not np.all(np.isfinite(C)):
        return math.inf
    if exact or bias is not None:
        return math.degrees(_quantile_exact(C, q, bias))
    lam, _ = _tangent_gaussian(C)
    if lam[1] <= 0:
        raise MeasurementError("the covariance is zero: the angle has no distribution")
    s, g = _hoyt_table(float(q))
    return math.degrees(math.sqrt(lam[1]) * float(np.interp(math.sqrt(lam[0] / lam[1]), s, g)))




def quantiles_2x2(C: np.ndarray, q: float) -> np.ndarray:
    """:func:`angle_quantile_deg` of a stack (S, 2, 2) of covariances (deg), vectorised."""
    a, b, d = C[:, 0, 0], 0.5 * (C[:, 0, 1] + C[:, 1, 0]), C[:, 1, 1]
    m, r = 0.5 * (a + d), np.sqrt(0.25 * (a - d) ** 2 + b ** 2)
    hi, lo = m + r, np.maximum(m - r, 0.0)
    s, g = _hoyt_table(float(q))
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(hi > 0, np.sqrt(lo / hi), 1.0)
    return np.degrees(np.sqrt(hi) * np.interp(ratio, s, g))



def quantile_interval(x, q: float = QUANTILE, level: float = 0.95) -> tuple[float, float, float]:
    """Empirical ``q`` quantile of ``x`` with a distribution-free confidence interval at
    ``level`` (binomial order statistics): ``(estimate, low, high)``.

    >>> est, lo, hi = quantile_interval(np.arange(1000.0), 0.5)
    >>> bool(lo < est < hi), (lo, hi)
    (True, (468.0, 531.0))
    """
    from scipy.stats import binom

    x = np.sort(np.asarray(x, float))
    n = len(x)
    a = (1 - level) / 2
    lo = int(binom.ppf(a, n, q))
    hi = int(binom.ppf(1 - a, n, q))
    return float(np.quantile(x, q)), float(x[max(lo - 1, 0)]), float(x[min(hi, n - 1)])

