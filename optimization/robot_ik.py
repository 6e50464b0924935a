"""Drake ``InverseKinematics`` of a serial robot: the independent method for robots.

The task: the tool frame T on a target pose X_WT (rotation R_WT, position p_WT in mm, base =
world frame). This module knows no closed form; which closed-form branch a solution is, is for
the comparison to decide (``drillrivet.application.robot_crosscheck.robot_crosscheck``).

The program (:func:`solve_pose_ik`), two SNOPT stages and a polish:

1. ``InverseKinematics(plant, with_joint_limits=True)`` with a position constraint (the tool
   origin on p_WT, exactly: lower = upper) and an orientation constraint (the tool frame's
   rotation within ``theta_bound = 0`` of R_WT), from the given guess. The orientation
   constraint is cosine-based (its gradient vanishes at the solution), so SNOPT reaches it to
   about 1e-6 rad only;
2. polish, from where stage 1 ended (from the guess if SNOPT reports stage 1 infeasible: it then
   ends anywhere, e.g. on a joint limit): the pose as three least-squares position costs, the tool
   origin on p_WT and the points ``LEVER_MM`` along the tool's x and z axes on theirs (rows whose
   residual in metres is the angle times the lever; limits kept). Measured on an IRB 6640-class
   arm from perturbed guesses: the two points as equality *constraints* instead stop with SNOPT
   info 41 at ~4e-7 rad; as costs every solve reaches ~1e-12 rad;
3. refinement (:func:`refine_pose`): the same nine residuals (:func:`pose_residual_vector`, mm)
   minimised by scipy's bounded trust-region least squares (``least_squares(method="trf")``,
   the joint limits as bounds) with the Jacobian of the plant's own kinematics
   (:func:`pose_jacobian`, from ``CalcJacobianSpatialVelocity``). Why: SNOPT stops stage 2 when
   its optimality test is met, and that test is on the gradient 2 J^T r of costs in m^2; near a
   singular pose (a UR5 wrist at sin q5 ~ 2e-3, an elbow at sin q3 ~ 5e-3) the smallest singular
   value of J is 1e-2..4e-1 mm/rad (1e-5..4e-4 m/rad), so the gradient along it is ~1e-14 while
   the residual is still 1e-6 mm and the joints up to 8e-3 degrees off (measured, ``crosscheck
   --machine ur5``, seed 0: 6 of 8416 solves). A
   Gauss-Newton step sees the residual, not its gradient; the trust region handles the
   curvature that makes a plain full step overshoot there. From stage 2's answer it takes 3
   evaluations typically (14 at most on those poses) and ends at ~1e-13 mm. It runs only where
   stage 2's answer leaves the joints undetermined by more than ``REFINE_ABOVE_RAD`` (|r| /
   sigma_min): measured, on 8 % of the UR5's solves from perturbed branches and 1 % of the
   IRB 6640's. Where trf stops with the residual along the smallest singular direction, it
   stopped on a *fold* (:func:`fold_starts`): a saddle of the cost between two solutions a few
   degrees apart, where the gradient vanishes at |r| ~ 1e-6 mm (measured: UR5, seed 2, pose 564,
   two solves stopped 1.4e-6 mm short); trf starts again from the fold's two roots by the
   second-order model along that direction, up to ``FOLD_ROUNDS`` times, and ends at ~1e-13 mm.

Scaling stage 2's costs to mm instead (a weight of 1e6) was measured too: it reaches ~1e-13 mm
on 5 of those 6 solves but SNOPT then reports info 41 (the point cannot be improved) on all of
them, and on the sixth it stays at 1.4e-6 mm.

Example
-------
>>> import numpy as np
>>> from drillrivet.models.robot import load_robot
>>> rp = robot_plant(load_robot("irb6640"))
>>> R, p = rp.tool_pose([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
>>> sol = solve_pose_ik(rp, R, p, guess=[0.12, 0.18, 0.33, 0.38, 0.52, 0.61])
>>> sol.success, bool(np.allclose(sol.q, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], atol=1e-8))
(True, True)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions
from scipy.optimize import least_squares

from drillrivet.foundation.errors import ConvergenceError, InvalidTargetError
from drillrivet.optimization.robot_plant import M_PER_MM, TOOL, RobotPlant, build_robot_plant

__all__ = ["TOLERANCES", "POSITION_TOL_MM", "ANGLE_TOL_RAD", "LEVER_MM", "LIMIT_SLACK", "REFINE_TOL",
           "REFINE_MAX_NFEV", "REFINE_ABOVE_RAD", "FOLD_SHARE", "FOLD_STEP_RAD", "FOLD_ROUNDS",
           "RobotDrakeSolution", "robot_plant", "solve_pose_ik", "two_stage_solve", "pose_residuals",
           "pose_residual_vector", "pose_jacobian", "pose_sigma_min", "refine_pose", "fold_starts", "perturbed",
           "random_q"]

TOLERANCES = {"Major feasibility tolerance": 1e-12, "Major optimality tolerance": 1e-12}
POSITION_TOL_MM = 1e-6
ANGLE_TOL_RAD = 1e-8
LEVER_MM = 500.0
LIMIT_SLACK = 1e-9
#: stage 3: scipy's ftol, xtol and gtol (relative). Why this value: the refinement is to stop at
#: the residual's floating-point floor (~1e-13 mm on a ~1e3 mm arm: 1e-16 relative), not at an
#: accuracy of its own; below the machine epsilon (2.2e-16) scipy disables the test (and warns),
#: and 1e-15 is a few epsilons above it
REFINE_TOL = 1e-15
#: stage 3: at most this many residual evaluations. Why: from stage 2's answer 3 are typical and
#: 14 the most measured (UR5 near its wrist singularity); 50 bounds the time of a solve that
#: does not converge (its answer is then judged by its residual like any other)
REFINE_MAX_NFEV = 50
#: stage 3 runs only where stage 2's answer leaves the joints undetermined by more than this:
#: |r| / sigma_min (rad; the first-order distance to the exact solution, :func:`pose_sigma_min`).
#: Why 1e-10 rad: a refinement would then move the joints by at most ~1e-10 rad (6e-9 degrees,
#: far below any match tolerance the comparison uses) and scipy's ~1.2 ms per call (CPU, 3 ms
#: per SNOPT solve) is spent only on the solves that need it
REFINE_ABOVE_RAD = 1e-10
#: stage 3 starts again from a fold's roots (:func:`fold_starts`) only where the residual it
#: stopped at lies along the smallest singular direction to this share (the fold's signature;
#: measured 1 - 1e-7 at UR5 seed 2 pose 564). Why 0.9: a residual held off by a joint limit lies
#: in the well-conditioned directions and is not a fold; 0.9 leaves a margin for the others
FOLD_SHARE = 0.9
#: the step (rad) of the central difference of the Jacobian for the fold's second derivative.
#: Why 1e-6: its rounding error is ~eps |J| / h ~ 4e-7 mm/rad^2 and its truncation error
#: ~h^2 |J''| ~ 1e-9, against a second derivative of ~5e-3 mm/rad^2 along the fold (measured)
FOLD_STEP_RAD = 1e-6
#: stage 3: at most this many rounds of restarts from a fold's roots, each from the best answer
#: so far. Why 3: the quadratic model's root from the saddle itself (where u . J v ~ 0) is
#: 20-50 % too far (measured at UR5 seed 2 pose 564), so trf from it can stop short again
#: (1e-8 mm, measured); the second round's model, nearer the root, lands inside it
FOLD_ROUNDS = 3

_PLANTS: dict[int, tuple[object, RobotPlant]] = {}


def robot_plant(robot) -> RobotPlant:
    """A cached plant of the robot (by identity; bounded)."""
    hit = _PLANTS.get(id(robot))
    if hit is None or hit[0] is not robot:
        if len(_PLANTS) > 16:
            _PLANTS.clear()
        hit = _PLANTS[id(robot)] = (robot, build_robot_plant(robot))
    return hit[1]


@dataclass(frozen=True)
class RobotDrakeSolution:
    """One Drake solve: ``q`` (n,) rad in the description's joint order (None if not finite),
    ``success`` (accepted, see the module), the residuals by forward kinematics, SNOPT's
    status, the wall time and, if not accepted, why."""

    success: bool
    q: np.ndarray | None
    position_error_mm: float
    angle_error_rad: float
    status: str
    time_s: float
    reason: str = ""


def pose_residuals(rp: RobotPlant, q, R_WT, p_WT_mm) -> tuple[float, float]:
    """(|p - p_WT| mm, rotation angle of R^T R_WT rad) at joint values q by the plant's FK."""
    R, p = rp.tool_pose(q)
    c = (np.trace(R.T @ R_WT) - 1.0) / 2.0
    # the angle from the skew part (accurate near 0, where acos of the trace is not)
    E = R.T @ R_WT
    s = 0.5 * np.linalg.norm([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    return float(np.linalg.norm(p - p_WT_mm)), float(math.atan2(s, c))


def _tool_points(R, p) -> np.ndarray:
    return np.concatenate([p, p + LEVER_MM * R[:, 0], p + LEVER_MM * R[:, 2]])


def pose_residual_vector(rp: RobotPlant, q, R_WT, p_WT_mm) -> np.ndarray:
    """(9,) mm: the tool origin and the points ``LEVER_MM`` along the tool's x and z axes, by
    the plant's FK at q, minus their places at the target pose (stage 2's and 3's residuals;
    zero exactly when the pose is met)."""
    R, p = rp.tool_pose(q)
    return _tool_points(R, p) - _tool_points(np.asarray(R_WT, float), np.asarray(p_WT_mm, float))


def _skew(v) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def pose_jacobian(rp: RobotPlant, q) -> np.ndarray:
    """(9, n) mm/rad: the derivative of :func:`pose_residual_vector` by the joints (the target
    drops out), from the plant's spatial velocity Jacobian of the tool frame: a point at r from
    the tool origin moves at v + w x r."""
    R, _ = rp.tool_pose(q)
    J = rp.tool_jacobian(q)
    Jw, Jv = J[:3], J[3:]
    return np.vstack([Jv] + [Jv - _skew(LEVER_MM * R[:, k]) @ Jw for k in (0, 2)])


def pose_sigma_min(rp: RobotPlant, q) -> float:
    """The smallest singular value of :func:`pose_jacobian` at q (mm/rad): to first order, two
    joint vectors whose residual vectors differ by d mm are at most d / sigma_min rad apart
    (2-norm). Near a singular pose it tends to 0."""
    return float(np.linalg.svd(pose_jacobian(rp, q), compute_uv=False)[-1])


def refine_pose(rp: RobotPlant, q, R_WT, p_WT_mm, *, fold_rounds: int = FOLD_ROUNDS) -> tuple[np.ndarray, str]:
    """Stage 3 (see the module): from q (rad, the description's joint order) minimise
    :func:`pose_residual_vector` by scipy's bounded trust-region least squares on the plant's
    kinematics, the joint limits as bounds, unless q already determines the joints to
    ``REFINE_ABOVE_RAD``; where that stops on a fold (:func:`fold_starts`), again from the
    fold's roots, the best answer kept, at most ``fold_rounds`` times (0: trf alone, as before
    the folds were seen). Returns (q, a status naming scipy's or why not refined)."""
    lo, hi = np.asarray(rp.robot.lower, float), np.asarray(rp.robot.upper, float)
    x0 = np.clip(np.asarray(q, float), lo, hi)
    target = _tool_points(np.asarray(R_WT, float), np.asarray(p_WT_mm, float))
    r = float(np.linalg.norm(pose_residual_vector(rp, x0, R_WT, p_WT_mm)))
    s = pose_sigma_min(rp, x0)
    if r <= REFINE_ABOVE_RAD * s:
        return x0, f"stage 3 skipped: |r| / sigma_min = {r / s:.2g} rad"
    if not np.all(lo < hi):         # scipy's bounds need a range; a fixed joint is not refined
        return x0, "stage 3 skipped: a joint with lower = upper"

    def fun(x):
        R, p = rp.tool_pose(x)
        return _tool_points(R, p) - target

    def trf(x):
        return least_squares(fun, x, jac=lambda y: pose_jacobian(rp, y), bounds=(lo, hi), method="trf",
                             ftol=REFINE_TOL, xtol=REFINE_TOL, gtol=REFINE_TOL, max_nfev=REFINE_MAX_NFEV)

    res = trf(x0)
    x, r_x = res.x, res.fun
    how = f"stage 3: scipy trf status {res.status}, {res.nfev} evaluations"
    for rnd in range(fold_rounds):
        starts = fold_starts(rp, x, r_x)
        tried = [trf(np.clip(y, lo, hi)) for y in starts]
        better = [t for t in tried if np.linalg.norm(t.fun) < np.linalg.norm(r_x)]
        if not better:
            break
        best = min(better, key=lambda t: np.linalg.norm(t.fun))
        x, r_x = best.x, best.fun
        how += (f"; on a fold, round {rnd + 1} from its roots: trf status {best.status}, "
                f"{sum(t.nfev for t in tried)} evaluations")
    return x, how


def fold_starts(rp: RobotPlant, q, r) -> list[np.ndarray]:
    """Where stage 3 is to start again if it stopped at q (rad) with residual vector r (mm) on a
    *fold*: [] unless |r| / sigma_min still exceeds ``REFINE_ABOVE_RAD`` and r lies along the
    smallest singular direction u of :func:`pose_jacobian` (|u . r| >= ``FOLD_SHARE`` |r|);
    else the real roots t of the quadratic model of u . r along the near-null joint direction
    v, ``u . r + t u . J v + t^2 / 2 u . r_vv = 0`` (r_vv the second derivative along v, a
    central difference of the plant's Jacobian by ``FOLD_STEP_RAD``), as q + t v.

    Why: two solutions of a pose close together (a near-singular pose: measured, UR5 seed 2,
    pose 564, the wrist at sin q5 = -3.4e-3 with pairs of branches 2.2-2.75 degrees apart) are
    the two roots of such a fold, and between them the cost |r|^2 has a saddle: its gradient is
    zero there, so trf (and SNOPT before it) stop on it at |r| ~ 1e-6 mm, r entirely along u;
    the Gauss-Newton step from there is 3 degrees long and leaves the curved valley (rejected).
    The saddle's curvature is second order, which the model above sees; from its roots trf ends
    at ~1e-13 mm in 16-18 evaluations (measured on both of that pose's failures)."""
    q = np.asarray(q, float)
    r = np.asarray(r, float)
    J = pose_jacobian(rp, q)
    U, S, Vt = np.linalg.svd(J, full_matrices=False)
    u, v = U[:, -1], Vt[-1]
    norm_r = float(np.linalg.norm(r))
    if norm_r <= REFINE_ABOVE_RAD * S[-1] or abs(u @ r) < FOLD_SHARE * norm_r:
        return []
    h = FOLD_STEP_RAD
    r_vv = (pose_jacobian(rp, q + h * v) - pose_jacobian(rp, q - h * v)) @ v / (2 * h)
    c, b, a = float(u @ r), float(u @ J @ v), float(u @ r_vv)
    disc = b * b - 2 * a * c
    if a == 0.0 or disc < 0.0:
        return []
    return [q + ((-b + sign * math.sqrt(disc)) / a) * v for sign in (1.0, -1.0)]


def _solver() -> SnoptSolver:
    s = SnoptSolver()
    if not (s.available() and s.enabled()):     # pragma: no cover - the wheel ships SNOPT
        raise ConvergenceError("SNOPT is not available in this pydrake build")
    return s


def _options() -> SolverOptions:
    opts = SolverOptions()
    for k, v in TOLERANCES.items():
        opts.SetOption(SnoptSolver.id(), k, float(v))
    return opts


def _program(rp: RobotPlant, R_WT, p_m, stage: int) -> InverseKinematics:
    ik = InverseKinematics(rp.plant, with_joint_limits=True)
    W, T = rp.plant.world_frame(), rp.frame(TOOL)
    z3 = np.zeros(3)
    if stage == 1:
        ik.AddPositionConstraint(T, z3, W, p_m, p_m)
        ik.AddOrientationConstraint(W, RotationMatrix(R_WT), T, RotationMatrix(), 0.0)
        return ik
    lever = LEVER_MM * M_PER_MM
    ik.AddPositionCost(W, p_m, T, z3, np.eye(3))
    for k in (0, 2):
        e = np.zeros(3)
        e[k] = lever
        ik.AddPositionCost(W, p_m + R_WT[:, k] * lever, T, e, np.eye(3))
    return ik


def _check_pose(R_WT, p_WT_mm) -> tuple[np.ndarray, np.ndarray]:
    R = np.asarray(R_WT, float)
    p = np.asarray(p_WT_mm, float)
    if R.shape != (3, 3) or p.shape != (3,) or not (np.isfinite(R).all() and np.isfinite(p).all()):
        raise InvalidTargetError(f"a pose is a finite (3, 3) rotation and (3,) position; got {R.shape}, {p.shape}")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-9 or np.linalg.det(R) < 0:
        raise InvalidTargetError("rotation is not orthonormal within 1e-9")
    return R, p


def _within_limits(rp: RobotPlant, q) -> bool:
    lo, hi = np.asarray(rp.robot.lower, float), np.asarray(rp.robot.upper, float)
    return bool(np.all(q >= lo - LIMIT_SLACK) and np.all(q <= hi + LIMIT_SLACK))


def solve_pose_ik(rp: RobotPlant, R_WT, p_WT_mm, *, guess=None, refine: bool = True) -> RobotDrakeSolution:
    """Solve the pose task with Drake from one initial guess (rad, the description's joint
    order; default the zero pose); ``refine=False`` skips stage 3 (SNOPT's answer as it is).
    Never raises for an unsolvable target: the result has ``success=False`` and a ``reason``."""
    R, p = _check_pose(R_WT, p_WT_mm)
    return two_stage_solve(rp, lambda stage: _program(rp, R, p * M_PER_MM, stage),
                           lambda qj: pose_residuals(rp, qj, R, p), "pose", guess=guess,
                           refine=(lambda qj: refine_pose(rp, qj, R, p)) if refine else None)


def two_stage_solve(rp: RobotPlant, program, residuals, what: str, *, guess=None,
                    refine=None) -> RobotDrakeSolution:
    """The robot programs' solve: stage 1 (``program(1)``) from the guess (rad; default the zero
    pose), then stage 2 (``program(2)``) from its answer where SNOPT reports success (from the
    guess otherwise), then, if given,
    ``refine(q_joints) -> (q_joints, status)`` from stage 2's answer where SNOPT reports
    success; the answer judged by ``residuals(q) -> (mm, rad)``, stage 2's solver status and the
    limits (``what`` names the task in the reason)."""
    t0 = time.perf_counter()
    q0 = rp.positions(np.zeros(len(rp.joint_names)) if guess is None else guess)
    solver, opts = _solver(), _options()
    ik = program(1)
    res = solver.Solve(ik.prog(), q0, opts)
    q = res.GetSolution(ik.q())
    status = f"{res.get_solution_result().name} (SNOPT info {res.get_solver_details().info})"
    if not res.is_success():
        # an infeasible stage 1 ends anywhere (measured: UR5, seed 1, pose 887, from 3 degrees off
        # a branch it ended with J4 on its -360 degree limit, and stage 2 from there in a bounded
        # minimum 0.45 mm off); stage 2 then starts from the guess (it reaches that branch)
        q, note = q0, f"stage 1: {status}, stage 2 from the guess; "
    else:
        note = ""
    if np.all(np.isfinite(q)):
        ik2 = program(2)
        res2 = solver.Solve(ik2.prog(), q, opts)
        q2 = res2.GetSolution(ik2.q())
        if np.all(np.isfinite(q2)):
            q, res = q2, res2
            status = f"{note}{res.get_solution_result().name} (SNOPT info {res.get_solver_details().info})"
    if not np.all(np.isfinite(q)):
        return RobotDrakeSolution(False, None, math.inf, math.inf, status, time.perf_counter() - t0,
                                  "no finite solution")
    qj = rp.joints_of(q)
    if refine is not None and res.is_success():
        q3, how = refine(qj)
        if np.all(np.isfinite(q3)):
            qj, status = q3, f"{status}; {how}"
    dt = time.perf_counter() - t0
    e_p, e_r = residuals(qj)
    reasons = []
    if not res.is_success():
        reasons.append(f"solver: {status}")
    if not _within_limits(rp, qj):
        reasons.append("a joint outside its limits")
    if e_p > POSITION_TOL_MM or e_r > ANGLE_TOL_RAD:
        reasons.append(f"{what} not met: {e_p:.3g} mm, {e_r:.3g} rad")
    return RobotDrakeSolution(not reasons, qj, e_p, e_r, status, dt, "; ".join(reasons))


def perturbed(rp: RobotPlant, q, rng: np.random.Generator, deg: float) -> np.ndarray:
    """q (rad) with every joint moved by a uniform +-deg, clipped to the limits."""
    q = np.asarray(q, float) + np.radians(rng.uniform(-deg, deg, len(q)))
    return np.clip(q, np.asarray(rp.robot.lower, float), np.asarray(rp.robot.upper, float))


def random_q(rp: RobotPlant, rng: np.random.Generator) -> np.ndarray:
    """Joint values drawn uniformly inside the limits (continuous joints: within +-pi)."""
    lo = np.maximum(np.asarray(rp.robot.lower, float), -math.pi * 4)
    hi = np.minimum(np.asarray(rp.robot.upper, float), math.pi * 4)
    lo = np.where(np.isfinite(np.asarray(rp.robot.lower, float)), lo, -math.pi)
    hi = np.where(np.isfinite(np.asarray(rp.robot.upper, float)), hi, math.pi)
    return rng.uniform(lo, hi)
