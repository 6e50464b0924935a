"""Forward kinematics and the geometric Jacobian of a 6R chain over many rows (issue 21).

The product of exponentials of a description (:func:`drillrivet.models.robot.forward_pose`),
evaluated on M joint vectors at once, component-wise on (3, M) column arrays. Each joint's
rotation is written ``R(h_i, q) = A_i Rz(q) A_i^T`` with a constant rotation ``A_i`` whose z
column is ``h_i``, and the chain is carried as ``G_i = R_0i A_(i+1)``:

    G_0 = A_1,   G_i = G_(i-1) Rz(q_i) C_i,   C_i = A_i^T A_(i+1)  (A_(n+1) = I),

so a joint costs a plane rotation of two columns (4 products, 2 sums on (3, M) arrays) and the
constant ``C_i`` -- a signed permutation (free: columns renamed) when consecutive axes are
coordinate axes, as on the shipped robots, else a 3 x 3 product. The joint axis now is
``w_i = R_0,(i-1) h_i = G_(i-1) e_z`` and ``R_0k P_k = G_k (A_(k+1)^T P_k)``.

:func:`fk_jac` returns ``(R_0T (M, 3, 3), p_0T (M, 3) mm, J (M, 6, n) or None)``, J's rows
(v in mm per rad; omega), base frame, at the TCP. numpy only.

Example
-------
>>> from drillrivet.models.robot import load_robot, forward_pose
>>> robot = load_robot("irb6640")
>>> q = np.radians([[10, 20, 30, 40, 50, 60]])
>>> R, p, J = fk_jac(chain(robot), q, True)
>>> R0, p0 = forward_pose(robot, q[0])
>>> bool(np.abs(R[0] - R0).max() < 1e-14), bool(np.abs(p[0] - p0).max() < 1e-9), J.shape
(True, True, (1, 6, 6))
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Chain", "chain", "fk_jac", "fk_jac_blocks", "position_columns", "position_rows_one"]


@dataclass(frozen=True)
class Chain:
    """The constants of :func:`fk_jac` for one description."""

    n: int
    A1: np.ndarray               # (3, 3) G_0
    C: tuple                     # per joint: ("perm", cols, signs) or ("mat", (3, 3))
    u: tuple                     # after joint i (0-based, i < n-1): A_(i+1)^T P_(i+1)
    p0: np.ndarray               # P_0
    tool: np.ndarray             # P_n + p_NT in the flange frame
    R_NT: np.ndarray
    H: np.ndarray
    P: np.ndarray
    p_NT: np.ndarray
    H_list: tuple = ()           # the same as Python floats (the one-row paths)
    P_list: tuple = ()
    pNT_list: tuple = ()
    #: :func:`position_rows_one`'s constants as Python floats: G_0's columns, per joint
    #: ("perm", src, signs) or ("mat", C's columns), the u, P_0, the tool
    floats: tuple = ()


def _frame(h: np.ndarray) -> np.ndarray:
    """A rotation with z column h (a coordinate axis gives a signed permutation)."""
    h = h / np.linalg.norm(h)
    k = int(np.argmax(np.abs(h)))
    if np.count_nonzero(h) == 1:           # exactly a coordinate axis (a 3e-11 tilt rounds
        # |h_k| to 1.0 exactly, but its other components are not 0: the general frame)
        z = np.zeros(3)
        z[k] = np.sign(h[k])
        x = np.zeros(3)
        x[(k + 1) % 3] = 1.0
        return np.column_stack([x, np.cross(z, x), z])
    a = np.eye(3)[int(np.argmin(np.abs(h)))]
    x = np.cross(a, h)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(h, x), h])


def _perm(C: np.ndarray):
    """("perm", source column per column, sign per column) for a signed permutation, else
    ("mat", C)."""
    if np.all((np.abs(C) == 0) | (np.abs(C) == 1)) and np.all(np.abs(C).sum(axis=0) == 1):
        src = tuple(int(np.argmax(np.abs(C[:, j]))) for j in range(3))
        return ("perm", src, tuple(float(C[src[j], j]) for j in range(3)))
    return ("mat", C)


_CACHE: dict[int, tuple[object, Chain]] = {}


def chain(robot) -> Chain:
    """:class:`Chain` of a description (its H, P and tool: the identified ones for a robot with
    deviations); found once per Robot object (a Robot is immutable)."""
    hit = _CACHE.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    if len(_CACHE) > 64:
        _CACHE.clear()
    c = _chain(robot)
    _CACHE[id(robot)] = (robot, c)
    return c


def _chain(robot) -> Chain:
    H = np.asarray(robot.H, float)
    P = np.asarray(robot.P, float)
    n = len(H)
    A = [_frame(h) for h in H] + [np.eye(3)]
    C = tuple(_perm(A[i].T @ A[i + 1]) for i in range(n))
    u = tuple(A[k].T @ P[k] for k in range(1, n))            # R_0k P_k = G_(k-1)' u: after joint k
    p_NT = np.asarray(robot.p_NT, float)
    floats = (tuple(map(tuple, A[0].T.tolist())),
              tuple(Ci if Ci[0] == "perm" else ("mat", tuple(map(tuple, Ci[1].T.tolist()))) for Ci in C),
              tuple(tuple(x.tolist()) for x in u), tuple(P[0].tolist()), tuple((P[n] + p_NT).tolist()))
    return Chain(n, A[0], C, u, P[0].copy(), P[n] + p_NT, np.asarray(robot.R_NT, float), H, P, p_NT,
                 tuple(map(tuple, H.tolist())), tuple(map(tuple, P.tolist())), tuple(p_NT.tolist()), floats)


def _times(cols, x):
    """sum_j x_j cols_j (zeros skipped); cols three (3, M) arrays, x (3,)."""
    out = None
    for j in range(3):
        if x[j] != 0.0:
            term = cols[j] * x[j]
            out = term if out is None else out + term
    return out


def _advance(c: Chain, i: int, g: list, p, s, co):
    """One joint of the chain's walk (rows broadcast): the frame's columns ``g`` turned by
    Rz(q_i) (``s``, ``co``: its sine and cosine) and by C_i, then ``p`` moved along the link
    after joint i (none after the last). Returns (g, p)."""
    g0 = g[0] * co + g[1] * s                                    # G Rz(q)
    g1 = g[1] * co - g[0] * s
    g = [g0, g1, g[2]]
    Ci = c.C[i]
    if Ci[0] == "perm":
        src, sgn = Ci[1], Ci[2]
        g = [g[src[j]] if sgn[j] > 0 else -g[src[j]] for j in range(3)]
    else:
        g = [_times(g, Ci[1][:, j]) for j in range(3)]
    if i < c.n - 1:
        d = _times(g, c.u[i])
        if d is not None:
            p = p + d
    return g, p


def fk_jac(c: Chain, Q: np.ndarray, jac: bool, rotation: bool = True):
    """(R_0T (M, 3, 3), p_0T (M, 3) mm, J (M, 6, n) or None) of joint vectors Q (M, n);
    ``rotation=False``: R_0T is None (not computed)."""
    Q = np.asarray(Q, float)
    M, n = Q.shape
    S, Co = np.sin(Q.T), np.cos(Q.T)                             # (n, M)
    one = np.ones(M)
    g = [np.outer(c.A1[:, j], one) for j in range(3)]            # columns of G_0, (3, M) each
    p = np.outer(c.p0, one)
    pts, ws = [], []
    for i in range(n):
        if jac:
            pts.append(p)
            ws.append(g[2])
        g, p = _advance(c, i, g, p, S[i], Co[i])
    # g now holds the columns of R_0n; the TCP: p + R_0n (P_n + p_NT)
    d = _times(g, c.tool)
    p_T = p if d is None else p + d
    R_T = np.empty((M, 3, 3)) if rotation else None
    for k in range(3 if rotation else 0):
        col = _times(g, c.R_NT[:, k])
        R_T[:, :, k] = (np.zeros((3, M)) if col is None else col).T
    if not jac:
        return R_T, p_T.T, None
    J = np.empty((6, n, M))
    for i in range(n):
        w, dd = ws[i], p_T - pts[i]
        J[0, i] = w[1] * dd[2] - w[2] * dd[1]
        J[1, i] = w[2] * dd[0] - w[0] * dd[2]
        J[2, i] = w[0] * dd[1] - w[1] * dd[0]
        J[3:, i] = w
    return R_T, p_T.T, np.ascontiguousarray(J.transpose(2, 0, 1))


def position_columns(c: Chain, QT: np.ndarray) -> np.ndarray:
    """The position rows of the geometric Jacobian at the TCP, ``V (3, n, M)`` in mm per rad
    (``V[:, i, m]`` = w_i x (p_0T - o_i) of row m: ``fk_jac``'s ``J[m, :3, i]``), of M joint
    vectors given as the columns of ``QT (n, M)``: the chain of :func:`fk_jac` with every
    joint's axis and point kept in two stacked arrays and the cross products taken over all
    joints at once (what a criterion of the position rows needs: no rotation, no omega rows)."""
    QT = np.asarray(QT, float)
    n, M = QT.shape
    S, Co = np.sin(QT), np.cos(QT)
    W = np.empty((n, 3, M))                                      # w_i, the joint axes now
    O = np.empty((n, 3, M))                                      # o_i, a point on each
    g = [c.A1[:, j, None] for j in range(3)]                     # (3, 1): broadcast over the rows
    p = c.p0[:, None]
    for i in range(n):
        W[i] = g[2]
        O[i] = p
        g, p = _advance(c, i, g, p, S[i], Co[i])
    d = _times(g, c.tool)
    D = (p if d is None else p + d) - O                           # p_0T - o_i, (n, 3, M)
    V = np.empty((3, n, M))
    np.multiply(W[:, 1], D[:, 2], out=V[0])
    V[0] -= W[:, 2] * D[:, 1]
    np.multiply(W[:, 2], D[:, 0], out=V[1])
    V[1] -= W[:, 0] * D[:, 2]
    np.multiply(W[:, 0], D[:, 1], out=V[2])
    V[2] -= W[:, 1] * D[:, 0]
    return V


def _times_one(g, x):
    """:func:`_times` on one row: sum_j x_j g_j (zeros skipped) of three 3-tuples, or None."""
    out = None
    for j in range(3):
        xj = x[j]
        if xj != 0.0:
            gj = g[j]
            term = (gj[0] * xj, gj[1] * xj, gj[2] * xj)
            out = term if out is None else (out[0] + term[0], out[1] + term[1], out[2] + term[2])
    return out


def position_rows_one(c: Chain, q) -> list:
    """:func:`position_columns` of one joint vector in Python floats: the 3 rows of n (mm per
    rad), the same operations in the same order (the same doubles)."""
    g0, g1, g2 = c.floats[0]
    Cs, us, p, tool = c.floats[1], c.floats[2], c.floats[3], c.floats[4]
    n = len(q)
    ws, os = [], []
    sin, cos = math.sin, math.cos
    for i in range(n):
        ws.append(g2)
        os.append(p)
        s, co = sin(q[i]), cos(q[i])
        g = ((g0[0] * co + g1[0] * s, g0[1] * co + g1[1] * s, g0[2] * co + g1[2] * s),
             (g1[0] * co - g0[0] * s, g1[1] * co - g0[1] * s, g1[2] * co - g0[2] * s), g2)
        Ci = Cs[i]
        if Ci[0] == "perm":
            src, sgn = Ci[1], Ci[2]
            g = tuple(g[src[j]] if sgn[j] > 0 else (-g[src[j]][0], -g[src[j]][1], -g[src[j]][2]) for j in range(3))
        else:
            g = tuple(_times_one(g, Ci[1][j]) or (0.0, 0.0, 0.0) for j in range(3))
        g0, g1, g2 = g
        if i < n - 1:
            d = _times_one(g, us[i])
            if d is not None:
                p = (p[0] + d[0], p[1] + d[1], p[2] + d[2])
    d = _times_one(g, tool)
    t0, t1, t2 = p if d is None else (p[0] + d[0], p[1] + d[1], p[2] + d[2])
    out = [[0.0] * n for _ in range(3)]
    for i, (w, o) in enumerate(zip(ws, os)):
        d0, d1, d2 = t0 - o[0], t1 - o[1], t2 - o[2]
        out[0][i] = w[1] * d2 - w[2] * d1
        out[1][i] = w[2] * d0 - w[0] * d2
        out[2][i] = w[0] * d1 - w[1] * d0
    return out


def fk_jac_blocks(c: Chain, Q: np.ndarray, jac: bool, block: int = 4096, rotation: bool = True):
    """:func:`fk_jac` over blocks of ``block`` rows (the temporaries stay in cache)."""
    if len(Q) <= block:
        return fk_jac(c, Q, jac, rotation)
    parts = [fk_jac(c, Q[i:i + block], jac, rotation) for i in range(0, len(Q), block)]
    return (np.concatenate([a for a, _, _ in parts]) if rotation else None, np.concatenate([b for _, b, _ in parts]),
            np.concatenate([j for _, _, j in parts]) if jac else None)
