"""A machine's derivation from its structure's (:mod:`drillrivet.symbolic.structure`): the axis
values put in at the last step.

:func:`instantiate` puts the machine's directions into the structure's assignments, in order.
A measured machine (some direction a 30-digit Float of its double) goes through the structure's
compiled templates (:mod:`drillrivet.symbolic.structure_template`: every coefficient of every
expanded expression one mpmath evaluation, rounding residue below
:data:`~drillrivet.symbolic.derive_measured.CHOP` removed); a machine whose directions are all
exact (a nominal one: the symbolic proof of the structure) by substitution, exact numbers kept
exact (:func:`_inst`). A named intermediate that becomes a bare symbol or a number is put into
the later ones (w . v = w0_z for an axis along z). Every decision that depends on the values is
taken here, in floating point with the tolerances of :mod:`drillrivet.symbolic.derive_measured`:
parallel axes and the tool axis along k1 (:data:`PARALLEL_TOL`, by
:func:`drillrivet.symbolic.derive._direction_step`, which also names the errors), the reachable
signs of the singular direction (:data:`REACH_TOL`), the position solve (N constant: its inverse,
a numpy rank test at 1e-9; N angle-dependent: Cramer's rule over ``detN``), the opposed tool's
axis and its linear solve (Nu a number: a rank test at 1e-9) and its compatibility condition.

The nominal xyzac's exact axes put into its structure's derivation (what the symbolic proof of
the structure takes; a calibrated xyzac gets 30-digit Floats in the same places):

>>> from drillrivet.models.machine import load_machine
>>> from drillrivet.symbolic.structure import derive_structure
>>> m = load_machine("xyzac")
>>> d = instantiate(derive_structure(m), m)
>>> d.expr("h"), d.expr("C")
(sqrt(1 - dz**2), atan2(dx*zy, dy*zy))
"""

from __future__ import annotations

import re

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import StructureError
from drillrivet.symbolic.chains import SymbolicMachine
from drillrivet.symbolic.derive_measured import FREE, REACH_TOL, _check_regular, _parallel, _reachable_signs, \
    assign_position, chop, cramer
from drillrivet.symbolic.structure import StructureDerivation

__all__ = ["instantiate", "derive_measured"]

#: named intermediates put into the later assignments when they instantiate to a symbol or number
_INLINABLE = re.compile(r"w\d+_[xyzk]|z[kxyz]")
#: the position's named vectors (rotated about a joint: collected by its cosine and sine)
_ROTATED = re.compile(r"w\d+_[xyz]")


def _inst(e: sp.Expr, env: dict) -> sp.Expr:
    """``e`` with the numbers of ``env`` put in, without rounding residue, expanded where that
    is not longer; atan2 and square roots kept as they are (the printer and the algebraic form
    recognise them), atan2 not evaluated (its sign analysis of long arguments costs more than
    the rest of the instantiation)."""
    if isinstance(e, sp.atan2):
        return sp.atan2(*(_inst(a, env) for a in e.args), evaluate=False)
    if e.is_Pow and e.exp == sp.S.Half:
        return sp.sqrt(_inst(e.base, env))
    return _tidy_num(e.xreplace(env))


def _tidy_num(e: sp.Expr) -> sp.Expr:
    """An instantiated expression without rounding residue, expanded where that is not longer."""
    if isinstance(e, sp.atan2):
        return sp.atan2(*(_tidy_num(a) for a in e.args), evaluate=False)
    if e.is_Pow and e.exp == sp.S.Half:
        return sp.sqrt(_tidy_num(e.base))
    flat = chop(e)
    full = chop(sp.expand(e))
    return full if sp.count_ops(full) <= sp.count_ops(flat) else flat


class _Put:
    """Instantiation of the structure's expressions for one machine: by its compiled templates
    (:mod:`drillrivet.symbolic.structure_template`) when a direction is measured, by
    substitution (:func:`_inst`, exact numbers kept exact) when all are exact."""

    def __init__(self, sd, env):
        self.env = env
        self.inlined: dict = {}
        self.expanded = False            # the last result expanded anew (not the template's form)
        self.fast = any(getattr(v, "is_Float", False) for v in env.values())
        if self.fast:
            from drillrivet.symbolic.structure_template import compiled
            self.templates, run = compiled(sd)
            self.coeffs = run(env)

    def __call__(self, e):
        self.expanded = True
        if not self.fast:
            return _inst(e, {**self.env, **self.inlined})
        r = self.templates[e].build(self.coeffs)
        if self.inlined and r.free_symbols & self.inlined.keys():
            return _tidy_num(r.xreplace(self.inlined))
        self.expanded = False
        return r

    def substitute(self, e):
        """A whole expression with the numbers put in by substitution (no template)."""
        return e.xreplace({**self.env, **self.inlined})


def _values(sd: StructureDerivation, sm: SymbolicMachine) -> dict:
    """{direction symbol: the machine's number} for every direction of the structure."""
    ssm = sd.ssm
    pairs = [(ssm.axes[j], sm.axes[j]) for j in ssm.axes] + [(ssm.tool_axis, sm.tool_axis)]
    if ssm.support_direction is not None:
        pairs.append((ssm.support_direction, sm.support_direction))
    if ssm.opposed_axis is not None:
        pairs.append((ssm.opposed_axis, sm.opposed_axis))
    return {s: v for syms, vals in pairs for s, v in zip(syms, vals)}


def _floats(v) -> np.ndarray:
    return np.array([float(x) for x in v], float)


def derive_measured(sm: SymbolicMachine, step: list | None = None):
    """A measured machine's derivation: its structure's (derived once per process), instantiated.
    The direction's errors (joint count, parallel axes, the tool axis along k1) come first, as
    from the exact derivation."""
    from drillrivet.symbolic.derive import Derivation, _direction_step
    from drillrivet.symbolic.structure import derive_structure

    _direction_step(Derivation(sm), sm.machine, sm.machine.source)
    return instantiate(derive_structure(sm.machine), sm.machine, sm, step)


def instantiate(sd: StructureDerivation, machine, sm: SymbolicMachine | None = None, step: list | None = None):
    """The :class:`~drillrivet.symbolic.derive.Derivation` of ``machine`` (of ``sd``'s structure)."""
    from drillrivet.symbolic.derive import Derivation, SingularForm, _direction_step
    from drillrivet.symbolic.derive_algebra import _algebraic, _tidy

    sm = sm or SymbolicMachine(machine)
    m, src, q = sm.machine, machine.source, sm.q
    step = step if step is not None else ["direction"]
    d = Derivation(sm)
    ja, jb, k1, k2 = _direction_step(d, m, src)          # the errors and decisions on the values
    if (ja, jb) != (sd.ja, sd.jb):
        raise AssertionError(f"structure pair {(sd.ja, sd.jb)} != machine's {(ja, jb)}")
    k12 = np.cross(_floats(k1), _floats(k2))
    d.reach_tol = REACH_TOL / float(k12 @ k12)
    env = _values(sd, sm)
    inst = _Put(sd, env)

    def put(v, e):
        """Append v = e instantiated, or put e into the later ones (a symbol or number); a
        rotated vector collected by the joint's cosine and sine (Rodrigues' factored form: the
        module's operations of the machine-by-machine derivation)."""
        e = inst(e)
        if inst.expanded and _ROTATED.fullmatch(str(v)):     # an inlined symbol was put in
            e = sp.collect(e, sorted(e.atoms(sp.cos, sp.sin), key=sp.default_sort_key))
        if _INLINABLE.fullmatch(str(v)) and (e.is_Symbol or e.is_Number):
            inst.inlined[v] = e
        else:
            d.assignments.append((v, e))
        return e

    for v, e in sd.assignments:
        if str(v) == "zx":
            step[0] = "position"
        put(v, e)
    th_a, th_b = dict(d.assignments)[q[ja]], dict(d.assignments)[q[jb]]
    h_expr = dict(d.assignments).get(sp.Symbol("h", real=True))
    d.steps.append(("gamma", r"\gamma = s\,h,\quad h = " + sp.latex(h_expr), h_expr))
    d.steps.append(("subproblem 2", rf"e^{{\hat\omega_{{{ja}}} {ja}}} u = e^{{\hat\omega_{{{jb}}} {jb}}}\,O",
                    (th_a, th_b)))
    reach = _reachable_signs(k1, k2, sm.tool_axis)
    d.singular = SingularForm(jb, ja, tuple(k2), reach, [(q[jb], FREE), (q[ja], inst(sd.singular_angle))])

    _solve_position(d, sd, inst, m, src)
    step[0] = "supports and opposed tool"
    for sym, expr, work_angles in sd.columns:
        d.assignments.append((sym, _tidy(inst(expr), work_angles)))
    if sd.columns:
        d.decomposition.append(f"supports: heights of {', '.join(str(c) for c, _, _ in sd.columns)} "
                               "from the work chain's pose")
    angles = {ja, jb}
    if sd.opposed is not None:
        angles.add(_solve_opposed(d, sd, inst, m, src, _tidy))
    d.angles = tuple(str(a) for a in (ja, jb)) + ((sd.opposed["ju"],) if sd.opposed is not None else ())
    step[0] = "algebraic form"
    d.algebraic = _algebraic(d.assignments, angles, None, True)
    direction = {"zk", "h", "zx", "zy", "zz", ja, jb} | {f"{p}{j}" for p in "xyrcs" for j in (ja, jb)}
    d.singular.assignments += [(v, e) for v, e in d.assignments if str(v) not in direction]
    d.outputs = tuple(str(v) for v, _ in d.assignments if str(v) in m.joints or str(v) in m.columns)
    return d


def _solve_position(d, sd: StructureDerivation, inst, m, src) -> None:
    """N q = b with N's numbers put in: its inverse when it is constant (regular: numpy's rank at
    1e-9, else the StructureError of :func:`_check_regular`), Cramer's rule over a named
    determinant ``detN`` when it depends on the angles."""
    q, lin = d.sm.q, list(sd.lin)
    N = sd.N.applyfunc(inst)
    b = sd.b.applyfunc(inst)
    if not N.free_symbols:
        if np.linalg.matrix_rank(np.array(N.evalf(), dtype=float), tol=1e-9) < 3:
            _check_regular(N, lin, [], m, src)
        x = chop(N.inv() * b).applyfunc(sp.expand)
    else:
        det = chop(sp.expand(N.det()))
        if det == 0:
            raise StructureError("joints", f"the position equations are singular in {', '.join(lin)} at "
                                 "every pose (their directions stay in one plane)", src)
        x = cramer(d, N, b, det)
    out = assign_position(d, q, lin, x)
    d.steps.append(("position", r"g_W\,(o_W + P) = g_T\,p_t", out))
    d.decomposition.append(f"position: linear in {', '.join(lin)} (measured axes: the structure's "
                           "derivation with these axes put in, named vectors joint by joint, a 3x3 solve)")


def _solve_opposed(d, sd: StructureDerivation, inst, m, src, tidy) -> str:
    """The opposed tool's joint angle and prismatic joints with the machine's numbers."""
    from drillrivet.symbolic.derive_algebra import _record_opposed

    o, sm = sd.opposed, d.sm
    q, ju, unknown = sm.q, sd.opposed["ju"], sd.opposed["unknown"]
    p0 = inst.substitute(o["p"]).subs({v: 0 for v in q.values()})
    if _parallel(_floats(sm.axes[ju]), _floats(p0)):
        raise StructureError("opposed_tool.axis", f"the opposed tool axis is along {ju}: it cannot be turned", src)
    a1 = inst(o["angle"])
    d.assignments.append((q[ju], a1))
    d.steps.append(("subproblem 1", rf"e^{{\hat\omega_{{{ju}}} {ju}}} u_o = -e^{{\hat\omega_{{{sd.ja}}} {sd.ja}}} u", a1))
    Nu = o["Nu"].applyfunc(inst)
    if np.linalg.matrix_rank(np.array(Nu.evalf(), dtype=float), tol=1e-9) != len(unknown):
        raise StructureError("opposed_tool.chain", f"its prismatic joints {unknown} are not independent", src)
    r0 = o["r0"].applyfunc(inst)
    x = -(Nu.T * Nu).inv() * Nu.T * r0
    for j, e in zip(unknown, x):
        d.assignments.append((q[j], tidy(e, [q[sd.ja], q[ju]])))
    _record_opposed(d, ju, unknown, x, chop(sp.expand(r0 + Nu * x)))
    return ju
