"""The machine's inverse solution, derived by program from the PoE chains (seed 000, Sect. 2).

Steps (each kept, with its sympy expression, in :class:`Derivation.steps` for the report):

1. Rotation (Eq. 7-11). Prismatic joints do not turn vectors, so the lower tool axis in the
   bracket frame is R_B(B)^T R_A2(A2) u_lower = O, i.e. R_A2(A2) u_lower = R_B(B) O:
   Paden–Kahan subproblem 2 with k1 = w_A2, p1 = u_lower, k2 = w_B, p2 = O. Its two roots
   gamma = s sqrt(gamma^2), s = +-1, give (A2, B) and (pi - A2, B + pi).
2. Translation (Eq. 12-14). With the angles known, g_bw(Z, B) P = g_lower(X, Y2, A2) O_t is
   linear in the prismatic joints X, Y2, Z: solved exactly.
3. POGO columns. Z_i is the vertical displacement of column i's ball point under (Z, B).
4. Upper chain (Eq. 15-16). Upper tool axis opposite to the lower one: subproblem 1 for A1.
   Upper tool tip on the bucking-bar point: linear in Y1, Z5; the component of the equation
   that Y1 and Z5 cannot move is a condition on the geometry (``compatibility``): for this
   structure x(P_A1) = x(O_t), the coaxial assumption of Eq. (15).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from drillrivet.models.machine import Machine
from drillrivet.symbolic.chains import SymbolicMachine
from drillrivet.symbolic.subproblems import sp1, sp2

TARGET_POINT = sp.symbols("px py pz", real=True)
TARGET_NORMAL = sp.symbols("dx dy dz", real=True)
S = sp.Symbol("s", real=True)          # root sign of A2: +1 principal, -1 the other branch
H = sp.Symbol("h", positive=True)      # sqrt(gamma^2) > 0 away from the singularity


@dataclass
class Derivation:
    sm: SymbolicMachine
    #: ordered (variable, expression): each expression uses the target, the geometry
    #: symbols, s and variables assigned before it
    assignments: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    compatibility: list[sp.Expr] = field(default_factory=list)
    steps: list[tuple[str, str, object]] = field(default_factory=list)

    #: the same solution without trigonometric calls of derived angles: cos/sin of each
    #: angle atan2(y, x) as x/r, y/r, simplified under |O| = 1 and s^2 = 1 (for generated code)
    algebraic: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)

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


def _strip_positive(expr: sp.Expr, h: sp.Symbol) -> sp.Expr:
    """atan2(h*a, h*b) -> atan2(a, b) for a positive symbol h."""
    def repl(y, x):
        y2, x2 = sp.cancel(y / h), sp.cancel(x / h)
        if not (y2.has(h) or x2.has(h)):
            return sp.atan2(y2, x2)
        return sp.atan2(y, x)
    return expr.replace(sp.atan2, repl)


def _unit_normal(expr: sp.Expr) -> sp.Expr:
    """Simplify with s^2 = 1 and dx^2 + dy^2 + dz^2 = 1 (normalised input), h = sqrt(dx^2 + dz^2)."""
    dx, dy, dz = TARGET_NORMAL
    h = sp.Symbol("h", real=True)
    e = sp.expand(expr).subs(S**2, 1).subs(h, sp.sqrt(dx**2 + dz**2))
    e = sp.expand(e).subs(dx**2 + dy**2 + dz**2, 1).subs(sp.sqrt(dx**2 + dz**2), h)
    return sp.simplify(e)


def _algebraic(assignments, angles) -> list[tuple[sp.Symbol, sp.Expr]]:
    """Replace cos/sin of derived angles by symbols cX, sX defined as x/r, y/r of atan2(y, x).

    An angle whose cosine and sine equal an earlier angle's is assigned that angle (A1 = A2).
    """
    out, trig, exprs, seen = [], {}, {}, {}
    for v, e in assignments:
        e = e.subs(trig)
        if str(v) in angles:
            y, x = e.args if isinstance(e, sp.atan2) else (sp.sin(e), sp.cos(e))
            r = _unit_normal(sp.sqrt((x**2 + y**2).subs(exprs)))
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


def _tidy(expr: sp.Expr, angles) -> sp.Expr:
    trig = [f(a) for a in angles for f in (sp.cos, sp.sin)]
    return sp.collect(sp.expand(expr), trig, sp.factor)


def derive(machine: Machine | None = None) -> Derivation:
    """Derive the closed-form inverse solution of the machine (symbolic geometry)."""
    sm = SymbolicMachine(machine)
    m = sm.machine
    d = Derivation(sm)
    q = sm.q
    P = sp.Matrix(TARGET_POINT)
    O = sp.Matrix(TARGET_NORMAL)

    # 1. rotation: subproblem 2 ---------------------------------------------------------
    rot_lower = [j for j in m.chains["lower"] if m.joints[j].revolute]
    rot_bracket = [j for j in m.chains["bracket"] if m.joints[j].revolute]
    if len(rot_lower) != 1 or len(rot_bracket) != 1:
        raise NotImplementedError("derivation expects one rotary joint in the lower chain and one in the bracket")
    ja, jb = rot_lower[0], rot_bracket[0]
    sol = sp2(sm.tool_axes["lower"], O, sm.axes[ja], sm.axes[jb], root_sign=S)
    th_a, th_b = sol.thetas[0]
    # the radicand of gamma: find the sqrt and name it h
    sqrts = sorted({a for a in (th_a.atoms(sp.Pow) | th_b.atoms(sp.Pow)) if a.exp == sp.Rational(1, 2)},
                   key=sp.default_sort_key)
    h_sym = sp.Symbol("h", real=True)
    if len(sqrts) == 1:
        root = sqrts[0]
        th_a = _strip_positive(th_a.subs(root, H), H).subs(H, h_sym)
        th_b = _strip_positive(th_b.subs(root, H), H).subs(H, h_sym)
        d.assignments.append((h_sym, root))
        d.steps.append(("gamma", r"\gamma = s\,h,\quad h = " + sp.latex(root), root))
    d.steps.append(("subproblem 2", r"e^{\hat\omega_{A2} A_2} u = e^{\hat\omega_B B}\,O", sol))
    d.assignments += [(q[ja], th_a), (q[jb], th_b)]

    # 2. translation: linear in the prismatic joints of the lower and bracket chains -------
    lin = [j for c in ("lower", "bracket") for j in m.chains[c] if not m.joints[j].revolute]
    lin = list(dict.fromkeys(lin))
    world_rivet = (sm.bracket() * sp.Matrix([*P, 1]))[:3, 0]
    eqs = list(world_rivet - sm.lower_tip())
    solved = sp.solve(eqs, [q[j] for j in lin], dict=True)
    if len(solved) != 1:
        raise RuntimeError(f"translation equations not uniquely solvable for {lin}")
    for j in lin:
        d.assignments.append((q[j], _tidy(solved[0][q[j]], [q[ja], q[jb]])))
    d.steps.append(("translation", r"g_{bw}(Z,B)\,P = g_{lower}(X,Y_2,A_2)\,O_t", solved[0]))

    # 3. POGO columns -------------------------------------------------------------------
    for c in sm.column_at:
        z = sp.Symbol(c, real=True)
        d.assignments.append((z, _tidy(sm.column_height(c), [q[jb]])))

    # 4. upper chain --------------------------------------------------------------------
    rot_upper = [j for j in m.chains["upper"] if m.joints[j].revolute]
    if len(rot_upper) != 1:
        raise NotImplementedError("derivation expects one rotary joint in the upper chain")
    ju = rot_upper[0]
    lower_axis_world = sm.lower_axis()
    a1 = sp1(sm.tool_axes["upper"], -lower_axis_world, sm.axes[ju]).thetas[0][0]
    d.assignments.append((q[ju], sp.simplify(a1)))
    d.steps.append(("subproblem 1", r"e^{\hat\omega_{A1} A_1} u_{upper} = -e^{\hat\omega_{A2} A_2} u_{lower}", a1))

    unknown = [j for j in m.chains["upper"] if not m.joints[j].revolute and j not in lin]
    r = sm.upper_tip() - sm.lower_tip()
    N = r.jacobian([q[j] for j in unknown])
    if any(e.free_symbols for e in N):
        raise NotImplementedError("upper prismatic joints must enter linearly")
    r0 = r.subs({q[j]: 0 for j in unknown})
    x = -(N.T * N).inv() * N.T * r0
    for j, e in zip(unknown, x):
        d.assignments.append((q[j], _tidy(e, [q[ja], q[ju]])))
    compat = sp.simplify(r0 + N * x)
    d.compatibility = [e for e in compat if e != 0]
    d.steps.append(("upper tip", r"g_{upper}(X,Y_1,Z_5,A_1)\,t_1 = g_{lower}(X,Y_2,A_2)\,O_t", dict(zip(unknown, x))))
    d.algebraic = _algebraic(d.assignments, {ja, jb, ju})
    return d
