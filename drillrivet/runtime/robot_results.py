"""The results of a six-axis robot's inverse kinematics: one branch (:class:`RobotBranch`), one pose
(:class:`PoseSolution`, its branches built on first use where the chosen one did not need them),
and the typed error of a pose no branch serves (:func:`_infeasible`). numpy only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError, JointLimitError
from drillrivet.models.robot import Robot
from drillrivet.runtime.reasons import LimitViolation
from drillrivet.runtime.robot_pose import matrix_quaternion
from drillrivet.runtime.robot_table import VERIFY_TOL_MM, VERIFY_TOL_RAD, _consts, _Table, _windings

__all__ = ["RobotBranch", "PoseSolution"]


@dataclass(frozen=True)
class RobotBranch:
    """One branch of the closed form for one pose.

    ``branch`` is its 1-based index in the module's table (``signs`` its sign tuple, ``label``
    its name: shoulder front/back, elbow up/down, wrist flip); ``joints`` degrees, ``q`` radians
    (NaN where the branch has no real solution); ``windings``: for each joint with several
    2 pi-equivalents inside its limits, all of them (degrees); ``residual_mm`` and
    ``residual_rad``: the numeric forward kinematics of ``q`` against the pose."""

    branch: int
    label: str
    signs: tuple[int, ...]
    joints: dict[str, float]
    q: dict[str, float]
    exact: bool
    least_squares: bool
    singular: bool
    feasible: bool
    residual_mm: float
    residual_rad: float
    violations: list[LimitViolation] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    windings: dict[str, tuple[float, ...]] = field(default_factory=dict)

    @property
    def reasons(self) -> list[str]:
        """Why the branch is not feasible (empty when it is)."""
        return list(self.notes) + [str(v) for v in self.violations]

    @property
    def converged(self) -> bool:
        """The answer reaches the pose: exact and verified within VERIFY_TOL_MM / _RAD (on a robot
        with deviations, issue 21: Newton on the exact model converged; otherwise it is shown
        as least squares, never feasible)."""
        return self.exact and self.residual_mm <= VERIFY_TOL_MM and self.residual_rad <= VERIFY_TOL_RAD

    def as_dict(self) -> dict:
        return {"branch": self.branch, "label": self.label, "signs": list(self.signs),
                "joints_deg": {k: _num(v) for k, v in self.joints.items()},
                "exact": self.exact, "least_squares": self.least_squares, "singular": self.singular,
                "feasible": self.feasible, "residual_mm": _num(self.residual_mm),
                "residual_rad": _num(self.residual_rad), "converged": self.converged, "reasons": self.reasons,
                "windings_deg": {k: list(v) for k, v in self.windings.items()}}


def _num(v: float):
    return float(v) if math.isfinite(v) else None


@dataclass(frozen=True)
class PoseSolution:
    """The chosen branch (``joints`` degrees, ``q`` radians) and every branch with its verdict
    (``branches``: built on first use where the chosen one did not need them)."""

    robot: str
    joints: dict[str, float]
    q: dict[str, float]
    branch: int
    label: str
    singular: bool
    #: the branches (a list), or a function that computes them (on first use)
    _branches: object = field(repr=False)
    rotation: np.ndarray = None
    position: np.ndarray = None

    @property
    def branches(self) -> list[RobotBranch]:
        """Every branch listed (``all_branches=True``) or the chosen one, each with its verdict."""
        b = self._branches
        if callable(b):
            b = b()
            object.__setattr__(self, "_branches", b)
        return b

    def __getitem__(self, joint: str) -> float:
        return self.joints[joint]

    @property
    def feasible(self) -> list[RobotBranch]:
        return [b for b in self.branches if b.feasible]

    def to_dict(self) -> dict:
        return {"robot": self.robot, "branch": self.branch, "label": self.label, "singular": self.singular,
                "joints_deg": dict(self.joints), "position_mm": self.position.tolist(),
                "quaternion_wxyz": matrix_quaternion(self.rotation).tolist(),
                "branches": [b.as_dict() for b in self.branches]}


def _branches(robot: Robot, mod, tab: _Table, n: int, which=None) -> list[RobotBranch]:
    """The RobotBranch objects of pose n (all branches, or the indices in ``which``)."""
    c = _consts(robot)
    joints = robot.joints
    Qr = tab.Q[n].tolist()
    Qd = np.degrees(tab.Q[n]).tolist()
    within = tab.within[n].tolist()
    ls, sing, fin = tab.ls[n].tolist(), tab.sing[n].tolist(), tab.finite[n].tolist()
    feas, ver = tab.feasible[n].tolist(), tab.verified[n].tolist()
    rmm, rrad = tab.res_mm[n].tolist(), tab.res_rad[n].tolist()
    signs_all = getattr(mod, "BRANCHES", ())
    labels = getattr(mod, "BRANCH_LABELS", ())
    out = []
    for b in (range(len(Qr)) if which is None else which):
        notes, viol = [], []
        if not fin[b]:
            notes.append("no real solution (a subproblem has no root)")
        elif ls[b]:
            notes.append(f"least squares: the pose is not reached (residual {rmm[b]:.3g} mm, {rrad[b]:.3g} rad)")
        if fin[b]:
            wb = within[b]
            for i, j in enumerate(joints):
                if not wb[i]:
                    viol.append(LimitViolation(j, Qd[b][i], c.limits_deg[i], "deg"))
            if not ls[b] and not ver[b]:
                notes.append(f"forward kinematics off the pose by {rmm[b]:.3g} mm, {rrad[b]:.3g} rad "
                             f"(> {VERIFY_TOL_MM:g} mm / {VERIFY_TOL_RAD:g} rad)")
        out.append(RobotBranch(
            b + 1, labels[b] if b < len(labels) else f"branch {b + 1}",
            tuple(int(x) for x in signs_all[b]) if b < len(signs_all) else (),
            dict(zip(joints, Qd[b])), dict(zip(joints, Qr[b])), fin[b] and not ls[b], ls[b], sing[b],
            feas[b], rmm[b], rrad[b], viol, notes, _windings(c, joints, Qr[b]) if fin[b] else {}))
    return out


def _infeasible(robot: Robot, branches: list[RobotBranch], index: int | None, R, t):
    """The typed error of a pose with no feasible branch."""
    where = f"pose {index}: " if index is not None else ""
    exact = [b for b in branches if b.exact]
    if not exact:
        fin = [b for b in branches if b.least_squares and math.isfinite(b.residual_mm)]
        dist = f"; the nearest least-squares branch misses it by {min(b.residual_mm for b in fin):.6g} mm" if fin else ""
        raise InvalidTargetError(f"{where}the pose is out of reach: no branch of the closed form reaches "
                                 f"position {np.round(t, 6).tolist()} mm with the given rotation{dist}", index)
    lim = [b for b in exact if b.violations]
    if not lim:
        b = exact[0]
        raise InvalidTargetError(f"{where}no branch verified: {'; '.join(b.reasons)}", index)

    def excess(v: LimitViolation) -> float:
        lo, hi = v.limits
        return max(lo - v.value, v.value - hi, 0.0) / (hi - lo)

    k = min(range(len(lim)), key=lambda i: (sum(map(excess, lim[i].violations)), i))
    worst = max(lim[k].violations, key=excess)
    raise JointLimitError(worst.axis, worst.value, worst.limits, worst.unit, lim, index, branch=lim[k].branch)
