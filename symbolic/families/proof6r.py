"""Symbolic proof of a six-axis robot's derived closed form, step by step.

The closed form is a straight-line program of subproblems (:mod:`.sixr`). FK o IK = identity
on each branch where it is exact follows from three kinds of checks, each simplified to 0 by
sympy for the robot's structure (exact axes, the offsets as symbols):

1. **Subproblem lemmas**, read from the program's own expressions for every branch (sign tuple):
   a subproblem-4 (and 3) step's (sin, cos) ~ (Y, X) satisfy a Y + b X = c rho^2 and
   X^2 + Y^2 = rho^4 whenever xi^2 = rho^2 - c^2 (the discriminant condition: xi real); its
   a, b, c are those of its equation h . R(k, q) p = d; a subproblem-1 step's atan2 arguments are
   |x'|^2 (sin phi, cos phi) for v = R(k, phi) x (so q = phi); a subproblem-2 step's z lies on both
   circles (k1 . z = k1 . p1, k2 . z = k2 . p2, |z| = |p1| when gamma^2 >= 0).
2. **Reductions at the generating joints**: with the pose replaced by FK(q*) of generic joints
   q* (cosines and sines as symbols, reduced modulo c^2 + s^2 = 1) and the angles found before a
   step by their generating values, each step's equation holds at q*. With 1, each step returns
   every root of an equation q* satisfies: every generating q is one branch's answer.
3. **Structure identities** (generic joints): the wrist centre does not depend on q4..q6 (or the
   UR form of it), the parallel axes leave h2 fixed, the orientation is fixed by the images of
   two independent axes. With 1 they make each exact branch's answer satisfy FK = pose.

    python -m drillrivet.symbolic.families.proof6r irb6640
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import sympy as sp

from drillrivet.symbolic.families.sixr import (SG, RobotDerivation, Sqrt0, Where, _dot, derive_robot,
                                               rotm)

__all__ = ["RobotCheck", "prove_robot"]


@dataclass
class RobotCheck:
    name: str
    branch: tuple | None        # the sign tuple, or None for a branch-independent check
    residual: list

    @property
    def ok(self) -> bool:
        return all(e == 0 for e in self.residual)


def _joint_symbols():
    C = sp.symbols("C1:7", real=True)
    S = sp.symbols("S1:7", real=True)
    return C, S


def _reduce(expr, pairs) -> sp.Expr:
    """expr (a polynomial in the sines) modulo c^2 + s^2 = 1: s^k -> (1 - c^2)^(k // 2) s^(k % 2)."""
    expr = sp.expand(expr)
    if expr == 0:
        return expr
    ss = [s for _, s in pairs]
    num, den = sp.fraction(sp.together(expr))
    poly = sp.Poly(sp.expand(num), *ss)
    out = 0
    for monom, coeff in poly.terms():
        term = coeff
        for (c, s), k in zip(pairs, monom):
            term *= (1 - c**2) ** (k // 2) * s ** (k % 2)
        out += term
    return sp.expand(out)


def _unwrap(e):
    """The non-singular value of an angle assignment (Where(flag, 0, value) -> value)."""
    return e.args[2] if isinstance(e, Where) else e


def _angle_symbol(s) -> bool:
    n = str(s)
    return n[:1] in "qcs" and n[1:].isdigit()


def _full(A, e, keep=frozenset()):
    """e with every assigned symbol (but the kept ones and the angles) replaced by its value."""
    e = sp.sympify(e)
    for _ in range(200):
        subs = {s: A[s] for s in e.free_symbols if s in A and s not in keep and not _angle_symbol(s)}
        if not subs:
            return e
        e = e.xreplace(subs)
    raise RuntimeError("assignment cycle")


def _syms(*vs):
    out = set()
    for v in vs:
        out |= set(sp.sympify(v).free_symbols) if not isinstance(v, sp.MatrixBase) else set().union(
            *(sp.sympify(x).free_symbols for x in v))
    return frozenset(out)


def _lemma_checks(d: RobotDerivation) -> list[RobotCheck]:
    prog = d.program
    A = prog.as_dict()
    out = []
    for st in prog.steps:
        q = [sp.Symbol(f"q{j}", real=True) for j in st.joints]
        D = st.data
        if st.kind in ("sp3", "sp4"):
            a, b, c, xi = (D[k] for k in ("a", "b", "c", "xi"))
            h, p, k, dd = D["h"], D["p"], D["k"], D["d"]
            inputs = _syms(h, p, dd)
            if st.kind == "sp3":
                p1, p2, d2 = D["p1"], D["p2"], D["d2"]
                inputs = _syms(p1, p2, d2)
                out.append(RobotCheck(f"q{st.joints[0]}: subproblem 3 is subproblem 4 with d = (|p1|^2 + |p2|^2 - d^2) / 2",
                                      None, [sp.expand(_full(A, dd, inputs) - (_dot(p1, p1) + _dot(p2, p2) - d2) / 2)]))
                dd = _full(A, dd, inputs)
            kp = _dot(k, p)
            out.append(RobotCheck(f"q{st.joints[0]}: a, b, c of h . R(k, q) p = d", None,
                                  [sp.expand(_full(A, a, inputs) - _dot(h, k.cross(p))),
                                   sp.expand(_full(A, b, inputs) - (_dot(h, p) - _dot(h, k) * kp)),
                                   sp.expand(_full(A, c, inputs) - (dd - _dot(h, k) * kp))]))
            keep = _syms(a, b, c, xi)
            y, x = _unwrap(A[q[0]]).args
            y, x = _full(A, y, keep), _full(A, x, keep)
            r2 = sp.expand(a**2 + b**2)
            xi_ok = isinstance(A.get(xi), Sqrt0) and sp.expand(_full(A, A[xi].args[0], keep) - (r2 - c**2)) == 0
            for br in d.branches:
                sub = dict(zip(SG, br))
                Y, X = sp.expand(y.subs(sub)), sp.expand(x.subs(sub))
                res1 = sp.expand(a * Y + b * X - c * r2)
                n2 = sp.expand(sp.expand(X**2 + Y**2).subs(xi**2, r2 - c**2))
                res2 = sp.expand(n2 - r2**2)
                out.append(RobotCheck(f"q{st.joints[0]}: subproblem {st.kind[-1]} roots satisfy a sin + b cos = c "
                                      "and sin^2 + cos^2 = 1 (xi^2 = rho^2 - c^2)", br,
                                      [res1, res2, sp.Integer(0 if xi_ok else 1)]))
        elif st.kind == "sp1":
            out.append(_sp1_check(A, q[0], D["x"], D["v"], D["k"]))
        elif st.kind == "sp2":
            p1, p2, k1, k2, z = D["p1"], D["p2"], D["k1"], D["k2"], D["z"]
            g = D["g"]
            keep = _syms(p1, p2) | {g}
            ze = sp.Matrix([_full(A, e, keep) for e in z])
            g2 = _full(A, A[g].args[0], _syms(p1, p2))
            for br in d.branches:
                zb = ze.subs(dict(zip(SG, br)))
                res = [sp.expand(_dot(k1, zb) - _dot(k1, p1)), sp.expand(_dot(k2, zb) - _dot(k2, p2))]
                nz = sp.expand(sp.expand(_dot(zb, zb) - _dot(p1, p1)).subs(g**2, g2))
                out.append(RobotCheck(f"q{st.joints[0]}, q{st.joints[1]}: subproblem 2's z on both circles "
                                      "(gamma^2 >= 0)", br, res + [nz]))
            out.append(_sp1_check(A, q[0], p1, z, k1))
            out.append(_sp1_check(A, q[1], p2, z, k2))
    return out


def _sp1_check(A, q, x, v, k) -> RobotCheck:
    """atan2 arguments of q against the lemma: for v = R(k, phi) x they are |x'|^2 (sin, cos)."""
    keep = _syms(x, v)
    y_e, x_e = (_full(A, e, keep) for e in _unwrap(A[q]).args)
    res = [sp.expand(y_e - _dot(k, x.cross(v))), sp.expand(x_e - (_dot(x, v) - _dot(k, x) * _dot(k, v)))]
    X = sp.Matrix(sp.symbols("X1:4", real=True))
    cp, sp_ = sp.symbols("cphi sphi", real=True)
    V = rotm(k, cp, sp_) * X
    xp2 = _dot(X, X) - _dot(k, X) ** 2
    lem = [_reduce(_dot(k, X.cross(V)) - xp2 * sp_, [(cp, sp_)]),
           _reduce(_dot(X, V) - _dot(k, X) * _dot(k, V) - xp2 * cp, [(cp, sp_)])]
    return RobotCheck(f"{q}: subproblem 1 atan2(k . (x x v), x . v - (k . x)(k . v)) = phi for v = R(k, phi) x",
                      None, res + lem)


def _fk(d: RobotDerivation, C, S):
    H, P = d.H, d.P
    R = sp.eye(3)
    p = P[0]
    Rs = []
    for i in range(6):
        Ri = rotm(H[i], C[i], S[i])
        Rs.append(Ri)
        R = R * Ri
        p = p + R * P[i + 1]
    return R, p, Rs


def _reduction_checks(d: RobotDerivation) -> list[RobotCheck]:
    """Each step's equation holds at the generating joints (pose = FK(q*))."""
    prog = d.program
    A = prog.as_dict()
    C, S = _joint_symbols()
    pairs = list(zip(C, S))
    R06, p06, Rs = _fk(d, C, S)
    base = {}
    for i in range(3):
        for j in range(3):
            base[sp.Symbol(f"R06_{i}{j}", real=True)] = R06[i, j]
        base[sp.Symbol(f"p06_{'xyz'[i]}", real=True)] = p06[i]
    for i in range(6):
        base[sp.Symbol(f"c{i + 1}", real=True)] = C[i]
        base[sp.Symbol(f"s{i + 1}", real=True)] = S[i]
    cache: dict = {}

    def value(e):
        """e in the generating joints: assignments expanded, R06/p06 and angles substituted."""
        e = sp.sympify(e)
        subs = {}
        for s in e.free_symbols:
            if s in base:
                subs[s] = base[s]
            elif s in A and not str(s).startswith("q"):
                if s not in cache:
                    cache[s] = _reduce(value(A[s]), pairs)
                subs[s] = cache[s]
        return sp.expand(e.xreplace(subs))

    out = []
    for st in prog.steps:
        D = st.data
        i = st.joints[0]
        if st.kind == "sp4":
            res = [_reduce(value(_dot(D["h"], _rot_k(D["k"], C[i - 1], S[i - 1]) * D["p"]) - D["d"]), pairs)]
        elif st.kind == "sp3":
            diff = _rot_k(D["k"], C[i - 1], S[i - 1]) * D["p1"] - D["p2"]
            res = [_reduce(value(_dot(diff, diff) - D["d2"]), pairs)]
        elif st.kind == "sp1":
            diff = _rot_k(D["k"], C[i - 1], S[i - 1]) * D["x"] - D["v"]
            res = [_reduce(value(e), pairs) for e in diff]
        else:
            j = st.joints[1]
            diff = _rot_k(D["k1"], C[i - 1], S[i - 1]) * D["p1"] - _rot_k(D["k2"], C[j - 1], S[j - 1]) * D["p2"]
            res = [_reduce(value(e), pairs) for e in diff]
        out.append(RobotCheck(f"reduction: {st.text or st.kind} holds at the generating joints", None, res))
    return out


def _rot_k(k, c, s):
    """R(k, q) for an axis k = +-h_i of the structure: a rotation about -h by q is about h by -q."""
    return rotm(k, c, s)


def _structure_checks(d: RobotDerivation) -> list[RobotCheck]:
    H, P = d.H, d.P
    C, S = _joint_symbols()
    pairs = list(zip(C, S))
    R06, p06, Rs = _fk(d, C, S)
    R1, R2, R3, R4, R5, R6 = Rs
    out = []
    if d.family.startswith("spherical"):
        wc = R1 * (P[1] + R2 * (P[2] + R3 * P[3]))
        out.append(RobotCheck("wrist centre p_06 - R_06 p_6T - p_0 = R1 (p_12 + R2 (p_23 + R3 p_34)): "
                              "independent of q4, q5, q6", None,
                              [_reduce(e, pairs) for e in (p06 - R06 * P[6] - P[0] - wc)]))
        if d.family == "spherical_two_parallel":
            out.append(RobotCheck("h2 . R3 x = h2 . x (axes 2 and 3 parallel)", None,
                                  [_reduce(e, pairs) for e in (H[1].T * R3 - H[1].T)]))
        else:
            out.append(RobotCheck("R2 p_12 = p_12 (joint 2's point on the axes' common point's line)", None,
                                  [_reduce(e, pairs) for e in (R2 * P[1] - P[1])]))
        out.append(RobotCheck("R_06 h6 = R_03 R4 R5 h6 and R6 h6 = h6", None,
                              [_reduce(e, pairs) for e in (R6 * H[5] - H[5])]))
        out.append(RobotCheck("axes 5 and 6 independent (h5 x h6 != 0: two images fix R_06)", None,
                              [sp.Integer(int(H[4].cross(H[5]) == sp.zeros(3, 1)))]))
    else:
        chain = R1 * (P[1] + R2 * (P[2] + R3 * (P[3] + R4 * P[4])))
        out.append(RobotCheck("p_06 - R_06 p_6T - p_0 = R1 (p_12 + R2 (p_23 + R3 (p_34 + R4 p_45))): "
                              "independent of q5, q6 (axes 5, 6 meet)", None,
                              [_reduce(e, pairs) for e in (p06 - R06 * P[6] - P[0] - chain)]))
        out.append(RobotCheck("h2 . R2 R3 R4 = h2 (axes 2, 3, 4 parallel)", None,
                              [_reduce(e, pairs) for e in (H[1].T * R2 * R3 * R4 - H[1].T)]))
        out.append(RobotCheck("R1^T R_06 R6^T R5^T = R2 R3 R4", None,
                              [_reduce(e, pairs) for e in (R1.T * R06 * R6.T * R5.T - R2 * R3 * R4)]))
    return out


def prove_robot(d: RobotDerivation | None = None, robot=None) -> list[RobotCheck]:
    """Every check of the stepwise proof (each ``ok`` when its residuals simplify to 0)."""
    d = d if d is not None else derive_robot(robot)
    return _lemma_checks(d) + _reduction_checks(d) + _structure_checks(d)


def main(argv=None) -> int:
    from drillrivet.models.robot import load_robot
    argv = sys.argv[1:] if argv is None else argv
    checks = prove_robot(robot=load_robot(argv[0] if argv else None))
    for c in checks:
        print(f"{'ok ' if c.ok else 'FAIL'} {str(c.branch or ''):14s} {c.name}")
    return 0 if all(c.ok for c in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
