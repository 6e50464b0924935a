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
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError, JointLimitError, OptionError
from drillrivet.io.validate import as_array, as_current
from drillrivet.models.robot import Robot, forward_pose  # noqa: F401 (the doctest's)
from drillrivet.runtime.robot_pose import (ORTHO_TOL, QUAT_TOL, _fail, _one_rotation, _positions,  # noqa: F401
                                           as_rotation, as_rotations, matrix_quaternion, quaternion_matrix,
                                           rotation_error)
from drillrivet.runtime.robot_one import fast_one, fk_one as _fk_one  # noqa: F401
from drillrivet.runtime.robot_results import PoseSolution, RobotBranch, _branches, _infeasible, _num  # noqa: F401
from drillrivet.runtime.robot_table import (VERIFY_TOL_MM, VERIFY_TOL_RAD, _2PI, _INV_2PI, _Consts,  # noqa: F401
                                            _consts, _cur_rad, _fk_rows, _keep_wrist, _parameters, _select,
                                            _Table, _table, _windings, _windings_k)

__all__ = ["ORTHO_TOL", "QUAT_TOL", "VERIFY_TOL_MM", "VERIFY_TOL_RAD", "POSE_COLUMNS", "RobotBranch",
           "PoseSolution", "PoseBatchSolution", "as_rotation", "as_rotations", "quaternion_matrix",
           "matrix_quaternion", "solve_pose", "solve_pose_batch", "kernel_all", "robot_module",
           "check_robot_current", "rotation_error", "pose_columns"]

#: the columns of a batch of poses (mm, unit quaternion w, x, y, z)
POSE_COLUMNS = ("x", "y", "z", "qw", "qx", "qy", "qz")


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
    if current is None:
        return None
    return as_current(current, _limits_deg(robot), set(robot.joints), "current")


def solve_pose(rotation, position, machine: Robot, current: Mapping[str, float] | None = None, *,
               all_branches: bool = True) -> PoseSolution:
    """Joint values (degrees) that put the tool frame on the pose (rotation: 3x3 or quaternion
    (w, x, y, z); position: mm; both in the base frame).

    ``current``: present joint values (degrees, any subset) for choosing the nearest branch and
    winding, and kept by q4 at a singular wrist. ``all_branches``: list every branch of the
    table (each verified; built on first use of ``branches`` when the pose is solved on floats,
    :mod:`drillrivet.runtime.robot_one`); ``False``: only the chosen one.
    """
    robot = machine
    R = as_rotations(rotation)
    if len(R) != 1:
        raise InvalidTargetError("solve_pose takes one pose; use solve_pose_batch for several")
    t = _positions(position, 1)
    cur = check_robot_current(robot, current)
    mod = robot_module(robot)
    cr = _cur_rad(robot, cur)
    sol = fast_one(robot, mod, R[0], t[0], cr, all_branches)      # floats: the chosen branch verified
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
