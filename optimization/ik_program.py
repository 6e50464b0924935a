"""Drake ``InverseKinematics`` of any machine: the second, independent IK method.

The task (the same for every machine of the point-and-direction class): the tool point on the
target point and the tool axis along the target direction, the target given in the work frame;
for a machine with an opposed tool, that tool's tip on the point ``offset`` along the direction
and its axis opposite; for a machine with support columns (closed-chain plant), the loop closed.

Units: targets and results in mm and degrees/radians at the edges (``point`` in mm in the work
frame, ``direction`` unit); the program itself works in SI inside the plant (see
``optimization.plant``). Joint values are keyed by the machine's axis names.

The program (``formulation="cost"``, the default; measured against the alternatives by
``ik_starts.formulation_study``, see ``drillrivet crosscheck --formulations``):

* Target frame T, fixed to the work frame: origin at the target point P, z axis along the
  direction n.
* Main tool, as a least-squares cost: |tool point - P|^2 + |point ``LEVER_MM`` behind the tool
  point on its axis - (P - ``LEVER_MM`` n)|^2 (work frame, metres). The minimum is 0 exactly at
  a solution of the task; a solution is accepted only if every condition holds afterwards
  (checked by forward kinematics, not from the solver's report).
* Opposed tool (if any), likewise: |tip - (P + on n)|^2 + |point ``LEVER_MM`` behind the tip -
  (P + (on + ``LEVER_MM``) n)|^2. These are 6 conditions on the opposed chain's 3 joints,
  consistent only because the tools are coaxial.
* Joint limits from the description (``InverseKinematics(plant, with_joint_limits=True)``),
  and, for the closed-chain plant, the plant's ball constraints, which ``InverseKinematics``
  adds itself.

Why costs and not equality constraints (``"points"``: the main tool's 3 + 2 rows in T as
constraints, the former default): on seed 000 both accept every target, but on the table-table
and head-head machines SNOPT stopped near the solution with info 41 ("current point cannot be
improved", 1e-5 to 1e-10 mm short) or 3 in 7 to 20 % of the perturbed starts (60 targets per
machine); the cost form accepted 60/60 on every shipped machine at 3e-12 to 5e-12 rad
(``drillrivet crosscheck --formulations --machine NAME``).

Why two points and not ``AddAngleBetweenVectorsConstraint``: that constraint is cosine-based;
its gradient vanishes at the solution, and it reached 1e-5 rad at best (pydrake facts note;
``ik_starts.formulation_study``). The second point gives the direction as linear rows whose
residual in metres is the angle times the lever: 1e-12 m at SNOPT's tolerance is 2e-12 rad.

Solver: SNOPT (``SnoptSolver``, shipped in the pip wheel), chosen explicitly, with major
feasibility and optimality tolerances 1e-12 (``TOLERANCES``). IPOPT is not used: on the
closed-chain program it stops with ``TOO_FEW_DOF`` (more equality rows than free variables).

Acceptance (``DrakeSolution.success``): SNOPT reports success, every joint is within its limits
(to ``LIMIT_SLACK``), the tool point(s) on target to ``POSITION_TOL_MM``, the tool axis (axes)
along the direction to ``ANGLE_TOL_RAD``, and the loop closed to ``POSITION_TOL_MM``.

Solutions: the one found depends on the initial guess. :func:`solve_ik` takes a guess (machine
values, e.g. a closed-form branch, perturbed); ``ik_starts.solve_branches`` runs a seeded multi-start
(the zero pose first, then random poses inside the limits) and returns the distinct solutions
it found, or says that it found none. Which branch of another method a solution is, is for the
comparison to decide (``drillrivet.application.crosscheck``): this module knows no closed form.

Example
-------
>>> sol = solve_ik([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395])
>>> sol.success, sol.solver, round(sol.axes["X"], 3), round(sol.axes["A2"], 4)
(True, 'SNOPT', -199.387, 18.1164)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Mapping

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions

from drillrivet.foundation.errors import ConvergenceError, DescriptionError, InvalidTargetError
from drillrivet.optimization.plant import MachinePlant, build_plant
from drillrivet.optimization.urdf_writer import M_PER_MM, OPPOSED, TOOL, WORK, default_machine, rpy_z_to

__all__ = ["SOLVER_NAME", "TOLERANCES", "POSITION_TOL_MM", "ANGLE_TOL_RAD", "LEVER_MM", "FORMULATIONS",
           "machine_plant", "target_frame", "Residuals", "DrakeSolution", "residuals", "solve_ik",
           "axes_of", "to_values"]

SOLVER_NAME = "SNOPT"
#: SNOPT options used by every program of this module
TOLERANCES = {"Major feasibility tolerance": 1e-12, "Major optimality tolerance": 1e-12}
#: acceptance thresholds (checked by forward kinematics after the solve)
POSITION_TOL_MM = 1e-6
ANGLE_TOL_RAD = 1e-8
LIMIT_SLACK = 1e-9           # SI units (m or rad)
#: distance (mm) of the second point behind each tool point on its axis (a numerical lever:
#: the direction residual in metres is the angle times this)
LEVER_MM = 500.0
#: two solutions are the same if every joint agrees to this (mm or rad; rotary modulo 2 pi)
SAME_TOL = 1e-6
#: a unit direction may be off unit length by this much (then normalised), else rejected
NORM_TOL = 1e-6
FORMULATIONS = ("cost-polish", "cost", "points", "points-constraints", "angle", "angle-tight", "points3", "points3-tight")
_INF = float("inf")


def _solver() -> SnoptSolver:
    s = SnoptSolver()
    if not (s.available() and s.enabled()):     # pragma: no cover - the wheel ships SNOPT
        raise ConvergenceError("SNOPT is not available in this pydrake build")
    return s


def _options(tolerances: Mapping[str, float] | None) -> SolverOptions:
    opts = SolverOptions()
    for k, v in (TOLERANCES if tolerances is None else tolerances).items():
        opts.SetOption(SnoptSolver.id(), k, float(v))
    return opts


#: built plants by (id(machine), bracket) -> (machine, plant); bounded
_PLANTS: dict[tuple[int, str], tuple[object, MachinePlant]] = {}


def machine_plant(machine=None, bracket: str = "serial") -> MachinePlant:
    """A cached plant of a machine (default: seed 000's) with the given bracket model."""
    machine = machine if machine is not None else default_machine()
    key = (id(machine), bracket)
    hit = _PLANTS.get(key)
    if hit is None or hit[0] is not machine:
        if len(_PLANTS) > 16:
            _PLANTS.clear()
        hit = _PLANTS[key] = (machine, build_plant(machine, bracket))
    return hit[1]


def target_frame(point_mm, direction) -> RigidTransform:
    """X_WorkT: T at the target point (SI) with its z axis along the direction."""
    R = RollPitchYaw(rpy_z_to(np.asarray(direction, float))).ToRotationMatrix()
    return RigidTransform(R, np.asarray(point_mm, float) * M_PER_MM)


@dataclass(frozen=True)
class Residuals:
    """How well a configuration meets the task (mm, rad), by forward kinematics."""

    tool_position_mm: float
    tool_angle_rad: float
    opposed_position_mm: float   # 0 without an opposed tool
    opposed_angle_rad: float
    loop_mm: float               # closed chain (0 for the serial plant)
    limits: float                # worst limit violation (SI), 0 inside

    def ok(self, pos_tol=POSITION_TOL_MM, ang_tol=ANGLE_TOL_RAD) -> bool:
        return (max(self.tool_position_mm, self.opposed_position_mm, self.loop_mm) <= pos_tol
                and max(self.tool_angle_rad, self.opposed_angle_rad) <= ang_tol
                and self.limits <= LIMIT_SLACK)

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class DrakeSolution:
    """One Drake IK solve. ``axes`` in mm / degrees keyed by the machine's axis names;
    ``values`` every plant joint in mm / rad (closed chain: the lift and tilt too)."""

    success: bool
    axes: dict[str, float]
    values: dict[str, float]
    solver: str
    status: str
    residuals: Residuals | None
    time_s: float             # program build + solve + check
    solve_time_s: float       # SNOPT alone
    bracket: str
    reason: str = ""


def to_values(mp: MachinePlant, axes: Mapping[str, float]) -> dict[str, float]:
    """Joint values in mm / rad from axis values in mm / degrees (the machine's joints only)."""
    s = mp.spec
    return {k: (math.radians(float(v)) if s.joints[k].revolute else float(v))
            for k, v in axes.items() if k in s.joints}


def axes_of(mp: MachinePlant, q_si: np.ndarray) -> tuple[dict[str, float], dict[str, float]]:
    """(axes in mm / deg in the machine's order, joint values in mm / rad) at Drake ``q``."""
    vals = mp.values(q_si)
    if mp.bracket == "serial":
        vals.update(mp.column_heights(q_si))
    s = mp.spec
    axes = {a: (math.degrees(vals[a]) if s.is_rotary(a) else vals[a]) for a in s.axes}
    return axes, vals


def _angle(u, v) -> float:
    return math.atan2(float(np.linalg.norm(np.cross(u, v))), float(np.clip(u @ v, -1.0, 1.0)))


def residuals(mp: MachinePlant, q_si: np.ndarray, point_mm, direction) -> Residuals:
    """The task's conditions at a configuration, by the plant's forward kinematics."""
    plant, ctx = mp.plant, mp._context
    plant.SetPositions(ctx, q_si)
    X_WW = mp.frame(WORK).CalcPoseInWorld(ctx)
    n_W = X_WW.rotation().matrix() @ np.asarray(direction, float)
    P = np.asarray(point_mm, float)
    X = mp.frame(TOOL).CalcPoseInWorld(ctx)
    tool_pos = float(np.linalg.norm(X.translation() - X_WW.multiply(P * M_PER_MM))) / M_PER_MM
    tool_ang = _angle(X.rotation().matrix()[:, 2], n_W)
    opp_pos = opp_ang = 0.0
    if mp.has_opposed:
        off = mp.spec.opposed.offset_mm
        X = mp.frame(OPPOSED).CalcPoseInWorld(ctx)
        goal = X_WW.multiply((P + off * np.asarray(direction, float)) * M_PER_MM)
        opp_pos = float(np.linalg.norm(X.translation() - goal)) / M_PER_MM
        opp_ang = _angle(X.rotation().matrix()[:, 2], -n_W)
    loop = 0.0
    for name, head in mp.ball_heads.items():      # closed chain: the ball constraints
        p_head = plant.GetBodyByName(head).body_frame().CalcPoseInWorld(ctx).translation()
        p_ball = X_WW.multiply(mp.spec.supports.columns[name].at * M_PER_MM)
        loop = max(loop, float(np.linalg.norm(p_head - p_ball)) / M_PER_MM)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    viol = float(max(0.0, np.max(lo - q_si), np.max(q_si - hi)))
    return Residuals(tool_pos, tool_ang, opp_pos, opp_ang, loop, viol)


def check_target(point, direction) -> tuple[np.ndarray, np.ndarray]:
    """A target point (3,) and unit direction (3,), or :class:`InvalidTargetError`."""
    P = np.asarray(point, dtype=float)
    n = np.asarray(direction, dtype=float)
    if P.shape != (3,) or n.shape != (3,):
        raise InvalidTargetError(f"point and direction must have 3 components, got shapes "
                                 f"{P.shape}, {n.shape}")
    if not (np.all(np.isfinite(P)) and np.all(np.isfinite(n))):
        raise InvalidTargetError("point and direction must be finite")
    norm = float(np.linalg.norm(n))
    if abs(norm - 1.0) > NORM_TOL:
        raise InvalidTargetError(f"the direction must be a unit vector, its length is {norm:.6g}")
    return P, n / norm


def _build_program(mp: MachinePlant, P: np.ndarray, n: np.ndarray, formulation: str):
    """The InverseKinematics program for one target; returns (ik, tolerances override)."""
    ik = InverseKinematics(mp.plant, with_joint_limits=True)
    wf, tf = mp.frame(WORK), mp.frame(TOOL)
    of = mp.frame(OPPOSED) if mp.has_opposed else None
    off = mp.spec.opposed.offset_mm if mp.has_opposed else 0.0
    lever = LEVER_MM * M_PER_MM
    z3 = np.zeros(3)
    behind = [0.0, 0.0, -lever]
    X_WT = target_frame(P, n)
    back = (np.array([0.0, 0.0, -_INF]), np.array([0.0, 0.0, 0.0]))
    P_m, O_m = P * M_PER_MM, (P + off * n) * M_PER_MM
    tol = None
    if formulation == "cost-polish":
        raise DescriptionError("formulation", "'cost-polish' is two programs (see solve_ik)")
    if formulation == "cost":
        ik.AddPositionCost(wf, P_m, tf, z3, np.eye(3))
        ik.AddPositionCost(wf, P_m - lever * n, tf, behind, np.eye(3))
        if of is not None:
            ik.AddPositionCost(wf, O_m, of, z3, np.eye(3))
            ik.AddPositionCost(wf, O_m + lever * n, of, behind, np.eye(3))
    elif formulation in ("points", "points-constraints"):
        ik.AddPositionConstraint(tf, z3, wf, X_WT, z3, z3)
        ik.AddPositionConstraint(tf, behind, wf, X_WT, *back)
        if of is not None:
            X_WO = target_frame(P + off * n, -n)
            if formulation == "points":
                ik.AddPositionCost(wf, O_m, of, z3, np.eye(3))
                ik.AddPositionCost(wf, O_m + lever * n, of, behind, np.eye(3))
            else:   # the opposed conditions as constraints too (redundant rows)
                ik.AddPositionConstraint(of, z3, wf, X_WO, z3, z3)
                ik.AddPositionConstraint(of, behind, wf, X_WO, *back)
    elif formulation in ("points3", "points3-tight"):
        # second points as full 3-row constraints in the work frame
        ik.AddPositionConstraint(tf, z3, wf, P_m, P_m)
        ik.AddPositionConstraint(tf, behind, wf, P_m - lever * n, P_m - lever * n)
        if of is not None:
            ik.AddPositionConstraint(of, z3, wf, O_m, O_m)
            ik.AddPositionConstraint(of, behind, wf, O_m + lever * n, O_m + lever * n)
        tol = {} if formulation == "points3" else None
    elif formulation in ("angle", "angle-tight"):
        ik.AddPositionConstraint(tf, z3, wf, P_m, P_m)
        ik.AddAngleBetweenVectorsConstraint(wf, n, tf, [0.0, 0.0, 1.0], 0.0, 0.0)
        if of is not None:
            ik.AddPositionConstraint(of, z3, wf, O_m, O_m)
            ik.AddAngleBetweenVectorsConstraint(wf, -n, of, [0.0, 0.0, 1.0], 0.0, 0.0)
        tol = {} if formulation == "angle" else None
    else:
        raise DescriptionError("formulation", f"expected one of {FORMULATIONS}, got {formulation!r}")
    return ik, tol


#: the refinement's tolerances (scipy's ftol, xtol, gtol) and evaluations
REFINE_TOL = 1e-15
REFINE_MAX_NFEV = 100


def _task_points(mp: MachinePlant, q_si, P, n) -> np.ndarray:
    """The cost's residual vector (mm, work frame): tool point - P and the point ``LEVER_MM``
    behind it on the tool axis - (P - ``LEVER_MM`` n), by the plant's forward kinematics."""
    p, d = mp.tool_in_work(q_si)
    return np.concatenate([p - P, (p - LEVER_MM * d) - (P - LEVER_MM * n)])


def refine(mp: MachinePlant, q_si, P, n) -> tuple[np.ndarray, str]:
    """A serial plant without an opposed tool, where both SNOPT programs stopped short: scipy's
    bounded trust-region least squares on :func:`_task_points` from SNOPT's answer, the plant's
    limits as bounds (the robot programme's stage 3, ``robot_ik.refine_pose``, for the 5-axis
    plants). Why: a measured tool axis 1 mrad from the last rotary axis leaves that joint's
    effect on the tool ~1e-3 of the others' (conditioning ~1e-3 everywhere), and SNOPT stopped
    at 2e-5 mm on one such machine (random machine 27 of the measured-geometry study); trf on
    the same residuals, Gauss-Newton on a zero residual, ends at ~1e-12 mm. Returns (q, a
    status suffix naming scipy's)."""
    from scipy.optimize import least_squares

    lo, hi = mp.plant.GetPositionLowerLimits(), mp.plant.GetPositionUpperLimits()
    x0 = np.clip(np.asarray(q_si, float), lo, hi)
    res = least_squares(lambda x: _task_points(mp, x, P, n), x0, bounds=(lo, hi), method="trf",
                        ftol=REFINE_TOL, xtol=REFINE_TOL, gtol=REFINE_TOL, max_nfev=REFINE_MAX_NFEV)
    return res.x, f"; refined by scipy trf (status {res.status}, {res.nfev} evaluations)"


def _run(mp: MachinePlant, P, n, formulation, q0, tolerances):
    """One SNOPT solve: (q, result, tolerance override used, seconds)."""
    ik, tol_override = _build_program(mp, P, n, formulation)
    t = time.perf_counter()
    res = _solver().Solve(ik.prog(), q0, _options(tol_override if tol_override is not None else tolerances))
    return res.GetSolution(ik.q()), res, time.perf_counter() - t


def solve_ik(point, direction, machine=None, *, guess: Mapping[str, float] | None = None,
             bracket: str = "serial", formulation: str = "cost-polish",
             tolerances: Mapping[str, float] | None = None, plant: MachinePlant | None = None,
             guess_q: np.ndarray | None = None) -> DrakeSolution:
    """Solve the task for one target with Drake from one initial guess.

    ``point`` (mm) and unit ``direction`` in the work frame. ``guess``: joint values in mm and
    radians keyed by joint (missing ones 0, i.e. the zero pose); ``guess_q`` (Drake's q, SI)
    overrides it. Never raises for an unsolvable target: the result has ``success=False`` and
    a ``reason``.

    ``"cost-polish"`` (the default): the ``"cost"`` program; where SNOPT does not report
    success there or a condition does not hold, the ``"points"`` program started where it
    ended, whose result is taken if SNOPT reports success and every condition holds.
    """
    t0 = time.perf_counter()
    P, n = check_target(point, direction)
    mp = plant or machine_plant(machine, bracket)
    q0 = np.asarray(guess_q, float) if guess_q is not None else mp.positions(dict(guess or {}))
    first = "cost" if formulation == "cost-polish" else formulation
    if first not in FORMULATIONS:
        raise DescriptionError("formulation", f"expected one of {FORMULATIONS + ('cost-polish',)}, "
                               f"got {formulation!r}")
    q, res, dt = _run(mp, P, n, first, q0, tolerances)
    if formulation == "cost-polish" and np.all(np.isfinite(q)) and not (
            res.is_success() and residuals(mp, q, P, n).ok()):
        q2, res2, dt2 = _run(mp, P, n, "points", q, tolerances)
        dt += dt2
        if res2.is_success() and np.all(np.isfinite(q2)) and residuals(mp, q2, P, n).ok():
            q, res = q2, res2
    refined = ""
    if (formulation == "cost-polish" and np.all(np.isfinite(q)) and not mp.has_opposed and not mp.ball_heads
            and not (res.is_success() and residuals(mp, q, P, n).ok())):
        q3, refined = refine(mp, q, P, n)
        if residuals(mp, q3, P, n).ok():
            q = q3
        else:
            refined = ""
    info = res.get_solver_details().info
    status = f"{res.get_solution_result().name} (SNOPT info {info})" + refined
    if not np.all(np.isfinite(q)):
        return DrakeSolution(False, {}, {}, res.get_solver_id().name(), status, None,
                             time.perf_counter() - t0, dt, mp.bracket, "no finite solution")
    axes, vals = axes_of(mp, q)
    r = residuals(mp, q, P, n)
    ok = (bool(res.is_success()) or bool(refined)) and r.ok()
    reason = ""
    if not ok and not res.is_success():
        reason = f"solver: {status}"
    elif not r.ok():
        reason = "conditions not met: " + ", ".join(f"{k}={v:.3g}" for k, v in r.as_dict().items())
    return DrakeSolution(ok, axes, vals, res.get_solver_id().name(), status, r,
                         time.perf_counter() - t0, dt, mp.bracket, reason)
