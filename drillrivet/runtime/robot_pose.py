"""Poses of a six-axis robot's tool frame: rotations from 3x3 matrices or unit quaternions
(w, x, y, z), validated and taken to the nearest rotation; positions in mm (numpy only).

Example
-------
>>> quaternion_matrix([1.0, 0.0, 0.0, 0.0]).tolist()
[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
"""

from __future__ import annotations

import math

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.io.validate import MAX_ABS, as_array

__all__ = ["ORTHO_TOL", "QUAT_TOL", "quaternion_matrix", "matrix_quaternion", "as_rotations", "as_rotation",
           "rotation_error"]

#: a rotation matrix must satisfy max |R^T R - I| <= ORTHO_TOL and det R > 0
ORTHO_TOL = 1e-6
#: a quaternion must have | |q| - 1 | <= QUAT_TOL
QUAT_TOL = 1e-6


def quaternion_matrix(quat) -> np.ndarray:
    """Rotation matrices of unit quaternions (w, x, y, z): (4,) -> (3, 3), (N, 4) -> (N, 3, 3).

    >>> quaternion_matrix([math.cos(0.5), 0, 0, math.sin(0.5)]).round(6).tolist()[0]
    [0.540302, -0.841471, 0.0]
    """
    q = np.asarray(quat, float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def matrix_quaternion(R) -> np.ndarray:
    """The unit quaternion (w, x, y, z), w >= 0, of a rotation matrix (3, 3) (Shepperd's method).

    >>> matrix_quaternion(quaternion_matrix([0.5, 0.5, 0.5, 0.5])).tolist()
    [0.5, 0.5, 0.5, 0.5]
    """
    R = np.asarray(R, float)
    t = np.trace(R)
    d = np.array([t, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(d))
    if k == 0:
        s = 2 * math.sqrt(1 + t)
        q = [s / 4, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2 * math.sqrt(1 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, s / 4, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2 * math.sqrt(1 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, s / 4, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2 * math.sqrt(1 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, s / 4]
    q = np.array(q)
    return -q if q[0] < 0 else q


def _fail(msg: str, index: int | None, batch: bool):
    raise InvalidTargetError(f"pose {index}: {msg}" if batch and index is not None else msg, index)


def _one_rotation(rotation) -> np.ndarray | None:
    """solve_pose's fast path: one float64 (3, 3) matrix that is a rotation to the last bits,
    or one unit quaternion, checked on Python floats; None: anything else (the general path
    decides, with its messages)."""
    if type(rotation) is not np.ndarray or rotation.dtype != np.float64:
        if isinstance(rotation, (list, tuple)) and len(rotation) == 4 and all(type(v) is float for v in rotation):
            w, x, y, z = rotation
        else:
            return None
    elif rotation.shape == (4,):
        w, x, y, z = rotation.tolist()
    elif rotation.shape == (3, 3):
        (a, b, c), (d, e, f), (g, h, i) = rotation.tolist()
        if not math.isfinite(a + b + c + d + e + f + g + h + i):
            return None
        off = max(abs(a * a + d * d + g * g - 1), abs(b * b + e * e + h * h - 1), abs(c * c + f * f + i * i - 1),
                  abs(a * b + d * e + g * h), abs(a * c + d * f + g * i), abs(b * c + e * f + h * i))
        det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
        if det < 0.5 or off > 0.5 * ORTHO_TOL:       # far from a reflection and from the bound
            return None
        R = rotation.reshape(1, 3, 3).copy()
        if off <= 4e-16:
            return R
        return _nearest(R, off)
    else:
        return None
    n2 = w * w + x * x + y * y + z * z
    if not (math.isfinite(n2) and abs(n2 - 1) <= QUAT_TOL):
        return None
    r = math.sqrt(n2)                  # quaternion_matrix of q / |q|, the same operations on floats
    w, x, y, z = w / r, x / r, y / r, z / r
    return np.array([[[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]])


def _nearest(R: np.ndarray, off_floats: float) -> np.ndarray:
    """as_rotations' polar decomposition of one (1, 3, 3) matrix, decided as it decides (its
    max |R^T R - I| > 1e-15, computed as it computes it where the float estimate is close)."""
    if off_floats <= 2e-15:
        off = float(np.abs(np.einsum("nki,nkj->nij", R, R) - np.eye(3)).max())
        if off <= 1e-15:
            return R
    u, _, vt = np.linalg.svd(R)
    return u @ vt


def as_rotations(rotation, name: str = "rotation", *, offset: int = 0) -> np.ndarray:
    """(N, 3, 3) rotations from (3, 3) / (N, 3, 3) matrices or (4,) / (N, 4) quaternions
    (w, x, y, z), validated (:data:`ORTHO_TOL`, :data:`QUAT_TOL`, finite, det > 0) and taken to
    the nearest rotation. Errors are :class:`InvalidTargetError` naming the pose."""
    fast = _one_rotation(rotation)
    if fast is not None:
        return fast
    a = as_array(rotation, name, None, error=InvalidTargetError)
    single = a.shape in ((3, 3), (4,))
    if a.shape == (3, 3):
        a = a[None]
    elif a.shape == (4,):
        a = a[None]
    batch = not single
    if a.ndim == 2 and a.shape[1] == 4:
        bad = ~np.isfinite(a).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            _fail(f"{name}: quaternion has a non-finite component: {a[i].tolist()}", i + offset, batch)
        n = np.linalg.norm(a, axis=1)
        bad = np.abs(n - 1) > QUAT_TOL
        if bad.any():
            i = int(np.argmax(bad))
            _fail(f"{name}: quaternion (w, x, y, z) has norm {n[i]:.9g}; expected a unit quaternion "
                  f"(within {QUAT_TOL:g})", i + offset, batch)
        return quaternion_matrix(a / n[:, None])
    if a.ndim != 3 or a.shape[1:] != (3, 3):
        raise InvalidTargetError(f"{name} must be a 3x3 matrix or a quaternion (w, x, y, z), or N of "
                                 f"them, got shape {np.shape(rotation)}")
    bad = ~np.isfinite(a).all(axis=(1, 2))
    if bad.any():
        i = int(np.argmax(bad))
        _fail(f"{name}: matrix has a non-finite entry", i + offset, batch)
    off = np.abs(np.einsum("nki,nkj->nij", a, a) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(a)
    bad = (off > ORTHO_TOL) | (det <= 0)
    if bad.any():
        i = int(np.argmax(bad))
        what = (f"is a reflection (determinant {det[i]:.6g})" if det[i] <= 0 else
                f"is not orthonormal: max |R^T R - I| = {off[i]:.3g} > {ORTHO_TOL:g}")
        _fail(f"{name}: matrix {what}", i + offset, batch)
    if off.max() > 1e-15:
        u, _, vt = np.linalg.svd(a)       # polar decomposition: the nearest rotation
        a = u @ vt
    return a


def as_rotation(rotation, name: str = "rotation") -> np.ndarray:
    """One validated rotation (3, 3) from a matrix or a quaternion (w, x, y, z)."""
    R = as_rotations(rotation, name)
    if len(R) != 1:
        raise InvalidTargetError(f"{name}: expected one rotation, got {len(R)}")
    return R[0]


def _positions(position, n: int | None = None, offset: int = 0) -> np.ndarray:
    if type(position) is np.ndarray and position.shape == (3,) and position.dtype == np.float64 and n == 1:
        x, y, z = position.tolist()
        if math.isfinite(x + y + z) and max(abs(x), abs(y), abs(z)) <= MAX_ABS:
            return position.reshape(1, 3).copy()
    p = as_array(position, "position", None, error=InvalidTargetError)
    if p.ndim == 1:
        p = p[None]
    if p.ndim != 2 or p.shape[1] != 3:
        raise InvalidTargetError(f"position must have 3 components (x, y, z in mm), got shape {np.shape(position)}")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        _fail(f"position has a non-finite component: {p[i].tolist()}", i + offset, len(p) > 1 or offset > 0)
    if n is not None and len(p) != n:
        raise InvalidTargetError(f"{n} rotations but {len(p)} positions")
    return p


def rotation_error(R, R_ref) -> np.ndarray:
    """The rotation residual (rad): ``|R - R_ref|_F / sqrt(2)``, which is ``2 sin(theta / 2)``
    for the angle theta of R^T R_ref (equal to theta to within theta^3 / 24: below 1e-9 rad it
    is theta to the last digit); (..., 3, 3) -> (...)."""
    d = (np.asarray(R) - R_ref).reshape(np.shape(R)[:-2] + (9,))
    return np.sqrt(np.einsum("...i,...i->...", d, d) * 0.5)
