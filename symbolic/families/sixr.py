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
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import StructureError
from drillrivet.symbolic.families import TOL_MM, TOL_RAD, Family, Verdict

__all__ = ["Program", "Step", "RobotDerivation", "SixRFamily", "SphericalTwoParallel",
           "SphericalTwoIntersecting", "ThreeParallel", "SIXR_FAMILIES", "derive_robot",
           "SG", "POSE_R", "POSE_T", "LS_TOL", "SING_TOL", "FREE_TOL"]

SG = sp.symbols("sg1 sg2 sg3", real=True)
POSE_R = sp.Matrix(3, 3, sp.symbols("R00 R01 R02 R10 R11 R12 R20 R21 R22", real=True))
POSE_T = sp.Matrix(sp.symbols("tx ty tz", real=True))
#: relative tolerance below which a discriminant counts as negative (least squares)
LS_TOL = 1e-9
#: squared sine below which the wrist is flagged singular (|sin| < 1e-6: near the singularity the
#: subproblem that meets it is a tangent and its angle is good to ~sqrt(machine epsilon))
SING_TOL = 1e-12
#: squared sine below which the free joint (q4 spherical, q6 three-parallel) is set to 0: the
#: exact singularity, where the other joint carries the determined sum
FREE_TOL = 1e-28


class Sqrt0(sp.Function):
    """sqrt(max(x, 0)): the root of a discriminant; 0 for a least-squares answer."""

    nargs = 1


class Where(sp.Function):
    """where(flag, value at the singularity, value elsewhere)."""

    nargs = 3


@dataclass
class Step:
    """One subproblem of the decomposition: ``kind`` 'sp1'..'sp4', the joints it gives, its
    data (sympy vectors and scalars, in the program's symbols) and the root sign (or None)."""

    kind: str
    joints: tuple[int, ...]
    data: dict
    sign: Any = None
    text: str = ""


@dataclass
class Program:
    """Straight-line program: ordered (symbol, expression) assignments."""

    assignments: list = field(default_factory=list)
    steps: list = field(default_factory=list)
    #: (name, discriminant symbol, scale symbol): least squares where disc < -LS_TOL * scale
    ls_flags: list = field(default_factory=list)
    #: (name, squared-sine expression symbol): singular where it is < SING_TOL
    sing_flags: list = field(default_factory=list)
    _n: dict = field(default_factory=dict)

    def scalar(self, name: str, e) -> sp.Expr:
        e = sp.sympify(e)
        if e.is_Number or e.is_Symbol:
            return e
        sym = sp.Symbol(name, real=True)
        self.assignments.append((sym, e))
        return sym

    def vec(self, name: str, v) -> sp.Matrix:
        return sp.Matrix([self.scalar(f"{name}_{c}", sp.expand(v[i])) for i, c in enumerate("xyz")])

    def mat(self, name: str, M) -> sp.Matrix:
        return sp.Matrix(3, 3, [self.scalar(f"{name}_{i}{j}", sp.expand(M[i, j]))
                                for i in range(3) for j in range(3)])

    def angle(self, i: int, y, x, where=None):
        """q_i = atan2(y, x); c_i, s_i its cosine and sine (symbols of later expressions)."""
        q = sp.Symbol(f"q{i}", real=True)
        e = sp.atan2(y, x)
        self.assignments.append((q, Where(where, 0, e) if where is not None else e))
        c, s = sp.Symbol(f"c{i}", real=True), sp.Symbol(f"s{i}", real=True)
        self.assignments.append((c, sp.cos(q)))
        self.assignments.append((s, sp.sin(q)))
        return c, s

    def as_dict(self) -> dict:
        return dict(self.assignments)


def _dot(a, b):
    return sp.expand((a.T * b)[0])


def rotm(h: sp.Matrix, c, s) -> sp.Matrix:
    """Rodrigues with an exact unit axis h and cosine/sine symbols."""
    K = sp.Matrix([[0, -h[2], h[1]], [h[2], 0, -h[0]], [-h[1], h[0], 0]])
    return sp.eye(3) + s * K + (1 - c) * K * K


def _perp_unit(h: sp.Matrix) -> sp.Matrix:
    """An exact vector perpendicular to h (h x e_j for the e_j least aligned with h)."""
    j = min(range(3), key=lambda i: abs(float(h[i])))
    e = sp.zeros(3, 1)
    e[j] = 1
    return h.cross(e)


# ---------------------------------------------------------------------------------------------
# subproblem steps appended to a program (float semantics: every root, LS flagged)
def sp1_step(prog: Program, i: int, x, v, k, text="", where=None):
    """q_i with R(k, q_i) x = v: atan2(k . (x x v), x . v - (k . x)(k . v))."""
    y = prog.scalar(f"y{i}", _dot(k, x.cross(v)))
    xx = prog.scalar(f"x{i}", _dot(x, v) - _dot(k, x) * _dot(k, v))
    prog.steps.append(Step("sp1", (i,), {"x": x, "v": v, "k": k}, None, text))
    return prog.angle(i, y, xx, where)


def sp4_step(prog: Program, i: int, h, p, k, d, sign, text=""):
    """q_i with h . R(k, q_i) p = d: a sin + b cos = c, (sin, cos) ~ (c a + sg xi b, c b - sg xi a)."""
    kp = _dot(k, p)
    a = prog.scalar(f"a{i}", _dot(h, k.cross(p)))
    b = prog.scalar(f"b{i}", _dot(h, p) - _dot(h, k) * kp)
    c = prog.scalar(f"cc{i}", sp.expand(d - _dot(h, k) * kp))
    rho2 = prog.scalar(f"rho{i}", a**2 + b**2)
    disc = prog.scalar(f"disc{i}", rho2 - c**2)
    xi = prog.scalar(f"xi{i}", Sqrt0(disc))
    prog.ls_flags.append((f"ls{i}", disc, rho2))
    prog.steps.append(Step("sp4", (i,), {"h": h, "p": p, "k": k, "d": d, "a": a, "b": b, "c": c,
                                         "rho2": rho2, "disc": disc, "xi": xi}, sign, text))
    return prog.angle(i, c * a + sign * xi * b, c * b - sign * xi * a)


def sp3_step(prog: Program, i: int, p1, p2, k, d2, sign, text=""):
    """q_i with |R(k, q_i) p1 - p2|^2 = d2: subproblem 4 with h = p2, p = p1."""
    dd = prog.scalar(f"dd{i}", (_dot(p1, p1) + _dot(p2, p2) - d2) / 2)
    out = sp4_step(prog, i, p2, p1, k, dd, sign, text)
    st = prog.steps[-1]
    st.kind = "sp3"
    st.data.update({"p1": p1, "p2": p2, "d2": d2, "dd": dd})
    return out


def sp2_step(prog: Program, i: int, j: int, p1, p2, k1, k2, sign, text="", sing=None):
    """(q_i, q_j) with R(k1, q_i) p1 = R(k2, q_j) p2 (exact axes k1, k2 not parallel):
    z = alpha k1 + beta k2 + sg gamma k1 x k2 on both circles."""
    cc = _dot(k1, k2)
    k12 = k1.cross(k2)
    n12 = _dot(k12, k12)
    a1, a2 = prog.scalar(f"u{i}", _dot(k1, p1)), prog.scalar(f"u{j}", _dot(k2, p2))
    alpha = prog.scalar(f"al{i}", (a1 - cc * a2) / (1 - cc**2))
    beta = prog.scalar(f"be{i}", (a2 - cc * a1) / (1 - cc**2))
    g2 = prog.scalar(f"gg{i}", (_dot(p1, p1) - alpha**2 - beta**2 - 2 * alpha * beta * cc) / n12)
    g = prog.scalar(f"g{i}", Sqrt0(g2))
    prog.ls_flags.append((f"ls{i}", g2, sp.Integer(1)))
    z = prog.vec(f"z{i}", alpha * k1 + beta * k2 + sign * g * k12)
    prog.steps.append(Step("sp2", (i, j), {"p1": p1, "p2": p2, "k1": k1, "k2": k2, "z": z,
                                           "alpha": alpha, "beta": beta, "g2": g2, "g": g}, sign, text))
    ci, si = sp1_step(prog, i, p1, z, k1)
    prog.steps.pop()
    cj, sj = sp1_step(prog, j, p2, z, k2, where=sing)
    prog.steps.pop()
    return (ci, si), (cj, sj)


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


def _pose(prog: Program):
    NT_R = sp.Matrix(3, 3, [sp.Symbol(f"NT_R{i}{j}", real=True) for i in range(3) for j in range(3)])
    NT_p = sp.Matrix([sp.Symbol(f"NT_p_{c}", real=True) for c in "xyz"])
    R06 = prog.mat("R06", POSE_R * NT_R.T)
    p06 = prog.vec("p06", POSE_T - R06 * NT_p)
    return R06, p06


def _wrist(prog: Program, H, R03, R06, sign):
    """Spherical wrist: R4 R5 h6 = R_36 h6 by subproblem 2 (q5, q4), then q6 by subproblem 1."""
    R36 = prog.mat("R36", R03.T * R06)
    w = prog.vec("w", R36 * H[5])
    wp = w - H[3] * _dot(H[3], w)
    sing = prog.scalar("wsin", _dot(wp, wp))
    prog.sing_flags.append(("sing", sing))
    flag = sp.Symbol("free", real=True)
    (c5, s5), (c4, s4) = sp2_step(prog, 5, 4, H[5], w, H[4], -H[3], sign,
                                  "subproblem 2 -> q4, q5: R(h5, q5) h6 = R(-h4, q4) R_36 h6", sing=flag)
    R4, R5 = rotm(H[3], c4, s4), rotm(H[4], c5, s5)
    v6 = prog.vec("v6", R5.T * R4.T * R36 * H[4])
    sp1_step(prog, 6, H[4], v6, H[5], "subproblem 1 -> q6: R(h6, q6) h5 = (R_03 R4 R5)^T R_06 h5")


def _spherical_two_parallel(prog, H, P):
    R06, p06 = _pose(prog)
    pw = prog.vec("pw", p06 - R06 * P[6])
    p16 = prog.vec("p16", pw - P[0])
    d1 = _dot(H[1], P[1] + P[2] + P[3])
    c1, s1 = sp4_step(prog, 1, H[1], p16, -H[0], d1, SG[0],
                      "subproblem 4 -> q1: h2 . R(-h1, q1) (p_w - p_0) = h2 . (p_12 + p_23 + p_34)")
    R1 = rotm(H[0], c1, s1)
    v = prog.vec("v", R1.T * p16 - P[1])
    c3, s3 = sp3_step(prog, 3, P[3], -P[2], H[2], _dot(v, v), SG[1],
                      "subproblem 3 -> q3: |R(h3, q3) p_34 + p_23| = |R1^T (p_w - p_0) - p_12|")
    R3 = rotm(H[2], c3, s3)
    x2 = prog.vec("x2", P[2] + R3 * P[3])
    c2, s2 = sp1_step(prog, 2, x2, v, H[1], "subproblem 1 -> q2: R(h2, q2) (p_23 + R3 p_34) = R1^T (p_w - p_0) - p_12")
    R03 = rotm(H[0], c1, s1) * rotm(H[1], c2, s2) * R3
    _wrist(prog, H, R03, R06, SG[2])


def _spherical_two_intersecting(prog, H, P):
    R06, p06 = _pose(prog)
    pw = prog.vec("pw", p06 - R06 * P[6])
    p16 = prog.vec("p16", pw - P[0])
    c3, s3 = sp3_step(prog, 3, P[3], -(P[1] + P[2]), H[2], _dot(p16, p16), SG[0],
                      "subproblem 3 -> q3: |R(h3, q3) p_34 + p_12 + p_23| = |p_w - p_0|")
    R3 = rotm(H[2], c3, s3)
    x = prog.vec("x2", P[1] + P[2] + R3 * P[3])
    (c2, s2), (c1, s1) = sp2_step(prog, 2, 1, x, p16, H[1], -H[0], SG[1],
                                  "subproblem 2 -> q1, q2: R(h2, q2) (p_12 + p_23 + R3 p_34) = R(-h1, q1) (p_w - p_0)")
    R03 = rotm(H[0], c1, s1) * rotm(H[1], c2, s2) * R3
    _wrist(prog, H, R03, R06, SG[2])


def _three_parallel(prog, H, P):
    R06, p06 = _pose(prog)
    p05 = prog.vec("p05", p06 - R06 * P[6] - P[0])
    d1 = _dot(H[1], P[1] + P[2] + P[3] + P[4])
    c1, s1 = sp4_step(prog, 1, H[1], p05, -H[0], d1, SG[0],
                      "subproblem 4 -> q1: h2 . R(-h1, q1) (p_05 - p_0) = h2 . (p_12 + p_23 + p_34 + p_45)")
    R1 = rotm(H[0], c1, s1)
    e5 = prog.scalar("e5", _dot(H[1], R1.T * R06 * H[5]))
    c5, s5 = sp4_step(prog, 5, H[1], H[5], H[4], e5, SG[1],
                      "subproblem 4 -> q5: h2 . R(h5, q5) h6 = h2 . R1^T R_06 h6")
    R5 = rotm(H[4], c5, s5)
    x6 = prog.vec("x6", R5.T * H[1])
    v6 = prog.vec("v6", R06.T * R1 * H[1])
    x6p = x6 - H[5] * _dot(H[5], x6)
    prog.sing_flags.append(("sing", prog.scalar("wsin", _dot(x6p, x6p))))
    c6, s6 = sp1_step(prog, 6, x6, v6, -H[5], "subproblem 1 -> q6: R(-h6, q6) R5^T h2 = R_06^T R1 h2",
                      where=sp.Symbol("free", real=True))
    R6 = rotm(H[5], c6, s6)
    R14 = prog.mat("R14", R1.T * R06 * R6.T * R5.T)
    w = prog.vec("w", R1.T * p05 - P[1] - R14 * P[4])
    c3, s3 = sp3_step(prog, 3, P[3], -P[2], H[2], _dot(w, w), SG[2],
                      "subproblem 3 -> q3: |R(h3, q3) p_34 + p_23| = |R1^T p_05 - p_12 - R_14 p_45|")
    R3 = rotm(H[2], c3, s3)
    x2 = prog.vec("x2", P[2] + R3 * P[3])
    c2, s2 = sp1_step(prog, 2, x2, w, H[1], "subproblem 1 -> q2: R(h2, q2) (p_23 + R3 p_34) = R1^T p_05 - p_12 - R_14 p_45")
    R2 = rotm(H[1], c2, s2)
    u = _perp_unit(H[3])
    v4 = prog.vec("v4", R3.T * R2.T * R14 * u)
    sp1_step(prog, 4, u, v4, H[3], "subproblem 1 -> q4: R(h4, q4) u = (R2 R3)^T R_14 u")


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
