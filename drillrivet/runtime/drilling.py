"""The 5-D drilling task on a six-axis robot: a hole (point, drill axis), the roll free.

A hole fixes five of the tool frame's six coordinates: the TCP on the point and the tool axis
(``R_NT[:, 2]``, the drill axis) along the *outward* normal, as every target in drillrivet. The
roll psi about the axis is free. :func:`solve_drilling` sweeps psi over [0, 360) degrees in
``roll_step_deg`` steps, every branch of the closed form at each sample (one call of the
generated batch kernel over the ``360 / step`` poses: :func:`drillrivet.runtime.drilling_sweep.sweep`),
keeps the candidates inside the limits (less ``margin_deg``) and away from the wrist singularity
(``|sin q5| >= min_sin_q5``), scores every admissible candidate by the criterion at once
(vectorised Jacobians: :mod:`drillrivet.runtime.drilling_criteria`), and refines the best sample
on its branch (:func:`drillrivet.runtime.drilling_refine.refine_roll`: Brent's iteration started
from the best sample and its two neighbours, ~2 evaluations; Brent's bounded method where a
neighbour is not admissible; each evaluation one pose in Python floats); the sample and its
refinement are verified by the forward kinematics in one call. A drill axis coaxial with the last joint
(:func:`drillrivet.runtime.drilling_sweep.coaxial`) is solved without a sweep
(:mod:`drillrivet.runtime.drilling_coaxial`). A panel of holes:
:func:`drillrivet.runtime.drilling_panel.solve_drilling_panel`.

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

import functools
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError, JointLimitError, OptionError
from drillrivet.models.robot import Robot
from drillrivet.foundation.rotations import tangent_basis
from drillrivet.runtime import drilling_refine as _rf
from drillrivet.runtime import drilling_sweep as _sw
from drillrivet.runtime import robot as _rt
from drillrivet.runtime.drilling_sweep import CRITERIA, MIN_SIN_Q5
from drillrivet.io.validate import as_array

__all__ = ["CRITERIA", "MIN_SIN_Q5", "DrillingSolution", "solve_drilling", "tool_rotations",
           "jacobian", "criterion_values"]

_M_PER_MM = 1e-3
_PENALTY = 1e30
#: the refinement's tolerance on the roll (rad; see :mod:`drillrivet.runtime.drilling_refine`)
XATOL_RAD = _rf.XATOL_RAD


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


def criterion_values(robot: Robot, Q: np.ndarray, normal, criterion: str, *, stiffness=None,
                     thrust_n: float = 200.0, current_rad=None) -> np.ndarray:
    """The criterion of each joint vector (M, n) (see the module), to be compared as stated."""
    from drillrivet.runtime.robot_calibrated import _chain

    if criterion not in CRITERIA:
        raise OptionError("criterion", f"expected one of {', '.join(CRITERIA)}, got {criterion!r}")
    mod = _rt.robot_module(robot)
    Kinv = _sw._stiffness_inv(stiffness, robot.n) if criterion == "deflection" else None
    tk = _sw.Task(robot, mod, _rt._consts(robot), _chain(robot), criterion, 1.0, Kinv, float(thrust_n),
                  None if current_rad is None else np.asarray(current_rad, float), 0.0, 0.0,
                  getattr(mod, "WRIST", (3, 4, 5))[1], () if Kinv is None else tuple(map(tuple, Kinv.tolist())))
    return _sw.values(tk, np.atleast_2d(np.asarray(Q, float)), normal)


@dataclass(frozen=True)
class DrillingSolution:
    """The chosen roll (degrees), branch (1-based), joints (degrees) and q (radians), the
    criterion's value, and the candidate table (every sample x branch: ``roll_deg``,
    ``branch``, ``feasible``, ``value`` (NaN where not feasible) and ``q`` (M, n) rad; for a drill axis coaxial with
    the last joint (``direct``) one row per branch at the chosen roll)."""

    roll_deg: float
    branch: int
    label: str
    joints: dict[str, float]
    q: dict[str, float]
    criterion: str
    value: float
    refined: bool
    candidates: dict[str, np.ndarray]
    direct: bool = False


_MAXIMISE = _sw.MAXIMISE


def _table_at(robot, mod, point, normal, rolls, cur_rad, verify=True):
    """The runtime's table (every branch, windings, limits, FK verification if ``verify``) of
    the tool frames at ``rolls`` about ``normal`` at ``point`` (robot_adjust's resolver)."""
    R = tool_rotations(normal, rolls)
    t = np.broadcast_to(point, (len(rolls), 3)).copy()
    return _rt._table(robot, mod, R, t, cur_rad, verify=verify), R, t


def _hole(point, axis):
    p = _rt._positions(point, 1)[0]
    nrm = as_array(axis, "axis", (3,), error=InvalidTargetError)
    norm = float(np.linalg.norm(nrm))
    if not math.isfinite(norm) or abs(norm - 1) > 1e-6:
        raise InvalidTargetError(f"axis has norm {norm:.9g}; expected a unit vector (within 1e-06)")
    return p, nrm / norm


def _roll_step(roll_step_deg) -> int:
    if isinstance(roll_step_deg, bool) or not (isinstance(roll_step_deg, (int, float)) and 0 < roll_step_deg <= 90):
        raise OptionError("roll_step_deg", f"expected a step in (0, 90] degrees, got {roll_step_deg!r}")
    return int(round(360.0 / roll_step_deg))


def no_roll(tk, sw, h: int, margin_deg: float, index=None):
    """The typed error of hole ``h`` of a sweep without an admissible candidate."""
    robot, c = tk.robot, tk.c
    Q, exact = sw.Q[h], sw.exact[h]
    within = exact & ((Q >= c.lo) & (Q <= c.hi)).all(axis=-1)
    where = f"hole {index}: " if index is not None else ""
    if within.any():
        raise InvalidTargetError(f"{where}no roll keeps every joint {margin_deg:g} deg inside its limits and "
                                 f"|sin {robot.joints[tk.wrist]}| >= {tk.min_sin:g} ({len(sw.rolls)} rolls, "
                                 "every branch)", index)
    if not exact.any():
        raise InvalidTargetError(f"{where}out of reach: no branch of the closed form puts the TCP on "
                                 f"{np.round(sw.points[h], 6).tolist()} mm with the drill axis along "
                                 f"{np.round(sw.R[h, 0][:, 2], 9).tolist()} at any of {len(sw.rolls)} rolls", index)
    # no roll within the limits: the sample nearest to feasible names the limiting joint
    over = np.degrees(np.maximum(c.lo - Q, Q - c.hi).clip(0)) / np.degrees(c.span)
    total = np.where(np.isfinite(over).all(axis=2) & exact, over.sum(axis=2), np.inf)
    i = int(np.unravel_index(int(np.argmin(total)), total.shape)[0])
    R, t = sw.R[h, i][None], np.asarray(sw.points[h], float)[None]
    tab = _rt._table(robot, tk.mod, R, t, tk.cur_rad)
    try:
        _rt._infeasible(robot, _rt._branches(robot, tk.mod, tab, 0), None, R[0], t[0])
    except JointLimitError as exc:
        if index is None:
            raise
        raise JointLimitError(exc.axis, exc.value, exc.limits, exc.unit, exc.branches, index, exc.branch) from None
    except InvalidTargetError as exc:
        if index is None:
            raise
        raise InvalidTargetError(f"{where}{exc}", index) from None


def _label(tk, b: int) -> str:
    labels = getattr(tk.mod, "BRANCH_LABELS", ())
    return labels[b] if b < len(labels) else f"branch {b + 1}"


def _solution(tk, roll, b, q, value, refined, cand, direct=False) -> DrillingSolution:
    joints = tk.robot.joints
    return DrillingSolution(math.degrees(roll) % 360.0, int(b) + 1, _label(tk, b),
                            {j: math.degrees(v) for j, v in zip(joints, q.tolist())}, dict(zip(joints, q.tolist())),
                            tk.criterion, float(value), refined, cand, direct)


def solve_drilling(point, axis, machine: Robot, *, criterion: str = "deflection",
                   current: Mapping[str, float] | None = None, roll_step_deg: float = 1.0,
                   margin_deg: float = 0.0, min_sin_q5: float = MIN_SIN_Q5, stiffness=None,
                   thrust_n: float = 200.0, refine: bool = True, direct: bool | None = None) -> DrillingSolution:
    """Joint values for a hole: the TCP on ``point`` (mm) with the drill axis along the unit
    outward normal ``axis``, the roll chosen by ``criterion`` (see the module). ``direct``:
    None detects a drill axis coaxial with the last joint (:func:`~drillrivet.runtime.drilling_sweep.coaxial`)
    and solves it without a sweep; False always sweeps; True requires the coaxial tool."""
    robot = machine
    k = _roll_step(roll_step_deg)
    p, nrm = _hole(point, axis)
    tk = _sw.task(robot, criterion=criterion, current=current, margin_deg=margin_deg, min_sin_q5=min_sin_q5,
                  stiffness=stiffness, thrust_n=thrust_n)
    is_coaxial = _sw.coaxial(robot)
    if direct and not is_coaxial:
        raise OptionError("direct", f"the tool's z axis is not the axis of {robot.joints[-1]} "
                          f"(within {_sw.COAXIAL_TOL:g} rad / mm): the roll must be swept")
    if is_coaxial and direct is not False:
        from drillrivet.runtime.drilling_coaxial import solve_coaxial
        return solve_coaxial(tk, p, nrm, margin_deg, _solution)
    rolls = np.arange(k) * (2 * math.pi / k)
    sw = _sw.sweep(tk, p, nrm, rolls)
    ok, vals = sw.ok[0], sw.value[0]
    B = ok.shape[1]
    roll_deg, branch = _grid(k, B)
    cand = {"roll_deg": roll_deg.copy(), "branch": branch.copy(), "feasible": ok.ravel(), "value": vals.ravel(),
            "q": sw.Q[0].reshape(k * B, -1)}
    score = np.where(ok, tk.sign * vals, np.inf)
    e12 = _sw.basis(nrm)
    while True:
        if not np.isfinite(score).any():
            no_roll(tk, sw, 0, margin_deg)
        i, b = np.unravel_index(int(np.argmin(score)), score.shape)
        sample = (float(rolls[i]), sw.Q[0, i, b].copy(), float(vals[i, b]), False)
        fine = _refined(tk, p, nrm, e12, b, sample, 2 * math.pi / k,
                        (score[(i - 1) % k, b], score[(i + 1) % k, b])) if refine else None
        # the sample and its refinement verified by the forward kinematics in one call
        Qv, Rv = [sample[1]], [sw.R[0, i]]
        if fine is not None:
            Qv.append(fine[1])
            Rv.append(_frame(nrm, e12, fine[0]))
        good = _sw.verified(tk, np.array(Qv), np.array(Rv), np.broadcast_to(p, (len(Qv), 3)))
        if good[0]:
            break
        score[i, b] = np.inf                # the closed form's answer is off the pose: never chosen
        cand["feasible"][i * B + b] = False
    best = fine if fine is not None and good[1] else sample
    return _solution(tk, best[0], b, best[1], best[2], best[3], cand)


@functools.lru_cache(maxsize=16)
def _grid(k: int, B: int) -> tuple[np.ndarray, np.ndarray]:
    """The candidate table's ``roll_deg`` and ``branch`` columns of k rolls x B branches (read-only;
    the table gets copies)."""
    roll_deg = np.repeat(np.degrees(np.arange(k) * (2 * math.pi / k)), B)
    branch = np.tile(np.arange(1, B + 1), k)
    roll_deg.flags.writeable = branch.flags.writeable = False
    return roll_deg, branch


def _frame(nrm, e12, psi: float) -> np.ndarray:
    """The tool frame at roll ``psi`` about ``nrm`` ((e1, e2) its basis, lists of floats)."""
    (a0, a1, a2), (b0, b1, b2) = e12
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c * a0 + s * b0, c * b0 - s * a0, nrm[0]], [c * a1 + s * b1, c * b1 - s * a1, nrm[1]],
                     [c * a2 + s * b2, c * b2 - s * a2, nrm[2]]])


def _refined(tk, p, nrm, e12, b, best, step, around):
    """(roll, q, value, True) of the refinement (:func:`drillrivet.runtime.drilling_refine.refine_roll`)
    on branch b around the sample ``best`` (roll, q, value, False) when it is better, else None
    (not verified here); ``around``: the neighbouring samples' scores (sign * value, inf where
    not admissible)."""
    seen: dict[float, tuple] = {}

    def f(psi):
        q, v = seen[psi] = _rf.one(tk, p, nrm, e12, psi, b)
        return _PENALTY if q is None else tk.sign * v     # finite: the parabolic steps need numbers

    f0 = tk.sign * best[2]
    x, fx, _ = _rf.refine_roll(f, best[0], f0, float(around[0]), float(around[1]), step, xatol=XATOL_RAD)
    if not (fx < _PENALTY and fx < f0):
        return None
    q, v = seen[x] if x in seen else _rf.one(tk, p, nrm, e12, x, b)
    if q is None:
        return None
    return x % (2 * math.pi), q, v, True


def _brent(tk, p, nrm, b, roll, step, best, around=None):
    """The refinement on branch b near the best sample ``best`` (roll, q, value, False): its
    result replaces the sample when it is better and verified by the forward kinematics.
    ``around``: the neighbouring samples' scores (None: both taken as not admissible)."""
    e12 = _sw.basis(nrm)
    fine = _refined(tk, p, nrm, e12, b, best, step, around if around is not None else (math.inf, math.inf))
    if fine is None or not _sw.verified(tk, fine[1][None], _frame(nrm, e12, fine[0])[None], np.asarray(p)[None])[0]:
        return best
    return fine
