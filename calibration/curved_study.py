"""The normal error on curved skins: plane-fit bias, wrong CAD curvature, layouts (report 4).

The study functions of ``notebooks/04_curved_skins.py``. Readings come from *exact* ray-surface
intersections (sphere, circular cylinder, saddle = hyperbolic paraboloid), not from the
estimator's osculating paraboloid, so the curved model's own truncation error shows too.

A head is ``(origins, directions, line)`` in its frame (mm; unit directions toward the surface;
``line`` the tool axis, a point and a unit direction toward the surface). A surface touches the
tool axis at ``P`` with unit normal ``n`` (toward the beams) there. Sign of a radius: > 0 where
the skin bends away from the rangefinders (convex, the outside of a fuselage).

Example
-------
>>> head = symmetric_head(4, slant_deg=0.0, spot_radius=30.0)
>>> s = Surface("sphere", 1000.0, *touching(head))
>>> round(plane_bias_deg(head, s), 9)         # centred symmetric head, normal incidence: none
0.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillrivet.foundation.errors import MeasurementError

__all__ = ["symmetric_head", "seed_head", "Surface", "touching", "exact_readings",
           "plane_bias_deg", "curved_error_deg", "bias_table", "layout_table",
           "wrong_curvature_table", "noise_table", "spot_offset_mm", "recentred", "SHAPES"]


def symmetric_head(n: int, *, slant_deg: float, spot_radius: float, standoff: float = 40.0,
                   phase_deg: float = 0.0):
    """A symmetric n-beam head (Sensors 2024, 24(7), 2059's parameters): beams at equal azimuth
    steps, each slanted by ``slant_deg`` from the head axis toward it, spots on a circle of
    ``spot_radius`` (mm) on the plane z = 0, ``standoff`` (mm) below the origins; tool axis the
    head axis (0, 0, -1) through the origin (the tool tip on that plane).

    >>> o, u, (p, a) = symmetric_head(3, slant_deg=10, spot_radius=20)
    >>> np.round(o[0] + 40 / u[0, 2] * -u[0], 6).tolist()      # the first spot at z = 0
    [20.0, 0.0, 0.0]
    """
    if n < 3:
        raise MeasurementError(f"a head needs at least 3 beams, got {n}")
    phi = np.radians(phase_deg) + 2 * np.pi * np.arange(n) / n
    t = math.radians(slant_deg)
    rho = spot_radius + standoff * math.tan(t)
    o = np.c_[rho * np.cos(phi), rho * np.sin(phi), np.full(n, standoff)]
    u = np.c_[-math.sin(t) * np.cos(phi), -math.sin(t) * np.sin(phi), -np.full(n, math.cos(t))]
    return o, u, (np.zeros(3), np.array([0.0, 0.0, -1.0]))


def seed_head(rig=None):
    """Seed 001's four-beam head with its tool axis from the (assumed) mounting."""
    from drillrivet.calibration.normal import tool_line
    from drillrivet.models.rig import load_rig

    rig = rig or load_rig()
    return np.array(rig.origins), np.array(rig.directions), tool_line(rig)


@dataclass(frozen=True)
class Surface:
    """An exact skin touching the tool axis at ``point`` with unit ``normal`` (toward the beams).

    ``kind``: ``"plane"``, ``"sphere"`` (radius R), ``"cylinder"`` (radius R, generator along
    ``direction``, i.e. curvature 1/R across it), ``"saddle"`` (hyperbolic paraboloid,
    curvatures +1/R along ``direction`` and -1/R across). ``direction`` is projected onto the
    tangent plane.
    """

    kind: str
    radius: float
    point: np.ndarray
    normal: np.ndarray
    direction: tuple | np.ndarray = (1.0, 0.0, 0.0)

    def frame(self):
        n = np.asarray(self.normal, float) / np.linalg.norm(self.normal)
        d0 = np.asarray(self.direction, float)
        d = d0 - (d0 @ n) * n
        d = d / np.linalg.norm(d)
        return n, d, np.cross(n, d)

    def curvature(self) -> dict:
        """The principal curvatures at ``point`` as ``measure_normal`` takes them."""
        n, d, e = self.frame()
        k = 1.0 / self.radius if self.kind != "plane" else 0.0
        if self.kind == "sphere" or self.kind == "plane":
            return {"k1": k, "k2": k, "d1": d, "kn": k}
        if self.kind == "cylinder":
            return {"k1": k, "k2": 0.0, "d1": e, "kn": k}
        return {"k1": k, "k2": -k, "d1": d, "kn": 0.0}


def touching(head, tilt_deg: float = 0.0, azimuth_deg: float = 0.0, offset: float = 0.0):
    """``(point, normal)`` of a skin meeting the head's tool axis ``offset`` mm beyond the
    line's point, its normal tilted by ``tilt_deg`` from the axis (about the direction at
    ``azimuth_deg`` in the plane normal to the axis)."""
    from scipy.spatial.transform import Rotation

    from drillrivet.calibration.beams import tangent_basis

    _, _, (p, a) = head
    t1, t2 = tangent_basis(-a)
    k = math.cos(math.radians(azimuth_deg)) * t1 + math.sin(math.radians(azimuth_deg)) * t2
    n = Rotation.from_rotvec(math.radians(tilt_deg) * k).apply(-a)
    return p + offset * a, n


def _roots_nearest(a, b, c, guess):
    """The real root of a x^2 + b x + c nearest ``guess`` (elementwise)."""
    out = np.empty_like(guess)
    for i in range(len(guess)):
        if abs(a[i]) < 1e-300:
            out[i] = -c[i] / b[i]
            continue
        disc = b[i] ** 2 - 4 * a[i] * c[i]
        if disc < 0:
            raise MeasurementError(f"beam {i} misses the surface")
        q = -0.5 * (b[i] + math.copysign(math.sqrt(disc), b[i]))
        r = np.array([q / a[i], c[i] / q if q != 0 else -b[i] / a[i]])
        out[i] = r[np.argmin(np.abs(r - guess[i]))]
    return out


def exact_readings(origins, directions, surface: Surface) -> np.ndarray:
    """Readings (mm) of the beams on the exact surface (the intersection nearest the tangent
    plane's)."""
    o, u = np.atleast_2d(origins), np.atleast_2d(directions)
    n, d, e = surface.frame()
    P = np.asarray(surface.point, float)
    guess = ((P - o) @ n) / (u @ n)
    if surface.kind == "plane":
        return guess
    R = float(surface.radius)
    X = o - P
    if surface.kind == "sphere":
        c = P - R * n                                       # centre (R < 0: toward the beams)
        Y = o - c
        return _roots_nearest(np.ones(len(o)), 2 * (Y * u).sum(1), (Y * Y).sum(1) - R * R, guess)
    if surface.kind == "cylinder":
        c = P - R * n

        def perp(v):
            return v - np.outer(v @ d, d)
        Y, U = perp(o - c), perp(u)
        return _roots_nearest((U * U).sum(1), 2 * (Y * U).sum(1), (Y * Y).sum(1) - R * R, guess)
    if surface.kind == "saddle":
        k = 1.0 / R                                          # n.x + k/2 ((d.x)^2 - (e.x)^2) = 0
        a = 0.5 * k * ((u @ d) ** 2 - (u @ e) ** 2)
        b = u @ n + k * ((X @ d) * (u @ d) - (X @ e) * (u @ e))
        cc = X @ n + 0.5 * k * ((X @ d) ** 2 - (X @ e) ** 2)
        return _roots_nearest(a, b, cc, guess)
    raise MeasurementError(f"unknown surface kind {surface.kind!r}")


def _angle_deg(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), float(a @ b)))


def plane_bias_deg(head, surface: Surface) -> float:
    """Angle (deg) between the plane fit's normal and the skin's normal at the tool point,
    noise-free."""
    from drillrivet.calibration.normal import measure_normal

    o, u, line = head
    m = measure_normal((o, u), exact_readings(o, u, surface), sigma=1.0, check=False, at=line)
    return _angle_deg(m.normal, surface.normal)


def curved_error_deg(head, surface: Surface, *, curvature=None, scale: float = 1.0,
                     paraboloid: bool = False) -> float:
    """Noise-free error (deg) of the curved estimate at the tool point with the surface's own
    curvature times ``scale`` (a wrong CAD curvature), or ``curvature`` given. ``paraboloid``:
    drop the ``kn`` term (the pure osculating paraboloid, exact only to second order)."""
    from drillrivet.calibration.normal import measure_normal

    o, u, line = head
    c = dict(curvature or surface.curvature())
    c["k1"], c["k2"] = c["k1"] * scale, c["k2"] * scale
    c["kn"] = 0.0 if paraboloid else c.get("kn", 0.0) * scale
    m = measure_normal((o, u), exact_readings(o, u, surface), sigma=1.0, check=False, at=line,
                       curvature=c)
    return _angle_deg(m.normal, surface.normal)


def spot_offset_mm(head, surface: Surface | None = None) -> float:
    """Distance (mm) from the tool axis to the centroid of the spots (on ``surface``, default
    the plane normal to the axis through its point)."""
    o, u, (p, a) = head
    s = surface or Surface("plane", math.inf, p, -a)
    Q = o + exact_readings(o, u, s)[:, None] * u
    X = Q.mean(axis=0) - p
    return float(np.linalg.norm(X - (X @ a) * a))


def recentred(head):
    """The same head with its tool axis moved (parallel) through the centroid of its spots on
    the plane normal to the axis: the layout's own bias, apart from the offset of the axis."""
    o, u, (p, a) = head
    s = Surface("plane", math.inf, p, -a)
    Q = o + exact_readings(o, u, s)[:, None] * u
    X = Q.mean(axis=0) - p
    return o, u, (p + X - (X @ a) * a, a)


SHAPES = (("sphere", "sphere", 0.0), ("concave sphere", "sphere-", 0.0),
          ("cylinder 0 deg", "cylinder", 0.0), ("cylinder 45 deg", "cylinder", 45.0),
          ("cylinder 90 deg", "cylinder", 90.0), ("saddle", "saddle", 0.0))


def _surface(kind, R, P, n, orient_deg, head):
    from drillrivet.calibration.beams import tangent_basis

    t1, t2 = tangent_basis(n)
    d = math.cos(math.radians(orient_deg)) * t1 + math.sin(math.radians(orient_deg)) * t2
    if kind == "sphere-":
        return Surface("sphere", -R, P, n, d)
    return Surface(kind, R, P, n, d)


def bias_table(head, radii_mm, *, tilt_deg: float = 0.0, azimuth_deg: float = 0.0,
               shapes=SHAPES) -> list[dict]:
    """Rows ``{shape, radius_mm, plane_bias_deg, paraboloid_error_deg, curved_error_deg}``: the
    plane fit's bias at the tool point, the truncation error of the pure osculating paraboloid
    given the exact k1, k2, d1, and the error of the quadric with the ``kn`` term (exact for
    spheres, cylinders and this saddle)."""
    P, n = touching(head, tilt_deg, azimuth_deg)
    rows = []
    for name, kind, orient in shapes:
        for R in radii_mm:
            s = _surface(kind, R, P, n, orient, head)
            rows.append({"shape": name, "radius_mm": float(R),
                         "plane_bias_deg": plane_bias_deg(head, s),
                         "paraboloid_error_deg": curved_error_deg(head, s, paraboloid=True),
                         "curved_error_deg": curved_error_deg(head, s)})
    return rows


def layout_table(ns, slants_deg, spot_radii_mm, *, radius_mm: float = 1000.0,
                 tilt_deg: float = 3.0, shapes=SHAPES) -> list[dict]:
    """Worst plane-fit bias (deg) over ``shapes`` and four tilt azimuths for symmetric heads."""
    rows = []
    for n in ns:
        for t in slants_deg:
            for r in spot_radii_mm:
                head = symmetric_head(n, slant_deg=t, spot_radius=r)
                worst = {}
                for az in (0.0, 30.0, 60.0, 90.0):
                    P, nn = touching(head, tilt_deg, az)
                    for name, kind, orient in shapes:
                        b = plane_bias_deg(head, _surface(kind, radius_mm, P, nn, orient, head))
                        worst[name] = max(worst.get(name, 0.0), b)
                rows.append({"n": n, "slant_deg": t, "spot_radius_mm": r, **worst,
                             "worst_deg": max(worst.values())})
    return rows


def wrong_curvature_table(head, radii_mm, errors_pct, *, tilt_deg: float = 3.0,
                          shapes=SHAPES[:1] + SHAPES[2:3]) -> list[dict]:
    """Error (deg) of the curved model when the CAD curvature is off by ``x`` % (the curvature
    used is (1 + x/100) times the true one), beside the plane fit's bias."""
    P, n = touching(head, tilt_deg, 30.0)
    rows = []
    for name, kind, orient in shapes:
        for R in radii_mm:
            s = _surface(kind, R, P, n, orient, head)
            row = {"shape": name, "radius_mm": float(R), "plane_bias_deg": plane_bias_deg(head, s)}
            for x in errors_pct:
                row[f"{x:+g} %"] = curved_error_deg(head, s, scale=1 + x / 100.0)
            rows.append(row)
    return rows


def noise_table(ns, slants_deg, spot_radii_mm, *, sigma: float = 0.01) -> list[dict]:
    """First-order RMS normal error (deg) from reading noise ``sigma`` on a flat skin at normal
    incidence, for symmetric heads (the quantity Sensors 2024's simulation studies)."""
    from drillrivet.calibration.normal import measure_normal

    rows = []
    for n in ns:
        for t in slants_deg:
            for r in spot_radii_mm:
                o, u, line = head = symmetric_head(n, slant_deg=t, spot_radius=r)
                P, nn = touching(head)
                L = exact_readings(o, u, Surface("plane", math.inf, P, nn))
                m = measure_normal((o, u), L, sigma=sigma, check=False, at=line)
                rows.append({"n": n, "slant_deg": t, "spot_radius_mm": r,
                             "rms_deg": m.uncertainty_deg})
    return rows
