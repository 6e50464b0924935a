"""The forward-kinematics residual check of every solution the runtime returns (numpy only).

The closed form is proven symbolically, but the printed module is evaluated in floating point:
near a singular set (the target direction near the free axis) its radicands cancel, and a
wrong module would go unnoticed. So every returned joint vector is put through the machine's
own forward kinematics (products of exponentials of its joints, independent of the closed
form: the joint values' cosines and sines, not the module's intermediates) and compared with
the target:

* position: ``|p_W(q) - P|`` of the tool point in the work frame, the opposed tool's tip against
  the main tool axis, every support column's height against the work link's pose (mm);
* direction: ``|n_W(q) - O|`` of the tool axis in the work frame, and of the opposed tool's
  axis against the reversed main one (rad, for small errors).

A solution passes when both are within :data:`POSITION_TOL` and :data:`DIRECTION_TOL`.
:func:`residuals` works on Python floats (one target: ``math``) and on numpy arrays (a
batch: one pass of ufuncs per joint, no (N, 4, 4) matrices); the one-pose forms on Python floats
(a loop, and the straight-line function printed into the generated module) are in
:mod:`drillrivet.runtime.residual_one`.

Example
-------
>>> import numpy as np
>>> from drillrivet.models.machine import load_machine
>>> from drillrivet.runtime.modules import kinematics
>>> kin = kinematics(load_machine())
>>> n = np.array([-0.0077771, -0.310949, 0.950395])
>>> P, O = (-3009.117, 533.12, 522.966), tuple((n / np.linalg.norm(n)).tolist())
>>> raw = kin.module.inverse(kin.params, *P, *O, 1.0)
>>> q = {a: float(raw[a]) for a in kin.checked}
>>> ok, pos, ang = check(plan_of(kin), q, P, O)
>>> ok, pos < 1e-9, ang < 1e-12
(True, True, True)
>>> check(plan_of(kin), {**q, "X": q["X"] + 1e-3}, P, O)[:2]      # 1 um off: refused
(False, 0.001...)
"""

from __future__ import annotations

import math
import weakref

import numpy as np

__all__ = ["POSITION_TOL", "DIRECTION_TOL", "Plan", "plan_of", "residuals", "check", "direction"]

#: a solution reproduces the target point (and every dependent) within this (mm)
POSITION_TOL = 1e-7
#: ... and the target direction within this (rad; chord length of unit vectors)
DIRECTION_TOL = 1e-9


class _Joint:
    __slots__ = ("name", "revolute", "w", "a", "locked")

    def __init__(self, joint, locked):
        self.name = joint.name
        self.revolute = joint.revolute
        self.w = tuple(float(x) for x in joint.axis)
        self.a = tuple(float(x) for x in joint.point) if joint.revolute else (0.0, 0.0, 0.0)
        self.locked = locked


class Plan:
    """What the residual of a machine needs: its chains as joints, tool, work origin, opposed
    tool and columns (mm, unit vectors, base frame at the zero pose)."""

    def __init__(self, machine):
        m = machine
        self.machine = m

        def joints(chain):
            return [_Joint(m.joints[j], m.locked.get(j)) for j in chain]

        self.tool = joints(m.tool_chain)
        self.work = joints(m.work_chain)
        self.tool_steps = _steps(self.tool)
        self.work_steps = _steps(self.work)
        self.work_inverse = _steps(self.work, inverse=True)
        self.tool_point = tuple(float(x) for x in m.tool_point)
        self.tool_axis = tuple(float(x) for x in m.tool_axis)
        self.origin = tuple(float(x) for x in m.work_origin)
        ot = m.opposed_tool
        self.opposed = None
        if ot is not None:
            chain = joints(ot.chain)
            self.opposed = (_steps(chain), tuple(float(x) for x in ot.tip), tuple(float(x) for x in ot.axis),
                            float(ot.on))
        self.columns = []
        self.direction = None
        if m.supports is not None:
            self.direction = tuple(float(x) for x in m.supports.direction)
            d = tuple(float(x) for x in m.supports.direction)
            for name, col in m.columns.items():
                at0 = tuple(float(o + x) for o, x in zip(m.work_origin, col.at))
                self.columns.append((name, at0, d[0] * at0[0] + d[1] * at0[1] + d[2] * at0[2]))
        #: the opposed tool's chain (joints), None without one
        self.opposed_chain = chain if ot is not None else None
        js = {}
        for j in self.tool + self.work + (chain if ot is not None else []):
            js.setdefault(j.name, (j.name, j.revolute, j.locked))
        self.joint_list = list(js.values())


_PLANS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def plan_of(kin) -> Plan:
    """The residual plan of a :class:`~drillrivet.runtime.modules.Kinematics` (cached)."""
    p = _PLANS.get(kin.machine)
    if p is None:
        p = _PLANS[kin.machine] = Plan(kin.machine)
    return p


# -- one joint's exponential on (x, y, z) tuples of floats or arrays ---------------------------
def _aligned(w) -> tuple[int, float] | None:
    """(k, sign) of an axis along +-e_k, else None."""
    nz = [i for i in range(3) if w[i] != 0.0]
    if len(nz) == 1 and abs(w[nz[0]]) == 1.0:
        return nz[0], w[nz[0]]
    return None


def _revolute(j: _Joint):
    """f(p, n, c, s) -> (p', n'): the rotation about the joint's axis line (n may be None)."""
    al = _aligned(j.w)
    if al is not None:
        k, sign = al
        i, l = (k + 1) % 3, (k + 2) % 3           # the rotated plane, in cyclic order
        ai, al_ = j.a[i], j.a[l]
        neg = sign < 0

        def f(p, n, c, s):
            if neg:
                s = -s
            vi = p[i] - ai if ai else p[i]
            vl = p[l] - al_ if al_ else p[l]
            xi = c * vi - s * vl
            xl = s * vi + c * vl
            if ai:
                xi = xi + ai
            if al_:
                xl = xl + al_
            if n is not None:
                ni, nl = n[i], n[l]
                n = _put(k, n[k], c * ni - s * nl, s * ni + c * nl)
            return _put(k, p[k], xi, xl), n
        return f
    w, a = j.w, j.a

    def rodrigues(v, c, s):
        k1 = (w[1] * v[2] - w[2] * v[1], w[2] * v[0] - w[0] * v[2], w[0] * v[1] - w[1] * v[0])
        k2 = (w[1] * k1[2] - w[2] * k1[1], w[2] * k1[0] - w[0] * k1[2], w[0] * k1[1] - w[1] * k1[0])
        t = 1.0 - c
        return [v[m] + s * k1[m] + t * k2[m] for m in range(3)]

    def g(p, n, c, s):
        v = rodrigues([p[m] - a[m] for m in range(3)], c, s)
        return [v[m] + a[m] for m in range(3)], (None if n is None else rodrigues(n, c, s))
    return g


def _put(k, xk, xi, xl):
    """(x, y, z) from the component k and the next two in cyclic order."""
    if k == 0:
        return (xk, xi, xl)
    if k == 1:
        return (xl, xk, xi)
    return (xi, xl, xk)


def _prismatic(j: _Joint):
    """f(p, theta) -> p + theta w."""
    al = _aligned(j.w)
    if al is not None:
        k, sign = al

        if k == 0:
            return (lambda p, t: (p[0] + t, p[1], p[2])) if sign > 0 else (lambda p, t: (p[0] - t, p[1], p[2]))
        if k == 1:
            return (lambda p, t: (p[0], p[1] + t, p[2])) if sign > 0 else (lambda p, t: (p[0], p[1] - t, p[2]))
        return (lambda p, t: (p[0], p[1], p[2] + t)) if sign > 0 else (lambda p, t: (p[0], p[1], p[2] - t))
    w = j.w
    return lambda p, theta: [p[m] + w[m] * theta for m in range(3)]


def _steps(chain, inverse=False):
    """[(name, revolute, f)] of a chain: applied to a point, last joint first (forward), or
    first joint first with negated values (inverse)."""
    order = chain if inverse else list(reversed(chain))
    return [(j.name, j.revolute, _revolute(j) if j.revolute else _prismatic(j)) for j in order]


def _run(steps, vals, p, n, inverse=False):
    for name, rev, f in steps:
        v, cs = vals[name]
        if rev:
            p, n = f(p, n, cs[0], -cs[1] if inverse else cs[1])
        else:
            p = f(p, -v if inverse else v)
    return p, n


def _values(plan: "Plan", q, one: bool):
    """(value, (cos, sin)) per joint name of the chains (locked joints at their value)."""
    out = {}
    seen: dict = {}                                # the same array (A1 is A2): one cos, one sin
    for name, rev, locked in plan.joint_list:
        v = locked if locked is not None else q[name]
        if rev:
            key = id(v) if not one else None
            if key is not None and key in seen:
                cs = seen[key]
            elif one or np.ndim(v) == 0:
                cs = (math.cos(v), math.sin(v))
            else:
                cs = (np.cos(v), np.sin(v))
                if key is not None:
                    seen[key] = cs
            out[name] = (v, cs)
        else:
            out[name] = (v, None)
    return out


def residuals(plan: Plan, q, P, O):
    """(position residual (mm), direction residual (rad)) of joint values ``q`` (mapping of the
    checked axes, internal units: floats for one target, (N,) arrays for several) against the
    target point ``P`` and unit direction ``O`` (3 floats or 3 arrays). The position residual
    is the largest of the tool point's, the opposed tip's and the columns'; the direction
    residual the larger of the tool axis's and the opposed axis's. NaN anywhere -> NaN."""
    one = isinstance(next(iter(q.values())), float) if q else True
    vals = _values(plan, q, one)
    # the tool point and axis in the base frame, then into the work frame
    p_t, n_t = _run(plan.tool_steps, vals, plan.tool_point, plan.tool_axis)
    p, n = _run(plan.work_inverse, vals, p_t, n_t, inverse=True)
    sqrt = math.sqrt if one else np.sqrt
    o = plan.origin
    d0, d1, d2 = p[0] - o[0] - P[0], p[1] - o[1] - P[1], p[2] - o[2] - P[2]
    e0, e1, e2 = n[0] - O[0], n[1] - O[1], n[2] - O[2]
    pos = d0 * d0 + d1 * d1 + d2 * d2
    ang = e0 * e0 + e1 * e1 + e2 * e2
    if plan.opposed is not None:
        steps, tip, axis, on = plan.opposed
        p, n = _run(steps, vals, tip, axis)
        d0, d1, d2 = (p[i] - (p_t[i] + on * n_t[i]) for i in range(3))
        e0, e1, e2 = (n[i] + n_t[i] for i in range(3))
        pos = _max(pos, d0 * d0 + d1 * d1 + d2 * d2, one)
        ang = _max(ang, e0 * e0 + e1 * e1 + e2 * e2, one)
    pos = sqrt(pos)
    if plan.columns:
        # h = d . (g(at0) - at0) with g = (R, t) the work chain: (R^T d) . at0 + d . t - d . at0,
        # R^T d by the inverse chain's rotations, t = g(0)
        d = plan.direction
        _, u = _run(plan.work_inverse, vals, (0.0, 0.0, 0.0), d, inverse=True)
        t, _ = _run(plan.work_steps, vals, (0.0, 0.0, 0.0), None)
        dt = t[0] * d[0] + t[1] * d[1] + t[2] * d[2]
        for name, at0, dat in plan.columns:
            h = u[0] * at0[0] + u[1] * at0[1] + u[2] * at0[2] + (dt - dat)
            pos = _max(pos, abs(q[name] - h), one)
    return pos, sqrt(ang)


def _max(a, b, one):
    if one:
        return a if a > b or a != a else b     # NaN propagates
    return np.maximum(a, b)                    # NaN propagates


def check(plan: Plan, q, P, O):
    """(passes, position residual, direction residual): ``passes`` a bool (one target) or an
    (N,) bool array; NaN fails."""
    pos, ang = residuals(plan, q, P, O)
    if isinstance(pos, float):
        return (pos <= POSITION_TOL and ang <= DIRECTION_TOL), pos, ang
    return (pos <= POSITION_TOL) & (ang <= DIRECTION_TOL), pos, ang


def direction(plan: Plan, q):
    """The tool axis in the work frame (3 arrays) for joint values ``q`` (arrays)."""
    vals = _values(plan, q, False)
    _, n = _run(plan.tool_steps, vals, (0.0, 0.0, 0.0), plan.tool_axis)
    _, n = _run(plan.work_inverse, vals, (0.0, 0.0, 0.0), n, inverse=True)
    return n
