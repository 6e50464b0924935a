"""The roll sweep of the drilling task, batched (issue 21): the machinery of
:func:`drillrivet.runtime.drilling.solve_drilling` and
:func:`drillrivet.runtime.drilling_panel.solve_drilling_panel`.

* :func:`sweep`: H holes x k rolls in **one** call of the closed form's batch kernel
  (``inverse_all`` over H k poses, every branch), the singular wrist and the windings as
  :func:`drillrivet.runtime.robot.solve_pose_batch` does them, the admissibility (limits less a
  margin, ``|sin q5| >=`` a bound) and the criterion of every admissible candidate at once
  (vectorised Jacobians: :func:`jacobians`). Not verified by the forward kinematics there (the
  closed form's least-squares flag says which branch is exact); the chosen answers are
  (:func:`verified`).
* :func:`one`: one roll on one branch in Python floats (the module's ``inverse_one``): what
  Brent's method evaluates.
* :func:`coaxial`: whether the drill axis is the axis of the last joint (then the roll is that
  joint's angle and no sweep is needed).

The tool frame at roll psi: z = n, x = cos(psi) e1 + sin(psi) e2, y = z x x = -sin(psi) e1 +
cos(psi) e2, with (e1, e2) :func:`drillrivet.foundation.rotations.tangent_basis` of n.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError, OptionError
from drillrivet.foundation.rotations import tangent_basis
from drillrivet.io.validate import as_array
from drillrivet.runtime import robot as _rt

__all__ = ["CRITERIA", "MAXIMISE", "MIN_SIN_Q5", "COAXIAL_TOL", "Task", "task", "frames", "sweep", "one", "jacobians",
           "values", "verified", "coaxial"]

CRITERIA = ("deflection", "margin", "singularity", "manipulability", "current")
MAXIMISE = frozenset({"margin", "singularity", "manipulability"})
_M_PER_MM = 1e-3
#: the default smallest |sin q5| of a candidate (q5 = 2.9 degrees from the wrist singularity)
MIN_SIN_Q5 = 0.05
#: the drill axis is coaxial with the last joint when the tool z axis is within COAXIAL_TOL rad of
#: the joint's axis and the TCP within COAXIAL_TOL mm of the axis line (zero pose, flange frame)
COAXIAL_TOL = 1e-9


@dataclass(frozen=True)
class Task:
    """What every candidate of a drilling task is judged by (internal units)."""

    robot: object
    mod: object
    c: object                    # drillrivet.runtime.robot._Consts
    chain: object                # drillrivet.runtime.robot_calibrated._Chain (the Jacobians)
    criterion: str
    sign: float                  # -1 for a maximised criterion: argmin(sign * value) is the best
    Kinv: np.ndarray | None
    thrust_n: float
    cur_rad: np.ndarray | None
    margin: float                # rad
    min_sin: float
    wrist: int
    Kinv_list: tuple = ()
    Kinv_diag: tuple = ()        # the diagonal, when K is diagonal (Kinv_full False)
    Kinv_full: bool = True


def _stiffness_inv(stiffness, n: int) -> np.ndarray:
    if stiffness is None:
        raise OptionError("stiffness", "criterion 'deflection' needs the joint stiffness (N m / rad)")
    K = as_array(stiffness, "stiffness", None, error=InvalidTargetError)
    if K.shape == (n,):
        K = np.diag(K)
    if K.shape != (n, n) or not np.isfinite(K).all():
        raise InvalidTargetError(f"stiffness: expected {n} values (a diagonal, N m / rad) or a {n}x{n} matrix")
    try:
        np.linalg.cholesky(0.5 * (K + K.T))
    except np.linalg.LinAlgError:
        raise InvalidTargetError("stiffness: the matrix is not symmetric positive definite") from None
    return np.linalg.inv(K)


def task(robot, *, criterion: str, current, margin_deg: float, min_sin_q5: float, stiffness,
         thrust_n: float) -> Task:
    """The validated options of a drilling task (typed errors naming the option)."""
    from drillrivet.runtime.robot_calibrated import _chain

    if criterion not in CRITERIA:
        raise OptionError("criterion", f"expected one of {', '.join(CRITERIA)}, got {criterion!r}")
    for name, v in (("margin_deg", margin_deg), ("min_sin_q5", min_sin_q5), ("thrust_n", thrust_n)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise OptionError(name, f"expected a finite number >= 0, got {v!r}")
    cur = _rt.check_robot_current(robot, current)
    cur_rad = _rt._cur_rad(robot, cur)
    if criterion == "current" and cur_rad is None:
        raise OptionError("criterion", "criterion 'current' needs current")
    Kinv = _stiffness_inv(stiffness, robot.n) if criterion == "deflection" else None
    mod = _rt.robot_module(robot)
    return Task(robot, mod, _rt._consts(robot), _chain(robot), criterion, -1.0 if criterion in MAXIMISE else 1.0,
                Kinv, float(thrust_n), cur_rad, math.radians(margin_deg), float(min_sin_q5),
                getattr(mod, "WRIST", (3, 4, 5))[1], () if Kinv is None else tuple(map(tuple, Kinv.tolist())),
                () if Kinv is None else tuple(np.diag(Kinv).tolist()),
                Kinv is not None and bool(np.count_nonzero(Kinv - np.diag(np.diag(Kinv)))))


def frames(normals: np.ndarray, rolls: np.ndarray) -> np.ndarray:
    """(H, k, 3, 3) tool frames: z along each of the H unit ``normals``, the k ``rolls`` (rad)."""
    E = tangent_basis(np.atleast_2d(normals))                     # (H, 2, 3)
    e1, e2 = E[:, None, 0], E[:, None, 1]
    c, s = np.cos(rolls)[None, :, None], np.sin(rolls)[None, :, None]
    out = np.empty((len(E), len(rolls), 3, 3))
    out[..., 0] = c * e1 + s * e2
    out[..., 1] = c * e2 - s * e1
    out[..., 2] = np.atleast_2d(normals)[:, None, :]
    return out


def jacobians(tk: Task, Q: np.ndarray) -> np.ndarray:
    """Geometric Jacobians at the TCP (M, 6, n), base frame, v in metres per radian (the exact
    chain of the description, component-wise over the rows)."""
    from drillrivet.runtime.robot_calibrated import _fk_jac_blocks

    J = _fk_jac_blocks(tk.chain, np.ascontiguousarray(Q, float), True, rotation=False)[2]
    J[:, :3] *= _M_PER_MM
    return J


def values(tk: Task, Q: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """The criterion of M joint vectors (M, n) at drill axes ``normals`` (M, 3) or (3,)."""
    c = tk.c
    if tk.criterion == "margin":
        return np.degrees(np.min(np.minimum(Q - c.lo, c.hi - Q), axis=1))
    if tk.criterion == "singularity":
        return np.abs(np.sin(Q[:, tk.wrist]))
    if tk.criterion == "current":
        given = ~np.isnan(tk.cur_rad)
        d = np.where(given, (Q - np.where(given, tk.cur_rad, 0.0)) / c.span, 0.0)
        return np.einsum("mj,mj->m", d, d)
    J = jacobians(tk, Q)
    if tk.criterion == "manipulability":
        return np.sqrt(np.maximum(np.linalg.det(J @ np.swapaxes(J, 1, 2)), 0.0))
    n = np.broadcast_to(np.asarray(normals, float), (len(Q), 3))
    Jv = J[:, :3]
    tau = tk.thrust_n * np.einsum("mrj,mr->mj", Jv, n)           # J^T w, w = (f n, 0)
    dx = np.einsum("mrj,mj->mr", Jv, tau @ tk.Kinv.T)             # metres
    lat = dx - np.einsum("mr,mr->m", dx, n)[:, None] * n
    return np.sqrt(np.einsum("mr,mr->m", lat, lat)) / _M_PER_MM


#: the wrist flip's twin shares the arm (q1, q2, q3) to this tolerance (rad)
TWIN_TOL = 1e-12
_TWINS: dict[int, tuple[object, bool]] = {}


def twins(tk: Task) -> bool:
    """Whether branches 2m and 2m+1 are wrist-flip twins with the same criterion value:
    a spherical wrist family whose branch signs differ in the last (wrist) sign only, axes 4
    and 5 perpendicular and axis 6 parallel or perpendicular to axis 4 at the zero pose (then
    the flip q4 + pi, -q5, q6 + pi keeps the arm and every joint axis up to its sign: J becomes
    J S, S = diag(+-1)), and a criterion that J S leaves unchanged: ``singularity``,
    ``manipulability``, ``deflection`` with a diagonal stiffness (J S K^-1 S J^T = J K^-1 J^T)."""
    if tk.criterion not in ("singularity", "manipulability", "deflection"):
        return False
    if tk.criterion == "deflection" and np.count_nonzero(tk.Kinv - np.diag(np.diag(tk.Kinv))):
        return False
    hit = _TWINS.get(id(tk.robot))
    if hit is not None and hit[0] is tk.robot:
        return hit[1]
    mod, H = tk.mod, np.asarray(tk.robot.H, float)
    signs = tuple(getattr(mod, "BRANCHES", ()))
    ok = (str(getattr(mod, "FAMILY", "")).startswith("spherical") and not getattr(mod, "CALIBRATED", False)
          and len(signs) % 2 == 0 and len(H) == 6 and tuple(getattr(mod, "WRIST", (3, 4, 5))) == (3, 4, 5)
          and all(signs[b][:-1] == signs[b + 1][:-1] and signs[b][-1] == -signs[b + 1][-1]
                  for b in range(0, len(signs), 2)))
    if ok:
        h4, h5, h6 = H[3], H[4], H[5]
        ok = abs(h4 @ h5) <= 1e-12 and (np.linalg.norm(np.cross(h4, h6)) <= 1e-12 or abs(h4 @ h6) <= 1e-12)
    if len(_TWINS) > 64:
        _TWINS.clear()
    _TWINS[id(tk.robot)] = (tk.robot, bool(ok))
    return bool(ok)


def _windings(tk: Task, Q: np.ndarray) -> np.ndarray:
    """:func:`drillrivet.runtime.robot._windings_k` (the same values), only on the joints whose
    limits reach beyond (-pi, pi) or whose values do: on the others no 2 pi-equivalent but the
    value itself can be inside the limits (their range is under 2 pi)."""
    c = tk.c
    wide = ~((c.lo > -math.pi) & (c.hi < math.pi))
    if wide.all():
        return _rt._windings_k(c, Q, tk.cur_rad)
    narrow = np.flatnonzero(~wide)
    with np.errstate(invalid="ignore"):
        beyond = ~(np.abs(Q[..., narrow]) <= math.pi).all(axis=tuple(range(Q.ndim - 1)))
    cols = np.flatnonzero(wide)
    cols = np.union1d(cols, narrow[beyond]) if beyond.any() else cols
    if not len(cols):
        return Q
    sub = _SubConsts(c.lo_k[cols], c.hi_k[cols])
    out = Q.copy()
    out[..., cols] = _rt._windings_k(sub, Q[..., cols], None if tk.cur_rad is None else tk.cur_rad[cols])
    return out


@dataclass(frozen=True)
class _SubConsts:
    """The limits :func:`drillrivet.runtime.robot._windings_k` reads, for some joints."""

    lo_k: np.ndarray
    hi_k: np.ndarray


def _admissible(tk: Task, Q: np.ndarray, exact: np.ndarray) -> np.ndarray:
    c, m = tk.c, tk.margin
    inside = ((Q >= c.lo + m) & (Q <= c.hi - m)).all(axis=-1)
    return exact & inside & (np.abs(np.sin(Q[..., tk.wrist])) >= tk.min_sin)


@dataclass
class Sweep:
    """H holes x k rolls x B branches: Q (H, k, B, n) rad, exact (closed form not least
    squares, finite), ok (admissible), value (NaN where not admissible), R (H, k, 3, 3), the
    holes' points (H, 3)."""

    rolls: np.ndarray
    points: np.ndarray
    Q: np.ndarray
    exact: np.ndarray
    ok: np.ndarray
    value: np.ndarray
    R: np.ndarray


def sweep(tk: Task, points: np.ndarray, normals: np.ndarray, rolls: np.ndarray) -> Sweep:
    """Every roll of ``rolls`` (k,) at each of H holes, every branch: one batch of H k poses."""
    points, normals = np.atleast_2d(points), np.atleast_2d(normals)
    H, k = len(points), len(rolls)
    R = frames(normals, rolls)
    t = np.broadcast_to(points[:, None, :], (H, k, 3)).reshape(-1, 3)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        Q, LS, SING = tk.mod.inverse_all(tk.c.params, R.reshape(-1, 3, 3), t)
    n = tk.robot.n
    Q = np.asarray(Q, float).reshape(H * k, -1, n)
    B = Q.shape[1]
    LS = np.asarray(LS, bool).reshape(H * k, B)
    SING = np.asarray(SING, bool).reshape(H * k, B)
    if SING.any():
        Q = _rt._keep_wrist(tk.robot, Q, SING, tk.cur_rad, getattr(tk.mod, "WRIST", (3, 4, 5)),
                            math.sqrt(getattr(tk.mod, "FREE_TOL", 1e-28)))
    exact = np.isfinite(Q).all(axis=2) & ~LS
    Q = _windings(tk, Q)
    ok = _admissible(tk, Q, exact)
    val = np.full(ok.shape, np.nan)
    if ok.any():
        need, same = ok, None
        if B % 2 == 0 and twins(tk):          # a wrist flip's twin has the same value: computed once
            same = ok[:, 0::2] & ok[:, 1::2] & (np.abs(Q[:, 0::2, :3] - Q[:, 1::2, :3]).max(axis=2) <= TWIN_TOL)
            need = ok.copy()
            need[:, 1::2] &= ~same
        idx = np.nonzero(need)
        nrm = np.repeat(normals, k, axis=0)[idx[0]]
        val[idx] = values(tk, Q[idx], nrm)
        if same is not None:
            odd = val[:, 1::2]
            odd[same] = val[:, 0::2][same]
    sh = (H, k, B)
    return Sweep(rolls, points, Q.reshape(sh + (n,)), exact.reshape(sh), ok.reshape(sh), val.reshape(sh), R)


def one(tk: Task, point, normal, e12, psi: float, b: int):
    """Branch ``b`` at roll ``psi`` (rad), in Python floats (what Brent's method evaluates):
    (q (n,) or None if not admissible, value)."""
    e1, e2 = e12
    c, s = math.cos(psi), math.sin(psi)
    x = c * e1 + s * e2
    y = c * e2 - s * e1
    R = np.array([[x[0], y[0], normal[0]], [x[1], y[1], normal[1]], [x[2], y[2], normal[2]]])
    f = getattr(tk.mod, "inverse_one", None)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        Q, LS, SING = f(tk.c.params, R, point) if f is not None else tk.mod.inverse_all(tk.c.params, R, point)
    if bool(np.asarray(LS)[b]):
        return None, math.nan
    if bool(np.asarray(SING)[b]):                  # rare: the array path keeps the wrist
        Qb = _rt._keep_wrist(tk.robot, np.asarray(Q, float)[b:b + 1][None], np.ones((1, 1), bool), tk.cur_rad,
                             getattr(tk.mod, "WRIST", (3, 4, 5)), math.sqrt(getattr(tk.mod, "FREE_TOL", 1e-28)))
        q = Qb[0, 0].tolist()
    else:
        q = np.asarray(Q, float)[b].tolist()
    c_ = tk.c
    ref = tk.cur_rad.tolist() if tk.cur_rad is not None else None
    m = tk.margin
    for j in range(len(q)):
        v = q[j]
        if not math.isfinite(v):
            return None, math.nan
        lo, hi = c_.lo_list[j], c_.hi_list[j]
        k_lo, k_hi = (math.ceil((lo - v) / _2PI), math.floor((hi - v) / _2PI)) if math.isfinite(hi - lo) else (0, 0)
        if math.isfinite(hi - lo) and k_lo <= k_hi:
            r = 0.0 if ref is None or math.isnan(ref[j]) else ref[j]
            v += _2PI * min(max(round((r - v) / _2PI), k_lo), k_hi)
        elif not math.isfinite(hi - lo):
            if ref is not None and not math.isnan(ref[j]):
                v += _2PI * round((ref[j] - v) / _2PI)
        if not (lo + m <= v <= hi - m):
            return None, math.nan
        q[j] = v
    if abs(math.sin(q[tk.wrist])) < tk.min_sin:
        return None, math.nan
    return np.array(q), value_one(tk, q, normal)


_2PI = 2.0 * math.pi


def value_one(tk: Task, q: list, normal) -> float:
    """The criterion of one joint vector (Python floats; manipulability through numpy)."""
    crit = tk.criterion
    if crit in ("margin", "singularity", "current", "manipulability"):
        return float(values(tk, np.array([q]), normal)[0])
    Jv = _jv_one(tk.chain, q)                           # 3 rows of n, metres per rad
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


def _jv_one(ch, q: list) -> list:
    """The position rows of the geometric Jacobian at the TCP (3 lists of n, metres per rad) of
    one joint vector, in Python floats (the product of exponentials of ``ch``'s H, P)."""
    H, P, p_NT = ch.H_list, ch.P_list, ch.pNT_list
    R = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    p = list(P[0])
    pts, ws = [], []
    for i, qi in enumerate(q):
        hx, hy, hz = H[i]
        w = [R[0][0] * hx + R[0][1] * hy + R[0][2] * hz, R[1][0] * hx + R[1][1] * hy + R[1][2] * hz,
             R[2][0] * hx + R[2][1] * hy + R[2][2] * hz]
        pts.append(p)
        ws.append(w)
        c, s = math.cos(qi), math.sin(qi)
        v = 1.0 - c
        Ri = ((c + hx * hx * v, hx * hy * v - hz * s, hx * hz * v + hy * s),
              (hy * hx * v + hz * s, c + hy * hy * v, hy * hz * v - hx * s),
              (hz * hx * v - hy * s, hz * hy * v + hx * s, c + hz * hz * v))
        R = [[r[0] * Ri[0][k] + r[1] * Ri[1][k] + r[2] * Ri[2][k] for k in range(3)] for r in R]
        x = P[i + 1] if i + 1 < len(q) else (P[i + 1][0] + p_NT[0], P[i + 1][1] + p_NT[1], P[i + 1][2] + p_NT[2])
        p = [p[r] + R[r][0] * x[0] + R[r][1] * x[1] + R[r][2] * x[2] for r in range(3)]
    out = [[0.0] * len(q) for _ in range(3)]
    for i, (w, o) in enumerate(zip(ws, pts)):
        d0, d1, d2 = p[0] - o[0], p[1] - o[1], p[2] - o[2]
        out[0][i] = (w[1] * d2 - w[2] * d1) * _M_PER_MM
        out[1][i] = (w[2] * d0 - w[0] * d2) * _M_PER_MM
        out[2][i] = (w[0] * d1 - w[1] * d0) * _M_PER_MM
    return out


def verified(tk: Task, Q: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(M,) whether the forward kinematics of Q (M, n) puts the tool frame on R (M, 3, 3), t (M, 3)
    within the runtime's verification tolerances."""
    Rf, pf = _rt._fk_rows(tk.c, np.atleast_2d(Q))
    e_mm = np.linalg.norm(pf - t, axis=1)
    return (e_mm <= _rt.VERIFY_TOL_MM) & (_rt.rotation_error(Rf, R) <= _rt.VERIFY_TOL_RAD)


def coaxial(robot, tol: float = COAXIAL_TOL) -> bool:
    """Whether the drill axis (the tool z axis) is the last joint's axis: at the zero pose the
    tool z axis ``R_NT[:, 2]`` parallel to ``H[-1]`` within ``tol`` rad and the TCP within ``tol``
    mm of that axis's line. Then turning the last joint turns the tool about the drill axis
    and moves nothing else: the roll is that joint's angle."""
    h = np.asarray(robot.H[-1], float)
    z = np.asarray(robot.R_NT, float)[:, 2]
    off = np.asarray(robot.P[-1], float) + np.asarray(robot.p_NT, float)   # TCP - last joint's point
    return bool(np.linalg.norm(np.cross(z, h)) <= tol and np.linalg.norm(np.cross(off, h)) <= tol)
