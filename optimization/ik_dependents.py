"""Dependent joints found by Drake: the opposed tool's joints for held main joints, the
closed chain of support columns on its own (POGO), and the task's conditioning (how far a
configuration is from a singular direction).

Units: mm and radians at the edges (``values``, heights in mm); Drake's ``q`` is SI
(``optimization.plant``). The program itself is ``optimization.ik_program``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics

from drillrivet.foundation.errors import ConvergenceError, InvalidTargetError
from drillrivet.optimization.ik_program import (ANGLE_TOL_RAD, LEVER_MM, POSITION_TOL_MM, _options, _solver,
                                                machine_plant, residuals)
from drillrivet.optimization.plant import MachinePlant
from drillrivet.optimization.urdf_writer import M_PER_MM, OPPOSED, TOOL, WORK

__all__ = ["task_conditioning", "solve_dependents", "PogoState", "pogo_from_heights", "pogo_from_work"]

def task_conditioning(mp: MachinePlant, q_si: np.ndarray) -> float:
    """How far a configuration is from a singular direction: the smallest singular value of the
    direction's Jacobian, i.e. of the tool axis' turning rates across itself (two components,
    relative to the work frame) with respect to the main task's revolute joints. Dimensionless
    (a sine): 0 where the target direction lies along an axis that then turns freely, 1 at
    best; the position rows are left out (a regular structure solves them linearly).

    >>> mp = machine_plant()
    >>> round(task_conditioning(mp, mp.positions({"A2": 0.3})), 6)
    0.955336
    """
    from pydrake.multibody.tree import JacobianWrtVariable

    plant, ctx = mp.plant, mp._context
    plant.SetPositions(ctx, np.asarray(q_si, float))
    tf, wf = mp.frame(TOOL), mp.frame(WORK)
    J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kQDot, tf, np.zeros(3), wf, wf)
    a = tf.CalcPose(ctx, wf).rotation().matrix()[:, 2]
    e = np.eye(3)[int(np.argmin(np.abs(a)))]
    u = np.cross(a, e)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    cols = [mp.start(j) for j in mp.spec.main_joints if j in mp.revolute]
    if not cols:
        return 0.0
    rows = np.vstack([u @ J[:3], v @ J[:3]])[:, cols]
    return float(np.linalg.svd(rows, compute_uv=False)[-1]) if len(cols) >= 2 else 0.0


def solve_dependents(mp: MachinePlant, values: Mapping[str, float]) -> dict[str, float] | None:
    """The opposed tool's own joints (mm, rad) for main-task joint values (mm, rad), with the
    main joints held, limits ignored (the caller checks them); None if SNOPT cannot meet the
    opposed tool's conditions. {} for a machine without an opposed tool."""
    s = mp.spec
    if not mp.has_opposed:
        return {}
    q0 = mp.positions({k: v for k, v in values.items() if k in s.joints})
    P, n = mp.tool_in_work(q0)
    ik = InverseKinematics(mp.plant, with_joint_limits=False)
    q = ik.q()
    for name in s.main_joints:
        i = mp.start(name)
        ik.prog().AddBoundingBoxConstraint(q0[i], q0[i], q[i])
    lever = LEVER_MM * M_PER_MM
    O_m = (P + s.opposed.offset_mm * n) * M_PER_MM
    wf, of = mp.frame(WORK), mp.frame(OPPOSED)
    ik.AddPositionCost(wf, O_m, of, np.zeros(3), np.eye(3))
    ik.AddPositionCost(wf, O_m + lever * n, of, [0.0, 0.0, -lever], np.eye(3))
    res = _solver().Solve(ik.prog(), q0, _options(None))
    qs = res.GetSolution(q)
    if not res.is_success() or not np.all(np.isfinite(qs)):
        return None
    r = residuals(mp, qs, P, n)
    if max(r.opposed_position_mm, r.tool_position_mm) > POSITION_TOL_MM or \
            max(r.opposed_angle_rad, r.tool_angle_rad) > ANGLE_TOL_RAD:
        return None
    vals = mp.values(qs)
    return {j: vals[j] for j in s.dependent_joints}


# -- the closed chain of support columns on its own -------------------------------------------

@dataclass(frozen=True)
class PogoState:
    """The supported work link: column heights (mm), slides (mm), lift (mm) and tilt (rad)."""

    heights: dict[str, float]
    slides: dict[str, float]
    lift: float
    tilt: float
    rms_mm: float             # rms of (height - requested) for pogo_from_heights, else 0
    q: np.ndarray
    solver_status: str


def _pogo_solve(ik: InverseKinematics, q0: np.ndarray) -> tuple[np.ndarray, str]:
    res = _solver().Solve(ik.prog(), q0, _options(None))
    q = res.GetSolution(ik.q())
    status = f"{res.get_solution_result().name} (SNOPT info {res.get_solver_details().info})"
    if not res.is_success() or not np.all(np.isfinite(q)):
        raise ConvergenceError(f"POGO closed chain: SNOPT did not converge: {status}")
    return q, status


def _pogo_state(mp: MachinePlant, q: np.ndarray, heights_req=None, status="") -> PogoState:
    vals = mp.values(q)
    sup = mp.spec.supports
    heights = {c: vals[c] for c in sup.columns}
    slides = {c: vals[f"{c}_slide"] for c in sup.columns if f"{c}_slide" in vals}
    rms = 0.0
    if heights_req is not None:
        rms = float(np.sqrt(np.mean([(heights[c] - heights_req[c]) ** 2 for c in heights_req])))
    return PogoState(heights, slides, vals[sup.lift], vals[sup.tilt], rms, q, status)


def pogo_from_heights(heights: Mapping[str, float], machine=None) -> PogoState:
    """Drive the support columns to ``heights`` (mm) and let the closed chain place the work.

    The loop (ball constraints) is imposed exactly; the heights are met in the least-squares
    sense (cost sum (Z_i - h_i)^2), so heights a rigid work link cannot take give ``rms_mm`` > 0
    instead of a failure. Consistent heights are met exactly.
    """
    mp = machine_plant(machine, "pogo")
    sup = mp.spec.supports
    missing = [c for c in sup.columns if c not in heights]
    if missing:
        raise InvalidTargetError(f"heights missing for columns {missing}")
    ik = InverseKinematics(mp.plant, with_joint_limits=False)
    q = ik.q()
    for c in sup.columns:
        i = mp.start(c)
        ik.prog().AddQuadraticErrorCost(np.eye(1), [float(heights[c]) * M_PER_MM], [q[i]])
    q0 = mp.positions({c: float(heights[c]) for c in sup.columns} | {sup.tilt: 0.0})
    qs, status = _pogo_solve(ik, q0)
    return _pogo_state(mp, qs, {c: float(heights[c]) for c in sup.columns}, status)


def pogo_from_work(values: Mapping[str, float], machine=None) -> PogoState:
    """Column heights that hold the work link at work-chain values (mm, rad), by the closed
    chain: the work origin and every column's ball point are pulled to their places of the
    serial work chain by a least-squares cost; the loop closure is imposed exactly. Heights
    are read from the column joints."""
    mp = machine_plant(machine, "pogo")
    ik = InverseKinematics(mp.plant, with_joint_limits=False)
    X_WW = mp.work_pose(values)
    wf, W = mp.frame(WORK), mp.plant.world_frame()
    for p in [np.zeros(3)] + [c.at for c in mp.spec.supports.columns.values()]:
        p_m = np.asarray(p, float) * M_PER_MM
        ik.AddPositionCost(W, X_WW.multiply(p_m), wf, p_m, np.eye(3))
    qs, status = _pogo_solve(ik, mp.positions({}))
    return _pogo_state(mp, qs, None, status)

