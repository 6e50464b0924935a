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

The fit of the model to readings is :func:`drillrivet.calibration.surface_fit.fit_paraboloid`.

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

from drillrivet.foundation.errors import MeasurementError

__all__ = ["Curvature", "parse_curvature", "principal_frame", "paraboloid_readings", "MODELS",
           "model_parameters"]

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


def _gradients(o, u, L, P, n, E, K, kn):
    """The measured points and the quadric's gradient there."""
    Q = o + L[:, None] * u
    w = (Q - P) @ E.T
    h = (Q - P) @ n
    grad = n[None, :] * (1.0 + kn * h)[:, None] + (w @ K) @ E
    return Q, grad
