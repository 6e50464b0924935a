"""Runtime inverse kinematics of a six-axis robot: every closed-form branch, verified, selected.

numpy only. The closed form is the robot's generated module (``inverse_all``: every branch of
the derivation, its least-squares and wrist-singular flags; :mod:`drillrivet.symbolic.families`
derives it, the committed or cached module is found by :func:`robot_module`). This module
validates the pose, takes each joint to its 2 pi-windings inside the limits, keeps the
singular wrist at ``current``, checks the limits, verifies every returned solution by the
numeric forward kinematics (:func:`drillrivet.models.robot.forward_pose`) and selects one.

A pose is the tool (TCP) frame in the base frame: ``rotation`` a 3x3 matrix (orthonormal within
:data:`ORTHO_TOL`, determinant +1) or a unit quaternion (w, x, y, z) (within :data:`QUAT_TOL`);
both are taken to the nearest rotation (polar decomposition / normalisation); ``position`` in mm.

Flags per branch: ``exact`` (every subproblem had an exact root), ``least_squares`` (some
subproblem returned a least-squares answer: the pose is not reached; never feasible),
``singular`` (wrist singular: only q4 + q6 (or q4 - q6) is determined; q4 is kept at its
``current`` value, 0 without, and q6 follows).

Windings: a joint whose range is 360 degrees or more has several 2 pi-equivalents inside its
limits; each branch takes the one nearest ``current`` (nearest 0 without), which is the winding
that minimises the selection cost, and lists the others (``windings``).

Selection (as :mod:`drillrivet.runtime.branches` for the five-axis machines): among feasible
branches (exact, within the limits, limits inclusive, verified), with ``current`` the one
minimising ``sum_i ((q_i - current_i) / (hi_i - lo_i))^2`` over the joints in ``current``
(range-normalised; a continuous joint's range counts as 2 pi); without ``current``, the first
feasible branch in the module's order. None feasible: :class:`JointLimitError` naming the most
violated joint of the branch nearest to feasible; every branch least squares: the pose is out
of reach, an :class:`InvalidTargetError` with the distance.

Units: joint values in radians inside (``q``), degrees at the edges (``joints``); mm.

Example
-------
>>> from drillrivet.models.robot import load_robot, forward_pose
>>> robot = load_robot("irb6640")
>>> R, p = forward_pose(robot, np.radians([10, 20, 30, 40, 50, 60]))
>>> sol = solve_pose(R, p, robot, current={"A1": 10, "A2": 20, "A3": 30, "A4": 40, "A5": 50, "A6": 60})
>>> [round(v, 9) for v in sol.joints.values()]
[10.0, 20.0, 30.0, 40.0, 50.0, 60.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError, JointLimitError, OptionError
from drillrivet.models.robot import Robot, forward_pose
from drillrivet.runtime.reasons import LimitViolation
from drillrivet.io.validate import MAX_ABS, as_array, as_current

__all__ = ["ORTHO_TOL", "QUAT_TOL", "VERIFY_TOL_MM", "VERIFY_TOL_RAD", "POSE_COLUMNS", "RobotBranch",
           "PoseSolution", "PoseBatchSolution", "as_rotation", "as_rotations", "quaternion_matrix",
           "matrix_quaternion", "solve_pose", "solve_pose_batch", "kernel_all", "robot_module",
           "check_robot_current", "rotation_error", "pose_columns"]

#: a rotation matrix must satisfy max |R^T R - I| <= ORTHO_TOL and det R > 0
ORTHO_TOL = 1e-6
#: a quaternion must have | |q| - 1 | <= QUAT_TOL
QUAT_TOL = 1e-6
#: a returned solution's forward kinematics must reproduce the pose within these
VERIFY_TOL_MM = 1e-6
VERIFY_TOL_RAD = 1e-9
#: the columns of a batch of poses (mm, unit quaternion w, x, y, z)
POSE_COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz")
_2PI = 2 * math.pi
_INV_2PI = 1 / _2PI


# -- poses -------------------------------------------------------------------------------------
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
        if off > 4e-16 or det <= 0:
            return None
        return rotation.reshape(1, 3, 3).copy()
    else:
        return None
    n2 = w * w + x * x + y * y + z * z
    if not (math.isfinite(n2) and abs(n2 - 1) <= QUAT_TOL):
        return None
    return quaternion_matrix(np.array([[w, x, y, z]]) / math.sqrt(n2))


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


# -- the module --------------------------------------------------------------------------------
def robot_module(robot: Robot):
    """The robot's generated closed form (committed for the shipped robots, cached otherwise);
    :class:`~drillrivet.foundation.errors.NotDerivedError` if there is none yet (the API derives it)."""
    hit = _MODULES.get(id(robot))
    if hit is not None and hit[0] is robot:
        return hit[1]
    from drillrivet.runtime.robot_modules import find_robot_module

    if robot.deviations is not None:    # issue 21: the nominal closed form + Newton on the exact model
        from drillrivet.runtime.robot_calibrated import calibrated_module
        mod = calibrated_module(robot)
    else:
        mod = find_robot_module(robot)
    if len(_MODULES) > 64:
        _MODULES.clear()
    _MODULES[id(robot)] = (robot, mod)     # a Robot is immutable: its module is found once
    return mod


_MODULES: dict[int, tuple[Robot, object]] = {}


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
                tuple(tuple(x) for x in np.asarray(robot.R_NT, float).tolist()))
    if len(_CONSTS) > 64:
        _CONSTS.clear()
    _CONSTS[id(robot)] = (robot, c)
    return c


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


def kernel_all(robot: Robot, R, t, mod=None):
    """The generated closed form alone over N poses ((N, 3, 3), (N, 3) mm): every branch,
    ``(Q (N, B, n) rad, LS (N, B), SING (N, B))``; no validation, no windings, no selection
    (the figure of merit of the closed form itself: benchmarks)."""
    mod = mod or robot_module(robot)
    return mod.inverse_all(_parameters(robot, mod), R, t)


# -- current -----------------------------------------------------------------------------------
def _limits_deg(robot: Robot) -> dict[str, tuple[float, float]]:
    return {j: (math.degrees(lo), math.degrees(hi)) for j, lo, hi in zip(robot.joints, robot.lower, robot.upper)}


def check_robot_current(robot: Robot, current: Mapping[str, float] | None) -> dict[str, float] | None:
    """``current`` (degrees, any subset of the joints) checked: known joints, finite numbers,
    within the limits (a value outside taken to its 360-degree equivalent inside)."""
    return as_current(current, _limits_deg(robot), set(robot.joints), "current")


# -- results -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class RobotBranch:
    """One branch of the closed form for one pose.

    ``branch`` is its 1-based index in the module's table (``signs`` its sign tuple, ``label``
    its name: shoulder front/back, elbow up/down, wrist flip); ``joints`` degrees, ``q`` radians
    (NaN where the branch has no real solution); ``windings``: for each joint with several
    2 pi-equivalents inside its limits, all of them (degrees); ``residual_mm`` and
    ``residual_rad``: the numeric forward kinematics of ``q`` against the pose."""

    branch: int
    label: str
    signs: tuple[int, ...]
    joints: dict[str, float]
    q: dict[str, float]
    exact: bool
    least_squares: bool
    singular: bool
    feasible: bool
    residual_mm: float
    residual_rad: float
    violations: list[LimitViolation] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    windings: dict[str, tuple[float, ...]] = field(default_factory=dict)

    @property
    def reasons(self) -> list[str]:
        """Why the branch is not feasible (empty when it is)."""
        return list(self.notes) + [str(v) for v in self.violations]

    @property
    def converged(self) -> bool:
        """The answer reaches the pose: exact and verified within VERIFY_TOL_MM / _RAD (on a robot
        with deviations, issue 21: Newton on the exact model converged; otherwise it is shown
        as least squares, never feasible)."""
        return self.exact and self.residual_mm <= VERIFY_TOL_MM and self.residual_rad <= VERIFY_TOL_RAD

    def as_dict(self) -> dict:
        return {"branch": self.branch, "label": self.label, "signs": list(self.signs),
                "joints_deg": {k: _num(v) for k, v in self.joints.items()},
                "exact": self.exact, "least_squares": self.least_squares, "singular": self.singular,
                "feasible": self.feasible, "residual_mm": _num(self.residual_mm),
                "residual_rad": _num(self.residual_rad), "converged": self.converged, "reasons": self.reasons,
                "windings_deg": {k: list(v) for k, v in self.windings.items()}}


def _num(v: float):
    return float(v) if math.isfinite(v) else None


@dataclass(frozen=True)
class PoseSolution:
    """The chosen branch (``joints`` degrees, ``q`` radians) and every branch with its verdict."""

    robot: str
    joints: dict[str, float]
    q: dict[str, float]
    branch: int
    label: str
    singular: bool
    branches: list[RobotBranch]
    rotation: np.ndarray
    position: np.ndarray

    def __getitem__(self, joint: str) -> float:
        return self.joints[joint]

    @property
    def feasible(self) -> list[RobotBranch]:
        return [b for b in self.branches if b.feasible]

    def to_dict(self) -> dict:
        return {"robot": self.robot, "branch": self.branch, "label": self.label, "singular": self.singular,
                "joints_deg": dict(self.joints), "position_mm": self.position.tolist(),
                "quaternion_wxyz": matrix_quaternion(self.rotation).tolist(),
                "branches": [b.as_dict() for b in self.branches]}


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
        lo, hi, v = float(c.lo[i]), float(c.hi[i]), q[i]
        if not hi - lo >= _2PI or not (math.isfinite(lo) and math.isfinite(hi)):
            continue
        k_lo, k_hi = math.ceil((lo - v) * _INV_2PI), math.floor((hi - v) * _INV_2PI)
        if k_hi > k_lo:
            out[j] = tuple(math.degrees(v + _2PI * k) for k in range(k_lo, k_hi + 1))
    return out


def _branches(robot: Robot, mod, tab: _Table, n: int, which=None) -> list[RobotBranch]:
    """The RobotBranch objects of pose n (all branches, or the indices in ``which``)."""
    c = _consts(robot)
    joints = robot.joints
    Qr = tab.Q[n].tolist()
    Qd = np.degrees(tab.Q[n]).tolist()
    within = tab.within[n].tolist()
    ls, sing, fin = tab.ls[n].tolist(), tab.sing[n].tolist(), tab.finite[n].tolist()
    feas, ver = tab.feasible[n].tolist(), tab.verified[n].tolist()
    rmm, rrad = tab.res_mm[n].tolist(), tab.res_rad[n].tolist()
    signs_all = getattr(mod, "BRANCHES", ())
    labels = getattr(mod, "BRANCH_LABELS", ())
    out = []
    for b in (range(len(Qr)) if which is None else which):
        notes, viol = [], []
        if not fin[b]:
            notes.append("no real solution (a subproblem has no root)")
        elif ls[b]:
            notes.append(f"least squares: the pose is not reached (residual {rmm[b]:.3g} mm, {rrad[b]:.3g} rad)")
        if fin[b]:
            wb = within[b]
            for i, j in enumerate(joints):
                if not wb[i]:
                    viol.append(LimitViolation(j, Qd[b][i], c.limits_deg[i], "deg"))
            if not ls[b] and not ver[b]:
                notes.append(f"forward kinematics off the pose by {rmm[b]:.3g} mm, {rrad[b]:.3g} rad "
                             f"(> {VERIFY_TOL_MM:g} mm / {VERIFY_TOL_RAD:g} rad)")
        out.append(RobotBranch(
            b + 1, labels[b] if b < len(labels) else f"branch {b + 1}",
            tuple(int(x) for x in signs_all[b]) if b < len(signs_all) else (),
            dict(zip(joints, Qd[b])), dict(zip(joints, Qr[b])), fin[b] and not ls[b], ls[b], sing[b],
            feas[b], rmm[b], rrad[b], viol, notes, _windings(c, joints, Qr[b]) if fin[b] else {}))
    return out


def _infeasible(robot: Robot, branches: list[RobotBranch], index: int | None, R, t):
    """The typed error of a pose with no feasible branch."""
    where = f"pose {index}: " if index is not None else ""
    exact = [b for b in branches if b.exact]
    if not exact:
        fin = [b for b in branches if b.least_squares and math.isfinite(b.residual_mm)]
        dist = f"; the nearest least-squares branch misses it by {min(b.residual_mm for b in fin):.6g} mm" if fin else ""
        raise InvalidTargetError(f"{where}the pose is out of reach: no branch of the closed form reaches "
                                 f"position {np.round(t, 6).tolist()} mm with the given rotation{dist}", index)
    lim = [b for b in exact if b.violations]
    if not lim:
        b = exact[0]
        raise InvalidTargetError(f"{where}no branch verified: {'; '.join(b.reasons)}", index)

    def excess(v: LimitViolation) -> float:
        lo, hi = v.limits
        return max(lo - v.value, v.value - hi, 0.0) / (hi - lo)

    k = min(range(len(lim)), key=lambda i: (sum(map(excess, lim[i].violations)), i))
    worst = max(lim[k].violations, key=excess)
    raise JointLimitError(worst.axis, worst.value, worst.limits, worst.unit, lim, index, branch=lim[k].branch)


def solve_pose(rotation, position, machine: Robot, current: Mapping[str, float] | None = None, *,
               all_branches: bool = True) -> PoseSolution:
    """Joint values (degrees) that put the tool frame on the pose (rotation: 3x3 or quaternion
    (w, x, y, z); position: mm; both in the base frame).

    ``current``: present joint values (degrees, any subset) for choosing the nearest branch and
    winding, and kept by q4 at a singular wrist. ``all_branches``: list every branch of the
    table (each verified); ``False``: only the chosen one (the fast path).
    """
    robot = machine
    R = as_rotations(rotation)
    if len(R) != 1:
        raise InvalidTargetError("solve_pose takes one pose; use solve_pose_batch for several")
    t = _positions(position, 1)
    cur = check_robot_current(robot, current)
    mod = robot_module(robot)
    cr = _cur_rad(robot, cur)
    if not all_branches:
        sol = _fast_one(robot, mod, R[0], t[0], cr)
        if sol is not None:
            return sol
    tab = _table(robot, mod, R, t, cr, verify=all_branches)
    row, ok = _select(tab)
    if not all_branches and ok[0]:
        # the fast path: only the chosen branch verified; if it fails, every branch is
        r = int(row[0])
        Rf, pf = _fk_rows(_consts(robot), tab.Q[0, r:r + 1])
        e_mm = float(np.linalg.norm(pf[0] - t[0]))
        e_rad = float(rotation_error(Rf[0], R[0]))
        if e_mm <= VERIFY_TOL_MM and e_rad <= VERIFY_TOL_RAD:
            tab.res_mm[0, r], tab.res_rad[0, r] = e_mm, e_rad
        else:
            tab = _table(robot, mod, R, t, cr)
            row, ok = _select(tab)
    elif not all_branches:
        tab = _table(robot, mod, R, t, cr)
        row, ok = _select(tab)
    if not ok[0]:
        _infeasible(robot, _branches(robot, mod, tab, 0), None, R[0], t[0])
    r = int(row[0])
    branches = _branches(robot, mod, tab, 0, None if all_branches else (r,))
    chosen = branches[r] if all_branches else branches[0]
    return PoseSolution(robot.name, dict(chosen.joints), dict(chosen.q), chosen.branch, chosen.label,
                        chosen.singular, branches, R[0], t[0])


def _fk_one(c: _Consts, q: list) -> tuple[list, list]:
    """The PoE forward kinematics of one joint vector on Python floats: (R rows, p) mm (the
    formula of :func:`_fk_rows`, unrolled)."""
    a, b, d, e, f, g, h, i, j = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0     # R rows (a b d; e f g; h i j)
    P = c.P_list
    px, py, pz = P[0]
    for k, (hx, hy, hz) in enumerate(c.H_list):
        s, co = math.sin(q[k]), math.cos(q[k])
        v = 1.0 - co
        m00, m01, m02 = co + hx * hx * v, hx * hy * v - hz * s, hx * hz * v + hy * s
        m10, m11, m12 = hy * hx * v + hz * s, co + hy * hy * v, hy * hz * v - hx * s
        m20, m21, m22 = hz * hx * v - hy * s, hz * hy * v + hx * s, co + hz * hz * v
        a, b, d = a * m00 + b * m10 + d * m20, a * m01 + b * m11 + d * m21, a * m02 + b * m12 + d * m22
        e, f, g = e * m00 + f * m10 + g * m20, e * m01 + f * m11 + g * m21, e * m02 + f * m12 + g * m22
        h, i, j = h * m00 + i * m10 + j * m20, h * m01 + i * m11 + j * m21, h * m02 + i * m12 + j * m22
        x, y, z = P[k + 1]
        px += a * x + b * y + d * z
        py += e * x + f * y + g * z
        pz += h * x + i * y + j * z
    x, y, z = c.pNT_list
    p = [px + a * x + b * y + d * z, py + e * x + f * y + g * z, pz + h * x + i * y + j * z]
    T = c.RNT_list
    R = [[r0 * T[0][n] + r1 * T[1][n] + r2 * T[2][n] for n in range(3)] for r0, r1, r2 in ((a, b, d), (e, f, g), (h, i, j))]
    return R, p


def _fast_one(robot: Robot, mod, R, t, cr) -> PoseSolution | None:
    """solve_pose(all_branches=False) on Python floats: the windings, limits and selection of
    :func:`_table` / :func:`_select` (the same rules), the chosen branch verified by
    :func:`_fk_one`. None (the general path decides) at a singular wrist, where nothing is
    feasible, or where the chosen branch is not verified."""
    c = _consts(robot)
    one = getattr(mod, "inverse_one", None)
    if one is not None:                     # the module's single-pose form on Python floats
        Q, LS, SING = one(c.params, R, t)
        Q = Q.tolist() if hasattr(Q, "tolist") else [list(r) for r in Q]
        LS = LS.tolist() if hasattr(LS, "tolist") else list(LS)
        SING = SING.tolist() if hasattr(SING, "tolist") else list(SING)
    else:
        with np.errstate(invalid="ignore", divide="ignore"):
            Q, LS, SING = mod.inverse_all(c.params, R, t)
        Q = np.asarray(Q, float).reshape(-1, robot.n).tolist()
        LS = np.asarray(LS, bool).ravel().tolist()
        SING = np.asarray(SING, bool).ravel().tolist()
    lo, hi, span = c.lo_list, c.hi_list, c.span_list
    ref = None if cr is None else cr.tolist()
    best = None
    for b, q in enumerate(Q):
        if LS[b] or SING[b] or any(v != v for v in q):
            if SING[b]:
                return None
            continue
        w, cost, ok = [], 0.0, True
        for i, v in enumerate(q):
            r = ref[i] if ref is not None and ref[i] == ref[i] else 0.0
            if span[i] == _2PI and not math.isfinite(hi[i] - lo[i]):       # continuous
                v = v + _2PI * round((r - v) * _INV_2PI)
            else:
                k_lo, k_hi = math.ceil((lo[i] - v) * _INV_2PI), math.floor((hi[i] - v) * _INV_2PI)
                if k_lo <= k_hi:
                    v = v + _2PI * min(max(round((r - v) * _INV_2PI), k_lo), k_hi)
            if not lo[i] <= v <= hi[i]:
                ok = False
                break
            if ref is not None and ref[i] == ref[i]:
                cost += ((v - ref[i]) / span[i]) ** 2
            w.append(v)
        if ok and (best is None or (ref is not None and cost < best[0])):
            best = (cost, b, w)
            if ref is None:
                break
    if best is None:
        return None
    _, b, q = best
    Rf, pf = _fk_one(c, q)
    Rt, tt = R.tolist(), t.tolist()
    e_mm = math.sqrt(sum((pf[k] - tt[k]) ** 2 for k in range(3)))
    e_rad = math.sqrt(0.5 * sum((Rf[a][k] - Rt[a][k]) ** 2 for a in range(3) for k in range(3)))
    if not (e_mm <= VERIFY_TOL_MM and e_rad <= VERIFY_TOL_RAD):
        return None
    labels = getattr(mod, "BRANCH_LABELS", ())
    signs = getattr(mod, "BRANCHES", ())
    joints = robot.joints
    deg = [math.degrees(v) for v in q]
    label = labels[b] if b < len(labels) else f"branch {b + 1}"
    br = RobotBranch(b + 1, label, tuple(int(x) for x in signs[b]) if b < len(signs) else (),
                     dict(zip(joints, deg)), dict(zip(joints, q)), True, False, False, True, e_mm, e_rad,
                     [], [], _windings(c, joints, q))
    return PoseSolution(robot.name, dict(br.joints), dict(br.q), b + 1, label, False, [br], R, t)


@dataclass(frozen=True)
class PoseBatchSolution:
    """N poses: ``q`` (N, n) radians and ``joints`` {joint: (N,) degrees} of the chosen branch
    (NaN where not ok), ``branch`` (N,) 1-based (0 where not ok), ``singular`` (N,), ``ok``
    (N,), ``failures`` {index + start: typed error}; ``Q`` (N, B, n) every branch, ``feasible`` (N, B)."""

    robot: str
    joint_names: tuple[str, ...]
    q: np.ndarray
    branch: np.ndarray
    singular: np.ndarray
    ok: np.ndarray
    failures: dict
    start: int
    Q: np.ndarray
    feasible: np.ndarray
    least_squares: np.ndarray
    labels: tuple[str, ...] = ()

    @property
    def joints(self) -> dict[str, np.ndarray]:
        d = np.degrees(self.q)
        return {j: d[:, i] for i, j in enumerate(self.joint_names)}

    @property
    def status(self) -> list[str]:
        s = self.start
        return ["ok" if self.ok[i] else str(self.failures[i + s]).replace(f"pose {i + s}: ", "")
                for i in range(len(self.ok))]


def solve_pose_batch(rotations, positions, machine: Robot, current: Mapping[str, float] | None = None, *,
                     errors: str = "raise", start: int = 0) -> PoseBatchSolution:
    """:func:`solve_pose` over N poses (rotations (N, 3, 3) or quaternions (N, 4); positions
    (N, 3) mm), vectorised, the same rules. ``errors="mask"``: every pose answered, ``ok`` and
    ``failures`` per pose; ``"raise"``: the first failing pose's typed error. ``start`` is added
    to the reported indices (a chunk of a file)."""
    if errors not in ("raise", "mask"):
        raise OptionError("errors", f"expected 'raise' or 'mask', got {errors!r}")
    robot = machine
    if positions is None and _is_frame(rotations):
        return _solve_frame(rotations, robot, current, errors)
    if positions is None:
        raise InvalidTargetError("positions are missing (or pass a DataFrame with columns "
                                 f"{', '.join(POSE_COLUMNS)})")
    cur = check_robot_current(robot, current)
    mod = robot_module(robot)
    R, t, bad = _screened(rotations, positions, start, errors)
    tab = _table(robot, mod, R, t, _cur_rad(robot, cur))
    row, ok = _select(tab)
    N = len(R)
    for i in bad:
        ok[i - start] = False
    q = tab.Q[np.arange(N), row].copy()
    q[~ok] = np.nan
    branch = np.where(ok, row + 1, 0)
    singular = tab.sing[np.arange(N), row] & ok
    failures = dict(bad)
    for i in np.flatnonzero(~ok):
        if int(i) + start in failures:
            continue
        try:
            _infeasible(robot, _branches(robot, mod, tab, int(i)), int(i) + start, R[i], t[i])
        except (InvalidTargetError, JointLimitError) as exc:
            if errors == "raise":
                raise
            failures[int(i) + start] = exc
    return PoseBatchSolution(robot.name, tuple(robot.joints), q, branch, singular, ok, failures, start,
                             tab.Q, tab.feasible, tab.ls, tuple(getattr(mod, "BRANCH_LABELS", ())))


def _screened(rotations, positions, start: int, errors: str):
    """Validated (R (N, 3, 3), t (N, 3)) and, with ``errors="mask"``, {index: error} of the
    poses refused (their rows replaced by the identity pose, masked by the caller)."""
    bad: dict[int, InvalidTargetError] = {}
    rot = as_array(rotations, "rotation", None, error=InvalidTargetError)
    pos = as_array(positions, "position", None, error=InvalidTargetError)
    if rot.ndim == 2 and rot.shape[-1] == 4:
        ident = np.array([1.0, 0, 0, 0])
    elif rot.ndim == 3:
        ident = np.eye(3)
    else:
        ident = None
    while True:
        try:
            what = "rotation"
            R = as_rotations(rot, offset=start)
            what = "position"
            return R, _positions(pos, len(R), start), bad
        except InvalidTargetError as exc:
            i = exc.index
            if errors == "raise" or ident is None or i is None:
                raise
            bad[i] = exc
            if what == "rotation":
                rot = rot.copy()
                rot[i - start] = ident
            else:
                pos = pos.copy()
                pos[i - start] = 0.0


def _is_frame(obj) -> bool:
    return hasattr(obj, "columns") and hasattr(obj, "to_numpy") and hasattr(obj, "index")


def pose_columns(cols) -> tuple[np.ndarray, np.ndarray]:
    """(quaternions (N, 4), positions (N, 3)) from seven (N,) columns x, y, z, qw, qx, qy, qz."""
    c = [np.asarray(v, float) for v in cols]
    return np.column_stack(c[3:7]), np.column_stack(c[0:3])


def _solve_frame(df, robot: Robot, current, errors: str):
    """A DataFrame of poses (columns x, y, z, qw, qx, qy, qz) -> a DataFrame of the joints
    (degrees, a column per joint) with df's index, and ``branch`` (and ``status``)."""
    import pandas as pd

    missing = [c for c in POSE_COLUMNS if c not in df.columns]
    if missing:
        raise InvalidTargetError(f"the DataFrame lacks the pose column(s) {', '.join(missing)} "
                                 f"(expected {', '.join(POSE_COLUMNS)})")
    try:
        cols = [df[c].to_numpy(dtype=float) for c in POSE_COLUMNS]
    except (TypeError, ValueError) as exc:
        raise InvalidTargetError(f"the pose columns must be numbers: {exc}") from None
    quat, pos = pose_columns(cols)
    sol = solve_pose_batch(quat, pos, robot, current, errors=errors)
    out = pd.DataFrame(dict(sol.joints), index=df.index)
    out["branch"] = sol.branch
    if errors == "mask":
        out["status"] = sol.status
    return out
