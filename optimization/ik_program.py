"""Drake ``InverseKinematics`` of the whole machine: the second, independent IK method.

Units: targets and results in mm and degrees/radians like the closed form (``point`` in mm in
the bracket frame, ``normal`` unit); the program itself works in SI inside the plant (see
``optimization.plant``).

The program (``formulation="points"``, the default; measured against the alternatives by
:func:`formulation_study`, see ``drillrivet crosscheck --formulations``):

* Target frame T, fixed to the bracket frame: origin at the rivet point P, z axis along the rivet
  normal n. (A fixed offset of the bracket frame, passed to Drake as ``X_AbarA``; the
  constraints below are therefore expressed in the bracket frame.)
* Lower chain, as constraints: the bucking-bar point at the origin of T (3 rows), and the A2
  centre, the point of the lower tool axis at ``l_T2`` behind the bucking bar, on T's z axis
  (its x and y rows in T; its z row is left free because, with the first point held, it only
  restates the rigid distance ``l_T2`` and its Jacobian vanishes at the solution).
  Those 5 rows fix the 5 unknowns X, Y2, A2 and the bracket's Z, B.
* Upper chain, as a least-squares cost: |tool tip - P|^2 + |A1 centre - (P + l_T1 n)|^2 (the
  A1 centre is the point of the upper tool axis at ``l_T1`` behind the tip; the upper axis is
  -n). These are 6 conditions on 3 unknowns (Y1, Z5, A1), consistent only because the two
  effectors are coaxial; written as equality constraints they make the program degenerate
  and SNOPT often stops with info 41 ("current point cannot be improved"). As a cost with a
  zero minimum they are met to ~1e-12 m, and a solution is accepted only if every condition
  holds afterwards (checked by forward kinematics, not from the solver's report).
* Joint limits from the description (``InverseKinematics(plant, with_joint_limits=True)``),
  and, for the POGO bracket, the plant's ball constraints, which ``InverseKinematics`` adds
  itself.

Solver: SNOPT (``SnoptSolver``, shipped in the pip wheel), chosen explicitly, with major
feasibility and optimality tolerances 1e-12 (``TOLERANCES``). Measured on 200 targets from
perturbed closed-form guesses (``drillrivet crosscheck --formulations``): this formulation
accepted 200/200, worst tool-axis error 5e-12 rad, worst axis difference to the closed form
2e-9 mm/deg, 0.9 ms per SNOPT solve; the same with the upper conditions as constraints 48/200;
three-row second points 55/200 (21/200 at 1e-12); angle-between-vectors constraints 0/200
(median axis error 3e-5 rad at default tolerances, 1e-5 rad at 1e-12, worst 6e-3 rad).
IPOPT is not used: on the POGO program it stops with ``TOO_FEW_DOF`` (more equality rows than
free variables) and on the serial one it accepted 11 of 20 targets at its default tolerance,
at 4.7 ms per solve.

Acceptance (``DrakeSolution.success``): SNOPT reports success, every joint is within its limits
(to ``LIMIT_SLACK``), both tool points are on the rivet point to ``POSITION_TOL_MM`` and both
tool axes are along +-n to ``ANGLE_TOL_RAD``, and the POGO loop closes to ``POSITION_TOL_MM``.

Branches: the solution found depends on the initial guess. :func:`solve_ik` takes a guess
(machine values, e.g. a closed-form branch, perturbed); :func:`solve_branches` runs a seeded
multi-start (the zero pose first, then random poses inside the limits) and returns one
solution per branch found, or says that it found none.

Example
-------
>>> sol = solve_ik([-3009.117, 533.120, 522.966], [-0.0077771, -0.310949, 0.950395])
>>> sol.success, sol.solver, round(sol.axes["X"], 3), round(sol.axes["A2"], 4), sol.branch
(True, 'SNOPT', -199.387, 18.1164, 1)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import SnoptSolver, SolverOptions

from drillrivet.errors import ConvergenceError, DescriptionError, InvalidTargetError
from drillrivet.ik import default_machine, validate_targets
from drillrivet.models.machine import AXES, Machine
from drillrivet.optimization.plant import (BRACKET, BUCKING_BAR, M_PER_MM, TOOL_TIP, MachinePlant, _rpy_z_to,
                                build_plant)

SOLVER_NAME = "SNOPT"
#: SNOPT options used by every program of this module
TOLERANCES = {"Major feasibility tolerance": 1e-12, "Major optimality tolerance": 1e-12}
#: acceptance thresholds (checked by forward kinematics after the solve)
POSITION_TOL_MM = 1e-6
ANGLE_TOL_RAD = 1e-8
LIMIT_SLACK = 1e-9           # SI units (m or rad)
FORMULATIONS = ("points", "points-constraints", "angle", "angle-tight", "points3", "points3-tight")
ROTARY = ("A1", "A2", "B")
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


#: built plants by (machine, bracket); a plant refers to its machine, so the cache is bounded
_PLANTS: dict[tuple[Machine, str], MachinePlant] = {}


def machine_plant(machine: Machine | None = None, bracket: str = "serial") -> MachinePlant:
    """A cached plant of a machine (default: seed 000's) with the given bracket model."""
    machine = machine or default_machine()
    key = (machine, bracket)           # a Machine is hashed by identity
    if key not in _PLANTS:
        if len(_PLANTS) > 16:
            _PLANTS.clear()
        _PLANTS[key] = build_plant(machine, bracket)
    return _PLANTS[key]


def target_frame(point_mm, normal) -> RigidTransform:
    """X_BracketT: T at the rivet point (SI) with its z axis along the normal."""
    R = RollPitchYaw(_rpy_z_to(np.asarray(normal, float))).ToRotationMatrix()
    return RigidTransform(R, np.asarray(point_mm, float) * M_PER_MM)


@dataclass(frozen=True)
class Residuals:
    """How well a configuration meets the IK conditions (mm, rad), by forward kinematics."""

    lower_position_mm: float
    lower_angle_rad: float
    upper_position_mm: float
    upper_angle_rad: float
    loop_mm: float            # POGO loop closure (0 for the serial bracket)
    limits: float             # worst limit violation (SI), 0 inside

    def ok(self, pos_tol=POSITION_TOL_MM, ang_tol=ANGLE_TOL_RAD) -> bool:
        return (max(self.lower_position_mm, self.upper_position_mm, self.loop_mm) <= pos_tol
                and max(self.lower_angle_rad, self.upper_angle_rad) <= ang_tol
                and self.limits <= LIMIT_SLACK)

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


@dataclass(frozen=True)
class DrakeSolution:
    """One Drake IK solve. ``axes`` in mm / degrees (the closed form's AXES), ``q`` mm / rad."""

    success: bool
    axes: dict[str, float]
    q: dict[str, float]
    branch: int               # +1 principal (cos A2 > 0), -1 second root, 0 if unsolved
    solver: str
    status: str
    residuals: Residuals | None
    time_s: float             # program build + solve + check
    solve_time_s: float       # SNOPT alone
    bracket: str
    reason: str = ""


def branch_of(A2_rad: float) -> int:
    """The closed form's branch a solution belongs to: +1 if cos A2 > 0 (principal), else -1."""
    return 1 if math.cos(A2_rad) > 0 else -1


def _axes_from(mp: MachinePlant, q_si: np.ndarray) -> tuple[dict[str, float], dict[str, float]]:
    vals = mp.values(q_si)
    if mp.bracket == "serial":
        for name, h in mp.column_heights(q_si).items():
            vals[name] = h
    axes = {a: (math.degrees(vals[a]) if a in ROTARY else vals[a]) for a in AXES}
    return axes, vals


def residuals(mp: MachinePlant, q_si: np.ndarray, point_mm, normal) -> Residuals:
    """The IK conditions at a configuration, by the plant's forward kinematics."""
    plant = mp.plant
    ctx = mp._context
    plant.SetPositions(ctx, q_si)
    X_WB = mp.frame(BRACKET).CalcPoseInWorld(ctx)
    P_W = X_WB.multiply(np.asarray(point_mm, float) * M_PER_MM)
    n_W = X_WB.rotation().matrix() @ np.asarray(normal, float)
    out = {}
    for key, fname, sign in (("lower", BUCKING_BAR, 1.0), ("upper", TOOL_TIP, -1.0)):
        X = mp.frame(fname).CalcPoseInWorld(ctx)
        out[f"{key}_position_mm"] = float(np.linalg.norm(X.translation() - P_W)) / M_PER_MM
        c = float(np.clip(X.rotation().matrix()[:, 2] @ (sign * n_W), -1.0, 1.0))
        s = float(np.linalg.norm(np.cross(X.rotation().matrix()[:, 2], sign * n_W)))
        out[f"{key}_angle_rad"] = math.atan2(s, c)
    loop = 0.0
    for name, head in mp.ball_heads.items():      # POGO: the ball constraints of the loop
        p_head = plant.GetBodyByName(head).body_frame().CalcPoseInWorld(ctx).translation()
        p_ball = X_WB.multiply(mp.machine.columns[name].at * M_PER_MM)
        loop = max(loop, float(np.linalg.norm(p_head - p_ball)) / M_PER_MM)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    viol = float(max(0.0, np.max(lo - q_si), np.max(q_si - hi)))
    return Residuals(out["lower_position_mm"], out["lower_angle_rad"], out["upper_position_mm"],
                     out["upper_angle_rad"], loop, viol)


def _check_target(point, normal) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(point, dtype=float)
    O = np.asarray(normal, dtype=float)
    if P.shape != (3,) or O.shape != (3,):
        raise InvalidTargetError(f"point and normal must have 3 components, got shapes {P.shape}, {O.shape}")
    On = validate_targets(P[None], O[None])[0]
    return P, On


def _build_program(mp: MachinePlant, P: np.ndarray, n: np.ndarray, formulation: str):
    """The InverseKinematics program for one target; returns (ik, tolerances override)."""
    m = mp.machine
    ik = InverseKinematics(mp.plant, with_joint_limits=True)
    br, bb, tt = mp.frame(BRACKET), mp.frame(BUCKING_BAR), mp.frame(TOOL_TIP)
    l_lo, l_up = m.lengths["l_T2"] * M_PER_MM, m.lengths["l_T1"] * M_PER_MM
    z3 = np.zeros(3)
    X_BT = target_frame(P, n)
    free_z = (np.array([0.0, 0.0, -_INF]), np.array([0.0, 0.0, _INF]))
    tol = None
    if formulation in ("points", "points-constraints"):
        ik.AddPositionConstraint(bb, z3, br, X_BT, z3, z3)
        ik.AddPositionConstraint(bb, [0.0, 0.0, -l_lo], br, X_BT, *free_z)
        if formulation == "points":
            P_m, n_ = P * M_PER_MM, np.asarray(n)
            ik.AddPositionCost(br, P_m, tt, z3, np.eye(3))
            ik.AddPositionCost(br, P_m + l_up * n_, tt, [0.0, 0.0, -l_up], np.eye(3))
        else:   # the upper conditions as constraints too (redundant rows)
            ik.AddPositionConstraint(tt, z3, br, X_BT, z3, z3)
            ik.AddPositionConstraint(tt, [0.0, 0.0, -l_up], br, X_BT, *free_z)
    elif formulation in ("points3", "points3-tight"):
        # second points as full 3-row constraints in the bracket frame
        P_m = P * M_PER_MM
        ik.AddPositionConstraint(bb, z3, br, P_m, P_m)
        ik.AddPositionConstraint(bb, [0.0, 0.0, -l_lo], br, P_m - l_lo * n, P_m - l_lo * n)
        ik.AddPositionConstraint(tt, z3, br, P_m, P_m)
        ik.AddPositionConstraint(tt, [0.0, 0.0, -l_up], br, P_m + l_up * n, P_m + l_up * n)
        tol = {} if formulation == "points3" else None
    elif formulation in ("angle", "angle-tight"):
        P_m = P * M_PER_MM
        ik.AddPositionConstraint(bb, z3, br, P_m, P_m)
        ik.AddPositionConstraint(tt, z3, br, P_m, P_m)
        ik.AddAngleBetweenVectorsConstraint(br, n, bb, [0.0, 0.0, 1.0], 0.0, 0.0)
        ik.AddAngleBetweenVectorsConstraint(br, -n, tt, [0.0, 0.0, 1.0], 0.0, 0.0)
        tol = {} if formulation == "angle" else None
    else:
        raise DescriptionError("formulation", f"expected one of {FORMULATIONS}, got {formulation!r}")
    return ik, tol


def solve_ik(point, normal, machine: Machine | None = None, guess: Mapping[str, float] | None = None,
             bracket: str = "serial", formulation: str = "points",
             tolerances: Mapping[str, float] | None = None, plant: MachinePlant | None = None,
             guess_q: np.ndarray | None = None) -> DrakeSolution:
    """Solve the IK of one target with Drake from one initial guess.

    ``point`` (mm) and ``normal`` in the bracket frame. ``guess``: machine values in mm and
    radians keyed by joint (X, Y1, Y2, Z5, A1, A2, Z, B; missing ones 0, i.e. the zero pose);
    ``guess_q`` (Drake's q, SI) overrides it. Never raises for an unsolvable target: the result
    has ``success=False`` and a ``reason``.
    """
    t0 = time.perf_counter()
    P, n = _check_target(point, normal)
    mp = plant or machine_plant(machine, bracket)
    ik, tol_override = _build_program(mp, P, n, formulation)
    q0 = np.asarray(guess_q, float) if guess_q is not None else mp.positions(dict(guess or {}))
    t1 = time.perf_counter()
    res = _solver().Solve(ik.prog(), q0, _options(tol_override if tol_override is not None else tolerances))
    t2 = time.perf_counter()
    q = res.GetSolution(ik.q())
    info = res.get_solver_details().info
    status = f"{res.get_solution_result().name} (SNOPT info {info})"
    if not np.all(np.isfinite(q)):
        return DrakeSolution(False, {}, {}, 0, res.get_solver_id().name(), status, None,
                             time.perf_counter() - t0, t2 - t1, mp.bracket, "no finite solution")
    axes, vals = _axes_from(mp, q)
    r = residuals(mp, q, P, n)
    ok = bool(res.is_success()) and r.ok()
    reason = ""
    if not res.is_success():
        reason = f"solver: {status}"
    elif not r.ok():
        reason = "conditions not met: " + ", ".join(f"{k}={v:.3g}" for k, v in r.as_dict().items())
    return DrakeSolution(ok, axes, vals, branch_of(vals["A2"]), res.get_solver_id().name(), status, r,
                         time.perf_counter() - t0, t2 - t1, mp.bracket, reason)


def guess_from_axes(axes_or_q: Mapping[str, float], degrees: bool = False) -> dict[str, float]:
    """Machine values (mm, rad) of the joints from a closed-form ``Solution.q`` (or ``.axes``
    with ``degrees=True``)."""
    out = {}
    for k in ("X", "Y1", "Y2", "Z5", "A1", "A2", "Z", "B"):
        if k in axes_or_q:
            v = float(axes_or_q[k])
            out[k] = math.radians(v) if degrees and k in ROTARY else v
    return out


def perturbed_q(mp: MachinePlant, values: Mapping[str, float], rng: np.random.Generator,
                linear_mm: float, rotary_deg: float) -> np.ndarray:
    """Drake q of ``values`` (mm, rad) with every coordinate moved by a uniform random amount
    (+-``linear_mm`` on prismatic joints, +-``rotary_deg`` on revolute ones), clipped to the
    limits."""
    q = mp.positions(values)
    plant = mp.plant
    for name in mp.joint_names:
        j = plant.GetJointByName(name)
        i = j.position_start()
        is_rev = j.type_name() == "revolute"
        amp = math.radians(rotary_deg) if is_rev else linear_mm * M_PER_MM
        q[i] += rng.uniform(-amp, amp)
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    return np.clip(q, lo, hi)


def random_q(mp: MachinePlant, rng: np.random.Generator) -> np.ndarray:
    """A random Drake q inside the joint limits (revolute joints also within +-pi; passive,
    unlimited joints at 0)."""
    plant = mp.plant
    q = np.zeros(plant.num_positions())
    lo, hi = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    for name in mp.joint_names:
        j = plant.GetJointByName(name)
        i = j.position_start()
        a, b = lo[i], hi[i]
        if j.type_name() == "revolute":
            a, b = max(a, -math.pi), min(b, math.pi)
        if math.isfinite(a) and math.isfinite(b):
            q[i] = rng.uniform(a, b)
    return q


@dataclass(frozen=True)
class BranchSearch:
    """The solutions a multi-start found, one per branch (+1, -1), and every attempt."""

    found: dict[int, DrakeSolution]
    attempts: list[DrakeSolution] = field(repr=False)

    @property
    def none_found(self) -> bool:
        return not self.found

    @property
    def message(self) -> str:
        if self.none_found:
            reasons = sorted({a.reason.split(":")[0] for a in self.attempts})
            return (f"Drake found no solution in {len(self.attempts)} starts "
                    f"({'; '.join(reasons)})")
        return ", ".join(f"branch {b:+d}" for b in sorted(self.found, reverse=True)) + \
            f" found in {len(self.attempts)} starts"


def solve_branches(point, normal, machine: Machine | None = None, starts: int = 8, seed: int = 0,
                   bracket: str = "serial", guesses: Sequence[Mapping[str, float]] = (),
                   plant: MachinePlant | None = None) -> BranchSearch:
    """Multi-start Drake IK: each guess in ``guesses`` (mm, rad), then the zero pose, then
    random poses inside the limits (``numpy.random.default_rng(seed)``), ``starts`` in all
    besides ``guesses``. Keeps the first accepted solution of each branch."""
    mp = plant or machine_plant(machine, bracket)
    rng = np.random.default_rng(seed)
    found: dict[int, DrakeSolution] = {}
    attempts: list[DrakeSolution] = []
    q_starts = [mp.positions(dict(g)) for g in guesses]
    q_starts += [mp.positions({})] + [random_q(mp, rng) for _ in range(max(0, starts - 1))]
    for q0 in q_starts:
        sol = solve_ik(point, normal, plant=mp, guess_q=q0)
        attempts.append(sol)
        if sol.success and sol.branch not in found:
            found[sol.branch] = sol
    return BranchSearch(found, attempts)


# -- the POGO closed chain on its own --------------------------------------------------------

@dataclass(frozen=True)
class PogoState:
    """The POGO bracket: column heights (mm), slides (mm), bracket Z (mm) and B (rad)."""

    heights: dict[str, float]
    slides: dict[str, float]
    Z: float
    B: float
    rms_mm: float             # rms of (height - requested) for pogo_from_heights, else 0
    q: np.ndarray
    solver_status: str


def _pogo_solve(mp: MachinePlant, ik: InverseKinematics, q0: np.ndarray) -> tuple[np.ndarray, str]:
    res = _solver().Solve(ik.prog(), q0, _options(None))
    q = res.GetSolution(ik.q())
    status = f"{res.get_solution_result().name} (SNOPT info {res.get_solver_details().info})"
    if not res.is_success() or not np.all(np.isfinite(q)):
        raise ConvergenceError(f"POGO closed chain: SNOPT did not converge: {status}")
    return q, status


def _pogo_state(mp: MachinePlant, q: np.ndarray, heights_req=None, status="") -> PogoState:
    vals = mp.values(q)
    m = mp.machine
    heights = {c: vals[c] for c in m.columns}
    slides = {c: vals[f"{c}_slide"] for c in m.columns if f"{c}_slide" in vals}
    rms = 0.0
    if heights_req is not None:
        rms = float(np.sqrt(np.mean([(heights[c] - heights_req[c]) ** 2 for c in heights_req])))
    return PogoState(heights, slides, vals["Z"], vals["B"], rms, q, status)


def pogo_from_heights(heights: Mapping[str, float], machine: Machine | None = None) -> PogoState:
    """Drive the POGO columns to ``heights`` (mm) and let the closed chain place the bracket.

    The loop (ball constraints) is imposed exactly; the heights are met in the least-squares
    sense (cost sum (Z_i - h_i)^2), so heights a rigid bracket cannot take give ``rms_mm`` > 0
    instead of a failure. Consistent heights (Z1 = Z2, Z3 = Z4 for this layout) are met exactly.
    """
    mp = machine_plant(machine, "pogo")
    m = mp.machine
    missing = [c for c in m.columns if c not in heights]
    if missing:
        raise InvalidTargetError(f"heights missing for columns {missing}")
    ik = InverseKinematics(mp.plant, with_joint_limits=False)
    q = ik.q()
    for c in m.columns:
        i = mp.plant.GetJointByName(c).position_start()
        h = float(heights[c]) * M_PER_MM
        ik.prog().AddQuadraticErrorCost(np.eye(1), [h], [q[i]])
    # initial guess: the bracket hinge from the mean lever of the columns off the B axis
    q0 = mp.positions({c: float(heights[c]) for c in m.columns} | {"B": 0.0})
    qs, status = _pogo_solve(mp, ik, q0)
    return _pogo_state(mp, qs, {c: float(heights[c]) for c in m.columns}, status)


def pogo_from_bracket(Z: float, B: float, machine: Machine | None = None) -> PogoState:
    """Column heights that hold the bracket at (Z mm, B rad), by the closed chain: the bracket
    frame's origin and two further bracket points (along its x and y, at ``l12`` and ``l23``)
    are pulled to their places of the serial bracket (Z then B) by a least-squares cost; the
    loop closure is imposed exactly. Heights are read from the column joints."""
    mp = machine_plant(machine, "pogo")
    m = mp.machine
    ik = InverseKinematics(mp.plant, with_joint_limits=False)
    X_WB = mp.bracket_pose(Z, B)
    br = mp.frame(BRACKET)
    W = mp.plant.world_frame()
    for p in (np.zeros(3), np.array([m.lengths["l12"], 0.0, 0.0]), np.array([0.0, m.lengths["l23"], 0.0])):
        p_m = p * M_PER_MM
        ik.AddPositionCost(W, X_WB.multiply(p_m), br, p_m, np.eye(3))
    qs, status = _pogo_solve(mp, ik, mp.positions({}))
    return _pogo_state(mp, qs, None, status)


# -- formulation study -----------------------------------------------------------------------

def formulation_study(targets: Sequence[tuple[np.ndarray, np.ndarray, Mapping[str, float]]],
                      seed: int = 0, linear_mm: float = 50.0, rotary_deg: float = 5.0,
                      machine: Machine | None = None) -> dict[str, dict]:
    """Each formulation on the same targets from the same perturbed closed-form guesses.

    ``targets``: (point, normal, closed-form q in mm/rad). Returns per formulation the number
    of accepted solves, the worst tool-axis error (rad) and position error (mm) of the
    solver's answer, the worst axis difference to the closed form (mm/deg, over all solves,
    accepted or not) and the median solve time.
    """
    mp = machine_plant(machine, "serial")
    out = {}
    for form in FORMULATIONS:
        rng = np.random.default_rng(seed)
        ok, ang, pos, diff, times = 0, [], [], [], []
        for P, n, q_cf in targets:
            q0 = perturbed_q(mp, guess_from_axes(q_cf), rng, linear_mm, rotary_deg)
            s = solve_ik(P, n, plant=mp, guess_q=q0, formulation=form)
            times.append(s.solve_time_s)
            if s.residuals is None:
                continue
            ok += s.success
            ang.append(max(s.residuals.lower_angle_rad, s.residuals.upper_angle_rad))
            pos.append(max(s.residuals.lower_position_mm, s.residuals.upper_position_mm))
            diff.append(max(abs(_wrap_deg(s.axes[a] - math.degrees(q_cf[a]))) if a in ROTARY
                            else abs(s.axes[a] - q_cf[a]) for a in AXES))
        out[form] = {"accepted": ok, "solves": len(targets),
                     "max_axis_error_rad": float(max(ang)) if ang else float("nan"),
                     "median_axis_error_rad": float(np.median(ang)) if ang else float("nan"),
                     "max_position_error_mm": float(max(pos)) if pos else float("nan"),
                     "max_abs_diff": float(max(diff)) if diff else float("nan"),
                     "median_solve_time_s": float(np.median(times))}
    return out


def _wrap_deg(d: float) -> float:
    return (d + 180.0) % 360.0 - 180.0
