"""The derivation steps of the six-axis families: the straight-line program a derivation builds
(:class:`Program`, :class:`Step`), the Paden-Kahan subproblem steps appended to it (every root,
least squares flagged) and the three families' program builders; the pose and sign symbols and
the tolerances the generated modules use. The classification and the derivation record are in
:mod:`drillrivet.symbolic.families.sixr`.

>>> import sympy as sp
>>> from drillrivet.symbolic.families.sixr_steps import Program, sp1_step
>>> prog = Program()
>>> sp1_step(prog, 1, sp.Matrix([1, 0, 0]), sp.Matrix([0, 1, 0]), sp.Matrix([0, 0, 1]))
(c1, s1)
>>> prog.as_dict()[sp.Symbol("q1", real=True)]
pi/2
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import sympy as sp

__all__ = ["Program", "Step", "SG", "POSE_R", "POSE_T", "LS_TOL", "SING_TOL", "FREE_TOL", "Sqrt0", "Where",
           "rotm", "sp1_step", "sp2_step", "sp3_step", "sp4_step"]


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

