"""The inverse solution of a machine, derived by program from its PoE chains.

The engine decides the decomposition from the description and records which it chose
(:attr:`Derivation.decomposition`). For a machine with tool chain T and work chain W:

1. **Direction.** Prismatic joints do not turn vectors, so the task's direction equation
   R_T u = R_W O (u the tool axis, O the target direction in the work frame) involves only the
   revolute joints. Exactly two (unlocked) are needed -- one or three and more is a
   :class:`~drillrivet.foundation.errors.StructureError` naming the count (``locked:`` fixes redundant
   ones). Whatever their split between T and W, the equation is brought to Paden–Kahan
   subproblem 2, R(k1, t1) u = R(k2, t2) O:

   * one in each chain (seed 000: A2, B): k1 = w_T, k2 = w_W;
   * both in T (head-head): R(w_T2, t_T2) u = R(-w_T1, t_T1) O;
   * both in W (table-table): R(-w_W1, t_W1) u = R(w_W2, t_W2) O.

   Its two roots gamma = s sqrt(gamma^2), s = +-1, are the two branches. It degenerates where O
   is parallel to k2: the second joint then turns freely (the "free axis"); the runtime keeps
   its current value and solves the first by subproblem 1 (:attr:`Derivation.singular`).
2. **Position.** With the angles known, g_T p_t = g_W (o_W + P) is linear in the prismatic joints
   of both chains: a symbolic linear solve that must be regular (three unlocked prismatic joints
   whose directions span space) -- else a StructureError naming what the structure lacks.
3. **Supports.** A column's height is the displacement of its ball point along the support
   direction under the work chain's motion.
4. **Opposed tool** (seed 000's upper effector, Eq. 15-16). Its axis opposite to the main
   one: subproblem 1 for its one unsolved revolute joint. Its tip on the main tool axis:
   linear in its unsolved prismatic joints; the component of the equation they cannot move is
   a condition on the geometry (:attr:`Derivation.compatibility`; seed 000: x(P_A1) = x(O_t),
   the coaxial assumption of Eq. 15), checked when the machine is first used.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import StructureError
from drillrivet.models.machine import Machine
from drillrivet.foundation.rotations import axis_label
from drillrivet.symbolic.chains import SymbolicMachine, is_measured
from drillrivet.symbolic.subproblems import sp1, sp2

__all__ = ["Derivation", "SingularForm", "derive", "TARGET_POINT", "TARGET_NORMAL", "S", "FREE"]

TARGET_POINT = sp.symbols("px py pz", real=True)
TARGET_NORMAL = sp.symbols("dx dy dz", real=True)
S = sp.Symbol("s", real=True)          # root sign of subproblem 2: +1 principal, -1 the other branch
H = sp.Symbol("h", positive=True)      # sqrt(gamma^2) > 0 away from the singularity
FREE = sp.Symbol("free", real=True)    # the free axis' value at a singular direction


@dataclass
class SingularForm:
    """The solution where subproblem 2 degenerates (O parallel to ``vector``, the work-frame
    direction of the free axis): ``free`` takes a given value, the other angle follows from
    subproblem 1, everything after the angles is unchanged."""

    free: str                                  # the joint that turns freely
    other: str                                 # the other revolute joint
    vector: tuple                              # exact direction O must be parallel to (work frame)
    #: the signs sigma for which O = sigma * vector is reachable (k1 . u = k1 . O)
    reachable: tuple = (1, -1)
    assignments: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)


@dataclass
class Derivation:
    sm: SymbolicMachine
    #: ordered (variable, expression): each expression uses the target, the geometry
    #: symbols, s and variables assigned before it
    assignments: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    compatibility: list[sp.Expr] = field(default_factory=list)
    steps: list[tuple[str, str, object]] = field(default_factory=list)
    #: what the engine chose, one line per step (printed by ``drillrivet derive``)
    decomposition: list[str] = field(default_factory=list)
    #: the same solution without trigonometric calls of derived angles: cos/sin of each
    #: angle atan2(y, x) as x/r, y/r, simplified under |O| = 1 and s^2 = 1 (for generated code)
    algebraic: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    singular: SingularForm | None = None
    #: the revolute joints solved by subproblem 2, and the opposed tool's (subproblem 1)
    angles: tuple[str, ...] = ()
    #: every joint and column the solution assigns (the runtime's outputs)
    outputs: tuple[str, ...] = ()
    #: gamma^2 = g of subproblem 2 in [-reach_tol, 0) is taken as 0 by the printed module (a
    #: reachable tangent direction whose g rounds negative): REACH_TOL / |k1 x k2|^2, the
    #: rounding of g's numerator (unit-vector dot products, a few eps each) over its denominator
    reach_tol: float = 0.0
    #: (denominator, verdict) of every denominator of the printed module (codegen.denominators)
    denominators: list = field(default_factory=list)

    def expr(self, name: str) -> sp.Expr:
        return dict((str(v), e) for v, e in self.assignments)[name]

    def substituted(self, s_value: int, algebraic: bool = False) -> dict[str, sp.Expr]:
        """Every variable in terms of target and geometry only, for branch s = s_value."""
        env: dict[sp.Symbol, sp.Expr] = {S: sp.Integer(s_value)}
        out = {}
        for v, e in (self.algebraic if algebraic else self.assignments):
            val = e.subs(env)
            env[v] = val
            out[str(v)] = val
        return out

    def substituted_singular(self) -> dict[str, sp.Expr]:
        """Every variable of the singular form in terms of target, geometry and ``free``."""
        env: dict[sp.Symbol, sp.Expr] = {}
        out = {}
        for v, e in self.singular.assignments:
            val = e.subs(env)
            env[v] = val
            out[str(v)] = val
        return out


def _strip_positive(expr: sp.Expr, h: sp.Symbol) -> sp.Expr:
    """atan2(h*a, h*b) -> atan2(a, b) for a positive symbol h."""
    def repl(y, x):
        y2, x2 = sp.cancel(y / h), sp.cancel(x / h)
        if not (y2.has(h) or x2.has(h)):
            return sp.atan2(y2, x2)
        return sp.atan2(y, x)
    return expr.replace(sp.atan2, repl)


def _unit_normal(expr: sp.Expr, root: sp.Expr | None) -> sp.Expr:
    """Simplify with s^2 = 1 and dx^2 + dy^2 + dz^2 = 1 (normalised input), h = root."""
    dx, dy, dz = TARGET_NORMAL
    h = sp.Symbol("h", real=True)
    e = sp.expand(expr).subs(S**2, 1)
    if root is not None:
        e = e.subs(h, root)
    e = sp.expand(e).subs(dx**2 + dy**2 + dz**2, 1)
    if root is not None:
        e = e.subs(root, h)
    e = sp.simplify(e)
    # radicands the substitution above misses: a multiple of |O|^2 (25 dx^2 + 25 dy^2 + 25 dz^2
    # - 16 -> 9) and perfect squares (sqrt(dx^4 + 2 dx^2 dz^2 + dz^4) -> dx^2 + dz^2)
    return e.replace(lambda t: t.is_Pow and t.exp == sp.Rational(1, 2) and t.base.has(dx, dy, dz),
                     lambda t: sp.sqrt(sp.factor(_norm_reduced(t.base))))


def _norm_reduced(a: sp.Expr) -> sp.Expr:
    """a with any c (dx^2 + dy^2 + dz^2) of a constant c replaced by c (|O| = 1)."""
    dx, dy, dz = TARGET_NORMAL
    a = sp.expand(a)
    try:
        poly = sp.Poly(a, dx, dy, dz)
    except sp.PolynomialError:
        return a
    c = [poly.coeff_monomial(m) for m in (dx**2, dy**2, dz**2)]
    if c[0] != 0 and c[0] == c[1] == c[2] and not c[0].free_symbols:
        return sp.expand(a - c[0] * (dx**2 + dy**2 + dz**2) + c[0])
    return a


def _algebraic(assignments, angles, root, measured=False) -> list[tuple[sp.Symbol, sp.Expr]]:
    """Replace cos/sin of derived angles by symbols cX, sX defined as x/r, y/r of atan2(y, x).

    An angle whose cosine and sine equal an earlier angle's is assigned that angle (A1 = A2).
    A measured derivation (float directions) keeps the radius as its own variable ``rX`` =
    sqrt(x^2 + y^2): its simplification under |O| = 1 needs exact coefficients.
    """
    out, trig, exprs, seen = [], {}, {}, {}
    for v, e in assignments:
        e = e.subs(trig)
        if str(v) in angles and measured:
            y, x = e.args if isinstance(e, sp.atan2) else (sp.sin(e), sp.cos(e))
            r = sp.Symbol(f"r{v}", positive=True)
            c, s_ = sp.Symbol(f"c{v}", real=True), sp.Symbol(f"s{v}", real=True)
            xv, yv = sp.Symbol(f"x{v}", real=True), sp.Symbol(f"y{v}", real=True)
            out += [(xv, x), (yv, y), (r, sp.sqrt(xv**2 + yv**2)), (c, xv / r), (s_, yv / r)]
            e = sp.atan2(yv, xv)
            trig.update({sp.cos(v): c, sp.sin(v): s_})
            out.append((v, e))
            continue
        if str(v) in angles:
            y, x = e.args if isinstance(e, sp.atan2) else (sp.sin(e), sp.cos(e))
            r = _unit_normal(sp.sqrt((x**2 + y**2).subs(exprs)), root)
            cs = (sp.cancel(x / r), sp.cancel(y / r))
            key = tuple(sp.simplify(t.subs(exprs)) for t in cs)
            c, s_ = sp.Symbol(f"c{v}", real=True), sp.Symbol(f"s{v}", real=True)
            out += [(c, cs[0]), (s_, cs[1])]
            exprs.update({c: cs[0].subs(exprs), s_: cs[1].subs(exprs)})
            e = seen.get(key, sp.atan2(s_, c))
            seen.setdefault(key, v)
            trig.update({sp.cos(v): c, sp.sin(v): s_})
        out.append((v, e))
    return out


def _cramer(N: sp.Matrix, eqs: sp.Matrix, unknowns, angles) -> dict:
    """The linear system eqs = N x + e0 = 0 by Cramer's rule, cos/sin of the angles as
    polynomial symbols (det and the three minors of a 3x3 polynomial matrix; the removable
    factors are cancelled afterwards by :func:`_trig_cancel`)."""
    cs = {f(a): sp.Dummy(f"{f.__name__}{a}") for a in angles for f in (sp.cos, sp.sin)}
    Np = N.xreplace(cs)
    b = -eqs.subs({x: 0 for x in unknowns}).xreplace(cs)
    det = sp.expand(Np.det(method="berkowitz"))
    back = {v: k for k, v in cs.items()}
    out = {}
    for i, x in enumerate(unknowns):
        Ni = Np.copy()
        Ni[:, i] = b
        out[x] = (sp.expand(Ni.det(method="berkowitz")) / det).xreplace(back)
    return out


def _trig_cancel(expr: sp.Expr, angles) -> sp.Expr:
    """expr with the removable factors of its denominator cancelled: cos/sin of each angle as
    c, s with c^2 + s^2 = 1 (numerator and denominator reduced modulo it, to degree <= 1 in s,
    then their gcd cancelled), so sin(C1)^2 + cos(C1)^2 + cos(C1) becomes 1 + cos(C1) and
    cancels against the same factor of the numerator; a denominator that reduces to a number
    disappears. An expression without a trigonometric denominator is returned as it is.

    >>> C = sp.Symbol("C", real=True)
    >>> _trig_cancel(sp.cos(C) / (sp.sin(C)**2 + sp.cos(C)**2), [C])
    cos(C)
    """
    num, den = sp.fraction(sp.together(expr))
    if not any(den.has(sp.cos(a), sp.sin(a)) for a in angles):
        return expr
    cs = {a: (sp.Dummy(f"c{a}"), sp.Dummy(f"s{a}")) for a in angles}
    fwd = {f(a): v for a in angles for f, v in zip((sp.cos, sp.sin), cs[a])}
    ideal = [s_**2 + c**2 - 1 for c, s_ in cs.values()]
    gens = [s_ for _, s_ in cs.values()] + [c for c, _ in cs.values()]

    def red(p):
        p = sp.expand(p.xreplace(fwd))
        if not p.has(*gens):
            return p
        return sp.reduced(p, ideal, *gens, order="lex")[1]

    n, dn = red(num), red(den)
    q = sp.cancel(n / dn)
    n, dn = sp.fraction(q)
    n, dn = red(n), red(dn)
    back = {v: k for k, v in fwd.items()}
    return (n / dn).xreplace(back)


def _tidy(expr: sp.Expr, angles) -> sp.Expr:
    trig = [f(a) for a in angles for f in (sp.cos, sp.sin)]
    if is_measured(expr):
        return sp.collect(chop(sp.expand(expr)), trig)
    return sp.collect(sp.expand(expr), trig, sp.factor)


#: a measured derivation's float coefficient below this (or this close to an integer) is the
#: rounding of MEASURED_DIGITS-digit arithmetic (~1e-30 of O(1) rotation entries), not geometry:
#: the smallest genuine coefficient of a machine whose axes are 1e-7 rad off nominal is ~1e-21
CHOP = 1e-24


def chop(expr):
    """A measured derivation's expression without its rounding residue: Floats below
    :data:`CHOP` become 0, Floats within CHOP of an integer that integer (1.0*x -> x).

    >>> chop(sp.Float("1.0000000000000000000000000001", 30) * sp.Symbol("x") + sp.Float("3e-29", 30))
    x
    """
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(chop)
    rep = {}
    for f in expr.atoms(sp.Float):
        r = round(float(f))
        if abs(f) < CHOP:
            rep[f] = sp.Integer(0)
        elif abs(f - r) < CHOP:
            rep[f] = sp.Integer(r)
    return expr.xreplace(rep) if rep else expr


#: two unit axes whose angle (or angle to the opposite direction) is below this many radians
#: are parallel to the derivation: the closed form divides by sin(angle) (subproblem 2's
#: 1 - (k1.k2)^2, the atan2 radii), so an angle of 1e-7 rad amplifies a double's rounding
#: (1e-16) by 1/sin^2 = 1e14 -- below 1e-6 rad (1e12 amplification, errors ~1e-4 mm on a
#: 1 m machine) the structure is refused rather than solved badly
PARALLEL_TOL = 1e-6


def axis_angle(a, b) -> float:
    """The angle (rad) between the lines of two directions (0 for parallel or opposite)."""
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    return float(np.arctan2(np.linalg.norm(np.cross(a, b)), abs(float(a @ b))))


def _parallel(a, b, tol=PARALLEL_TOL) -> bool:
    return axis_angle(a, b) < tol


#: reachability of the singular direction O = sigma k2 (condition k1.u = sigma k1.k2, of
#: numbers that are unit-vector dot products): exact for an exact description; for a measured
#: one decided with this many ulps of 1 -- each dot product of two 17-digit unit vectors is
#: rounded by a few eps, so 64 eps (1.4e-14) covers their rounding and nothing that is
#: geometrically off the singular set by more than 1e-14 rad
REACH_TOL = 64 * float(np.finfo(float).eps)


def _reachable_signs(k1, k2, u) -> tuple:
    a, c = (k1.T * u)[0], (k1.T * k2)[0]
    if not (is_measured(a) or is_measured(c)):
        return tuple(sg for sg in (1, -1) if sp.simplify(a - sg * c) == 0)
    return tuple(sg for sg in (1, -1) if abs(float(a) - sg * float(c)) <= REACH_TOL)


def _position_measured(d: Derivation, sm: SymbolicMachine, lin, P) -> dict:
    """The position step of a measured machine: g_W (o_W + P) = g_T p_t through named
    intermediates. Each side is carried as an affine form v0 + sum_j q_j d_j in the unknown
    prismatic joints q_j, applied joint by joint from the chain's end (a revolute joint: v ->
    R (v - c) + c, assigned to new variables ``w<k>_x..z``); then N q = b, solved with N's
    inverse when N is constant, else by Cramer's rule over its named determinant ``detN``.
    Expanding the products of float rotations instead multiplies the module's size by 8."""
    m = sm.machine
    q = sm.q
    count = [0]

    dynamic = set(P) | set(q.values())      # what varies per target; geometry-only stays inline

    def name_vec(v):
        if not any(e.free_symbols & dynamic for e in v):
            return v
        k = count[0]
        count[0] += 1
        syms = sp.Matrix(sp.symbols(f"w{k}_x w{k}_y w{k}_z", real=True))
        d.assignments.extend(zip(syms, v))
        dynamic.update(syms)
        return syms

    def rotate(j, v):
        """R(w_j, q_j) v: a varying v about a measured axis in Rodrigues' form c v + s (w x v)
        + (1 - c)(w . v) w with w . v named (``w<k>_k``): 12 coefficients instead of the
        matrix's 27, each printed once (issue 26: the module's size)."""
        w = sm.axes[j]
        if not (is_measured(w) and any(e.free_symbols & dynamic for e in v)):
            from drillrivet.symbolic.screw import rotation
            R = chop(rotation(w, q[j]).applyfunc(sp.expand))
            return chop((R * v).applyfunc(sp.expand))
        k = count[0]
        count[0] += 1
        wv = sp.Symbol(f"w{k}_k", real=True)
        d.assignments.append((wv, chop(sp.expand((w.T * v)[0]))))
        dynamic.add(wv)
        wxv = chop(w.cross(v).applyfunc(sp.expand))
        c, s_ = sp.cos(q[j]), sp.sin(q[j])
        return sp.Matrix([c * v[i] + s_ * wxv[i] + w[i] * wv * (1 - c) for i in range(3)])

    def apply(chain, v0):
        ds = {}
        for j in reversed(chain):
            jt = m.joints[j]
            if j in sm.locked:
                if jt.revolute:          # locked at 0 (checked): identity
                    continue
                v0 = v0 + sm.axes[j] * sm.locked[j]
                continue
            if not jt.revolute:
                ds[j] = ds.get(j, sp.zeros(3, 1)) + sm.axes[j]
                continue
            c = sm.joint_points[j]
            rel = name_vec(v0 - c)             # not expanded: Rodrigues' form kept
            v0 = rotate(j, rel) + c         # named as the next joint's rel, or at the end
            ds = {k: name_vec(rotate(j, dv)) for k, dv in ds.items()}
        return name_vec(v0), ds

    w0, wd = apply(m.work_chain, sm.work_origin + P)
    t0, td = apply(m.tool_chain, sm.tool_point)
    cols = [td.get(j, sp.zeros(3, 1)) - wd.get(j, sp.zeros(3, 1)) for j in lin]
    N = sp.Matrix.hstack(*cols)
    b = w0 - t0
    if not N.free_symbols:
        Nf = np.array(N.evalf(), dtype=float)
        if np.linalg.matrix_rank(Nf, tol=1e-9) < 3:
            _check_regular(N, lin, [], m, sm.machine.source)
        x = chop(N.inv() * b)
        x = x.applyfunc(sp.expand)
    else:
        detN = sp.Symbol("detN", real=True)
        d.assignments.append((detN, chop(sp.expand(N.det()))))
        x = []
        for i in range(3):
            Ni = N.copy()
            Ni[:, i] = b
            x.append(chop(sp.expand(Ni.det())) / detN)
    out = {}
    for j, e in zip(lin, x):
        d.assignments.append((q[j], e))
        out[q[j]] = e
    return out


def _sp2_measured(d: Derivation, u, O, k1, k2):
    """Subproblem 2 R(k1, t1) u = R(k2, t2) O with float (measured) axes, through named
    intermediates: zk = k2 . O, h = sqrt(gamma^2) and the common point z = alpha k1 + beta k2 + s h k1 x k2
    (components zx, zy, zz), then t1 = sp1(u, z, k1), t2 = sp1(O, z, k2). The same formulas
    as :func:`drillrivet.symbolic.subproblems.sp2`; only the expansion is avoided (each float
    product expanded would carry every rounding term of 30-digit arithmetic)."""
    c = chop((k1.T * k2)[0])
    a1 = chop((k1.T * u)[0])
    # alpha, beta and gamma^2 depend on O only through k2 . O: named (zk), gamma^2 is a
    # quadratic in one number (3 coefficients, not the 10 of a quadratic form in dx, dy, dz)
    a2 = sp.Symbol("zk", real=True)
    d.assignments.append((a2, chop(sp.expand((k2.T * O)[0]))))
    alpha = chop(sp.expand((a1 - c * a2) / (1 - c**2)))
    beta = chop(sp.expand((a2 - c * a1) / (1 - c**2)))
    k12 = chop(k1.cross(k2))
    n12 = chop((k12.T * k12)[0])
    h = sp.Symbol("h", real=True)
    # |O|^2 = 1 (the runtime passes unit directions)
    gamma2 = chop(sp.expand((1 - alpha**2 - beta**2 - 2 * alpha * beta * c) / n12))
    d.assignments.append((h, sp.sqrt(gamma2)))
    d.steps.append(("gamma", r"\gamma = s\,h,\quad h = " + sp.latex(sp.sqrt(gamma2)), gamma2))
    zs = sp.symbols("zx zy zz", real=True)
    zexpr = chop((alpha * k1 + beta * k2 + S * h * k12).applyfunc(sp.expand))
    d.assignments += list(zip(zs, zexpr))
    z = sp.Matrix(zs)
    th1 = sp1(u, z, k1).thetas[0][0]
    th1 = sp.atan2(*(chop(sp.expand(a)) for a in th1.args))
    # sp1(O, z, k2) = atan2(k2 . (O x z), O . z - (k2 . O)(k2 . z)) with k2 . z = k2 . O = zk (z
    # is on the circle of O about k2): 3 coefficients for the cosine, not 9
    th2 = sp.atan2(chop(sp.expand((k2.T * O.cross(z))[0])), (O.T * z)[0] - a2**2)
    from drillrivet.symbolic.subproblems import SymbolicSolutions
    return SymbolicSolutions([(th1, th2)], gamma2 >= 0), th1, th2


# ---------------------------------------------------------------------------------------------
def _direction_step(d: Derivation, m: Machine, src) -> tuple[str, str, sp.Matrix, sp.Matrix]:
    """Choose the subproblem-2 form; returns (j1, j2, k1, k2) with j2 the free axis."""
    sm = d.sm
    rev_t = [j for j in m.tool_chain if m.joints[j].revolute and j not in m.locked]
    rev_w = [j for j in m.work_chain if m.joints[j].revolute and j not in m.locked]
    rev = rev_t + rev_w
    locked_rev = [j for j in m.tool_chain + m.work_chain if m.joints[j].revolute and j in m.locked]
    for j in locked_rev:
        if m.locked[j] != 0:
            raise StructureError(f"locked.{j}", "a locked revolute joint must be locked at 0 "
                                 "(its axis would otherwise move the later axes)", src)
    if len(rev) != 2:
        names = f" ({', '.join(rev)})" if rev else ""
        if len(rev) < 2:
            raise StructureError(
                "joints", f"{len(rev)} revolute joint{'s' if len(rev) != 1 else ''}{names} in the tool "
                "and work chains: setting a direction needs exactly 2 (a machine with fewer cannot "
                "orient the tool along an arbitrary target direction)", src)
        raise StructureError(
            "joints", f"{len(rev)} revolute joints{names} in the tool and work chains: the direction "
            "has 2 degrees of freedom, so the machine is redundant; fix all but 2 with "
            f"`locked: {{{rev[-1]}: 0}}`", src)
    u = sm.tool_axis
    ax = {j: sm.axes[j] for j in rev}
    if len(rev_t) == 1:
        (j1,), (j2,) = rev_t, rev_w
        k1, k2 = ax[j1], ax[j2]
        form = (f"one revolute joint in each chain: R({j1}) u = R({j2}) O, subproblem 2 with "
                f"k1 = w_{j1}, k2 = w_{j2}")
    elif len(rev_t) == 2:
        j2, j1 = rev_t                     # R(w1 t1) R(w2 t2) u = O -> R(w2, t2) u = R(-w1, t1) O
        k1, k2 = ax[j1], -ax[j2]
        form = (f"both revolute joints in the tool chain: R({j1}) u = R(-w_{j2}, {j2}) O, "
                f"subproblem 2 with k1 = w_{j1}, k2 = -w_{j2}")
    else:
        j1, j2 = rev_w                     # u = R(w1 t1) R(w2 t2) O -> R(-w1, t1) u = R(w2, t2) O
        k1, k2 = -ax[j1], ax[j2]
        form = (f"both revolute joints in the work chain: R(-w_{j1}, {j1}) u = R({j2}) O, "
                f"subproblem 2 with k1 = -w_{j1}, k2 = w_{j2}")
    kf1, kf2 = np.array(k1, float).ravel(), np.array(k2, float).ravel()
    ang = axis_angle(kf1, kf2)
    if ang < PARALLEL_TOL:
        near = "" if ang == 0 else (f" (angle {ang:.3g} rad = {np.degrees(ang):.3g} deg, below "
                                    f"{PARALLEL_TOL:g} rad: the closed form would divide by sin^2 of it)")
        raise StructureError("joints", f"revolute axes {j1} and {j2} are parallel{near}: the tool "
                             "direction can turn about one axis only", src)
    if _parallel(kf1, np.array(u, float).ravel()):
        raise StructureError("tool.axis", f"the tool axis is along the {j1} axis: turning {j1} does not "
                             "move it, so the direction has one degree of freedom", src)
    d.decomposition.append(f"direction: {form}; two roots s = +-1; degenerate where O is parallel "
                           f"to ±{axis_label(kf2).removeprefix('-')} ({j2} turns freely)")
    return j1, j2, k1, k2


#: the derivation's time budget (s): beyond it a DerivationTimeoutError, never an endless run
DERIVE_TIMEOUT = 300.0
TIMEOUT_ENV = "DRILLRIVET_DERIVE_TIMEOUT"


def derive(machine: Machine | None = None, *, timeout: float | None = None) -> Derivation:
    """Derive the closed-form inverse solution of a machine (symbolic geometry).

    Raises :class:`~drillrivet.foundation.errors.StructureError` for a structure outside the class, and
    :class:`~drillrivet.foundation.errors.DerivationTimeoutError` past ``timeout`` seconds (default
    ``$DRILLRIVET_DERIVE_TIMEOUT`` or :data:`DERIVE_TIMEOUT`; enforced by an interval timer in
    the main thread of a POSIX process, elsewhere unbounded).
    """
    import os
    import signal
    import threading

    if timeout is None:
        timeout = float(os.environ.get(TIMEOUT_ENV) or DERIVE_TIMEOUT)
    name = (machine.name if machine is not None else "seed000")
    step = ["direction"]
    if timeout <= 0 or not hasattr(signal, "setitimer") or threading.current_thread() is not threading.main_thread():
        return _derive(machine, step)

    def expired(signum, frame):
        from drillrivet.foundation.errors import DerivationTimeoutError
        raise DerivationTimeoutError(name, step[0], timeout)

    old = signal.signal(signal.SIGALRM, expired)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        return _derive(machine, step)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _derive(machine: Machine | None, step: list) -> Derivation:
    sm = SymbolicMachine(machine)
    m = sm.machine
    src = m.source
    d = Derivation(sm)
    q = sm.q
    P = sp.Matrix(TARGET_POINT)
    O = sp.Matrix(TARGET_NORMAL)

    measured = sm.measured

    # 1. direction: subproblem 2 ------------------------------------------------------------
    ja, jb, k1, k2 = _direction_step(d, m, src)
    k12 = np.cross(np.array(k1, float).ravel(), np.array(k2, float).ravel())
    d.reach_tol = REACH_TOL / float(k12 @ k12)
    if measured:
        sol, th_a, th_b = _sp2_measured(d, sm.tool_axis, O, k1, k2)
    else:
        sol = sp2(sm.tool_axis, O, k1, k2, root_sign=S)
        th_a, th_b = sol.thetas[0]
        sqrts = sorted({a for a in (th_a.atoms(sp.Pow) | th_b.atoms(sp.Pow)) if a.exp == sp.Rational(1, 2)},
                       key=sp.default_sort_key)
        h_sym = sp.Symbol("h", real=True)
        root = None
        if len(sqrts) == 1:
            root = sqrts[0]
            th_a = _strip_positive(th_a.subs(root, H), H).subs(H, h_sym)
            th_b = _strip_positive(th_b.subs(root, H), H).subs(H, h_sym)
            d.assignments.append((h_sym, root))
            d.steps.append(("gamma", r"\gamma = s\,h,\quad h = " + sp.latex(root), root))
    d.steps.append(("subproblem 2", rf"e^{{\hat\omega_{{{ja}}} {ja}}} u = e^{{\hat\omega_{{{jb}}} {jb}}}\,O", sol))
    d.assignments += [(q[ja], th_a), (q[jb], th_b)]
    # the singular form: jb free, ja from subproblem 1 on (u, R(k2, free) O)
    from drillrivet.symbolic.screw import rotation
    z = rotation(k2, FREE) * O
    th_a_sing = sp1(sm.tool_axis, z, k1).thetas[0][0]
    reach = _reachable_signs(k1, k2, sm.tool_axis)
    th_a_sing = chop(sp.expand(th_a_sing)) if measured else sp.simplify(th_a_sing)
    d.singular = SingularForm(jb, ja, tuple(k2), reach, [(q[jb], FREE), (q[ja], th_a_sing)])

    # 2. position: linear in the prismatic joints of the tool and work chains -----------------
    step[0] = "position"
    lin = [j for j in m.tool_chain + m.work_chain if not m.joints[j].revolute and j not in m.locked]
    world_target = (sm.work() * sp.Matrix([*P, 1]))[:3, 0]
    eqs = world_target - sm.tool_tip()
    if len(lin) != 3:
        more = (f"; fix the redundant ones with `locked:`" if len(lin) > 3 else "")
        raise StructureError("joints", f"{len(lin)} prismatic joint{'s' if len(lin) != 1 else ''} "
                             f"({', '.join(lin) or 'none'}) in the tool and work chains: the position "
                             f"needs exactly 3{more}", src)
    if measured:
        solved = [_position_measured(d, sm, lin, P)]
    else:
        N = eqs.jacobian([q[j] for j in lin])
        _check_regular(N, lin, [q[ja], q[jb]], m, src)
        if N.free_symbols:      # angle-dependent: Cramer's rule on c, s (sympy's rref over the
            solved = [_cramer(N, eqs, [q[j] for j in lin], [q[ja], q[jb]])]   # EX domain: minutes)
        else:
            solved = sp.solve(list(eqs), [q[j] for j in lin], dict=True)
        if len(solved) != 1:
            raise StructureError("joints", f"the position equations are not uniquely solvable for {lin}", src)
        for j in lin:
            e = _trig_cancel(solved[0][q[j]], [q[ja], q[jb]])
            d.assignments.append((q[j], _tidy(e, [q[ja], q[jb]])))
    d.steps.append(("position", r"g_W\,(o_W + P) = g_T\,p_t", solved[0]))
    d.decomposition.append(f"position: linear in {', '.join(lin)} " + ("(measured axes: named vectors joint by joint, a 3x3 solve)" if measured else "(symbolic solve, regular)"))

    # 3. supports ----------------------------------------------------------------------------
    step[0] = "supports and opposed tool"
    work_angles = [q[j] for j in (ja, jb) if j in m.work_chain]
    for c in sm.column_at:
        d.assignments.append((sp.Symbol(c, real=True), _tidy(sm.column_height(c), work_angles)))
    if sm.column_at:
        d.decomposition.append(f"supports: heights of {', '.join(sm.column_at)} from the work chain's pose")

    # 4. opposed tool ------------------------------------------------------------------------
    angles = {ja, jb}
    solved_joints = set(lin) | {ja, jb} | set(m.locked)
    ot = m.opposed_tool
    if ot is not None:
        rev_o = [j for j in ot.chain if m.joints[j].revolute and j not in solved_joints]
        if len(rev_o) != 1:
            raise StructureError("opposed_tool.chain", f"{len(rev_o)} unsolved revolute joints "
                                 f"({', '.join(rev_o) or 'none'}): its axis needs exactly 1", src)
        ju = rev_o[0]
        i = ot.chain.index(ju)
        R_before = sm.rotation_of(ot.chain[:i])
        R_after = sm.rotation_of(ot.chain[i + 1:])
        target = -sm.tool_direction()
        p_ = sm.opposed_axis if R_after == sp.eye(3) else R_after * sm.opposed_axis
        q_ = target if R_before == sp.eye(3) else R_before.T * target
        if _parallel(np.array(sm.axes[ju], float).ravel(), np.array(p_.subs({v: 0 for v in q.values()}), float).ravel()):
            raise StructureError("opposed_tool.axis", f"the opposed tool axis is along {ju}: it cannot be turned", src)
        a1 = sp1(p_, q_, sm.axes[ju]).thetas[0][0]
        d.assignments.append((q[ju], chop(sp.expand(a1)) if measured else sp.simplify(a1)))
        d.steps.append(("subproblem 1", rf"e^{{\hat\omega_{{{ju}}} {ju}}} u_o = -e^{{\hat\omega_{{{ja}}} {ja}}} u", a1))
        angles.add(ju)
        unknown = [j for j in ot.chain if not m.joints[j].revolute and j not in solved_joints]
        r = sm.opposed_tip_at() - sm.tool_tip()
        if ot.on:
            r = r - sp.nsimplify(float(ot.on), rational=True) * sm.tool_direction()
        Nu = r.jacobian([q[j] for j in unknown])
        if any(e.free_symbols for e in Nu):
            raise StructureError("opposed_tool.chain", "its unsolved prismatic joints must not follow a "
                                 "revolute joint (they must enter the tip equation linearly with constant "
                                 "coefficients)", src)
        if Nu.rank() != len(unknown):
            raise StructureError("opposed_tool.chain", f"its prismatic joints {unknown} are not independent", src)
        r0 = r.subs({q[j]: 0 for j in unknown})
        x = -(Nu.T * Nu).inv() * Nu.T * r0
        for j, e in zip(unknown, x):
            d.assignments.append((q[j], _tidy(e, [q[ja], q[ju]])))
        compat = chop(sp.expand(r0 + Nu * x)) if measured else sp.simplify(r0 + Nu * x)
        d.compatibility = [e for e in compat if e != 0]
        d.steps.append(("opposed tip", r"g_O\,p_o = g_T\,p_t + \mathrm{on}\; g_T u", dict(zip(unknown, x))))
        d.decomposition.append(
            f"opposed tool: {ju} by subproblem 1 (axis opposite to the tool's), "
            f"{', '.join(unknown)} by a linear solve; compatibility: "
            f"{', '.join(str(e) + ' = 0' for e in d.compatibility) or 'none'}")
    d.angles = tuple(str(a) for a in (ja, jb) + ((ju,) if ot is not None else ()))
    step[0] = "algebraic form"
    d.algebraic = _algebraic(d.assignments, angles, None if measured else root, measured)
    # the singular form reuses every assignment after the two angles
    direction = {"zk", "h", "zx", "zy", "zz", ja, jb} | {f"{p}{j}" for p in "xyrcs" for j in (ja, jb)}
    d.singular.assignments += [(v, e) for v, e in d.assignments if str(v) not in direction]
    d.outputs = tuple(str(v) for v, _ in d.assignments if str(v) in m.joints or str(v) in m.columns)
    return d


def _check_regular(N: sp.Matrix, lin, angles, m: Machine, src) -> None:
    """The position solve must be regular: name what the structure lacks if it is not."""
    det = N.det()
    if is_measured(det):
        det = chop(sp.expand(det))
        rng = np.random.default_rng(0)
        if det != 0 and abs(float(det.subs({a: float(rng.uniform(-1, 1)) for a in angles}))) > 1e-9:
            return
    else:
        det = sp.simplify(det)
        if det != 0:
            return
    # where det vanishes identically: the prismatic directions at a generic pose
    rng = np.random.default_rng(0)
    vals = {a: float(rng.uniform(-1, 1)) for a in angles}
    Nn = np.array(N.subs(vals).evalf(), dtype=float)
    cols = [Nn[:, i] / np.linalg.norm(Nn[:, i]) for i in range(3)]
    for i in range(3):
        for k in range(i + 1, 3):
            if _parallel(cols[i], cols[k], 1e-9):
                U, S_, Vt = np.linalg.svd(Nn)
                lack = U[:, -1]
                lack = lack / np.max(np.abs(lack)) if np.max(np.abs(lack)) else lack
                lack = lack * np.sign(lack[np.argmax(np.abs(lack))])
                raise StructureError("joints", f"prismatic axes {lin[i]} and {lin[k]} are parallel: "
                                     f"the target cannot be reached along {axis_label(np.round(lack, 12))}", src)
    U, S_, Vt = np.linalg.svd(Nn)
    raise StructureError("joints", f"prismatic axes {', '.join(lin)} lie in one plane: the target cannot "
                         f"be reached along {axis_label(np.round(U[:, -1], 12))}", src)
