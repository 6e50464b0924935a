"""Product-of-exponentials chains of a machine, in sympy, built from its description.

Geometry enters as symbols named after the description (``P_A2_y``, ``O_w_z``, ``l_T1``,
``Z3_at_x``; unnamed points as ``tool_point_x``, ``C_point_y``, ...) so that the derived closed
form takes any machine of the same structure; the structure itself (joint types, axis
directions, tool axes, chain order, locked joints) is read from the description and enters as
exact numbers. ``Machine.flat_parameters()`` gives the numbers for the symbols (same names).

For a machine with a tool chain T and a work chain W (seed 000: T = X, Y2, A2 and W = Z, B,
Eq. 2-4 of the paper):

* tool:      g_T = prod_{j in T} e^{xi_j q_j}, tool point p_t, axis u_t;
* work frame: g_W = prod_{j in W} e^{xi_j q_j} g_W(0), g_W(0) = (I, origin);
* opposed tool: g_O = prod_{j in O} e^{xi_j q_j}, tip p_o, axis u_o;
* support column c: height = d . (g_W a_c - a_c), a_c = origin + at_c.
"""

from __future__ import annotations

from fractions import Fraction

import sympy as sp

from drillrivet.models.machine import Machine, default_machine
from drillrivet.symbolic.screw import exp_twist, prismatic_twist, revolute_twist, transform_point, \
    transform_vector

__all__ = ["SymbolicMachine", "exact", "measured", "is_measured", "point_symbols", "opposed_tip", "MEASURED_DIGITS"]


_SURDS = [sp.sqrt(2), sp.sqrt(3), sp.sqrt(6)]
#: working precision (decimal digits) of a measured direction's components: the binary double
#: exactly, and arithmetic whose rounding (~1e-30) stays far below the double's own (1e-16)
MEASURED_DIGITS = 30
#: the largest denominator of an exact rational direction (3/5, 12/13, 28/53 ...); a direction
#: whose rational form needs more is measured (a calibrated or CAD axis, 17 digits)
MAX_DENOMINATOR = 10**6


def exact(v) -> sp.Matrix:
    """A direction from the description in exact numbers (1.0 -> 1, 0.7071067811865476 ->
    sqrt(2)/2 where that keeps a unit vector exactly unit, rationals of small denominators
    (0.6 -> 3/5) where they do).

    >>> exact([0.6, 0.8, 0.0]).T, exact([0.7071067811865476, 0.7071067811865476, 0]).T
    (Matrix([[3/5, 4/5, 0]]), Matrix([[sqrt(2)/2, sqrt(2)/2, 0]]))

    A direction that is neither (a measured one: 0.9999995000000417, 0.0006, 0.0008) enters
    as floats, :data:`MEASURED_DIGITS` digits of the double's exact value, not as a 17-digit
    rational (whose products made 300-digit integers in the generated code):

    >>> exact([0.9999995000000417, 0.000599999900000005, 0.0007999998666666733])[0].is_Float
    True
    """
    # nsimplify's rational form (0.3333333333333333 -> 1/3, within the double's rounding of it)
    # is sought only where one of a small denominator lies within 1e-13 of every component
    # (Fraction.limit_denominator gives the nearest; a random double has one ~1e-12 away):
    # nsimplify costs ~10 ms a component, and a measured direction has none
    if all(abs(Fraction(float(x)).limit_denominator(MAX_DENOMINATOR) - float(x)) < 1e-13 for x in v):
        rational = sp.Matrix([sp.nsimplify(float(x), rational=True) for x in v])
        if all(x.is_Integer for x in rational):
            return rational
        if all(x.q <= MAX_DENOMINATOR for x in rational) and (rational.T * rational)[0] == 1:
            return rational
    surd = sp.Matrix([sp.nsimplify(float(x), _SURDS, tolerance=1e-12) for x in v])
    norm2 = (surd.T * surd)[0] - 1
    # nsimplify finds some surd combination within 1e-12 of any number; one that is not
    # exactly unit shows it at 50 digits (|norm^2 - 1| ~ 1e-13), without sympy's simplify
    # (0.2-0.6 s a measured axis); an exactly unit one evaluates to 0 there and is proven below
    if abs(norm2.evalf(50)) > 1e-40:
        return measured(v)
    if sp.simplify(norm2) == 0:
        return surd
    return measured(v)


def measured(v) -> sp.Matrix:
    """A measured direction: sympy Floats holding the doubles exactly (:data:`MEASURED_DIGITS`)."""
    return sp.Matrix([sp.Float(float(x), MEASURED_DIGITS) for x in v])


def is_measured(e) -> bool:
    """Whether a sympy expression or matrix holds a measured (Float) number."""
    return bool(e.atoms(sp.Float))


def opposed_tip(ot, axis: sp.Matrix | None) -> sp.Matrix | None:
    """The opposed tool's tip as symbols (None without one): its named point, plus its named
    length along ``axis`` (the opposed axis, exact or as symbols), or ``opposed_tip_x..z``."""
    if ot is None:
        return None
    if not ot.symbolic:
        return point_symbols("opposed_tip")
    tip = point_symbols(ot.point_name)
    return tip + sp.Symbol(ot.offset_name, positive=True) * axis if ot.offset_name else tip


def point_symbols(name: str) -> sp.Matrix:
    return sp.Matrix(sp.symbols(f"{name}_x {name}_y {name}_z", real=True))


class SymbolicMachine:
    """The machine's chains with symbolic geometry and joint variables."""

    def __init__(self, machine: Machine | None = None):
        self.machine = machine or default_machine()
        m = self.machine
        self.q = {j: sp.Symbol(j, real=True) for j in m.joints}
        self.axes = {j: exact(jt.axis) for j, jt in m.joints.items()}
        self.tool_axis = exact(m.tool_axis)
        self.tool_point = point_symbols(m.point_parameter("tool")[0])
        self.work_origin = point_symbols(m.point_parameter("work")[0])
        self.joint_points = {j: point_symbols(m.point_parameter(j)[0])
                             for j, jt in m.joints.items() if jt.revolute}
        self.column_at = {c: point_symbols(m.point_parameter(c)[0]) for c in m.columns}
        self.support_direction = exact(m.supports.direction) if m.supports else None
        ot = m.opposed_tool
        self.opposed_axis = exact(ot.axis) if ot is not None else None
        self.opposed_tip = opposed_tip(ot, self.opposed_axis)
        #: locked joints enter as exact numbers
        self.locked = {j: sp.nsimplify(float(v), rational=True) for j, v in m.locked.items()}
        #: some direction is measured (floats): the derivation takes its floating-point path
        self.measured = any(is_measured(a) for a in (*self.axes.values(), self.tool_axis,
                                                     self.support_direction, self.opposed_axis)
                            if a is not None)

    # -- compatibility names (seed 000's notebook) -------------------------------------------
    @property
    def tool_axes(self) -> dict:
        out = {"lower": self.tool_axis}
        if self.opposed_axis is not None:
            out["upper"] = self.opposed_axis
        return out

    def structure(self) -> dict:
        """The structural data the derivation depends on (the runtime compares it)."""
        return self.machine.structure()

    # -- chains ----------------------------------------------------------------
    def joint_exp(self, name: str, theta=None) -> sp.Matrix:
        jt = self.machine.joints[name]
        if name in self.locked:
            theta = self.locked[name]
        theta = self.q[name] if theta is None else theta
        if jt.revolute:
            return exp_twist(revolute_twist(self.axes[name], self.joint_points[name]), theta)
        return exp_twist(prismatic_twist(self.axes[name]), theta)

    def chain_of(self, joints, q: dict | None = None) -> sp.Matrix:
        """Product of exponentials of a joint list, base first (Eq. 2)."""
        q = q or {}
        g = sp.eye(4)
        for j in joints:
            g = g * self.joint_exp(j, q.get(j))
        return g

    def chain(self, chain: str, q: dict | None = None) -> sp.Matrix:
        """'tool' | 'work' | 'opposed' (or seed 000's 'lower' | 'bracket' | 'upper')."""
        return self.chain_of(self._joints(chain), q)

    def _joints(self, chain: str):
        m = self.machine
        if chain in ("tool", "lower"):
            return m.tool_chain
        if chain in ("work", "bracket"):
            return m.work_chain
        if chain in ("opposed", "upper"):
            return m.opposed_tool.chain
        raise KeyError(chain)

    def rotation_of(self, joints) -> sp.Matrix:
        """The rotation part of a chain: product of the revolute joints' rotations."""
        return self.chain_of(joints)[:3, :3]

    def tool_tip(self, q=None) -> sp.Matrix:
        return transform_point(self.chain("tool", q), self.tool_point)

    def tool_direction(self, q=None) -> sp.Matrix:
        return transform_vector(self.chain("tool", q), self.tool_axis)

    def opposed_tip_at(self, q=None) -> sp.Matrix:
        return transform_point(self.chain("opposed", q), self.opposed_tip)

    def opposed_direction(self, q=None) -> sp.Matrix:
        return transform_vector(self.chain("opposed", q), self.opposed_axis)

    def work(self, q=None) -> sp.Matrix:
        """World pose of the work frame: g_W = prod e^{xi q} g_W(0) (seed 000: Eq. 4)."""
        g0 = sp.eye(4)
        g0[:3, 3] = self.work_origin
        return self.chain("work", q) * g0

    def column_height(self, column: str, q=None) -> sp.Expr:
        """Displacement of a support column's ball point along the support direction."""
        at0 = self.work_origin + self.column_at[column]
        d = self.support_direction
        return (d.T * (transform_point(self.chain("work", q), at0) - at0))[0]

    def target_in_work(self, q=None) -> tuple[sp.Matrix, sp.Matrix]:
        """(P, O): the tool point and axis in the work frame (seed 000: g_wr of Eq. 6)."""
        g = self.work(q)
        R, t = g[:3, :3], g[:3, 3]
        return R.T * (self.tool_tip(q) - t), R.T * self.tool_direction(q)

    # seed 000 names, kept for the notebook and errata
    lower_tip = tool_tip
    lower_axis = tool_direction
    upper_tip = opposed_tip_at
    upper_axis = opposed_direction
    bracket = work
    target_in_bracket = target_in_work
