"""Six-axis robot families: the closed form derived in sympy as a straight-line program of
Paden–Kahan subproblems (after IK-Geo's decompositions), geometry as parameters.

A robot (:class:`drillrivet.models.robot.Robot`) is first put in canonical form (joint points
slid along their axes, :meth:`Robot.canonical`); its structure is the exact axes H and which
offset components are zero; the nonzero components ``P{i}_{x,y,z}`` and the tool frame
``NT_*`` are symbols, so every robot of a structure (a measured one too) reuses one derivation.
The pose is the tool frame in the base, ``R00 .. R22`` and ``tx, ty, tz`` (mm); the flange pose
follows: R_06 = R_0T R_NT^T, p_06 = p_0T - R_06 p_NT.

Families (each one solver over the minimal description; every root; least squares flagged):

* ``spherical_two_parallel`` (IRB 6640, KUKA KR, FANUC R-2000): axes 4, 5, 6 meet, 2 || 3.
  Wrist centre p_w = p_06 - R_06 p_6T; subproblem 4 -> q1 (h2 . R(-h1, q1)(p_w - p_0) =
  h2 . (p_1 + p_2 + p_3)), 3 -> q3 (|p_2 + R3 p_3| = |R1^T (p_w - p_0) - p_1|), 1 -> q2,
  2 -> q4, q5 (R4 R5 h6 = R_36 h6), 1 -> q6.
* ``spherical_two_intersecting``: axes 4, 5, 6 meet, axes 1 and 2 meet: 3 -> q3, 2 -> q1, q2,
  2 -> q4, q5, 1 -> q6.
* ``three_parallel`` (UR): 2 || 3 || 4, axes 5 and 6 meet: 4 -> q1, 4 -> q5, 1 -> q6,
  3 -> q3, 1 -> q2, 1 -> q4.

Branch signs ``sg1, sg2, sg3`` (= +-1) choose the roots of the three two-root subproblems, in
the order of the decomposition; ``BRANCHES`` of a generated module lists the 8 sign tuples.
Singular sets: the wrist (spherical: R_36 h6 parallel to h4, i.e. q5 = 0 for perpendicular
axes; q4 + q6 is what is determined: q4 is set to 0 and the solution flagged; three parallel:
R5^T h2 parallel to h6, q6 set to 0 and flagged), the shoulder (subproblem 4 for q1 degenerate:
the wrist centre on axis 1's line of solutions), the elbow (subproblem 3 tangent: the arm
stretched or folded; one double root).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import StructureError
from drillrivet.symbolic.families import TOL_MM, TOL_RAD, Family, Verdict
from drillrivet.symbolic.families.sixr_steps import (FREE_TOL, LS_TOL, POSE_R, POSE_T, SG,  # noqa: F401 (re-exported)
                                                     SING_TOL, Program, Sqrt0, Step, Where, _dot, _perp_unit,
                                                     _pose, _spherical_two_intersecting,
                                                     _spherical_two_parallel, _three_parallel, _wrist, rotm,
                                                     sp1_step, sp2_step, sp3_step, sp4_step)

__all__ = ["Program", "Step", "RobotDerivation", "SixRFamily", "SphericalTwoParallel",
           "SphericalTwoIntersecting", "ThreeParallel", "SIXR_FAMILIES", "derive_robot",
           "SG", "POSE_R", "POSE_T", "LS_TOL", "SING_TOL", "FREE_TOL"]


# ---------------------------------------------------------------------------------------------
@dataclass
class RobotDerivation:
    """A robot structure's derivation: the program, its family, the structure it is for."""

    family: str
    robot: Any                   # the canonical robot it was derived from
    program: Program
    H: list                      # exact axes (sympy)
    P: list                      # offsets: symbols where nonzero
    decomposition: list[str]
    summary: str
    branches: tuple
    labels: tuple
    singular: list[str]
    parameters: tuple = ()

    @property
    def outputs(self):
        return tuple(self.robot.joints)


def _exact_axes(robot) -> list[sp.Matrix]:
    out = []
    for i, h in enumerate(robot.H):
        v = []
        for x in h:
            r = sp.nsimplify(float(x), [sp.sqrt(2), sp.sqrt(3)], tolerance=1e-15)
            v.append(r)
        m = sp.Matrix(v)
        if sp.simplify(_dot(m, m) - 1) != 0:
            raise StructureError(f"joints[{i}].axis", "the closed form needs axes whose components "
                                 "are exact (integers, sqrt(2)/2, sqrt(3)/2, ...); got "
                                 f"{h.tolist()}", robot.source)
        out.append(m)
    return out


def _offsets(robot) -> list[sp.Matrix]:
    return [sp.Matrix([sp.Symbol(f"P{i}_{c}", real=True) if p[j] != 0.0 else 0
                       for j, c in enumerate("xyz")]) for i, p in enumerate(robot.P)]


# ---------------------------------------------------------------------------------------------
def _line_distance(p1, h1, p2, h2) -> float:
    n = np.cross(h1, h2)
    nn = float(np.linalg.norm(n))
    w = np.asarray(p2) - np.asarray(p1)
    if nn < TOL_RAD:
        return float(np.linalg.norm(w - h1 * (h1 @ w)))
    return abs(float(w @ n)) / nn


def _common_point_miss(pts, hs) -> float:
    """How far three lines miss a common point (mm): the largest distance from the point
    nearest to all of them in least squares."""
    A = sum(np.eye(3) - np.outer(h, h) for h in hs)
    b = sum((np.eye(3) - np.outer(h, h)) @ p for p, h in zip(pts, hs))
    c = np.linalg.lstsq(A, b, rcond=None)[0]
    return max(float(np.linalg.norm((np.eye(3) - np.outer(h, h)) @ (c - p))) for p, h in zip(pts, hs))


def _angle(h1, h2) -> float:
    return float(np.linalg.norm(np.cross(h1, h2)))


class SixRFamily(Family):
    """A 6R family: structural conditions checked on the canonical robot, a program builder."""

    builder = None
    summary = ""
    labels = ("", "", "")

    def conditions(self, r) -> list[tuple[bool, str, float]]:      # pragma: no cover - abstract
        raise NotImplementedError

    def accepts(self, description: Any) -> Verdict:
        from drillrivet.models.robot import Robot
        if not isinstance(description, Robot):
            return Verdict(False, "a machine with tool and work chains, not a serial robot", float("inf"))
        if description.n != 6:
            return Verdict(False, f"{description.n} joints; a 6R family needs 6 "
                                  f"({'redundant' if description.n > 6 else 'too few'})", float("inf"))
        r = description.canonical()
        for ok, why, dist in self.conditions(r):
            if not ok:
                return Verdict(False, why, dist)
        return Verdict(True, self.summary)

    def derive(self, description: Any) -> RobotDerivation:
        v = self.accepts(description)
        if not v.ok:
            raise StructureError("joints", f"{self.name}: {v.reason}", getattr(description, "source", None))
        r = description.canonical()
        H, P = _exact_axes(r), _offsets(r)
        prog = Program()
        type(self).builder(prog, H, P)
        used = set()
        for _, e in prog.assignments:
            used |= {str(s) for s in e.free_symbols}
        assigned = {str(s) for s, _ in prog.assignments} | {"sing", "free"}
        inputs = {str(s) for s in (*POSE_R, *POSE_T, *SG)}
        params = tuple(sorted(used - assigned - inputs))
        branches = tuple(itertools.product((1, -1), repeat=3))
        labels = tuple(", ".join(f"{lab} {'+' if s > 0 else '-'}" for lab, s in zip(self.labels, b))
                       for b in branches)
        return RobotDerivation(self.name, r, prog, H, P, [s.text for s in prog.steps], self.summary,
                               branches, labels, list(self.singular), params)

    def prove(self, description: Any, derivation=None) -> list:
        from drillrivet.symbolic.families.proof6r import prove_robot
        return prove_robot(derivation if derivation is not None else self.derive(description))

    def generate(self, description: Any, out=None, derivation=None):
        from drillrivet.symbolic.families.codegen6r import generate_robot
        return generate_robot(description, out, derivation)


def _wrist_conditions(r):
    pts, H = r.points(), r.H
    miss = _common_point_miss(pts[3:6], H[3:6])
    out = [(miss <= TOL_MM, f"axes 4, 5, 6 miss a common point by {miss:.3g} mm", miss)]
    for a, b in ((3, 4), (4, 5)):
        ang = _angle(H[a], H[b])
        out.append((ang > TOL_RAD, f"axes {a + 1} and {b + 1} are parallel (the wrist cannot "
                                   "turn a direction freely)", ang))
    return out


class SphericalTwoParallel(SixRFamily):
    name = "spherical_two_parallel"
    summary = "subproblem 4 -> q1, 3 -> q3, 1 -> q2, 2 -> q4, q5, 1 -> q6"
    labels = ("shoulder", "elbow", "wrist")
    singular = ["wrist: R_36 h6 parallel to h4 (q5 = 0): q4 + q6 determined, q4 = 0, flagged",
                "shoulder: the wrist centre where subproblem 4 for q1 degenerates (on the line of axis 1 "
                "offset by the shoulder's h2 distance): q1 free",
                "elbow: subproblem 3 tangent (arm stretched or folded): q3 a double root"]
    builder = staticmethod(_spherical_two_parallel)

    def conditions(self, r):
        H = r.H
        par = _angle(H[1], H[2])
        return [*_wrist_conditions(r),
                (par <= TOL_RAD, f"axes 2 and 3 are not parallel ({np.degrees(np.arcsin(min(par, 1))):.3g} deg)", par),
                (_angle(H[0], H[1]) > TOL_RAD, "axes 1 and 2 are parallel", 0.0)]


class SphericalTwoIntersecting(SixRFamily):
    name = "spherical_two_intersecting"
    summary = "subproblem 3 -> q3, 2 -> q1, q2, 2 -> q4, q5, 1 -> q6"
    labels = ("elbow", "shoulder", "wrist")
    singular = ["wrist: R_36 h6 parallel to h4 (q5 = 0): q4 + q6 determined, q4 = 0, flagged",
                "shoulder: the wrist centre on axis 1: q1 free (subproblem 2 degenerate)",
                "elbow: subproblem 3 tangent: q3 a double root"]
    builder = staticmethod(_spherical_two_intersecting)

    def conditions(self, r):
        pts, H = r.points(), r.H
        d12 = _line_distance(pts[0], H[0], pts[1], H[1])
        p1_on_axis2 = float(np.linalg.norm(np.cross(r.P[1], H[1])))
        return [*_wrist_conditions(r),
                (d12 <= TOL_MM, f"axes 1 and 2 miss each other by {d12:.3g} mm", d12),
                (_angle(H[0], H[1]) > TOL_RAD, "axes 1 and 2 are parallel", 0.0),
                (p1_on_axis2 <= TOL_MM, f"joint 2's point is {p1_on_axis2:.3g} mm off the common point's axis", p1_on_axis2)]


class ThreeParallel(SixRFamily):
    name = "three_parallel"
    summary = "subproblem 4 -> q1, 4 -> q5, 1 -> q6, 3 -> q3, 1 -> q2, 1 -> q4"
    labels = ("shoulder", "wrist", "elbow")
    singular = ["wrist: R5^T h2 parallel to h6: q6 free (set to 0, flagged)",
                "shoulder: subproblem 4 for q1 degenerate: q1 free",
                "elbow: subproblem 3 tangent: q3 a double root"]
    builder = staticmethod(_three_parallel)

    def conditions(self, r):
        H, P = r.H, r.P
        par = max(_angle(H[1], H[2]), _angle(H[2], H[3]))
        d56 = float(np.linalg.norm(P[5]))
        return [(par <= TOL_RAD, f"axes 2, 3, 4 are not parallel ({np.degrees(np.arcsin(min(par, 1))):.3g} deg)", par),
                (d56 <= TOL_MM, f"axes 5 and 6 miss each other by {d56:.3g} mm", d56),
                (_angle(H[0], H[1]) > TOL_RAD, "axes 1 and 2 are parallel", 0.0),
                (_angle(H[3], H[4]) > TOL_RAD, "axes 4 and 5 are parallel", 0.0),
                (_angle(H[4], H[5]) > TOL_RAD, "axes 5 and 6 are parallel", 0.0)]


SIXR_FAMILIES = [SphericalTwoParallel(), SphericalTwoIntersecting(), ThreeParallel()]


def derive_robot(robot) -> RobotDerivation:
    """The derivation of a robot by the first 6R family that accepts it (else StructureError)."""
    from drillrivet.symbolic.families import classify
    fam = classify(robot)
    return fam.derive(robot)
