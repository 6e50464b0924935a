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

The sympy rewrites of the steps are in :mod:`drillrivet.symbolic.derive_algebra`, the steps of a
measured machine (float axes) and the derivation's symbols and tolerances in
:mod:`drillrivet.symbolic.derive_measured`; the public names are re-exported here. A measured
machine's derivation is its structure's (:mod:`drillrivet.symbolic.structure`: derived once per
process with every direction as symbols) with its numbers put in
(:mod:`drillrivet.symbolic.structure_instantiate`); ``_derive(machine, step, structure=False)``
derives it machine by machine instead (the same formulas: kept for comparison).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import StructureError
from drillrivet.models.machine import Machine
from drillrivet.foundation.rotations import axis_label
from drillrivet.symbolic.chains import SymbolicMachine
from drillrivet.symbolic.derive_algebra import _algebraic, _cramer, _record_opposed, _strip_positive, _tidy, _trig_cancel
from drillrivet.symbolic.derive_measured import (  # the symbols and tolerances re-exported here
    CHOP as CHOP,
    FREE,
    H,
    PARALLEL_TOL,
    REACH_TOL,
    TARGET_NORMAL,
    TARGET_POINT,
    S,
    _check_regular,
    _parallel,
    _position_measured,
    _reachable_signs,
    _sp2_measured,
    axis_angle,
    chop,
)
from drillrivet.symbolic.subproblems import sp1, sp2

__all__ = ["Derivation", "SingularForm", "derive", "TARGET_POINT", "TARGET_NORMAL", "S", "FREE"]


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


def _derive(machine: Machine | None, step: list, *, structure: bool = True) -> Derivation:
    sm = SymbolicMachine(machine)
    if sm.measured and structure:   # float axes: the structure's derivation, the values put in
        from drillrivet.symbolic.structure_instantiate import derive_measured

        return derive_measured(sm, step)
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
        _record_opposed(d, ju, unknown, x, chop(sp.expand(r0 + Nu * x)) if measured else sp.simplify(r0 + Nu * x))
    d.angles = tuple(str(a) for a in (ja, jb) + ((ju,) if ot is not None else ()))
    step[0] = "algebraic form"
    d.algebraic = _algebraic(d.assignments, angles, None if measured else root, measured)
    # the singular form reuses every assignment after the two angles
    direction = {"zk", "h", "zx", "zy", "zz", ja, jb} | {f"{p}{j}" for p in "xyrcs" for j in (ja, jb)}
    d.singular.assignments += [(v, e) for v, e in d.assignments if str(v) not in direction]
    d.outputs = tuple(str(v) for v, _ in d.assignments if str(v) in m.joints or str(v) in m.columns)
    return d
