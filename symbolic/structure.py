"""One derivation per *structure*: the closed form with every axis direction as symbols.

A measured or calibrated machine (float axes, :func:`drillrivet.symbolic.chains.is_measured`)
has the structure of its nominal one: the same joint kinds in the same chains, the same locked
joints, opposed tool and supports. :func:`derive_structure` derives that structure once per
process with every direction a symbol (``k_<joint>_x..z``, ``k_tool``, ``k_support``,
``k_opposed``: :class:`StructuralMachine`), through the named-intermediate steps of
:mod:`drillrivet.symbolic.derive_measured` (subproblem 2 through zk = k2 . O, h and the common
point z; the position joint by joint in Rodrigues' form; no expansion of products of
directions). :func:`drillrivet.symbolic.structure_instantiate.instantiate` puts a machine's axis
values in at the last step and takes every decision that depends on them in floating point.

What decides the form of the derivation is :func:`structure_key`; the axis values are not in it:

>>> from drillrivet.models.machine import load_machine
>>> m = load_machine("xyzac")
>>> key = structure_key(m)
>>> key[-1]            # the revolute pair of subproblem 2, k1 = -w_A, k2 = w_C (table-table)
('pair', ('A', 'C', -1, 1))
>>> import dataclasses, numpy as np
>>> A = dataclasses.replace(m.joints["A"], axis=np.array([0.9999995, 1e-3, 0.0]))
>>> structure_key(m.replace(joints={**m.joints, "A": A})) == key       # A's axis 1 mrad off
True

The cache lives in this process only: nothing is written to or read back from disk (a
derivation is never unpickled or evaluated from a file).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from drillrivet.foundation.errors import StructureError
from drillrivet.symbolic.chains import SymbolicMachine, opposed_tip, point_symbols
from drillrivet.symbolic.derive_measured import FREE, TARGET_NORMAL, TARGET_POINT, S, VectorNamer
from drillrivet.symbolic.screw import rotation

__all__ = ["structure_key", "StructuralMachine", "StructureDerivation", "derive_structure"]


def _dot(a, b):
    return (a.T * b)[0]


def _pair(m) -> tuple[str, str, int, int]:
    """(j1, j2, sign1, sign2): the revolute joints of subproblem 2, k1 = sign1 w_j1 and k2 =
    sign2 w_j2, j2 the free axis (the rule of :func:`drillrivet.symbolic.derive._direction_step`,
    which names the errors; here only the structure's choice)."""
    rev_t = [j for j in m.tool_chain if m.joints[j].revolute and j not in m.locked]
    rev_w = [j for j in m.work_chain if m.joints[j].revolute and j not in m.locked]
    if len(rev_t) + len(rev_w) != 2:
        raise StructureError("joints", f"{len(rev_t) + len(rev_w)} revolute joints in the tool and work "
                             "chains: setting a direction needs exactly 2", m.source)
    if len(rev_t) == 1:
        return rev_t[0], rev_w[0], 1, 1
    if len(rev_t) == 2:
        return rev_t[1], rev_t[0], 1, -1
    return rev_w[0], rev_w[1], -1, 1


def structure_key(machine) -> tuple:
    """What decides the form of the derivation, as data: joint kinds and names in their order,
    the chains (the tool/work split), the geometry parameters' names, the locked joints (and
    their values: a locked prismatic joint's offset), the opposed tool and the supports present,
    and which revolute pair goes to subproblem 2. Not the axis directions."""
    m = machine
    roles = ["tool", "work"] + [j for j in m.joints if m.joints[j].revolute] + list(m.columns)
    ot = m.opposed_tool
    opposed = None if ot is None else (tuple(ot.chain), float(ot.on), bool(ot.symbolic),
                                       ot.point_name, ot.offset_name)
    return (("joints", tuple((j, jt.type) for j, jt in m.joints.items())),
            ("tool_chain", tuple(m.tool_chain)), ("work_chain", tuple(m.work_chain)),
            ("points", tuple((r, m.point_parameter(r)[0]) for r in roles)),
            ("locked", tuple(sorted((j, float(v)) for j, v in m.locked.items()))),
            ("opposed_tool", opposed),
            ("supports", None if m.supports is None else tuple(m.supports.columns)),
            ("pair", _pair(m)))


def axis_symbols(name: str) -> sp.Matrix:
    """A direction as three symbols (Dummies: they never reach the printed module, and cannot
    meet a geometry parameter's name)."""
    return sp.Matrix([sp.Dummy(f"k_{name}_{c}", real=True) for c in "xyz"])


class StructuralMachine(SymbolicMachine):
    """:class:`SymbolicMachine` with every direction a symbol: built from a machine's structure
    only (names, kinds, chains, locked values); its axis values are never read."""

    def __init__(self, machine):                    # noqa: super().__init__ reads the axes: not called
        self.machine = m = machine
        self.q = {j: sp.Symbol(j, real=True) for j in m.joints}
        self.axes = {j: axis_symbols(j) for j in m.joints}
        self.tool_axis = axis_symbols("tool")
        self.tool_point = point_symbols(m.point_parameter("tool")[0])
        self.work_origin = point_symbols(m.point_parameter("work")[0])
        self.joint_points = {j: point_symbols(m.point_parameter(j)[0])
                             for j, jt in m.joints.items() if jt.revolute}
        self.column_at = {c: point_symbols(m.point_parameter(c)[0]) for c in m.columns}
        self.support_direction = axis_symbols("support") if m.supports else None
        ot = m.opposed_tool
        self.opposed_axis = axis_symbols("opposed") if ot is not None else None
        self.opposed_tip = opposed_tip(ot, self.opposed_axis)
        self.locked = {j: sp.nsimplify(float(v), rational=True) for j, v in m.locked.items()}
        self.measured = True

    def directions(self) -> dict[str, tuple[sp.Matrix, object]]:
        """{role: (symbols, the machine's direction)} of every direction of the structure."""
        m = self.machine
        out = {f"joint {j}": (self.axes[j], m.joints[j].axis) for j in m.joints}
        out["tool axis"] = (self.tool_axis, m.tool_axis)
        if self.support_direction is not None:
            out["support direction"] = (self.support_direction, m.supports.direction)
        if self.opposed_axis is not None:
            out["opposed tool axis"] = (self.opposed_axis, m.opposed_tool.axis)
        return out


@dataclass
class StructureDerivation:
    """The derivation of a structure (directions as symbols); :func:`instantiate` makes a
    machine's :class:`~drillrivet.symbolic.derive.Derivation` of it."""

    key: tuple
    ssm: StructuralMachine
    ja: str                          # subproblem 2's first joint
    jb: str                          # its second: the free axis at a singular direction
    k1: sp.Matrix
    k2: sp.Matrix
    #: ordered (variable, expression) of the direction and the position's named vectors
    assignments: list = field(default_factory=list)
    #: the other angle at a singular direction (jb = FREE): subproblem 1
    singular_angle: sp.Expr = None
    lin: tuple = ()                  # the position's prismatic joints
    N: sp.Matrix = None              # N q_lin = b (entries: directions, named vectors)
    b: sp.Matrix = None
    columns: list = field(default_factory=list)     # (symbol, height expression)
    #: the opposed tool: ju, its axis p_ and target q_ (subproblem 1), its angle, the unknown
    #: prismatic joints, their (constant) Jacobian Nu and the residual r0 at 0
    opposed: dict | None = None


_CACHE: dict[tuple, StructureDerivation] = {}


def derive_structure(machine) -> StructureDerivation:
    """The derivation of ``machine``'s structure (:func:`structure_key`), derived on first
    request in this process and reused for every machine of the same structure."""
    key = structure_key(machine)
    sd = _CACHE.get(key)
    if sd is None:
        sd = _CACHE[key] = _derive_structure(machine, key)
    return sd


def _sp1(p, q, k) -> sp.Expr:
    """Subproblem 1's angle atan2(k . (p' x q'), p' . q') (primes: projections on the plane
    normal to k), without :func:`drillrivet.symbolic.subproblems.sp1`'s exactness condition (an
    equation of the whole expressions, slow and unused here)."""
    pp, qp = p - k * _dot(k, p), q - k * _dot(k, q)
    return sp.atan2(_dot(k, pp.cross(qp)), _dot(pp, qp))


def _derive_structure(m, key) -> StructureDerivation:
    ssm = StructuralMachine(m)
    q = ssm.q
    P, O = sp.Matrix(TARGET_POINT), sp.Matrix(TARGET_NORMAL)
    ja, jb, sa, sb = _pair(m)
    k1, k2 = sa * ssm.axes[ja], sb * ssm.axes[jb]
    sd = StructureDerivation(key, ssm, ja, jb, k1, k2)
    _direction(sd, P, O)
    _position(sd, P)
    work_angles = [q[j] for j in (ja, jb) if j in m.work_chain]
    sd.columns = [(sp.Symbol(c, real=True), ssm.column_height(c), work_angles) for c in ssm.column_at]
    if m.opposed_tool is not None:
        _opposed(sd)
    return sd


def _direction(sd: StructureDerivation, P, O) -> None:
    """Subproblem 2 R(k1, t1) u = R(k2, t2) O through zk = k2 . O, h = sqrt(gamma^2) and the
    common point z = alpha k1 + beta k2 + s h k1 x k2 (as :func:`_sp2_measured`)."""
    ssm, k1, k2 = sd.ssm, sd.k1, sd.k2
    u, q = ssm.tool_axis, ssm.q
    c, a1 = _dot(k1, k2), _dot(k1, u)
    zk = sp.Symbol("zk", real=True)
    alpha = (a1 - c * zk) / (1 - c**2)
    beta = (zk - c * a1) / (1 - c**2)
    k12 = k1.cross(k2)
    h = sp.Symbol("h", real=True)
    gamma2 = (1 - alpha**2 - beta**2 - 2 * alpha * beta * c) / _dot(k12, k12)     # |O| = 1
    zs = sp.symbols("zx zy zz", real=True)
    z = sp.Matrix(zs)
    sd.assignments += [(zk, _dot(k2, O)), (h, sp.sqrt(gamma2))]
    sd.assignments += list(zip(zs, alpha * k1 + beta * k2 + S * h * k12))
    # sp1(O, z, k2) with k2 . z = k2 . O = zk: atan2(k2 . (O x z), O . z - zk^2)
    sd.assignments += [(q[sd.ja], _sp1(u, z, k1)),
                       (q[sd.jb], sp.atan2(_dot(k2, O.cross(z)), _dot(O, z) - zk**2))]
    sd.singular_angle = _sp1(u, rotation(k2, FREE) * O, k1)


def _position(sd: StructureDerivation, P) -> None:
    """g_W (o_W + P) = g_T p_t through named vectors (:func:`_position_measured`'s program with
    symbolic directions): each side an affine form v0 + sum_j q_j d_j in the prismatic joints,
    applied joint by joint from the chain's end; a revolute joint turns a varying vector in
    Rodrigues' form c v + s (w x v) + (1 - c)(w . v) w with w . v named ``w<k>_k``."""
    ssm, m = sd.ssm, sd.ssm.machine
    q = ssm.q
    lin = [j for j in m.tool_chain + m.work_chain if not m.joints[j].revolute and j not in m.locked]
    if len(lin) != 3:
        more = "; fix the redundant ones with `locked:`" if len(lin) > 3 else ""
        raise StructureError("joints", f"{len(lin)} prismatic joint{'s' if len(lin) != 1 else ''} "
                             f"({', '.join(lin) or 'none'}) in the tool and work chains: the position "
                             f"needs exactly 3{more}", m.source)
    name_vec = VectorNamer(sd.assignments, set(P) | set(q.values()))
    dynamic = name_vec.dynamic

    def rotate(j, v):
        w = ssm.axes[j]
        if not any(e.free_symbols & dynamic for e in v):
            return rotation(w, q[j]) * v
        k = name_vec.next()
        wv = sp.Symbol(f"w{k}_k", real=True)
        sd.assignments.append((wv, _dot(w, v)))
        dynamic.add(wv)
        wxv = w.cross(v)
        c, s_ = sp.cos(q[j]), sp.sin(q[j])
        return sp.Matrix([c * v[i] + s_ * wxv[i] + w[i] * wv * (1 - c) for i in range(3)])

    def apply(chain, v0):
        ds = {}
        for j in reversed(chain):
            if j in ssm.locked:
                if not m.joints[j].revolute:        # a revolute one is locked at 0: identity
                    v0 = v0 + ssm.axes[j] * ssm.locked[j]
                continue
            if not m.joints[j].revolute:
                ds[j] = ds.get(j, sp.zeros(3, 1)) + ssm.axes[j]
                continue
            c = ssm.joint_points[j]
            v0 = rotate(j, name_vec(v0 - c)) + c
            ds = {k: name_vec(rotate(j, dv)) for k, dv in ds.items()}
        return name_vec(v0), ds

    w0, wd = apply(m.work_chain, ssm.work_origin + P)
    t0, td = apply(m.tool_chain, ssm.tool_point)
    sd.lin = tuple(lin)
    sd.N = sp.Matrix.hstack(*[td.get(j, sp.zeros(3, 1)) - wd.get(j, sp.zeros(3, 1)) for j in lin])
    sd.b = w0 - t0


def _opposed(sd: StructureDerivation) -> None:
    """The opposed tool (seed 000's upper effector): its one unsolved revolute joint by
    subproblem 1 (its axis opposite to the tool's), its unsolved prismatic joints by a linear
    solve of its tip onto the tool axis (done at instantiation: Nu is a number there)."""
    ssm, m = sd.ssm, sd.ssm.machine
    q, ot, src = ssm.q, m.opposed_tool, m.source
    solved = set(sd.lin) | {sd.ja, sd.jb} | set(m.locked)
    rev_o = [j for j in ot.chain if m.joints[j].revolute and j not in solved]
    if len(rev_o) != 1:
        raise StructureError("opposed_tool.chain", f"{len(rev_o)} unsolved revolute joints "
                             f"({', '.join(rev_o) or 'none'}): its axis needs exactly 1", src)
    ju = rev_o[0]
    i = ot.chain.index(ju)
    R_before, R_after = ssm.rotation_of(ot.chain[:i]), ssm.rotation_of(ot.chain[i + 1:])
    target = -ssm.tool_direction()
    p_ = ssm.opposed_axis if R_after == sp.eye(3) else R_after * ssm.opposed_axis
    q_ = target if R_before == sp.eye(3) else R_before.T * target
    unknown = [j for j in ot.chain if not m.joints[j].revolute and j not in solved]
    r = ssm.opposed_tip_at() - ssm.tool_tip()
    if ot.on:
        r = r - sp.nsimplify(float(ot.on), rational=True) * ssm.tool_direction()
    Nu = r.jacobian([q[j] for j in unknown])
    if any(e.free_symbols & set(q.values()) for e in Nu):
        raise StructureError("opposed_tool.chain", "its unsolved prismatic joints must not follow a "
                             "revolute joint (they must enter the tip equation linearly with constant "
                             "coefficients)", src)
    sd.opposed = {"ju": ju, "p": p_, "q": q_, "angle": _sp1(p_, q_, ssm.axes[ju]), "unknown": unknown,
                  "Nu": Nu, "r0": r.subs({q[j]: 0 for j in unknown})}
