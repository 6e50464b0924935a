"""Rotations shared by every layer (numpy; foundation: imports nothing of drillrivet).

* :func:`hat` -- the skew matrix of a 3-vector;
* :func:`rodrigues` -- the one Rodrigues formula, for one angle or an array of angles;
* :func:`tangent_basis` -- a deterministic orthonormal basis of the plane orthogonal to a unit vector;
* :func:`axis_label` -- 'x', '-y', ... for a coordinate axis (messages).

>>> np.round(rodrigues([0, 0, 1], np.pi / 2) @ [1.0, 0, 0], 12).tolist()
[0.0, 1.0, 0.0]
"""

from __future__ import annotations

import numpy as np

__all__ = ["hat", "rodrigues", "tangent_basis", "axis_label", "cross_rows"]


def hat(w) -> np.ndarray:
    """3x3 skew matrix with hat(w) @ x = w x x.

    >>> hat([1, 2, 3]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    w = np.asarray(w, float)
    return np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])


def rodrigues(k, theta) -> np.ndarray:
    """exp(hat(k) theta) = I + sin(theta) K + (1 - cos(theta)) K^2 for a unit axis k.

    ``theta`` a number -> (3, 3); an array of shape (N,) -> (N, 3, 3).
    """
    K = hat(k)
    th = np.asarray(theta, float)
    if th.ndim == 0:
        return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def tangent_basis(u) -> np.ndarray:
    """Orthonormal basis ``(e1, e2)`` of the plane orthogonal to unit ``u``; (3,) -> (2, 3),
    (N, 3) -> (N, 2, 3). ``(e1, e2, u)`` is right-handed. Deterministic: ``e1`` is ``u`` x the
    coordinate axis least aligned with ``u``, normalised.

    >>> tangent_basis([0.0, 0.0, 1.0]).tolist()
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    """
    u = np.asarray(u, float)
    uu = np.atleast_2d(u)
    axis = np.eye(3)[np.argmin(np.abs(uu), axis=1)]
    e1 = np.cross(uu, axis)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(uu, e1)
    out = np.stack([e1, e2], axis=1)
    return out[0] if u.ndim == 1 else out


def axis_label(v, tol: float = 1e-12) -> str:
    """'x', 'y', 'z' (with a sign) for a coordinate axis, else the components.

    >>> axis_label([0, -1, 0]), axis_label([0.6, 0.8, 0])
    ('-y', '(0.6, 0.8, 0)')
    """
    v = np.asarray(v, float)
    for i, name in enumerate("xyz"):
        e = np.zeros(3)
        e[i] = 1.0
        if np.allclose(v, e, atol=tol):
            return name
        if np.allclose(v, -e, atol=tol):
            return "-" + name
    return "(" + ", ".join(f"{x:g}" for x in v) + ")"


def cross_rows(a, b) -> np.ndarray:
    """``np.cross(a, b)`` for (N, 3) (or (3,)) ``a`` and one vector ``b``, the same doubles
    (the same products and differences in the same order), without np.cross's axis handling,
    which costs ~30 us per call on one target.

    >>> cross_rows(np.array([[1.0, 0, 0], [0, 0, 1.0]]), np.array([0, 1.0, 0])).tolist()
    [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]]
    """
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    return np.stack([a1 * b[2] - a2 * b[1], a2 * b[0] - a0 * b[2], a0 * b[1] - a1 * b[0]], axis=-1)
