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
batch: one pass of ufuncs per joint, no (N, 4, 4) matrices).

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

__all__ = ["POSITION_TOL", "DIRECTION_TOL", "Plan", "plan_of", "residuals", "check", "check_floats"]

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
        self.flat = (_flat(self.tool), _flat(self.work, inverse=True),
                     _flat(chain) if ot is not None else None, _flat(self.work))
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


# -- one target on Python floats: the same products and sums, without a call per joint --------
def _flat(chain, inverse=False):
    """The steps of a chain for :func:`_run_floats`: (name, kind, data) with kind 0 a prismatic
    joint along +-e_k, 1 a revolute joint about +-e_k, 2 a prismatic and 3 a revolute joint of
    any other axis; applied to a point last joint first (or, inverse, first joint first with
    negated values)."""
    out = []
    for j in (chain if inverse else list(reversed(chain))):
        al = _aligned(j.w)
        if al is not None:
            k, sign = al
            i, l = (k + 1) % 3, (k + 2) % 3
            out.append((j.name, 1 if j.revolute else 0, (k, i, l, sign, j.a[i], j.a[l])))
        else:
            out.append((j.name, 3 if j.revolute else 2, (j.w, j.a)))
    return out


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


def check_floats(plan: Plan, q, P, O) -> tuple[bool, float, float]:
    """:func:`check` of one target on Python floats (``q`` a mapping of floats; ``P``, ``O``
    three floats each): the same residuals as :func:`residuals`, computed without a function
    call per joint (the one-pose path of ``drillrivet.solve``)."""
    vals = {}
    cos, sin = math.cos, math.sin
    for name, rev, locked in plan.joint_list:
        v = locked if locked is not None else q[name]
        vals[name] = (v, (cos(v), sin(v)) if rev else None)
    fl = plan.flat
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
        pos = max(pos, d0 * d0 + d1 * d1 + d2 * d2)
        ang = max(ang, e0 * e0 + e1 * e1 + e2 * e2)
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
            e = abs(q[name] - h)
            if e > pos or e != e:
                pos = e
    ang = math.sqrt(ang)
    if pos != pos or ang != ang:
        return False, pos, ang
    return (pos <= POSITION_TOL and ang <= DIRECTION_TOL), pos, ang


# -- one target, straight-line: the steps above written out once per machine -----------------
# The text is a fixed template filled with step kinds and indices only: every number (axis
# points, tool, columns) and every joint name reaches the function as data (the tuples K and N),
# never as code; it is built once per Plan.
_LINE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _emit(lines, consts, steps, P, N, names, names_idx, inverse):
    """Lines applying ``steps`` to the point variables P (and vector variables N or None)."""
    for name, kind, d in steps:
        if name not in names_idx:
            names_idx[name] = len(names)
            names.append(name)
        j = names_idx[name]
        if kind == 0:
            k, _, _, sign, _, _ = d
            op = "-" if (sign < 0) != inverse else "+"
            lines.append(f"{P[k]} = {P[k]} {op} v{j}")
        elif kind == 1:
            k, i, l, sign, ai, al = d
            s = f"(-s{j})" if (sign < 0) != inverse else f"s{j}"
            ka, kb = len(consts), len(consts) + 1
            consts += [ai, al]
            lines.append(f"t0 = {P[i]} - K[{ka}]; t1 = {P[l]} - K[{kb}]")
            lines.append(f"{P[i]} = c{j} * t0 - {s} * t1 + K[{ka}]; {P[l]} = {s} * t0 + c{j} * t1 + K[{kb}]")
            if N is not None:
                lines.append(f"t0 = {N[i]}; t1 = {N[l]}")
                lines.append(f"{N[i]} = c{j} * t0 - {s} * t1; {N[l]} = {s} * t0 + c{j} * t1")
        else:
            w = d[0]
            kw = len(consts)
            consts += list(w)
            if kind == 2:
                op = "-" if inverse else "+"
                for m in range(3):
                    lines.append(f"{P[m]} = {P[m]} {op} K[{kw + m}] * v{j}")
            else:
                a = d[1]
                ka = len(consts)
                consts += list(a)
                s = f"(-s{j})" if inverse else f"s{j}"
                for tgt, base in ((P, True), (N, False)):
                    if tgt is None:
                        continue
                    if base:
                        lines.append(f"u0 = {P[0]} - K[{ka}]; u1 = {P[1]} - K[{ka + 1}]; u2 = {P[2]} - K[{ka + 2}]")
                    else:
                        lines.append(f"u0 = {N[0]}; u1 = {N[1]}; u2 = {N[2]}")
                    w0, w1, w2 = (f"K[{kw + m}]" for m in range(3))
                    lines.append(f"k0 = {w1} * u2 - {w2} * u1; k1 = {w2} * u0 - {w0} * u2; k2 = {w0} * u1 - {w1} * u0")
                    lines.append(f"h0 = {w1} * k2 - {w2} * k1; h1 = {w2} * k0 - {w0} * k2; h2 = {w0} * k1 - {w1} * k0")
                    lines.append(f"tt = 1.0 - c{j}")
                    off = [f" + K[{ka + m}]" if base else "" for m in range(3)]
                    lines.append(f"{tgt[0]} = u0 + {s} * k0 + tt * h0{off[0]}; {tgt[1]} = u1 + {s} * k1 + tt * h1{off[1]}; "
                                 f"{tgt[2]} = u2 + {s} * k2 + tt * h2{off[2]}")


def _compile_floats(plan: Plan):
    """(function f(q, P, O) -> (position residual, direction residual), names) for one target
    on floats: :func:`check_floats` without its loop."""
    consts: list = []
    names: list = []
    idx: dict = {}
    body: list = []
    fl = plan.flat
    consts += list(plan.tool_point) + list(plan.tool_axis)
    body.append("x, y, z = K[0], K[1], K[2]; nx, ny, nz = K[3], K[4], K[5]")
    Pv, Nv = ("x", "y", "z"), ("nx", "ny", "nz")
    _emit(body, consts, fl[0], Pv, Nv, names, idx, False)
    body.append("px_, py_, pz_, qx_, qy_, qz_ = x, y, z, nx, ny, nz")
    _emit(body, consts, fl[1], Pv, Nv, names, idx, True)
    ko = len(consts)
    consts += list(plan.origin)
    body.append(f"d0 = x - K[{ko}] - P[0]; d1 = y - K[{ko + 1}] - P[1]; d2 = z - K[{ko + 2}] - P[2]")
    body.append("e0 = nx - O[0]; e1 = ny - O[1]; e2 = nz - O[2]")
    body.append("pos = d0 * d0 + d1 * d1 + d2 * d2; ang = e0 * e0 + e1 * e1 + e2 * e2")
    if plan.opposed is not None:
        _, tip, axis, on = plan.opposed
        kt = len(consts)
        consts += list(tip) + list(axis) + [on]
        body.append(f"x, y, z = K[{kt}], K[{kt + 1}], K[{kt + 2}]; nx, ny, nz = K[{kt + 3}], K[{kt + 4}], K[{kt + 5}]")
        _emit(body, consts, fl[2], Pv, Nv, names, idx, False)
        on_ = f"K[{kt + 6}]"
        body.append(f"d0 = x - (px_ + {on_} * qx_); d1 = y - (py_ + {on_} * qy_); d2 = z - (pz_ + {on_} * qz_)")
        body.append("e0 = nx + qx_; e1 = ny + qy_; e2 = nz + qz_")
        body.append("t0 = d0 * d0 + d1 * d1 + d2 * d2; t1 = e0 * e0 + e1 * e1 + e2 * e2")
        body.append("pos = t0 if t0 > pos or t0 != t0 else pos; ang = t1 if t1 > ang or t1 != t1 else ang")
    body.append("pos = sqrt(pos); ang = sqrt(ang)")
    cols = []
    if plan.columns:
        kd = len(consts)
        consts += list(plan.direction)
        body.append(f"x, y, z = 0.0, 0.0, 0.0; nx, ny, nz = K[{kd}], K[{kd + 1}], K[{kd + 2}]")
        _emit(body, consts, fl[1], Pv, Nv, names, idx, True)
        body.append("ux_, uy_, uz_ = nx, ny, nz")
        body.append("x, y, z = 0.0, 0.0, 0.0")
        _emit(body, consts, fl[3], Pv, None, names, idx, False)
        body.append(f"dt = x * K[{kd}] + y * K[{kd + 1}] + z * K[{kd + 2}]")
        for name, at0, dat in plan.columns:
            kc = len(consts)
            consts += list(at0) + [dat]
            cols.append(name)
            body.append(f"e = abs(C{len(cols) - 1} - (ux_ * K[{kc}] + uy_ * K[{kc + 1}] + uz_ * K[{kc + 2}] + (dt - K[{kc + 3}])))")
            body.append("pos = e if e > pos or e != e else pos")
    body.append("return pos, ang")
    locked = {n: lk for n, _, lk in plan.joint_list}
    revolute = {n: r for n, r, _ in plan.joint_list}
    head = ["def residual_floats(q, P, O):"]
    for j, name in enumerate(names):
        src = f"L[{j}]" if locked.get(name) is not None else f"q[N[{j}]]"
        head.append(f"    v{j} = {src}")
        if revolute[name]:
            head.append(f"    c{j} = cos(v{j}); s{j} = sin(v{j})")
    for c in range(len(cols)):
        head.append(f"    C{c} = q[CN[{c}]]")
    src = "\n".join(head + ["    " + ln for ln in body]) + "\n"
    ns = {"K": tuple(float(x) for x in consts), "N": tuple(names), "CN": tuple(cols),
          "L": tuple(locked.get(n) for n in names), "cos": math.cos, "sin": math.sin, "sqrt": math.sqrt}
    exec(compile(src, "<drillrivet.runtime.residual: one-pose check>", "exec"), ns)
    return ns["residual_floats"]


def check_line(plan: Plan, q, P, O) -> tuple[bool, float, float]:
    """:func:`check_floats` by the straight-line function of the plan (built on first use)."""
    f = _LINE.get(plan)
    if f is None:
        f = _LINE[plan] = _compile_floats(plan)
    pos, ang = f(q, P, O)
    if pos != pos or ang != ang:
        return False, pos, ang
    return (pos <= POSITION_TOL and ang <= DIRECTION_TOL), pos, ang
