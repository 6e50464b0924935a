"""The measured-geometry steps of the derivation: a machine whose axes are floats.

A measured description (:func:`drillrivet.symbolic.chains.is_measured`) carries its axes as
30-digit Floats, so the derivation names intermediates instead of expanding float products
(:func:`_position_measured`, :func:`_sp2_measured`: the machine-by-machine path, which
:mod:`drillrivet.symbolic.structure` follows with directions as symbols) and removes the
rounding residue of that arithmetic (:func:`chop`). The tolerances that decide whether two axes are parallel
(:data:`PARALLEL_TOL`) and whether a singular direction is reachable (:data:`REACH_TOL`) are
here too, with the regularity check of the position solve (:func:`_check_regular`). The
derivation's symbols (target, root sign, free axis) are defined here, the lowest module of the
derivation, and re-exported by :mod:`drillrivet.symbolic.derive`.

>>> axis_angle((0, 0, 1), (0, 0, -2)) < PARALLEL_TOL     # opposite directions: one line
True
>>> round(float(np.degrees(axis_angle((1, 0, 0), (1, 1, 0)))), 9)
45.0
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import StructureError
from drillrivet.foundation.rotations import axis_label
from drillrivet.symbolic.chains import SymbolicMachine, is_measured
from drillrivet.symbolic.subproblems import sp1

if TYPE_CHECKING:
    from drillrivet.models.machine import Machine
    from drillrivet.symbolic.derive import Derivation

TARGET_POINT = sp.symbols("px py pz", real=True)
TARGET_NORMAL = sp.symbols("dx dy dz", real=True)
S = sp.Symbol("s", real=True)          # root sign of subproblem 2: +1 principal, -1 the other branch
H = sp.Symbol("h", positive=True)      # sqrt(gamma^2) > 0 away from the singularity
FREE = sp.Symbol("free", real=True)    # the free axis' value at a singular direction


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


class VectorNamer:
    """Names each vector that varies per target (depends on a symbol of ``dynamic``) as
    ``w<k>_x, w<k>_y, w<k>_z``, its value appended to ``assignments`` and its symbols added to
    ``dynamic``; a geometry-only vector stays inline. ``next()`` draws the shared counter ``k``
    (a rotation's named dot product ``w<k>_k`` uses it too)."""

    def __init__(self, assignments: list, dynamic: set):
        self.assignments, self.dynamic, self.count = assignments, dynamic, 0

    def next(self) -> int:
        k = self.count
        self.count += 1
        return k

    def __call__(self, v: sp.Matrix) -> sp.Matrix:
        if not any(e.free_symbols & self.dynamic for e in v):
            return v
        k = self.next()
        syms = sp.Matrix(sp.symbols(f"w{k}_x w{k}_y w{k}_z", real=True))
        self.assignments.extend(zip(syms, v))
        self.dynamic.update(syms)
        return syms


def _position_measured(d: Derivation, sm: SymbolicMachine, lin, P) -> dict:
    """The position step of a measured machine: g_W (o_W + P) = g_T p_t through named
    intermediates. Each side is carried as an affine form v0 + sum_j q_j d_j in the unknown
    prismatic joints q_j, applied joint by joint from the chain's end (a revolute joint: v ->
    R (v - c) + c, assigned to new variables ``w<k>_x..z``); then N q = b, solved with N's
    inverse when N is constant, else by Cramer's rule over its named determinant ``detN``.
    Expanding the products of float rotations instead multiplies the module's size by 8."""
    m = sm.machine
    q = sm.q
    # what varies per target; geometry-only stays inline
    name_vec = VectorNamer(d.assignments, set(P) | set(q.values()))
    dynamic = name_vec.dynamic

    def rotate(j, v):
        """R(w_j, q_j) v: a varying v about a measured axis in Rodrigues' form c v + s (w x v)
        + (1 - c)(w . v) w with w . v named (``w<k>_k``): 12 coefficients instead of the
        matrix's 27, each printed once (issue 26: the module's size)."""
        w = sm.axes[j]
        if not (is_measured(w) and any(e.free_symbols & dynamic for e in v)):
            from drillrivet.symbolic.screw import rotation
            R = chop(rotation(w, q[j]).applyfunc(sp.expand))
            return chop((R * v).applyfunc(sp.expand))
        k = name_vec.next()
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
        x = cramer(d, N, b)
    return assign_position(d, q, lin, x)


def cramer(d: Derivation, N: sp.Matrix, b: sp.Matrix, det=None) -> list:
    """x = N^-1 b by Cramer's rule over a named determinant ``detN`` (its value, ``det`` or N's
    determinant chopped, appended to ``d``'s assignments), each entry chopped and expanded."""
    detN = sp.Symbol("detN", real=True)
    d.assignments.append((detN, chop(sp.expand(N.det())) if det is None else det))
    x = []
    for i in range(3):
        Ni = N.copy()
        Ni[:, i] = b
        x.append(chop(sp.expand(Ni.det())) / detN)
    return x


def assign_position(d: Derivation, q: dict, lin, x) -> dict:
    """Each prismatic joint of ``lin`` assigned its entry of ``x``: {its symbol: expression}."""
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
