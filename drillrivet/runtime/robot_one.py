"""One pose of a six-axis robot on Python floats: the lean path of ``solve_pose`` (numpy only).

The module's ``inverse_one`` gives every branch; the windings, limits and selection are the rules
of :func:`drillrivet.runtime.robot_table._table` / ``_select`` (the same doubles: the same
operations on the same values), and only the chosen branch is verified by the forward
kinematics (:func:`fk_one`). The other branches, when asked for (``all_branches=True``), are
built on first use of ``PoseSolution.branches`` by the general table. None -- the general path
decides -- at a singular wrist, where nothing is feasible, or where the chosen branch is not
verified.

Example
-------
>>> import numpy as np
>>> from drillrivet.models.robot import load_robot, forward_pose
>>> from drillrivet.runtime.robot import robot_module
>>> robot = load_robot("irb6640")
>>> R, p = forward_pose(robot, np.radians([10, 20, 30, 40, 50, 60]))
>>> sol = fast_one(robot, robot_module(robot), R, p, None, False)
>>> sol.label, [round(v, 6) for v in sol.joints.values()][:3]
('shoulder +, elbow -, wrist +', [10.0, 20.0, 30.0])
"""

from __future__ import annotations

import math

from drillrivet.models.robot import Robot
from drillrivet.runtime.robot_results import PoseSolution, RobotBranch, _branches
from drillrivet.runtime.robot_table import (_2PI, _INV_2PI, VERIFY_TOL_MM, VERIFY_TOL_RAD, _Consts, _consts,
                                            _table)

__all__ = ["fk_one", "fast_one"]

_PI = math.pi


def fk_one(c: _Consts, q) -> tuple[list, list]:
    """The PoE forward kinematics of one joint vector on Python floats: (R rows, p) mm (the
    formula of :func:`drillrivet.runtime.robot_table._fk_rows`, unrolled; a joint about +-e_k
    turns two columns of the chain's rotation, any other axis multiplies Rodrigues' matrix)."""
    # the chain's rotation, columns (a, e, h), (b, f, i), (d, g, j)
    a, b, d, e, f, g, h, i, j = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    P = c.P_list
    px, py, pz = P[0]
    sin, cos = math.sin, math.cos
    H = c.H_list
    for k, al in enumerate(c.aligned_list):
        s, co = sin(q[k]), cos(q[k])
        if al is not None:
            axis = al[0]
            if al[3] < 0:
                s = -s
            if axis == 0:       # columns 1, 2 turn
                b, f, i, d, g, j = (co * b + s * d, co * f + s * g, co * i + s * j,
                                    co * d - s * b, co * g - s * f, co * j - s * i)
            elif axis == 1:     # columns 2, 0
                d, g, j, a, e, h = (co * d + s * a, co * g + s * e, co * j + s * h,
                                    co * a - s * d, co * e - s * g, co * h - s * j)
            else:               # columns 0, 1
                a, e, h, b, f, i = (co * a + s * b, co * e + s * f, co * h + s * i,
                                    co * b - s * a, co * f - s * e, co * i - s * h)
        else:
            hx, hy, hz = H[k]
            v = 1.0 - co
            m00, m01, m02 = co + hx * hx * v, hx * hy * v - hz * s, hx * hz * v + hy * s
            m10, m11, m12 = hy * hx * v + hz * s, co + hy * hy * v, hy * hz * v - hx * s
            m20, m21, m22 = hz * hx * v - hy * s, hz * hy * v + hx * s, co + hz * hz * v
            a, b, d = a * m00 + b * m10 + d * m20, a * m01 + b * m11 + d * m21, a * m02 + b * m12 + d * m22
            e, f, g = e * m00 + f * m10 + g * m20, e * m01 + f * m11 + g * m21, e * m02 + f * m12 + g * m22
            h, i, j = h * m00 + i * m10 + j * m20, h * m01 + i * m11 + j * m21, h * m02 + i * m12 + j * m22
        x, y, z = P[k + 1]
        px += a * x + b * y + d * z
        py += e * x + f * y + g * z
        pz += h * x + i * y + j * z
    x, y, z = c.pNT_list
    p = [px + a * x + b * y + d * z, py + e * x + f * y + g * z, pz + h * x + i * y + j * z]
    (t00, t01, t02), (t10, t11, t12), (t20, t21, t22) = c.RNT_list
    R = [[a * t00 + b * t10 + d * t20, a * t01 + b * t11 + d * t21, a * t02 + b * t12 + d * t22],
         [e * t00 + f * t10 + g * t20, e * t01 + f * t11 + g * t21, e * t02 + f * t12 + g * t22],
         [h * t00 + i * t10 + j * t20, h * t01 + i * t11 + j * t21, h * t02 + i * t12 + j * t22]]
    return R, p


def _windings_one(c: _Consts, joints, q) -> dict[str, tuple[float, ...]]:
    """:func:`~drillrivet.runtime.robot_table._windings` over the joints with a range of 2 pi
    or more only (a narrower range holds one winding at most)."""
    out = {}
    lo_l, hi_l, tp, inv, r2d = c.lo_list, c.hi_list, _2PI, _INV_2PI, _RAD_TO_DEG
    for k in c.wide_list:
        v = q[k]
        k_lo, k_hi = math.ceil((lo_l[k] - v) * inv), math.floor((hi_l[k] - v) * inv)
        if k_hi == k_lo + 1:                # the common case: two windings
            out[joints[k]] = ((v + tp * k_lo) * r2d, (v + tp * k_hi) * r2d)
        elif k_hi > k_lo:
            out[joints[k]] = tuple([(v + tp * n) * r2d for n in range(k_lo, k_hi + 1)])
    return out


#: math.degrees(x) is x * (180 / pi) in CPython (mathmodule.c's radToDeg): the same doubles
_RAD_TO_DEG = 180.0 / math.pi


def _errors(Rf, pf, R, t) -> tuple[float, float]:
    """(|p_f - t| mm, |R_f - R|_F / sqrt 2 rad): :func:`~drillrivet.runtime.robot_pose.rotation_error`."""
    (a, b, c), (d, e, f), (g, h, i) = R.tolist()
    x, y, z = t.tolist()
    (a1, b1, c1), (d1, e1, f1), (g1, h1, i1) = Rf
    dx, dy, dz = pf[0] - x, pf[1] - y, pf[2] - z
    r = ((a1 - a) ** 2 + (b1 - b) ** 2 + (c1 - c) ** 2 + (d1 - d) ** 2 + (e1 - e) ** 2 + (f1 - f) ** 2
         + (g1 - g) ** 2 + (h1 - h) ** 2 + (i1 - i) ** 2)
    return math.sqrt(dx * dx + dy * dy + dz * dz), math.sqrt(0.5 * r)


def _lists(mod, c: _Consts, R, t):
    """(Q rows, LS, SING) of the module's one-pose form as Python lists."""
    Q, LS, SING = mod.inverse_one(c.params, R, t)
    if hasattr(Q, "tolist"):                # a module returning arrays (a calibrated robot's)
        Q, LS, SING = Q.tolist(), list(LS.tolist()), list(SING.tolist())
    return Q, LS, SING


def _wound(c: _Consts, q, ref):
    """The branch's joint values at their windings nearest ``ref`` (rad or None per joint;
    nearest 0 without) and the selection cost, or None where a joint is outside its limits
    (or NaN): :func:`~drillrivet.runtime.robot_table._windings_k` on floats."""
    lo, hi, span, narrow = c.lo_list, c.hi_list, c.span_list, c.narrow_list
    w = []
    cost = 0.0
    for k in range(len(q)):
        v = q[k]
        lk, hk = lo[k], hi[k]
        r = None if ref is None else ref[k]
        if lk <= v <= hk and (narrow[k] or (r is None and -_PI <= v <= _PI)):
            # the winding is v + 2 pi * 0: a range < 2 pi holds one, and nearest 0 of a |v| <= pi is v
            v = v + 0.0
        else:
            if not math.isfinite(v):        # no real solution on this branch
                return None
            rr = r if r is not None else 0.0
            if span[k] == _2PI and not math.isfinite(hk - lk):       # continuous
                v = v + _2PI * round((rr - v) * _INV_2PI)
            else:
                k_lo, k_hi = math.ceil((lk - v) * _INV_2PI), math.floor((hk - v) * _INV_2PI)
                if k_lo <= k_hi:
                    v = v + _2PI * min(max(round((rr - v) * _INV_2PI), k_lo), k_hi)
            if not lk <= v <= hk:
                return None
        if r is not None:
            cost += ((v - r) / span[k]) ** 2
        w.append(v)
    return w, cost


_NAMES: dict = {}


def _names(mod, b: int) -> tuple[str, tuple[int, ...]]:
    """(label, signs) of branch b of a module (its BRANCH_LABELS, BRANCHES), kept per module."""
    hit = _NAMES.get(id(mod))
    if hit is None or hit[0] is not mod:
        labels, signs = getattr(mod, "BRANCH_LABELS", ()), getattr(mod, "BRANCHES", ())
        n = max(len(labels), len(signs), 8)
        hit = _NAMES[id(mod)] = (mod, [(labels[i] if i < len(labels) else f"branch {i + 1}",
                                        tuple(int(x) for x in signs[i]) if i < len(signs) else ())
                                       for i in range(n)])
    names = hit[1]
    return names[b] if b < len(names) else (f"branch {b + 1}", ())


def fast_one(robot: Robot, mod, R, t, cr, all_branches: bool) -> PoseSolution | None:
    """solve_pose of one validated pose (R (3, 3), t (3,) mm; ``cr`` current in rad, NaN where
    not given, or None) on Python floats, or None (the general path decides)."""
    if getattr(mod, "inverse_one", None) is None:
        return None
    c = _consts(robot)
    try:
        Q, LS, SING = _lists(mod, c, R, t)
    except (ArithmeticError, ValueError):
        return None
    if any(SING):
        return None                         # the singular wrist: q4 kept at current (the table)
    ref = None if cr is None else [None if x != x else x for x in cr.tolist()]     # NaN: not given
    best = None
    for b, q in enumerate(Q):
        if LS[b]:
            continue
        got = _wound(c, q, ref)
        if got is None:
            continue
        if ref is None:
            best = (0.0, b, got[0])
            break
        if best is None or got[1] < best[0]:
            best = (got[1], b, got[0])
    if best is None:
        return None
    _, b, q = best
    Rf, pf = fk_one(c, q)
    e_mm, e_rad = _errors(Rf, pf, R, t)
    if not (e_mm <= VERIFY_TOL_MM and e_rad <= VERIFY_TOL_RAD):
        return None
    label, signs = _names(mod, b)
    joints = robot.joints
    deg = [math.degrees(v) for v in q]
    br = object.__new__(RobotBranch)        # the frozen dataclass's 14 fields in one update
    br.__dict__.update(branch=b + 1, label=label, signs=signs,
                       joints=dict(zip(joints, deg)), q=dict(zip(joints, q)), exact=True, least_squares=False,
                       singular=False, feasible=True, residual_mm=e_mm, residual_rad=e_rad, violations=[],
                       notes=[], windings=_windings_one(c, joints, q))
    if all_branches:
        def every():
            tab = _table(robot, mod, R[None], t[None], cr)
            return _branches(robot, mod, tab, 0)
        listed = every
    else:
        listed = [br]
    sol = object.__new__(PoseSolution)
    sol.__dict__.update(robot=robot.name, joints=dict(br.joints), q=dict(br.q), branch=b + 1, label=label,
                        singular=False, _branches=listed, rotation=R, position=t)
    return sol
