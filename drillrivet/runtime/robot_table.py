"""The branch table of a six-axis robot over N poses (numpy only): every branch of the generated
closed form after the singular wrist (q4 kept at ``current``), the 2 pi-windings nearest
``current`` inside the limits, the limit check, the forward-kinematics verification and the
selection cost (range-normalised distance to ``current``); the per-robot constants it needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.models.robot import Robot
from drillrivet.runtime.robot_pose import rotation_error

__all__ = ["VERIFY_TOL_MM", "VERIFY_TOL_RAD"]

#: a returned solution's forward kinematics must reproduce the pose within these
VERIFY_TOL_MM = 1e-6
VERIFY_TOL_RAD = 1e-9
_2PI = 2 * math.pi
_INV_2PI = 1 / _2PI


@dataclass(frozen=True)
class _Consts:
    """Per-robot constants of the runtime (computed once per Robot object)."""

    params: dict
    lo: np.ndarray
    hi: np.ndarray
    lo_k: np.ndarray              # limits for the winding arithmetic (+-inf for continuous)
    hi_k: np.ndarray
    span: np.ndarray              # hi - lo, 2 pi for a continuous joint
    K: np.ndarray                 # (n, 3, 3) hat(h_i)
    K2: np.ndarray                # (n, 3, 3) hat(h_i)^2
    P: np.ndarray
    R_NT: np.ndarray
    p_NT: np.ndarray
    limits_deg: tuple
    H_list: tuple = ()
    lo_list: tuple = ()
    hi_list: tuple = ()
    span_list: tuple = ()
    P_list: tuple = ()
    pNT_list: tuple = ()
    RNT_list: tuple = ()
    #: per joint: finite limits less than 2 pi apart (one winding at most inside)
    narrow_list: tuple = ()
    #: per joint: (k, i, l, sign) of an axis along sign * e_k (i, l the next two in cyclic
    #: order), None for any other axis
    aligned_list: tuple = ()
    #: the joints with finite limits 2 pi or more apart (several windings inside)
    wide_list: tuple = ()


_CONSTS: dict[int, tuple[Robot, _Consts]] = {}


def _consts(robot: Robot) -> _Consts:
    hit = _CONSTS.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    H = np.asarray(robot.H, float)
    K = np.zeros((robot.n, 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -H[:, 2], H[:, 1], -H[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = H[:, 2], -H[:, 1], H[:, 0]
    lo, hi = np.asarray(robot.lower, float), np.asarray(robot.upper, float)
    span = np.where(np.isfinite(hi - lo), hi - lo, _2PI)
    from drillrivet.runtime.robot_modules import robot_parameters

    c = _Consts(robot_parameters(robot), lo, hi, lo, hi, span,
                K, K @ K, np.asarray(robot.P, float), np.asarray(robot.R_NT, float),
                np.asarray(robot.p_NT, float),
                tuple((math.degrees(a), math.degrees(b)) for a, b in zip(lo, hi)),
                tuple(tuple(h) for h in H.tolist()), tuple(lo.tolist()), tuple(hi.tolist()), tuple(span.tolist()),
                tuple(tuple(x) for x in np.asarray(robot.P, float).tolist()), tuple(np.asarray(robot.p_NT, float).tolist()),
                tuple(tuple(x) for x in np.asarray(robot.R_NT, float).tolist()),
                tuple(bool(math.isfinite(a) and math.isfinite(b) and b - a < _2PI)
                      for a, b in zip(lo.tolist(), hi.tolist())),
                tuple(_aligned(h) for h in H.tolist()),
                tuple(k for k, (a, b) in enumerate(zip(lo.tolist(), hi.tolist()))
                      if math.isfinite(a) and math.isfinite(b) and b - a >= _2PI))
    if len(_CONSTS) > 64:
        _CONSTS.clear()
    _CONSTS[id(robot)] = (robot, c)
    return c


def _aligned(h) -> tuple | None:
    """(k, i, l, sign) of a unit axis along sign * e_k, else None."""
    nz = [k for k in range(3) if h[k] != 0.0]
    if len(nz) == 1 and abs(h[nz[0]]) == 1.0:
        k = nz[0]
        return k, (k + 1) % 3, (k + 2) % 3, float(h[k])
    return None


def _parameters(robot: Robot, mod):
    return _consts(robot).params


def _fk_rows(c: _Consts, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numeric PoE forward kinematics of M joint vectors (M, n) -> (M, 3, 3), (M, 3) mm: the
    formula of :func:`drillrivet.models.robot.forward_pose` (Rodrigues per joint, then the
    chain), all joints' rotations at once."""
    s, co = np.sin(Q)[..., None, None], np.cos(Q)[..., None, None]
    Rj = np.eye(3) + s * c.K + (1.0 - co) * c.K2            # (M, n, 3, 3)
    n = Q.shape[1]
    Rc = np.empty_like(Rj)
    Rc[:, 0] = Rj[:, 0]
    for i in range(1, n):
        np.matmul(Rc[:, i - 1], Rj[:, i], out=Rc[:, i])
    p = c.P[0] + np.einsum("mjab,jb->ma", Rc, c.P[1:])
    R = Rc[:, -1]
    return R @ c.R_NT, p + R @ c.p_NT


# -- the table ---------------------------------------------------------------------------------
@dataclass
class _Table:
    """Every branch of N poses (internal units): Q (N, B, n) after windings and the singular
    wrist, flags and verdicts (N, B)."""

    Q: np.ndarray
    ls: np.ndarray
    sing: np.ndarray
    finite: np.ndarray
    within: np.ndarray           # (N, B, n) bool
    res_mm: np.ndarray
    res_rad: np.ndarray
    verified: np.ndarray
    feasible: np.ndarray
    cost: np.ndarray | None


def _keep_wrist(robot: Robot, Q, sing, cur_rad, wrist, free_sin: float = 1e-14):
    """At a singular wrist only q4 +- q6 is determined: q4 set to ``current`` (0 without) and
    q6 moved so that the tool frame is unchanged (h4 and R(h5, q5) h6 are parallel there, with
    sign sigma: R(h4, d) R5 R(h6, -sigma d) = R5)."""
    i, k, j = wrist
    if not sing.any():
        return Q
    Q = Q.copy()
    target = cur_rad[i] if cur_rad is not None and not math.isnan(cur_rad[i]) else 0.0
    # only where the module set q4 itself (the exact singularity, |sin q5|^2 < FREE_TOL); near it
    # the solution is flagged singular but q4 and q6 are determined and kept
    exact = np.abs(np.sin(Q[..., k])) <= free_sin
    idx = np.nonzero(sing & exact & np.isfinite(Q[..., i]))
    if not len(idx[0]):
        return Q
    h4, h5, h6 = robot.H[i], robot.H[k], robot.H[j]
    q5 = Q[idx + (k,)]
    # R(h5, q5) h6, Rodrigues on the rows
    c, s = np.cos(q5)[:, None], np.sin(q5)[:, None]
    v = h6 * c + np.cross(h5, h6) * s + np.outer(1 - c[:, 0], h5 @ h6) * h5
    sigma = np.sign(v @ h4)
    sigma[sigma == 0] = 1.0
    d = target - Q[idx + (i,)]
    Q[idx + (i,)] = target
    Q[idx + (j,)] = Q[idx + (j,)] - sigma * d
    return Q


def _windings_k(c: _Consts, Q: np.ndarray, ref: np.ndarray | None) -> np.ndarray:
    """Every joint of every branch at its 2 pi-equivalent inside the limits nearest ``ref``
    (rad, NaN: not given -> nearest 0), as :func:`drillrivet.runtime.branches.equivalent`;
    where none is inside, the value itself (the limit check rejects it)."""
    k_lo = np.ceil((c.lo_k - Q) * _INV_2PI)
    k_hi = np.floor((c.hi_k - Q) * _INV_2PI)
    r = 0.0 if ref is None else np.where(np.isnan(ref), 0.0, ref)
    k = np.minimum(np.maximum(np.round((r - Q) * _INV_2PI), k_lo), np.maximum(k_lo, k_hi))
    return np.where(k_lo <= k_hi, Q + _2PI * k, Q)


def _table(robot: Robot, mod, R, t, cur_rad, *, verify: bool = True) -> _Table:
    c = _consts(robot)
    N = len(R)
    one = getattr(mod, "inverse_one", None)
    if N == 1 and one is not None:          # one pose: the module's float form (the same values)
        Q, LS, SING = one(c.params, R[0], t[0])
    else:
        with np.errstate(invalid="ignore", divide="ignore"):
            Q, LS, SING = mod.inverse_all(c.params, R, t)
    Q = np.asarray(Q, float).reshape(N, -1, robot.n)
    LS = np.asarray(LS, bool).reshape(Q.shape[:2])
    SING = np.asarray(SING, bool).reshape(Q.shape[:2])
    if SING.any():
        Q = _keep_wrist(robot, Q, SING, cur_rad, getattr(mod, "WRIST", (3, 4, 5)),
                        math.sqrt(getattr(mod, "FREE_TOL", 1e-28)))
    finite = np.isfinite(Q).all(axis=2)
    Q = _windings_k(c, Q, cur_rad)
    within = (Q >= c.lo) & (Q <= c.hi)
    res_mm = np.full(Q.shape[:2], np.inf)
    res_rad = np.full(Q.shape[:2], np.inf)
    if verify and finite.any():
        all_finite = finite.all()
        rows = Q.reshape(-1, robot.n) if all_finite else Q[finite]
        Rf, pf = _fk_rows(c, rows)
        B = Q.shape[1]
        Rt = np.repeat(R, B, axis=0) if all_finite else np.broadcast_to(R[:, None], Q.shape[:2] + (3, 3))[finite]
        tt = np.repeat(t, B, axis=0) if all_finite else np.broadcast_to(t[:, None], Q.shape[:2] + (3,))[finite]
        d = pf - tt
        e_mm = np.sqrt(np.einsum("mi,mi->m", d, d))
        e_rad = rotation_error(Rf, Rt)
        if all_finite:
            res_mm, res_rad = e_mm.reshape(Q.shape[:2]), e_rad.reshape(Q.shape[:2])
        else:
            res_mm[finite], res_rad[finite] = e_mm, e_rad
    verified = (res_mm <= VERIFY_TOL_MM) & (res_rad <= VERIFY_TOL_RAD) if verify else finite.copy()
    feasible = finite & ~LS & within.all(axis=2) & verified
    cost = None
    if cur_rad is not None:
        given = ~np.isnan(cur_rad)
        d = np.where(given, (Q - np.where(given, cur_rad, 0.0)) / c.span, 0.0)
        cost = np.einsum("nbj,nbj->nb", d, d)
    return _Table(Q, LS, SING, finite, within, res_mm, res_rad, verified, feasible, cost)


def _select(tab: _Table) -> tuple[np.ndarray, np.ndarray]:
    """(chosen branch index (N,), any feasible (N,))."""
    ok = tab.feasible.any(axis=1)
    if tab.cost is None:
        row = np.argmax(tab.feasible, axis=1)
    else:
        row = np.argmin(np.where(tab.feasible, tab.cost, np.inf), axis=1)
    return row, ok


def _cur_rad(robot: Robot, cur: Mapping[str, float] | None) -> np.ndarray | None:
    if not cur:
        return None
    return np.array([math.radians(cur[j]) if j in cur else math.nan for j in robot.joints])


def _windings(c: _Consts, joints, q: list) -> dict[str, tuple[float, ...]]:
    out = {}
    for i, j in enumerate(joints):
        if c.narrow_list[i]:                # a range < 2 pi holds one winding at most
            continue
        lo, hi, v = c.lo_list[i], c.hi_list[i], q[i]
        if not hi - lo >= _2PI or not (math.isfinite(lo) and math.isfinite(hi)):
            continue
        k_lo, k_hi = math.ceil((lo - v) * _INV_2PI), math.floor((hi - v) * _INV_2PI)
        if k_hi > k_lo:
            out[j] = tuple(math.degrees(v + _2PI * k) for k in range(k_lo, k_hi + 1))
    return out