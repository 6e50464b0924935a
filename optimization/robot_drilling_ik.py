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

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics

from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.optimization.robot_ik import LEVER_MM, RobotDrakeSolution, two_stage_solve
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
    return two_stage_solve(rp, lambda stage: _program(rp, p * M_PER_MM, n, stage),
                           lambda qj: drilling_residuals(rp, qj, p, n), "hole", guess=guess)
