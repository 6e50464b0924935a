"""The criteria of the drilling task's candidates (issue 21): many joint vectors at once
(:func:`values`, what the roll sweep scores) and one in Python floats (:func:`value_one`, what
the roll refinement evaluates). The criteria are those of :mod:`drillrivet.runtime.drilling`.

The lateral deflection of M candidates takes the position rows of the geometric Jacobian
(:func:`drillrivet.runtime.robot_jacobian.position_columns`: ``V (3, n, M)`` mm per rad, the
chain of the description once for all M, every joint's cross product in one stack) and then,
with a = V^T n (the thrust's joint torques over f, per mm) and the deflection
``dx = 1e-3 f V K^-1 a`` mm (J = 1e-3 V in metres), its part normal to the drill axis: a few
operations on (n, M) arrays, no per-candidate Python.
"""

from __future__ import annotations

import math

import numpy as np

from drillrivet.runtime.robot_jacobian import fk_jac_blocks, position_columns, position_rows_one

__all__ = ["jacobians", "values", "values_t", "deflection_t", "value_one"]

_M_PER_MM = 1e-3


def jacobians(tk, Q: np.ndarray) -> np.ndarray:
    """Geometric Jacobians at the TCP (M, 6, n), base frame, v in metres per radian (the exact
    chain of the description, component-wise over the rows)."""
    J = fk_jac_blocks(tk.chain, np.ascontiguousarray(Q, float), True, rotation=False)[2]
    J[:, :3] *= _M_PER_MM
    return J


def values(tk, Q: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The criterion of M joint vectors (M, n) at drill axes ``normals`` (M, 3) or (3,)."""
    Q = np.asarray(Q, float)
    return values_t(tk, np.ascontiguousarray(Q.T), normals)


def values_t(tk, QT: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """:func:`values` of joint vectors given as the columns of ``QT (n, M)``."""
    c = tk.c
    if tk.criterion == "margin":
        return np.degrees(np.min(np.minimum(QT - c.lo[:, None], c.hi[:, None] - QT), axis=0))
    if tk.criterion == "singularity":
        return np.abs(np.sin(QT[tk.wrist]))
    if tk.criterion == "current":
        given = ~np.isnan(tk.cur_rad)
        d = np.where(given[:, None], (QT - np.where(given, tk.cur_rad, 0.0)[:, None]) / c.span[:, None], 0.0)
        return np.einsum("jm,jm->m", d, d)
    if tk.criterion == "manipulability":
        J = jacobians(tk, QT.T)
        return np.sqrt(np.maximum(np.linalg.det(J @ np.swapaxes(J, 1, 2)), 0.0))
    return deflection_t(tk, QT, normals)


def deflection_t(tk, QT: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The lateral deflection (mm) of the columns of ``QT (n, M)`` under ``tk.thrust_n`` along
    the drill axes ``normals`` ((3,) for all, or (M, 3))."""
    V = position_columns(tk.chain, QT)                               # (3, n, M) mm / rad
    nrm = np.asarray(normals, float)
    if nrm.ndim == 1:
        n0, n1, n2 = nrm.tolist()
    else:
        n0, n1, n2 = np.ascontiguousarray(nrm.T)                      # (M,) each
    a = V[0] * n0
    a += V[1] * n1
    a += V[2] * n2                                                    # (n, M): n . v_i
    if tk.Kinv_full:
        dq = tk.Kinv @ a
    else:
        dq = a * np.asarray(tk.Kinv_diag)[:, None]
    dx = np.einsum("rim,im->rm", V, dq)                               # (3, M)
    t = dx[0] * n0 + dx[1] * n1 + dx[2] * n2
    lx, ly, lz = dx[0] - t * n0, dx[1] - t * n1, dx[2] - t * n2
    return np.sqrt(lx * lx + ly * ly + lz * lz) * (tk.thrust_n * _M_PER_MM)


def value_one(tk, q: list, normal) -> float:
    """The criterion of one joint vector (Python floats; manipulability through numpy)."""
    crit = tk.criterion
    if crit in ("margin", "singularity", "current", "manipulability"):
        return float(values(tk, np.array([q]), normal)[0])
    Jv = [[v * _M_PER_MM for v in row] for row in position_rows_one(tk.chain, q)]   # 3 rows, m / rad
    n = len(q)
    nx, ny, nz = float(normal[0]), float(normal[1]), float(normal[2])
    f = tk.thrust_n
    tau = [f * (Jv[0][j] * nx + Jv[1][j] * ny + Jv[2][j] * nz) for j in range(n)]
    dq = [math.fsum(map(float.__mul__, row, tau)) for row in tk.Kinv_list] if tk.Kinv_full else \
        [k * t for k, t in zip(tk.Kinv_diag, tau)]
    dx = [math.fsum(map(float.__mul__, row, dq)) for row in Jv]
    a = dx[0] * nx + dx[1] * ny + dx[2] * nz
    lx, ly, lz = dx[0] - a * nx, dx[1] - a * ny, dx[2] - a * nz
    return math.sqrt(lx * lx + ly * ly + lz * lz) / _M_PER_MM
