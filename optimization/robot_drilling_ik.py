"""Drake ``InverseKinematics`` of the 5-D drilling task on a serial robot (issue 21).

The task: the TCP on a hole's point p (mm, base = world frame) and the tool's z axis along the
unit drill axis n; the roll about n is free. This module knows no closed form: the guess
(e.g. the closed form's choice) is the caller's.

The program (:func:`solve_drilling_ik`), as :func:`drillrivet.optimization.robot_ik.solve_pose_ik`
does it for a pose, two stages:

1. ``InverseKinematics(plant, with_joint_limits=True)`` with the TCP on p exactly (a position
   constraint, lower = upper) and the angle between the tool's z and n at most 0
   (``AddAngleBetweenVectorsConstraint``; cosine-based, so reached to about 1e-6 rad only);
2. polish: two least-squares position costs, the TCP on p and the point ``LEVER_MM`` along the
   tool's z on p + LEVER_MM n (a residual in metres is the angle times the lever; limits kept).

Acceptance (``RobotDrakeSolution.success``): SNOPT's success, the joints within their limits
and, by the plant's forward kinematics, the TCP within ``POSITION_TOL_MM`` of p and the tool z
within ``ANGLE_TOL_RAD`` of n.
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics

from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.optimization.robot_ik import (ANGLE_TOL_RAD, LEVER_MM, POSITION_TOL_MM, RobotDrakeSolution,
                                              _options, _solver, _within_limits)
from drillrivet.optimization.robot_plant import M_PER_MM, TOOL, RobotPlant

__all__ = ["solve_drilling_ik", "drilling_residuals"]


def drilling_residuals(rp: RobotPlant, q, point_mm, axis) -> tuple[float, float]:
    """(|p_T - point| mm, angle between the tool z and ``axis`` rad) by the plant's FK at q."""
    R, p = rp.tool_pose(q)
    z = R[:, 2]
    n = np.asarray(axis, float)
    return float(np.linalg.norm(p - np.asarray(point_mm, float))), float(math.atan2(np.linalg.norm(np.cross(z, n)), z @ n))


def _program(rp: RobotPlant, p_m, n, stage: int) -> InverseKinematics:
    ik = InverseKinematics(rp.plant, with_joint_limits=True)
    W, T = rp.plant.world_frame(), rp.frame(TOOL)
    z3, ez = np.zeros(3), np.array([0.0, 0.0, 1.0])
    if stage == 1:
        ik.AddPositionConstraint(T, z3, W, p_m, p_m)
        ik.AddAngleBetweenVectorsConstraint(W, n, T, ez, 0.0, 0.0)
        return ik
    lever = LEVER_MM * M_PER_MM
    ik.AddPositionCost(W, p_m, T, z3, np.eye(3))
    ik.AddPositionCost(W, p_m + n * lever, T, ez * lever, np.eye(3))
    return ik


def solve_drilling_ik(rp: RobotPlant, point_mm, axis, *, guess=None) -> RobotDrakeSolution:
    """Solve the drilling task with Drake from one initial guess (rad, the description's joint
    order; default the zero pose). Never raises for an unsolvable hole: the result has
    ``success=False`` and a ``reason``."""
    p = np.asarray(point_mm, float)
    n = np.asarray(axis, float)
    if p.shape != (3,) or n.shape != (3,) or not (np.isfinite(p).all() and np.isfinite(n).all()):
        raise InvalidTargetError(f"a hole is a finite (3,) point and (3,) axis; got {p.shape}, {n.shape}")
    if abs(np.linalg.norm(n) - 1.0) > 1e-9:
        raise InvalidTargetError(f"axis has norm {np.linalg.norm(n):.12g}; expected a unit vector (within 1e-9)")
    p_m = p * M_PER_MM
    t0 = time.perf_counter()
    q0 = rp.positions(np.zeros(len(rp.joint_names)) if guess is None else guess)
    solver, opts = _solver(), _options()
    ik = _program(rp, p_m, n, 1)
    res = solver.Solve(ik.prog(), q0, opts)
    q = res.GetSolution(ik.q())
    status = f"{res.get_solution_result().name} (SNOPT info {res.get_solver_details().info})"
    if np.all(np.isfinite(q)):
        ik2 = _program(rp, p_m, n, 2)
        res2 = solver.Solve(ik2.prog(), q, opts)
        q2 = res2.GetSolution(ik2.q())
        if np.all(np.isfinite(q2)):
            q, res = q2, res2
            status = f"{res.get_solution_result().name} (SNOPT info {res.get_solver_details().info})"
    dt = time.perf_counter() - t0
    if not np.all(np.isfinite(q)):
        return RobotDrakeSolution(False, None, math.inf, math.inf, status, dt, "no finite solution")
    qj = rp.joints_of(q)
    e_p, e_r = drilling_residuals(rp, qj, p, n)
    reasons = []
    if not res.is_success():
        reasons.append(f"solver: {status}")
    if not _within_limits(rp, qj):
        reasons.append("a joint outside its limits")
    if e_p > POSITION_TOL_MM or e_r > ANGLE_TOL_RAD:
        reasons.append(f"hole not met: {e_p:.3g} mm, {e_r:.3g} rad")
    return RobotDrakeSolution(not reasons, qj, e_p, e_r, status, dt, "; ".join(reasons))
