"""The closed form of a six-axis robot against Drake's InverseKinematics (application layer).

The robot counterpart of :mod:`drillrivet.application.crosscheck` (the machines'): seeded random
poses of the robot (joints drawn inside ``SHRINK`` of each range about its centre, the pose by
the Drake plant's forward kinematics, :mod:`drillrivet.optimization.robot_ik`), solved by the
closed form (every branch, ``drillrivet.solve_pose``) and by Drake from each feasible branch
perturbed and from the zero pose; every Drake solution is matched to a feasible closed-form
branch modulo 2 pi (:func:`robot_crosscheck`, :class:`RobotCrosscheckReport`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from drillrivet.application.crosscheck import SHRINK
from drillrivet.foundation.errors import DrillrivetError

__all__ = ["ROBOT_TOL_DEG", "ROBOT_MULTISTART", "ROBOT_PERTURB_DEG", "RobotCrosscheckReport",
           "robot_crosscheck"]

#: robots: a Drake solution equals a closed-form branch if every joint agrees to this (degrees,
#: modulo 360: a winding is the same joint position). Not 1e-6 as for the machines: Drake accepts
#: a pose at 1e-8 rad, and near a singular pose of a UR5 that is a few 1e-6 degrees in the joints
#: (measured: 3 of 977 solves between 1.4e-6 and 2.4e-6 degrees, the closed form's own residual
#: ~1e-12); the report counts the solutions beyond 1e-6 degrees
ROBOT_TOL_DEG = 1e-5
#: robots: starts from the zero pose and then random poses before a zero-start solve fails
ROBOT_MULTISTART = 32
#: robots: every joint of a closed-form branch perturbed by up to this (degrees) for Drake's guess
ROBOT_PERTURB_DEG = 3.0


@dataclass
class RobotCrosscheckReport:
    """Drake's InverseKinematics against the closed form of a robot, per solve.

    A *failure*: a Drake solve (from a perturbed feasible branch, or from the zero pose with
    restarts) that Drake does not accept; an accepted Drake solution that equals no feasible
    closed-form branch (modulo 2 pi, within ``ROBOT_TOL_DEG``); a pose whose generating joints
    are not among the closed form's feasible branches."""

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
                "tolerance_deg": ROBOT_TOL_DEG, "perturbation_deg": ROBOT_PERTURB_DEG,
                "acceptance": {"position_mm": rik.POSITION_TOL_MM, "angle_rad": rik.ANGLE_TOL_RAD},
                "branches_exercised": dict(sorted(self.branches_exercised.items())),
                "median_time_s": {
                    "closed_form": float(np.median(self.closed_form_times_s)) if self.closed_form_times_s else None,
                    "drake": float(np.median(self.drake_times_s)) if self.drake_times_s else None},
                "ok": self.ok}


def _wrapped_deg(a: np.ndarray, b: np.ndarray) -> float:
    d = (np.degrees(np.asarray(a, float) - np.asarray(b, float)) + 180.0) % 360.0 - 180.0
    return float(np.abs(d).max())


def robot_crosscheck(samples: int = 100, seed: int = 0, robot=None, *, zero_start: bool = True,
                     progress=None) -> RobotCrosscheckReport:
    """Seeded random poses of a robot (joints drawn inside ``SHRINK`` of each range about its
    centre, the pose by the Drake plant's forward kinematics), solved by the closed form
    (every branch) and by Drake from each feasible branch perturbed by ``ROBOT_PERTURB_DEG``
    and from the zero pose (restarted from random poses, at most ``ROBOT_MULTISTART`` starts);
    every Drake solution is matched to a feasible closed-form branch."""
    from drillrivet.application.api import resolve_robot, solve_pose
    from drillrivet.optimization import robot_ik as rik

    robot = resolve_robot(robot)
    rp = rik.robot_plant(robot)
    rep = RobotCrosscheckReport(robot.name, samples, seed)
    rng = np.random.default_rng([seed, 3])
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    mid, half = (lo + hi) / 2, SHRINK * (hi - lo) / 2
    it = range(samples)
    if progress is not None:
        it = progress(it)
    for i in it:
        q_gen = rng.uniform(mid - half, mid + half)
        R, p = rp.tool_pose(q_gen)
        t0 = time.perf_counter()
        try:
            sol = solve_pose(R, p, robot)
        except DrillrivetError as exc:
            rep.closed_form_times_s.append(time.perf_counter() - t0)
            rep.generating_missed += 1
            rep.fail(f"pose {i}: the closed form finds no feasible branch: {exc}")
            continue
        rep.closed_form_times_s.append(time.perf_counter() - t0)
        feas = [b for b in sol.branches if b.feasible]
        qs = {b.branch: np.array(list(b.q.values())) for b in feas}
        if not any(_wrapped_deg(q, q_gen) <= ROBOT_TOL_DEG for q in qs.values()):
            rep.generating_missed += 1
            rep.fail(f"pose {i}: the generating joints are not among the feasible branches")

        def record(ds, what):
            rep.solves += 1
            rep.drake_times_s.append(ds.time_s)
            if not ds.success:
                rep.fail(f"pose {i}, {what}: Drake: {ds.reason}")
                return
            diffs = {b: _wrapped_deg(ds.q, q) for b, q in qs.items()}
            b = min(diffs, key=diffs.get) if diffs else None
            if b is None or diffs[b] > ROBOT_TOL_DEG:
                rep.fail(f"pose {i}, {what}: Drake's solution {np.degrees(ds.q).round(6).tolist()} deg "
                         f"equals no feasible closed-form branch (nearest {diffs.get(b, float('nan')):.3g} deg)")
                return
            rep.max_abs_diff_deg = max(rep.max_abs_diff_deg, diffs[b])
            rep.beyond_1e6_deg += diffs[b] > 1e-6
            rep.branches_exercised[str(b)] = rep.branches_exercised.get(str(b), 0) + 1

        for b, q in qs.items():
            rep.from_branch += 1
            record(rik.solve_pose_ik(rp, R, p, guess=rik.perturbed(rp, q, rng, ROBOT_PERTURB_DEG)),
                   f"from branch {b} perturbed")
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
