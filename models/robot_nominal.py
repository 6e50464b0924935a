"""Near-exact robot descriptions: axes and axis meetings within a stated tolerance of exact ones
are taken as the nominal (exact) class, the difference carried as identified deviations.

A CAD-exported URDF gives axes with 1e-12 noise (``[0, 0.70710678118655, 0.70710678118654]``),
a calibration axes a few mrad off and wrist axes missing their common point by a few 0.01 mm.
The closed forms (:mod:`drillrivet.symbolic.families`) need exact axes and exact meetings.
:func:`nominalize` makes a nominal robot from such a description:

* an axis within :data:`NEAR_TOL_RAD` of a unit vector whose components are 0, +-1/2,
  +-sqrt(2)/2, +-sqrt(3)/2 or +-1 is taken as that vector (an axis with other exact components,
  a rational one as [0.6, 0.8, 0], stays as given);
* consecutive axes whose lines miss a common point by at most :data:`NEAR_TOL_MM` (the largest
  distance from their least-squares point, the classifier's measure) are moved, parallel to
  themselves, through that point (a spherical wrist, UR's axes 5 and 6); each joint's point
  keeps its place along its axis;
* offset components below :data:`NEAR_TOL_MM` are 0.

The robot returned keeps the description's (true) H and P: its forward kinematics is the
exact model, and its ``deviations`` (:class:`drillrivet.models.robot_deviations.Deviations`)
hold the nominal H, P and the tilts and offsets between them, so every solve runs through
the calibrated path (the nominal closed form seeds Newton steps on the exact model,
:mod:`drillrivet.runtime.robot_calibrated`): answers are exact on the true model. A
description already exact is returned unchanged; one beyond the tolerances is left as given,
and the derivation refuses it with the distance (``axes 4, 5, 6 miss a common point by 0.4 mm``).

Example
-------
>>> from drillrivet.models.robot import load_robot
>>> r = load_robot("irb6640")
>>> nominalize(r) is r
True
>>> H = r.H.copy(); H[1] = [0.0, 0.99999, 0.004472]       # axis 2 tilted by 4.5 mrad
>>> n = nominalize(r.replace(H=H / np.linalg.norm(H, axis=1, keepdims=True)))
>>> n.deviations.H_nominal[1].tolist(), round(float(np.hypot(*n.deviations.tilt_mrad[1])), 2)
([0.0, 1.0, 0.0], 4.47)
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["NEAR_TOL_RAD", "NEAR_TOL_MM", "nominalize", "exact_axis", "nearest_exact_axis"]

#: an axis within this angle (rad; 10 mrad, 0.57 deg) of an exact direction is that direction
NEAR_TOL_RAD = 0.010
#: consecutive axes missing a common point by at most this (mm) meet; offsets below it are 0
NEAR_TOL_MM = 0.25
#: exact components and their squares (exact: 4 x the square is an integer)
_EXACT = np.array([0.0, 0.5, math.sqrt(2) / 2, math.sqrt(3) / 2, 1.0])
_QUARTERS = np.array([0, 1, 2, 3, 4])
#: below this (mm) the lines already meet (the classifier's own tolerance)
_MEET_MM = 1e-9


def nearest_exact_axis(h) -> np.ndarray | None:
    """The unit vector with components in {0, +-1/2, +-sqrt(2)/2, +-sqrt(3)/2, +-1} nearest to
    ``h`` component by component, or None if those components do not make a unit vector.

    >>> nearest_exact_axis([0.0, 0.7071067811866, 0.7071067811865]).tolist()
    [0.0, 0.7071067811865476, 0.7071067811865476]
    """
    h = np.asarray(h, float)
    k = np.abs(np.abs(h)[:, None] - _EXACT[None, :]).argmin(axis=1)
    if int(_QUARTERS[k].sum()) != 4:
        return None
    return np.sign(h) * _EXACT[k] + 0.0


def exact_axis(h) -> bool:
    """Whether an axis is exact for the derivation: its components are the exact values above,
    or rationals with small denominators whose squares sum to 1 exactly ([0.6, 0.8, 0])."""
    from fractions import Fraction

    h = np.asarray(h, float)
    e = nearest_exact_axis(h)
    if e is not None and np.array_equal(e, h):
        return True
    fr = [Fraction(float(x)).limit_denominator(1000) for x in h]
    return all(float(f) == float(x) for f, x in zip(fr, h)) and sum(f * f for f in fr) == 1


def _ls_point(pts, hs):
    A = sum(np.eye(3) - np.outer(h, h) for h in hs)
    b = sum((np.eye(3) - np.outer(h, h)) @ p for p, h in zip(pts, hs))
    c = np.linalg.lstsq(A, b, rcond=None)[0]
    miss = max(float(np.linalg.norm((np.eye(3) - np.outer(h, h)) @ (c - p))) for p, h in zip(pts, hs))
    return c, miss


def _parallel(h1, h2) -> bool:
    return float(np.linalg.norm(np.cross(h1, h2))) < 1e-12


def _groups(pts, H, tol):
    """Runs of consecutive, pairwise non-parallel axes whose lines miss a common point by at most
    ``tol``: [(first, last, point, miss)], each at least two long."""
    out, i, n = [], 0, len(H)
    while i < n - 1:
        j, best = i, None
        while j + 1 < n and not _parallel(H[j], H[j + 1]):
            c, miss = _ls_point(pts[i:j + 2], H[i:j + 2])
            if miss > tol:
                break
            j, best = j + 1, (c, miss)
        if best is not None:
            out.append((i, j, best[0], best[1]))
            i = j
        else:
            i += 1
    return out


def _nominal_geometry(H, P):
    """(H0, P0) of the rules above, from a geometry (H (n, 3), P (n + 1, 3) mm)."""
    H0 = np.array(H, float)
    for i, h in enumerate(H0):
        if exact_axis(h):
            continue
        e = nearest_exact_axis(h)
        if e is not None and math.atan2(float(np.linalg.norm(np.cross(h, e))), float(h @ e)) <= NEAR_TOL_RAD:
            H0[i] = e
    pts = np.cumsum(P[:-1], axis=0)
    flange = P.sum(axis=0)
    new = pts.copy()
    for first, last, c, miss in _groups(pts, H0, NEAR_TOL_MM):
        if miss > _MEET_MM:      # each line through c; its point keeps its place along the axis
            for k in range(first, last + 1):
                new[k] = c + H0[k] * float((new[k] - c) @ H0[k])
    P0 = np.diff(np.vstack([np.zeros(3), new, flange]), axis=0)
    P0 = np.where(np.abs(P0) < NEAR_TOL_MM, 0.0, P0) + 0.0
    # merged points share one place exactly (the zeroing above kept their offsets 0)
    return H0, P0


def _tilt_mrad(h0, h) -> np.ndarray:
    from drillrivet.foundation.rotations import tangent_basis

    w = h - (h @ h0) * h0
    s = float(np.linalg.norm(w))
    if s == 0.0:
        return np.zeros(2)
    t = math.atan2(s, float(h @ h0)) * w / s
    e1, e2 = tangent_basis(h0)
    return np.array([t @ e1, t @ e2]) * 1e3


def nominalize(robot):
    """The robot, or the robot carrying its nominal class as deviations (module docstring)."""
    from drillrivet.models.robot_deviations import Deviations

    dev = getattr(robot, "deviations", None)
    Hn = np.asarray(dev.H_nominal if dev is not None else robot.H, float)
    Pn = np.asarray(dev.P_nominal if dev is not None else robot.P, float)
    if robot.n != 6 or (all(exact_axis(h) for h in Hn)
                        and all(m <= _MEET_MM for *_, m in _groups(np.cumsum(Pn[:-1], axis=0), Hn, NEAR_TOL_MM))):
        return robot
    H0, P0 = _nominal_geometry(Hn, Pn)
    if np.array_equal(H0, Hn) and np.array_equal(P0, Pn):
        return robot
    H, P = np.asarray(robot.H, float), np.asarray(robot.P, float)
    tilt = np.array([_tilt_mrad(h0, h) for h0, h in zip(H0, H)])
    off = np.cumsum(P[:-1], axis=0) - np.cumsum(P0[:-1], axis=0)
    fl = P.sum(axis=0) - P0.sum(axis=0)
    return robot.replace(deviations=Deviations(tilt, off, fl, H0, P0))
