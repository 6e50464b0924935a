"""The 5-D drilling task on a six-axis robot: a hole (point, drill axis), the roll free.

A hole fixes five of the tool frame's six coordinates: the TCP on the point and the tool axis
(``R_NT[:, 2]``, the drill axis) along the *outward* normal, as every target in drillrivet. The
roll psi about the axis is free. :func:`solve_drilling` sweeps psi over [0, 360) degrees in
``roll_step_deg`` steps, every branch of the closed form at each sample (one batch of
``360 / step`` poses through :func:`drillrivet.runtime.robot.solve_pose_batch`'s table), keeps
the candidates inside the limits (less ``margin_deg``) and away from the wrist singularity
(``|sin q5| >= min_sin_q5``), scores each by the criterion, and refines the best sample between
its neighbours on the same branch with Brent's method (``scipy.optimize.minimize_scalar``,
bounded).

The tool frame at roll psi: z = the unit normal n, x = cos(psi) e1 + sin(psi) e2, y = z x x, with
(e1, e2) :func:`drillrivet.foundation.rotations.tangent_basis` of n (deterministic).

Criteria (``criterion=``; each candidate's value, in the unit stated):

``"deflection"`` (minimised, mm)
    the lateral hole-position deflection ``|(J K^-1 J^T w)_perp|`` under a thrust of ``thrust_n``
    newtons along the drill axis (w = (f, 0): a force at the TCP), J the geometric Jacobian at
    the TCP (base frame, metres), K the joint stiffness (``stiffness``: a length-6 diagonal in
    N m / rad or a 6x6 matrix), perp: the component normal to the drill axis;
``"margin"`` (maximised, degrees) the smallest distance of a joint to its limits;
``"singularity"`` (maximised) ``|sin q5|``, the distance to the wrist singularity;
``"manipulability"`` (maximised) ``sqrt(det(J J^T))`` (J in metres and radians);
``"current"`` (minimised) the range-normalised distance to ``current`` (degrees), as the
    selection of :func:`~drillrivet.runtime.robot.solve_pose`.

Units: mm and degrees at the edges, radians inside (``q``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError, OptionError
from drillrivet.models.robot import Robot
from drillrivet.foundation.rotations import tangent_basis
from drillrivet.runtime import robot as _rt
from drillrivet.io.validate import as_array

__all__ = ["CRITERIA", "MIN_SIN_Q5", "DrillingSolution", "solve_drilling", "tool_rotations",
           "jacobian", "criterion_values"]

CRITERIA = ("deflection", "margin", "singularity", "manipulability", "current")
_MAXIMISE = {"margin", "singularity", "manipulability"}
#: the default smallest |sin q5| of a candidate (q5 = 2.9 degrees from the wrist singularity)
MIN_SIN_Q5 = 0.05
_M_PER_MM = 1e-3
_PENALTY = 1e30
#: Brent's tolerance on the roll (rad; 0.0006 degrees)
XATOL_RAD = 1e-5


def tool_rotations(normal, roll_rad) -> np.ndarray:
    """(N, 3, 3) tool frames with z along ``normal`` and the roll angles ``roll_rad`` (N,)."""
    n = np.asarray(normal, float)
    e1, e2 = tangent_basis(n)
    c, s = np.cos(roll_rad)[:, None], np.sin(roll_rad)[:, None]
    x = c * e1 + s * e2
    y = np.cross(n, x)
    return np.stack([x, y, np.broadcast_to(n, x.shape)], axis=2)


def jacobian(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """Geometric Jacobians at the TCP, base frame: (M, n) joint vectors -> (M, 6, n), rows
    (v in metres per radian; omega), by the product of exponentials of the description."""
    c = _rt._consts(robot)
    Q = np.atleast_2d(Q)
    s, co = np.sin(Q)[..., None, None], np.cos(Q)[..., None, None]
    Rj = np.eye(3) + s * c.K + (1.0 - co) * c.K2
    M, n = Q.shape
    Rc = np.empty_like(Rj)                          # R_0i, i = 1..n
    Rc[:, 0] = Rj[:, 0]
    for i in range(1, n):
        np.matmul(Rc[:, i - 1], Rj[:, i], out=Rc[:, i])
    prev = np.concatenate([np.broadcast_to(np.eye(3), (M, 1, 3, 3)), Rc[:, :-1]], axis=1)   # R_0,i-1
    w = np.einsum("mjab,jb->mja", prev, robot.H)                       # joint axes now
    # joint i's point now: P0 + R_01 P1 + ... + R_0,i-1 P_i-1 (mm)
    pts = np.cumsum(np.einsum("mjab,jb->mja", prev, c.P[:-1]), axis=1)
    p_flange = pts[:, -1] + np.einsum("mab,b->ma", Rc[:, -1], c.P[-1])
    p_T = p_flange + np.einsum("mab,b->ma", Rc[:, -1], c.p_NT)
    J = np.empty((M, 6, n))
    J[:, 3:] = np.swapaxes(w, 1, 2)
    J[:, :3] = np.swapaxes(np.cross(w, p_T[:, None, :] - pts), 1, 2) * _M_PER_MM
    return J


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


def criterion_values(robot: Robot, Q: np.ndarray, normal, criterion: str, *, stiffness=None,
                     thrust_n: float = 200.0, current_rad=None) -> np.ndarray:
    """The criterion of each joint vector (M, n) (see the module), to be compared as stated."""
    c = _rt._consts(robot)
    n = np.asarray(normal, float)
    if criterion == "margin":
        lo = np.where(np.isfinite(c.lo), c.lo, -np.inf)
        d = np.minimum(Q - lo, c.hi - Q)
        return np.degrees(np.min(d, axis=1))
    if criterion == "singularity":
        return np.abs(np.sin(Q[:, 4]))
    if criterion == "current":
        given = ~np.isnan(current_rad)
        d = np.where(given, (Q - np.where(given, current_rad, 0.0)) / c.span, 0.0)
        return np.einsum("mj,mj->m", d, d)
    J = jacobian(robot, Q)
    if criterion == "manipulability":
        return np.sqrt(np.maximum(np.linalg.det(J @ np.swapaxes(J, 1, 2)), 0.0))
    if criterion == "deflection":
        Kinv = _stiffness_inv(stiffness, robot.n)
        w = np.concatenate([float(thrust_n) * n, np.zeros(3)])
        tau = np.einsum("mrj,r->mj", J, w)                   # J^T w
        dq = tau @ Kinv.T
        dx = np.einsum("mrj,mj->mr", J[:, :3], dq)           # metres
        lat = dx - np.outer(dx @ n, n)
        return np.linalg.norm(lat, axis=1) / _M_PER_MM
    raise OptionError("criterion", f"expected one of {', '.join(CRITERIA)}, got {criterion!r}")


@dataclass(frozen=True)
class DrillingSolution:
    """The chosen roll (degrees), branch (1-based), joints (degrees) and q (radians), the
    criterion's value, and the candidate table (every sample x branch: ``roll_deg``,
    ``branch``, ``feasible``, ``value``; NaN where not feasible)."""

    roll_deg: float
    branch: int
    label: str
    joints: dict[str, float]
    q: dict[str, float]
    criterion: str
    value: float
    refined: bool
    candidates: dict[str, np.ndarray]


def _table_at(robot, mod, point, normal, rolls, cur_rad, verify=True):
    R = tool_rotations(normal, rolls)
    t = np.broadcast_to(point, (len(rolls), 3)).copy()
    return _rt._table(robot, mod, R, t, cur_rad, verify=verify), R, t


def solve_drilling(point, axis, machine: Robot, *, criterion: str = "deflection",
                   current: Mapping[str, float] | None = None, roll_step_deg: float = 1.0,
                   margin_deg: float = 0.0, min_sin_q5: float = MIN_SIN_Q5, stiffness=None,
                   thrust_n: float = 200.0, refine: bool = True) -> DrillingSolution:
    """Joint values for a hole: the TCP on ``point`` (mm) with the drill axis along the unit
    outward normal ``axis``, the roll chosen by ``criterion`` (see the module)."""
    robot = machine
    if criterion not in CRITERIA:
        raise OptionError("criterion", f"expected one of {', '.join(CRITERIA)}, got {criterion!r}")
    if not (isinstance(roll_step_deg, (int, float)) and 0 < roll_step_deg <= 90):
        raise OptionError("roll_step_deg", f"expected a step in (0, 90] degrees, got {roll_step_deg!r}")
    p = _rt._positions(point, 1)[0]
    nrm = as_array(axis, "axis", (3,), error=InvalidTargetError)
    norm = float(np.linalg.norm(nrm))
    if not math.isfinite(norm) or abs(norm - 1) > 1e-6:
        raise InvalidTargetError(f"axis has norm {norm:.9g}; expected a unit vector (within 1e-06)")
    nrm = nrm / norm
    cur = _rt.check_robot_current(robot, current)
    cur_rad = _rt._cur_rad(robot, cur)
    if criterion == "current" and cur_rad is None:
        raise OptionError("criterion", "criterion 'current' needs current")
    if criterion == "current":
        cur_rad = np.where(np.isnan(cur_rad), np.nan, cur_rad)
    mod = _rt.robot_module(robot)
    k = int(round(360.0 / roll_step_deg))
    rolls = np.radians(np.arange(k) * (360.0 / k))
    tab, R, t = _table_at(robot, mod, p, nrm, rolls, cur_rad)
    c = _rt._consts(robot)
    margin = math.radians(margin_deg)
    wrist = getattr(mod, "WRIST", (3, 4, 5))[1]

    def admissible(Q, feasible):
        inside = ((Q >= c.lo + margin) & (Q <= c.hi - margin)).all(axis=-1)
        return feasible & inside & (np.abs(np.sin(Q[..., wrist])) >= min_sin_q5)

    ok = admissible(tab.Q, tab.feasible)                          # (k, B)
    kk, B = ok.shape
    values = np.full((kk, B), np.nan)
    if ok.any():
        idx = np.nonzero(ok)
        values[idx] = criterion_values(robot, tab.Q[idx], nrm, criterion, stiffness=stiffness,
                                       thrust_n=thrust_n, current_rad=cur_rad)
    cand = {"roll_deg": np.repeat(np.degrees(rolls), B), "branch": np.tile(np.arange(1, B + 1), kk),
            "feasible": ok.ravel(), "value": values.ravel()}
    if not ok.any():
        # the sample nearest to feasible names the limiting axis
        if tab.feasible.any():
            raise InvalidTargetError(f"no roll keeps every joint {margin_deg:g} deg inside its limits and "
                                     f"|sin {robot.joints[wrist]}| >= {min_sin_q5:g} ({k} rolls, every branch)")
        # no roll within the limits: the sample nearest to feasible names the limiting joint
        span = np.degrees(c.span)
        over = np.degrees(np.maximum(c.lo - tab.Q, tab.Q - c.hi).clip(0)) / span
        total = np.where(np.isfinite(over).all(axis=2) & ~tab.ls, over.sum(axis=2), np.inf)
        i = int(np.unravel_index(int(np.argmin(total)), total.shape)[0])
        _rt._infeasible(robot, _rt._branches(robot, mod, tab, i), None, R[i], t[i])
    sign = -1.0 if criterion in _MAXIMISE else 1.0
    score = np.where(ok, sign * values, np.inf)
    i, b = np.unravel_index(int(np.argmin(score)), score.shape)
    best_roll, best_q, best_val, refined = float(rolls[i]), tab.Q[i, b].copy(), float(values[i, b]), False
    if refine:
        step = 2 * math.pi / k

        def f(psi):           # not verified here: the chosen roll is, below
            tb, _, _ = _table_at(robot, mod, p, nrm, np.array([psi]), cur_rad, verify=False)
            if not admissible(tb.Q, tb.feasible)[0, b]:
                return _PENALTY         # finite: Brent's parabolic steps need numbers
            v = criterion_values(robot, tb.Q[0, b:b + 1], nrm, criterion, stiffness=stiffness,
                                 thrust_n=thrust_n, current_rad=cur_rad)[0]
            return sign * float(v)

        from scipy.optimize import minimize_scalar

        r = minimize_scalar(f, bounds=(rolls[i] - step, rolls[i] + step), method="bounded",
                            options={"xatol": XATOL_RAD})
        if r.fun < _PENALTY and r.fun < sign * best_val:
            tb, _, _ = _table_at(robot, mod, p, nrm, np.array([float(r.x)]), cur_rad)
            if tb.feasible[0, b]:       # verified by the forward kinematics
                best_roll, best_q, best_val, refined = (float(r.x) % (2 * math.pi), tb.Q[0, b].copy(),
                                                        sign * float(r.fun), True)
    labels = getattr(mod, "BRANCH_LABELS", ())
    return DrillingSolution(math.degrees(best_roll), int(b) + 1, labels[b] if b < len(labels) else f"branch {b + 1}",
                            {j: math.degrees(v) for j, v in zip(robot.joints, best_q.tolist())},
                            dict(zip(robot.joints, best_q.tolist())), criterion, best_val, refined, cand)
