"""The forward-kinematics residual check of one target on Python floats (numpy only).

Two forms of the same sums and products as :func:`drillrivet.runtime.residual.residuals`:

* :func:`check_floats`: a loop over the joints of the :class:`~drillrivet.runtime.residual.Plan`
  (any machine; no generated code);
* the straight-line program of a plan (:mod:`drillrivet.runtime.residual_program`), printed
  into the generated module as ``residual_one`` by :mod:`drillrivet.symbolic.codegen` (through
  the sympy code printer, sealed with the module's hash): :func:`one_pose_check` finds it there
  and checks that the module's ``RESIDUAL_KEY`` is the plan's program key -- else the loop form
  is used. Nothing is compiled at run time.

Both give the residuals of :func:`check_floats` to the last bit (the same operations in the same
order); NaN anywhere fails.

Example
-------
>>> import numpy as np
>>> from drillrivet.models.machine import load_machine
>>> from drillrivet.runtime.modules import kinematics
>>> from drillrivet.runtime.residual import plan_of
>>> kin = kinematics(load_machine())
>>> n = np.array([-0.0077771, -0.310949, 0.950395])
>>> P, O = (-3009.117, 533.12, 522.966), tuple((n / np.linalg.norm(n)).tolist())
>>> raw = kin.module.inverse(kin.params, *P, *O, 1.0)
>>> q = {a: float(raw[a]) for a in kin.checked}
>>> check_line(plan_of(kin), q, P, O) == check_floats(plan_of(kin), q, P, O)
True
>>> one_pose_check(kin).printed            # the generated module's residual_one
True
"""

from __future__ import annotations

import math
import weakref

from drillrivet.runtime.residual import DIRECTION_TOL, POSITION_TOL, Plan, plan_of
from drillrivet.runtime.residual_program import (Program, _build, checked_order, constants, flat,  # noqa: F401
                                                 program, program_key)

__all__ = ["check_floats", "check_line", "Program", "program", "program_key", "constants",
           "OnePoseCheck", "one_pose_check", "one_pose_order", "checked_order", "verdict"]


# -- the loop form -----------------------------------------------------------------------------
def _run_floats(steps, vals, p, n, inverse):
    """p, n (lists of 3 floats, changed in place) through the steps."""
    for name, kind, d in steps:
        v, cs = vals[name]
        if kind == 0:
            k, _, _, sign, _, _ = d
            p[k] += -v * sign if inverse else v * sign
        elif kind == 1:
            k, i, l, sign, ai, al = d
            c, s = cs
            if (sign < 0) != inverse:
                s = -s
            vi, vl = p[i] - ai, p[l] - al
            p[i], p[l] = c * vi - s * vl + ai, s * vi + c * vl + al
            if n is not None:
                ni, nl = n[i], n[l]
                n[i], n[l] = c * ni - s * nl, s * ni + c * nl
        elif kind == 2:
            w = d[0]
            t = -v if inverse else v
            for m in range(3):
                p[m] += w[m] * t
        else:
            w, a = d
            c, s = cs
            if inverse:
                s = -s
            vv = [p[m] - a[m] for m in range(3)]
            r = _rodrigues_f(w, c, s, vv)
            p[0], p[1], p[2] = r[0] + a[0], r[1] + a[1], r[2] + a[2]
            if n is not None:
                n[0], n[1], n[2] = _rodrigues_f(w, c, s, n)


def _rodrigues_f(w, c, s, v):
    k1 = (w[1] * v[2] - w[2] * v[1], w[2] * v[0] - w[0] * v[2], w[0] * v[1] - w[1] * v[0])
    k2 = (w[1] * k1[2] - w[2] * k1[1], w[2] * k1[0] - w[0] * k1[2], w[0] * k1[1] - w[1] * k1[0])
    t = 1.0 - c
    return (v[0] + s * k1[0] + t * k2[0], v[1] + s * k1[1] + t * k2[1], v[2] + s * k1[2] + t * k2[2])


def _worse(a: float, b: float) -> float:
    """The larger of two residuals, NaN if either is NaN."""
    return b if b > a or b != b else a


def check_floats(plan: Plan, q, P, O) -> tuple[bool, float, float]:
    """(passes, position residual, direction residual) of one target on Python floats (``q`` a
    mapping of floats; ``P``, ``O`` three floats each): the residuals of
    :func:`~drillrivet.runtime.residual.residuals`, without a function call per joint."""
    vals = {}
    cos, sin = math.cos, math.sin
    for name, rev, locked in plan.joint_list:
        v = locked if locked is not None else q[name]
        vals[name] = (v, (cos(v), sin(v)) if rev else None)
    fl = flat(plan)
    p, n = list(plan.tool_point), list(plan.tool_axis)
    _run_floats(fl[0], vals, p, n, False)
    pt, nt = list(p), list(n)
    _run_floats(fl[1], vals, p, n, True)
    o = plan.origin
    d0, d1, d2 = p[0] - o[0] - P[0], p[1] - o[1] - P[1], p[2] - o[2] - P[2]
    e0, e1, e2 = n[0] - O[0], n[1] - O[1], n[2] - O[2]
    pos = d0 * d0 + d1 * d1 + d2 * d2
    ang = e0 * e0 + e1 * e1 + e2 * e2
    if plan.opposed is not None:
        _, tip, axis, on = plan.opposed
        p, n = list(tip), list(axis)
        _run_floats(fl[2], vals, p, n, False)
        d0, d1, d2 = p[0] - (pt[0] + on * nt[0]), p[1] - (pt[1] + on * nt[1]), p[2] - (pt[2] + on * nt[2])
        e0, e1, e2 = n[0] + nt[0], n[1] + nt[1], n[2] + nt[2]
        pos = _worse(pos, d0 * d0 + d1 * d1 + d2 * d2)
        ang = _worse(ang, e0 * e0 + e1 * e1 + e2 * e2)
    pos = math.sqrt(pos)
    if plan.columns:
        d = plan.direction
        u = list(d)
        _run_floats(fl[1], vals, [0.0, 0.0, 0.0], u, True)
        t = [0.0, 0.0, 0.0]
        _run_floats(fl[3], vals, t, None, False)
        dt = t[0] * d[0] + t[1] * d[1] + t[2] * d[2]
        for name, at0, dat in plan.columns:
            h = u[0] * at0[0] + u[1] * at0[1] + u[2] * at0[2] + (dt - dat)
            pos = _worse(pos, abs(q[name] - h))
    ang = math.sqrt(ang)
    if pos != pos or ang != ang:
        return False, pos, ang
    return (pos <= POSITION_TOL and ang <= DIRECTION_TOL), pos, ang


# -- the runtime's use -------------------------------------------------------------------------
def verdict(r, opposed: bool) -> tuple[bool, float, float]:
    """(passes, position residual, direction residual) of the program's returns ``r``."""
    pos, ang = r[0], r[1]
    k = 2
    if opposed:
        pos, ang = _worse(pos, r[2]), _worse(ang, r[3])
        k = 4
    if pos != pos or ang != ang:
        return False, pos, ang
    pos, ang = math.sqrt(pos), math.sqrt(ang)
    for e in r[k:]:
        pos = _worse(pos, abs(e))
    if pos != pos:
        return False, pos, ang
    return (pos <= POSITION_TOL and ang <= DIRECTION_TOL), pos, ang


class OnePoseCheck:
    """The one-pose check of a Kinematics: ``printed`` True when the generated module's
    ``residual_one`` is used (its RESIDUAL_KEY is the plan's), else the loop form.
    ``__call__(values, P, O)``: ``values`` the checked axes' values in the order ``checked``
    (:func:`one_pose_order`)."""

    __slots__ = ("plan", "mod", "consts", "locked", "opposed", "printed", "checked")

    def __init__(self, kin):
        plan = plan_of(kin)
        self.plan = plan
        self.checked = one_pose_order(kin)
        prog, consts = _build(plan, self.checked)
        mod = kin.module
        fn = getattr(mod, "residual_one", None)
        self.printed = fn is not None and getattr(mod, "RESIDUAL_KEY", None) == program_key(prog)
        self.mod = mod if self.printed else None
        self.consts = tuple(consts)
        self.locked = [lk for _, _, lk in plan.joint_list if lk is not None]
        self.opposed = prog.opposed

    def __call__(self, values: list, P, O) -> tuple[bool, float, float]:
        if self.mod is None:
            return check_floats(self.plan, dict(zip(self.checked, values)), P, O)
        if self.locked:
            values = values + self.locked
        return verdict(self.mod.residual_one(self.consts, values, *P, *O), self.opposed)


def one_pose_order(kin) -> tuple[str, ...]:
    """The order of the checked axes on the one-pose path: the module's ONE_OUTPUTS where they
    are the machine's checked axes in some order (a machine of the same structure may report
    them otherwise), else the runtime's."""
    mine = checked_order(kin.machine)
    theirs = tuple(getattr(kin.module, "ONE_OUTPUTS", None) or ())
    return theirs if len(theirs) == len(mine) and set(theirs) == set(mine) else mine


_CHECKS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def one_pose_check(kin) -> OnePoseCheck:
    """The :class:`OnePoseCheck` of a Kinematics (cached)."""
    c = _CHECKS.get(kin)
    if c is None:
        c = _CHECKS[kin] = OnePoseCheck(kin)
    return c


def check_line(plan: Plan, q, P, O) -> tuple[bool, float, float]:
    """:func:`check_floats` by the printed straight-line function of the plan's machine (``q``
    a mapping of the checked axes); the loop form where the module has none."""
    from drillrivet.runtime.modules import kinematics

    chk = one_pose_check(kinematics(plan.machine))
    return chk([q[a] for a in chk.checked], P, O)
