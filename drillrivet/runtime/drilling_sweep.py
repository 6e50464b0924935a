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
from drillrivet.runtime.robot_table import _INV_2PI
from drillrivet.runtime.drilling_criteria import jacobians, value_one, values, values_t
from drillrivet.runtime.drilling_refine import one

__all__ = ["CRITERIA", "MAXIMISE", "MIN_SIN_Q5", "COAXIAL_TOL", "Task", "task", "frames", "basis", "sweep", "one",
           "jacobians", "values", "value_one", "verified", "coaxial"]

CRITERIA = ("deflection", "margin", "singularity", "manipulability", "current")
MAXIMISE = frozenset({"margin", "singularity", "manipulability"})
_2PI = 2.0 * math.pi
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
        if np.isfinite(K).all() and (K > 0).all():          # a diagonal: positive definite, inverted exactly
            return np.diag(1.0 / K)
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
    diag = () if Kinv is None else tuple(Kinv.diagonal().tolist())
    return Task(robot, mod, _rt._consts(robot), _chain(robot), criterion, -1.0 if criterion in MAXIMISE else 1.0,
                Kinv, float(thrust_n), cur_rad, math.radians(margin_deg), float(min_sin_q5),
                getattr(mod, "WRIST", (3, 4, 5))[1], () if Kinv is None else tuple(map(tuple, Kinv.tolist())),
                diag, Kinv is not None and np.count_nonzero(Kinv) > np.count_nonzero(Kinv.diagonal()))


def basis(u) -> tuple[list, list]:
    """(e1, e2) of :func:`drillrivet.foundation.rotations.tangent_basis` of one unit vector u,
    as lists of Python floats: the same operations in the same order (the same doubles)."""
    u0, u1, u2 = (float(x) for x in u)
    m = [abs(u0), abs(u1), abs(u2)]
    b0, b1, b2 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))[m.index(min(m))]
    e = [u1 * b2 - u2 * b1, u2 * b0 - u0 * b2, u0 * b1 - u1 * b0]
    nrm = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
    x0, x1, x2 = e[0] / nrm, e[1] / nrm, e[2] / nrm
    return [x0, x1, x2], [u1 * x2 - u2 * x1, u2 * x0 - u0 * x2, u0 * x1 - u1 * x0]


def frames(normals: np.ndarray, rolls: np.ndarray) -> np.ndarray:
    """(H, k, 3, 3) tool frames: z along each of the H unit ``normals``, the k ``rolls`` (rad).
    Laid out entry-major (a view of a (3, 3, H, k) array): each entry ``[..., i, j]`` over all
    frames is contiguous, as the batch kernel reads them."""
    normals = np.atleast_2d(normals)
    H, k = len(normals), len(rolls)
    c, s = np.cos(rolls), np.sin(rolls)
    out = np.empty((3, 3, H, k))
    if H == 1:                                                   # one hole: its basis in floats
        e1, e2 = basis(normals[0])
        out[:, 0, 0] = np.multiply.outer(e1, c) + np.multiply.outer(e2, s)
        out[:, 1, 0] = np.multiply.outer(e2, c) - np.multiply.outer(e1, s)
    else:
        E = tangent_basis(normals).transpose(1, 2, 0)[..., None]  # (2, 3, H, 1)
        e1, e2 = E[0], E[1]
        out[:, 0] = c * e1 + s * e2
        out[:, 1] = c * e2 - s * e1
    out[:, 2] = normals.T[:, :, None]
    return out.transpose(2, 3, 0, 1)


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
    if tk.criterion == "deflection" and tk.Kinv_full:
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
    """:func:`drillrivet.runtime.robot._windings_k` (the same values) of Q (..., n)."""
    n = Q.shape[-1]
    QT = np.asarray(Q, float).reshape(-1, n).T.copy()
    _windings_t(tk, QT)
    return QT.T.reshape(Q.shape)


def _windings_t(tk: Task, QT: np.ndarray) -> None:
    """:func:`_windings` in place on the joints as rows, ``QT (n, M)``. A joint is left as it is
    when every |q| <= pi and either its limits lie inside (-pi, pi) (no other 2 pi-equivalent
    can be inside them) or they reach -pi and pi and no ``current`` is given for it (the
    equivalent nearest 0 inside them is q itself); every other joint takes the formula of
    :func:`drillrivet.runtime.robot._windings_k` on its row (the same operations)."""
    c, ref = tk.c, tk.cur_rad
    top = np.abs(QT).max(axis=1).tolist() if QT.shape[1] else [0.0] * len(QT)    # NaN where a NaN is
    for j in range(len(QT)):
        lo, hi = c.lo_list[j], c.hi_list[j]
        r = None if ref is None or math.isnan(ref[j]) else float(ref[j])
        if top[j] <= math.pi and ((lo > -math.pi and hi < math.pi) or (r is None and lo <= -math.pi and hi >= math.pi)):
            continue
        row = QT[j]
        lo_k, hi_k = float(c.lo_k[j]), float(c.hi_k[j])
        k_lo = np.ceil((lo_k - row) * _INV_2PI)
        k_hi = np.floor((hi_k - row) * _INV_2PI)
        k = np.minimum(np.maximum(np.round(((0.0 if r is None else r) - row) * _INV_2PI), k_lo), np.maximum(k_lo, k_hi))
        QT[j] = np.where(k_lo <= k_hi, row + _2PI * k, row)


def _admissible(tk: Task, Q: np.ndarray, exact: np.ndarray) -> np.ndarray:
    c, m = tk.c, tk.margin
    inside = ((Q >= c.lo + m) & (Q <= c.hi - m)).all(axis=-1)
    return exact & inside & (np.abs(np.sin(Q[..., tk.wrist])) >= tk.min_sin)


def _admissible_t(tk: Task, QT: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """:func:`_admissible` of the joints as rows, ``QT (n, M)`` -> (M,)."""
    c, m = tk.c, tk.margin
    inside = ((QT >= (c.lo + m)[:, None]) & (QT <= (c.hi - m)[:, None])).all(axis=0)
    return exact & inside & (np.abs(np.sin(QT[tk.wrist])) >= tk.min_sin)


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
    t = np.empty((3, H, k))                       # coordinate-major, as R
    t[...] = points.T[:, :, None]
    t = t.reshape(3, -1).T
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        Q, LS, SING = tk.mod.inverse_all(tk.c.params, R.reshape(-1, 3, 3), t)
    n = tk.robot.n
    Q = np.asarray(Q, float).reshape(H * k, -1, n)
    B = Q.shape[1]
    LS = np.asarray(LS, bool).reshape(-1)
    SING = np.asarray(SING, bool).reshape(H * k, B)
    if SING.any():
        Q = _rt._keep_wrist(tk.robot, Q, SING, tk.cur_rad, getattr(tk.mod, "WRIST", (3, 4, 5)),
                            math.sqrt(getattr(tk.mod, "FREE_TOL", 1e-28)))
    QT = Q.reshape(-1, n).T.copy()                # (n, H k B): the joints as rows
    exact = np.isfinite(QT).all(axis=0) & ~LS
    _windings_t(tk, QT)
    ok = _admissible_t(tk, QT, exact)
    val = np.full(ok.shape, np.nan)
    if ok.any():
        need, same = ok, None
        if B % 2 == 0 and twins(tk):          # a wrist flip's twin has the same value: computed once
            ok2, arm = ok.reshape(H * k, B), QT[:3].reshape(3, H * k, B)
            same = ok2[:, 0::2] & ok2[:, 1::2] & (np.abs(arm[..., 0::2] - arm[..., 1::2]).max(axis=0) <= TWIN_TOL)
            need = ok.copy()
            need.reshape(H * k, B)[:, 1::2] &= ~same
        idx = np.flatnonzero(need)
        val[idx] = values_t(tk, QT[:, idx], normals[0] if H == 1 else normals[idx // (k * B)])
        if same is not None:
            v2 = val.reshape(H * k, B)
            odd = v2[:, 1::2]
            odd[same] = v2[:, 0::2][same]
    sh = (H, k, B)
    return Sweep(rolls, points, np.ascontiguousarray(QT.T).reshape(sh + (n,)), exact.reshape(sh), ok.reshape(sh),
                 val.reshape(sh), R)


#: up to this many rows :func:`verified` runs on Python floats
VERIFY_FLOAT_ROWS = 4


def verified(tk: Task, Q: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(M,) whether the forward kinematics of Q (M, n) puts the tool frame on R (M, 3, 3), t (M, 3)
    within the runtime's verification tolerances (up to :data:`VERIFY_FLOAT_ROWS` rows by
    :func:`drillrivet.runtime.robot_one.fk_one` on floats, else on arrays: the same formula)."""
    Q = np.atleast_2d(Q)
    if len(Q) <= VERIFY_FLOAT_ROWS:
        from drillrivet.runtime.robot_one import _errors, fk_one

        out = np.empty(len(Q), bool)
        for m, (q, Rm, tm) in enumerate(zip(Q.tolist(), R, t)):
            e_mm, e_rad = _errors(*fk_one(tk.c, q), Rm, tm) if all(map(math.isfinite, q)) else (math.inf, math.inf)
            out[m] = e_mm <= _rt.VERIFY_TOL_MM and e_rad <= _rt.VERIFY_TOL_RAD
        return out
    Rf, pf = _rt._fk_rows(tk.c, Q)
    e_mm = np.linalg.norm(pf - t, axis=1)
    return (e_mm <= _rt.VERIFY_TOL_MM) & (_rt.rotation_error(Rf, R) <= _rt.VERIFY_TOL_RAD)


_COAXIAL: dict[int, tuple[object, bool]] = {}


def coaxial(robot, tol: float = COAXIAL_TOL) -> bool:
    """Whether the drill axis (the tool z axis) is the last joint's axis: at the zero pose the
    tool z axis ``R_NT[:, 2]`` parallel to ``H[-1]`` within ``tol`` rad and the TCP within ``tol``
    mm of that axis's line. Then turning the last joint turns the tool about the drill axis
    and moves nothing else: the roll is that joint's angle. (Found once per Robot object at
    the default ``tol``: a Robot is immutable.)"""
    if tol != COAXIAL_TOL:
        return _coaxial(robot, tol)
    hit = _COAXIAL.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    if len(_COAXIAL) > 64:
        _COAXIAL.clear()
    out = _coaxial(robot, tol)
    _COAXIAL[id(robot)] = (robot, out)
    return out


def _coaxial(robot, tol: float) -> bool:
    h = np.asarray(robot.H[-1], float)
    z = np.asarray(robot.R_NT, float)[:, 2]
    off = np.asarray(robot.P[-1], float) + np.asarray(robot.p_NT, float)   # TCP - last joint's point
    return bool(np.linalg.norm(np.cross(z, h)) <= tol and np.linalg.norm(np.cross(off, h)) <= tol)
