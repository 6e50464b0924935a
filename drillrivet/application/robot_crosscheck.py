"""The closed form of a six-axis robot against Drake's InverseKinematics (application layer).

The robot counterpart of :mod:`drillrivet.application.crosscheck` (the machines'): seeded random
poses of the robot (joints drawn inside ``SHRINK`` of each range about its centre, the pose by
the Drake plant's forward kinematics, :mod:`drillrivet.optimization.robot_ik`), solved by the
closed form (every branch, ``drillrivet.solve_pose``) and by Drake from each feasible branch
perturbed and from the zero pose; every Drake solution is matched to a feasible closed-form
branch modulo 2 pi (:func:`robot_crosscheck`, :class:`RobotCrosscheckReport`).

The match tolerance (:func:`match_tolerance_deg`) is ``ROBOT_TOL_DEG`` or, where the pose is
ill-conditioned, what the residuals determine: two joint vectors q_a, q_b whose nine pose
residuals (``robot_ik.pose_residual_vector``, mm) are r_a and r_b are, to first order, at most
``|r_a - r_b| / sigma_min <= (|r_a| + |r_b|) / sigma_min`` rad apart, sigma_min the smallest
singular value of the residuals' Jacobian (``robot_ik.pose_sigma_min``, mm/rad; it tends to 0 at
a singular pose). So a joint difference within ``MATCH_SAFETY`` times that is the same solution
to the accuracy both are computed to, and one beyond it is not: the tolerance tells a numerical
error from a different solution (a branch the closed form would have missed); whether q is a
solution of the pose at all is the acceptance's question (``robot_ik.POSITION_TOL_MM``,
``ANGLE_TOL_RAD``), asked first. The generating joints are matched to the closed form's branches
the same way.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from drillrivet.application.crosscheck import SHRINK
from drillrivet.foundation.errors import DrillrivetError

__all__ = ["ROBOT_TOL_DEG", "MATCH_SAFETY", "ROBOT_MULTISTART", "ROBOT_PERTURB_DEG", "RobotCrosscheckReport",
           "RobotSample", "robot_samples", "match_tolerance_deg", "match_branch", "robot_crosscheck"]

#: robots: a Drake solution equals a closed-form branch if every joint agrees to this (degrees,
#: modulo 360: a winding is the same joint position) or to the conditioned tolerance of the
#: module, whichever is larger. Why 1e-6: the machines' tolerance (``crosscheck.TOL_DEG``). It was
#: 1e-5 while SNOPT's answers stopped up to 6e-6 mm short near a singular UR5 pose (joints up to
#: 8e-3 degrees off); with ``robot_ik``'s stage 3 the residuals are ~1e-13 mm and the largest
#: difference measured over 1000 poses per shipped robot (seed 0) is 1.6e-10 degrees (UR5),
#: 8.2e-11 (KR Quantec), 4.7e-11 (IRB 6640); a pose conditioned worse than that is what the
#: derived term is for
ROBOT_TOL_DEG = 1e-6
#: the factor on the first-order bound (|r_a| + |r_b|) / sigma_min of the match tolerance. Why 2:
#: the bound is linear; along the near-null direction of a near-singular pose the residual is
#: curved, and 2 covers second-order terms up to the size of the first-order one. Measured on the
#: six SNOPT answers (stage 3 off) that failed the UR5 cross-check (seed 0, poses 276, 745, 795,
#: 875): their distance to the branch is 0.69-0.76 of the first-order bound
MATCH_SAFETY = 2.0
#: robots: starts from the zero pose and then random poses before a zero-start solve fails
ROBOT_MULTISTART = 32
#: robots: every joint of a closed-form branch perturbed by up to this (degrees) for Drake's guess
ROBOT_PERTURB_DEG = 3.0


@dataclass
class RobotCrosscheckReport:
    """Drake's InverseKinematics against the closed form of a robot, per solve.

    A *failure*: a Drake solve (from a perturbed feasible branch, or from the zero pose with
    restarts) that Drake does not accept; an accepted Drake solution that equals no feasible
    closed-form branch (modulo 2 pi, within :func:`match_tolerance_deg`); a pose whose generating
    joints are not among the closed form's feasible branches (the same tolerance).
    ``max_tolerance_deg`` is the largest tolerance a matched solution was given and
    ``conditioned`` counts the matches whose tolerance exceeded ``ROBOT_TOL_DEG``."""

    robot: str
    samples: int
    seed: int
    solves: int = 0
    failures: int = 0
    failure_reasons: list[str] = field(default_factory=list)
    from_branch: int = 0
    from_zero: int = 0
    restarted: int = 0
    generating_missed: int = 0
    max_abs_diff_deg: float = 0.0
    max_tolerance_deg: float = 0.0
    conditioned: int = 0
    beyond_1e6_deg: int = 0
    branches_exercised: dict[str, int] = field(default_factory=dict)
    drake_times_s: list[float] = field(default_factory=list)
    closed_form_times_s: list[float] = field(default_factory=list)

    def fail(self, reason: str) -> None:
        self.failures += 1
        if len(self.failure_reasons) < 5:
            self.failure_reasons.append(reason)

    @property
    def ok(self) -> bool:
        return self.failures == 0 and self.solves > 0

    def as_dict(self) -> dict:
        from drillrivet.optimization import robot_ik as rik

        return {"robot": self.robot, "samples": self.samples, "seed": self.seed, "solves": self.solves,
                "from_branch": self.from_branch, "from_zero": self.from_zero, "restarted": self.restarted,
                "failures": self.failures, "failure_reasons": self.failure_reasons,
                "generating_missed": self.generating_missed, "max_abs_diff_deg": self.max_abs_diff_deg,
                "matched_beyond_1e-6_deg": self.beyond_1e6_deg, "zero_start_max_starts": ROBOT_MULTISTART,
                "tolerance_deg": ROBOT_TOL_DEG, "match_safety": MATCH_SAFETY,
                "max_tolerance_deg": self.max_tolerance_deg, "conditioned_matches": self.conditioned,
                "perturbation_deg": ROBOT_PERTURB_DEG,
                "acceptance": {"position_mm": rik.POSITION_TOL_MM, "angle_rad": rik.ANGLE_TOL_RAD},
                "branches_exercised": dict(sorted(self.branches_exercised.items())),
                "median_time_s": {
                    "closed_form": float(np.median(self.closed_form_times_s)) if self.closed_form_times_s else None,
                    "drake": float(np.median(self.drake_times_s)) if self.drake_times_s else None},
                "ok": self.ok}


def _wrapped_deg(a: np.ndarray, b: np.ndarray) -> float:
    d = (np.degrees(np.asarray(a, float) - np.asarray(b, float)) + 180.0) % 360.0 - 180.0
    return float(np.abs(d).max())


def match_tolerance_deg(rp, q_a, q_b, R_WT, p_WT_mm) -> float:
    """Degrees: the largest joint difference at which q_a and q_b (rad) count as one solution of
    the pose, ``max(ROBOT_TOL_DEG, MATCH_SAFETY (|r_a| + |r_b|) / sigma_min)`` (the module), the
    residuals and sigma_min by the Drake plant's kinematics (sigma_min at q_b)."""
    from drillrivet.optimization import robot_ik as rik

    r = sum(float(np.linalg.norm(rik.pose_residual_vector(rp, q, R_WT, p_WT_mm))) for q in (q_a, q_b))
    s = rik.pose_sigma_min(rp, q_b)
    derived = np.degrees(MATCH_SAFETY * r / s) if s > 0 else np.inf
    return float(max(ROBOT_TOL_DEG, derived))


def match_branch(rp, q, branches: dict, R_WT, p_WT_mm) -> tuple[object, float, float]:
    """(branch, difference deg, tolerance deg): the feasible branch (``{label: q rad}``) nearest
    to q (rad; largest joint difference modulo 360), and whether it matches is ``difference <=
    tolerance`` (:func:`match_tolerance_deg`). (None, inf, tolerance floor) without branches."""
    if not branches:
        return None, float("inf"), ROBOT_TOL_DEG
    diffs = {b: _wrapped_deg(q, qb) for b, qb in branches.items()}
    b = min(diffs, key=diffs.get)
    return b, diffs[b], match_tolerance_deg(rp, q, branches[b], R_WT, p_WT_mm)


@dataclass(frozen=True)
class RobotSample:
    """One pose of the cross-check: its index, the generating joints (rad), the pose (R_WT,
    p_WT mm), the closed form's feasible branches ``{label: q rad}`` (None and ``error`` if it
    found none) and Drake's guess from each of them (perturbed)."""

    i: int
    q_gen: np.ndarray
    R: np.ndarray
    p: np.ndarray
    branches: dict | None
    guesses: dict
    closed_form_time_s: float
    error: str = ""


def robot_samples(samples: int, seed: int, robot, rp):
    """The seeded poses of :func:`robot_crosscheck`, one :class:`RobotSample` each, in order
    (the closed form solved, Drake's guesses drawn; no Drake solve): pose i of a seed is the same
    here and in the cross-check, so a pose it reports can be regenerated from the seed."""
    from drillrivet.application.api import solve_pose
    from drillrivet.optimization import robot_ik as rik

    rng = np.random.default_rng([seed, 3])
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    mid, half = (lo + hi) / 2, SHRINK * (hi - lo) / 2
    for i in range(samples):
        q_gen = rng.uniform(mid - half, mid + half)
        R, p = rp.tool_pose(q_gen)
        t0 = time.perf_counter()
        try:
            sol = solve_pose(R, p, robot)
        except DrillrivetError as exc:
            yield RobotSample(i, q_gen, R, p, None, {}, time.perf_counter() - t0, str(exc))
            continue
        dt = time.perf_counter() - t0
        qs = {b.branch: np.array(list(b.q.values())) for b in sol.branches if b.feasible}
        guesses = {b: rik.perturbed(rp, q, rng, ROBOT_PERTURB_DEG) for b, q in qs.items()}
        yield RobotSample(i, q_gen, R, p, qs, guesses, dt)


def robot_crosscheck(samples: int = 100, seed: int = 0, robot=None, *, zero_start: bool = True,
                     progress=None) -> RobotCrosscheckReport:
    """Seeded random poses of a robot (:func:`robot_samples`: joints drawn inside ``SHRINK`` of
    each range about its centre, the pose by the Drake plant's forward kinematics), solved by
    the closed form (every branch) and by Drake from each feasible branch perturbed by
    ``ROBOT_PERTURB_DEG`` and from the zero pose (restarted from random poses, at most
    ``ROBOT_MULTISTART`` starts); every Drake solution is matched to a feasible closed-form
    branch (:func:`match_branch`)."""
    from drillrivet.application.api import resolve_robot
    from drillrivet.optimization import robot_ik as rik

    robot = resolve_robot(robot)
    rp = rik.robot_plant(robot)
    rep = RobotCrosscheckReport(robot.name, samples, seed)
    it = robot_samples(samples, seed, robot, rp)
    if progress is not None:        # over the range: the bar knows the total
        it = (smp for _, smp in zip(progress(range(samples)), it))
    for smp in it:
        i, R, p, qs = smp.i, smp.R, smp.p, smp.branches
        rep.closed_form_times_s.append(smp.closed_form_time_s)
        if qs is None:
            rep.generating_missed += 1
            rep.fail(f"pose {i}: the closed form finds no feasible branch: {smp.error}")
            continue
        b, d, tol = match_branch(rp, smp.q_gen, qs, R, p)
        if b is None or d > tol:
            rep.generating_missed += 1
            rep.fail(f"pose {i}: the generating joints are not among the feasible branches")

        def record(ds, what):
            rep.solves += 1
            rep.drake_times_s.append(ds.time_s)
            if not ds.success:
                rep.fail(f"pose {i}, {what}: Drake: {ds.reason}")
                return
            b, d, tol = match_branch(rp, ds.q, qs, R, p)
            if b is None or d > tol:
                rep.fail(f"pose {i}, {what}: Drake's solution {np.degrees(ds.q).round(6).tolist()} deg "
                         f"equals no feasible closed-form branch (nearest {d:.3g} deg, tolerance {tol:.3g} deg)")
                return
            rep.max_abs_diff_deg = max(rep.max_abs_diff_deg, d)
            rep.max_tolerance_deg = max(rep.max_tolerance_deg, tol)
            rep.conditioned += tol > ROBOT_TOL_DEG
            rep.beyond_1e6_deg += d > 1e-6
            rep.branches_exercised[str(b)] = rep.branches_exercised.get(str(b), 0) + 1

        for b, g in smp.guesses.items():
            rep.from_branch += 1
            record(rik.solve_pose_ik(rp, R, p, guess=g), f"from branch {b} perturbed")
        if zero_start:
            rep.from_zero += 1
            ds = rik.solve_pose_ik(rp, R, p)
            if not ds.success:
                rep.restarted += 1
                r_rng = np.random.default_rng([seed, 4, i])
                for _ in range(ROBOT_MULTISTART - 1):
                    ds = rik.solve_pose_ik(rp, R, p, guess=rik.random_q(rp, r_rng))
                    if ds.success:
                        break
            record(ds, "from the zero pose (with restarts)")
    return rep
