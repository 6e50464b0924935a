"""The fused batch path of :func:`drillrivet.runtime.batch.solve_batch`, chunk by chunk.

Validation into work buffers, the principal branch by the generated module's three-address
form ``inverse_into`` (written by codegen, :mod:`drillrivet.symbolic.fused`: ``inverse``'s
operations in its order, bit for bit) straight into the output block, the 2 pi-equivalents
decided per chunk, every limit in a few ufunc calls, and the general path
(:mod:`drillrivet.runtime.branches`) only where needed: the steps listed in
:mod:`drillrivet.runtime.batch`. The values are those of
:func:`drillrivet.runtime.branches.evaluate_branch` bit for bit. Units: mm and radians in the
block (degrees are written by the caller).
"""

from __future__ import annotations

import math

import numpy as np

from drillrivet.foundation.errors import InvalidTargetError

__all__: list[str] = []

#: |n|^2 surely within the unit tolerance of validate_targets (margins against rounding)
_SCREEN_LO, _SCREEN_HI = (1 - 0.99e-6) ** 2, (1 + 0.99e-6) ** 2


def _chunk(rt, c, out, cur, lo, hi, rot, n_lin, into, same, work, vbuf, bad, bad2, branch, ok,
           singular, offset, failures, cond) -> bool:
    """One chunk of targets (columns ``c``) solved into ``out`` (checked axes x rows); True when
    every row took the fused path, is within its limits (no NaN anywhere) and passed the residual
    check. ``cond``: the chunk's condition numbers, written. ``into``: :func:`_into`'s
    (function, work buffers it uses, outputs that are no block row) or None."""
    names = rt.names
    mlen = len(c[0])
    w = [b[:mlen] for b in work]
    vb = [b[:mlen] for b in vbuf] + w[:2]          # the closed form's work buffers are free here
    On, valid, near_free = _validate(rt, c, offset, failures, vb, cond=cond)
    if rt.free_index is None:
        _condition(rt, On, cond, w[0])
    if cur is not None or valid is not None or near_free:
        _general(rt, c, On, valid, cur, out, branch, ok, singular, offset, failures)
        return False
    with np.errstate(invalid="ignore", divide="ignore"):   # NaN rows: the check judges them
        if into is not None:
            fn, n_work, extra = into      # outputs that are no block row: scratch after the work
            dest = {a: out[j] for j, a in enumerate(names)}
            dest.update({a: w[n_work + i] for i, a in enumerate(extra)})
            fn(rt.params, c[0], c[1], c[2], On[0], On[1], On[2], 1.0, dest, w)
        else:
            raw = rt.inverse(rt.params, c[0], c[1], c[2], On[0], On[1], On[2], 1.0)
            for j, a in enumerate(names):
                out[j] = raw[a]
    done: dict = {}
    inside = True                        # every rotary row proven within its limits
    for j in rot:
        key = (same.get(names[j], names[j]), lo[j, 0], hi[j, 0])
        if key in done:
            np.copyto(out[j], out[done[key]])
        else:
            inside &= _equivalent_inplace(rt, out[j], float(lo[j, 0]), float(hi[j, 0]), w[0])
            done[key] = j
    # every row through the forward kinematics: a chunk with a row that fails (or a NaN) takes
    # the general path, which solves such rows again or records their error
    if not _verified(rt, c, On, out):
        valid = None
        if not np.isfinite(c[0].sum() + c[1].sum() + c[2].sum()):
            On, valid, _ = _validate(rt, c, offset, failures, vb, recheck=True)
        _general(rt, c, On, valid, cur, out, branch, ok, singular, offset, failures)
        return False
    # every limit at once: two reductions over the block (its linear rows when the rotary ones
    # are proven inside) decide a chunk inside its limits (a NaN fails them too)
    k = n_lin if inside else len(names)
    blk = out[:k]
    if (blk.min(axis=1, keepdims=True) >= lo[:k]).all() and (blk.max(axis=1, keepdims=True) <= hi[:k]).all():
        return True
    if not np.isfinite(c[0].sum() + c[1].sum() + c[2].sum()):
        # a non-finite point: the chunk again by the general path, validated row by row
        On, valid, _ = _validate(rt, c, offset, failures, vb, recheck=True)
        _general(rt, c, On, valid, cur, out, branch, ok, singular, offset, failures)
        return False
    b, b2 = bad[:, :mlen], bad2[:, :mlen]
    np.less(out, lo, out=b)
    np.greater(out, hi, out=b2)
    np.logical_or(b, b2, out=b)
    idx = np.flatnonzero(np.logical_or.reduce(b, axis=0))
    _second(rt, c, On, idx, out, b, branch, ok, offset, failures)
    return False


def _verified(rt, c, On, out) -> bool:  # noqa: D401
    """Every row of the block ``out`` (the checked axes, block order) reproduces its target by
    the forward kinematics (:func:`drillrivet.runtime.residual.check`)."""
    from drillrivet.runtime.residual import check

    q = {a: out[j] for j, a in enumerate(rt.names)}
    for a, b in rt.same.items():      # rows copied from another (A1 is A2): the same doubles, one cos
        if a in q and b in q:
            q[a] = q[b]
    with np.errstate(invalid="ignore", over="ignore"):
        passed, _, _ = check(rt.plan, q, c[:3], On)
    return bool(passed.all())


def _condition(rt, On, cond, t) -> None:
    """cond = 1 / |On x k| per row (inf along the free axis k), ``t`` a work buffer."""
    k = rt.kin.free_vector
    a0, a1, a2 = On
    cond[...] = 0.0
    for x, y, kx, ky in ((a1, a2, k[2], k[1]), (a2, a0, k[0], k[2]), (a0, a1, k[1], k[0])):
        # the cross product's component x * kx - y * ky, squared and summed
        if kx == 0.0 and ky == 0.0:
            continue
        np.multiply(x, kx, out=t)
        if ky != 0.0:
            t -= y * ky
        t *= t
        cond += t
    with np.errstate(divide="ignore", invalid="ignore"):
        np.sqrt(cond, out=cond)
        np.divide(1.0, cond, out=cond)


def _unreachable(rt, c, free, ok, branch, offset, failures) -> None:
    """Rows whose free axis is NaN although no failure was recorded: a direction the rotary
    axes cannot reach (tilted axes); recorded as the runtime's typed error, never a NaN."""
    if not np.isnan(free.sum()):
        return
    from drillrivet.runtime.failures import unreachable_error

    for i in np.flatnonzero(np.isnan(free) & ok):
        O = np.array([c[3][i], c[4][i], c[5][i]])
        failures[offset + int(i)] = unreachable_error(rt.kin, O / np.linalg.norm(O), offset + int(i), True)
        ok[i] = False
        branch[i] = 0


_2PI = 2 * math.pi
#: radians to degrees: np.degrees(x) is x * (180 / pi), bit for bit (a test checks)
_DEG = 180.0 / math.pi
#: doubles of padding per output row
_PAD = 64


def _into(module, names):
    """(``(inverse_into, WORK_BUFFERS, its outputs that are not in names)``, INTO_ALIASES among
    ``names``) of a generated module: its three-address form, written by codegen
    (:mod:`drillrivet.symbolic.fused`), bit for bit ``inverse``; (None, {}) when the module
    has none (codegen says why in the module) or it does not write every one of ``names``
    (then ``inverse`` itself is evaluated)."""
    fn = getattr(module, "inverse_into", None)
    outputs = getattr(module, "INTO_OUTPUTS", None) or ()
    if fn is None or not set(names) <= set(outputs):
        return None, {}
    extra = tuple(a for a in outputs if a not in names)
    same = {a: b for a, b in module.INTO_ALIASES.items() if a in names}
    return (fn, module.WORK_BUFFERS, extra), same


def _equivalent_inplace(rt, v: np.ndarray, lo: float, hi: float, t: np.ndarray) -> bool:
    """``v[...] = equivalent(v, lo, hi)`` (the runtime's, without current) with ``t`` a work
    buffer of v's length; True when every value is then proven within ``[lo, hi]``.

    The runtime's value is ``lo + mod(v - lo, 2 pi)``, where the mod is exact when
    ``0 <= v - lo < 2 pi``; ``x -> x - lo`` and ``x -> x + lo`` are monotone in floating point,
    so the extremes of ``v`` decide that (and ``<= hi``) for the whole chunk without a pass."""
    if hi - lo < _2PI:
        vmin, vmax = v.min(), v.max()
        if vmin - lo >= 0.0 and vmax - lo < _2PI:
            if (vmax - lo) + lo <= hi:      # and (vmin - lo) + lo >= lo: all inside
                np.subtract(v, lo, out=v)
                np.add(v, lo, out=v)
                return True
            np.subtract(v, lo, out=t)
            np.add(t, lo, out=t)
            np.copyto(v, t, where=t <= hi)
            return False
    v[...] = rt.equivalent(v, lo, hi)
    return False


def _validate(rt, c, offset, failures, buf, recheck=False, cond=None):
    """(normalised normals (3 arrays), valid, near_free): ``valid`` None when every target is
    valid, else a mask with the failures recorded; ``near_free``: some direction may be along the
    free axis (the chunk then takes the general path, which solves it as singular). ``buf``: five
    work arrays of the chunk's length (the normals are returned in three of them)."""
    _NORM2_LO, _NORM2_HI = rt.norm2
    px, py, pz, dx, dy, dz = c
    s0, s1, s2, xz, n2 = buf
    np.multiply(dx, dx, out=s0)
    np.multiply(dy, dy, out=s1)
    np.multiply(dz, dz, out=s2)
    np.add(s0, s2, out=xz)
    np.add(xz, s1, out=n2)                      # (dx^2 + dz^2) + dy^2: einsum's order, bit for bit
    n2max = n2.max()
    # a margin of 100 on tol^2: rows this far from the free axis are not singular whatever the
    # rounding (off2 / n2 >= 100 tol^2 follows from min(off2) >= 100 tol^2 max(n2))
    off2_min = rt.off_free_axis2_min((s0, s1, s2), xz)
    if cond is not None and rt.free_index is not None:
        # the condition number 1 / |O x k| = |O| / |O x k| of the raw normal, from its squares
        k = rt.free_index
        if k == 1:
            np.copyto(cond, xz)
        else:
            np.add(*[(s0, s1, s2)[j] for j in range(3) if j != k], out=cond)
        with np.errstate(divide="ignore", invalid="ignore"):
            np.divide(n2, cond, out=cond)
        np.sqrt(cond, out=cond)
    tol2 = 100 * rt.singular_tol ** 2
    near_free = off2_min is None or not off2_min >= tol2 * n2max
    # The points are not checked here: a non-finite one makes a non-finite axis, which fails the
    # limit check of solve_columns, and that chunk is then validated row by row (``recheck``).
    if not recheck and _NORM2_LO <= n2.min() and n2max <= _NORM2_HI:
        np.sqrt(n2, out=n2)
        return _divide((dx, dy, dz), n2, (s0, s1, s2)), None, near_free
    P = np.column_stack(c[:3])
    O = np.column_stack(c[3:])
    valid = np.ones(len(px), dtype=bool)
    # a screen with margins: rows that pass it cannot fail validate_targets; the others are
    # checked one by one by validate_targets itself (its message and its class)
    with np.errstate(invalid="ignore", over="ignore"):
        sure = np.isfinite(P).all(axis=1) & (n2 >= _SCREEN_LO) & (n2 <= _SCREEN_HI)
    for i in np.flatnonzero(~sure):
        try:
            rt.validate(P[i:i + 1], O[i:i + 1], offset + int(i))
        except InvalidTargetError as exc:
            failures[offset + int(i)] = exc
            valid[i] = False
    with np.errstate(invalid="ignore", divide="ignore"):
        np.sqrt(n2, out=n2)
        On = _divide((dx, dy, dz), n2, (s0, s1, s2))
    return On, (None if valid.all() and not recheck else valid), near_free


def _divide(d, s, out):
    for x, o in zip(d, out):
        np.divide(x, s, out=o)
    return out


def _general(rt, c, On, valid, cur, out, branch, ok, singular, offset, failures):
    """A chunk by the runtime's evaluate_branch on both branches (``current`` given, invalid
    rows, or a direction near the free axis)."""
    idx = np.arange(len(c[0])) if valid is None else np.flatnonzero(valid)
    if valid is not None:
        bad = ~valid
        out[:, bad] = np.nan
        branch[bad] = 0
        ok[bad] = False
    if not len(idx):
        return
    P = np.column_stack([v[idx] for v in c[:3]])
    O = np.column_stack([v[idx] for v in On])
    with np.errstate(invalid="ignore", divide="ignore"):
        ev1 = rt.evaluate(P, O, 1, cur)
    for j, a in enumerate(rt.names):
        out[j, idx] = ev1.values[a]
    singular[idx] = ev1.singular
    need = np.ones(len(idx), dtype=bool) if cur else ~ev1.feasible
    if not need.any():
        return
    sub = np.flatnonzero(need)
    with np.errstate(invalid="ignore", divide="ignore"):
        ev2 = rt.evaluate(P[sub], O[sub], -1, cur)
    _settle(rt, ev1.take(sub), ev2, idx[sub], O[sub], out, branch, ok, singular, offset, failures)


def _second(rt, c, On, idx, out, violated, branch, ok, offset, failures):
    """Rows ``idx`` of a chunk whose principal branch (``out``, ``violated``) is infeasible:
    the second branch by the general path, then the choice."""
    row = {a: j for j, a in enumerate(rt.names)}
    ev1 = rt.branch_values({a: out[row[a], idx] for a in rt.checked},
                           {a: violated[row[a], idx] for a in rt.checked},
                           np.zeros(len(idx), dtype=bool))
    P = np.column_stack([v[idx] for v in c[:3]])
    O = np.column_stack([v[idx] for v in On])
    ev2 = rt.evaluate(P, O, -1, None)
    _settle(rt, ev1, ev2, idx, O, out, branch, ok, None, offset, failures)


def _settle(rt, ev1, ev2, idx, O, out, branch, ok, singular, offset, failures):
    """Choose between two evaluated branches for rows ``idx`` (normals ``O``); record the rows
    where neither is feasible."""
    none = ~(ev1.feasible | ev2.feasible)
    if none.any():
        rows = np.flatnonzero(none)
        for k in rows:
            failures[offset + int(idx[k])] = rt.infeasible([ev1, ev2], int(k), O, offset + int(idx[k]))
        out[:, idx[rows]] = np.nan
        branch[idx[rows]] = 0
        ok[idx[rows]] = False
    take = rt.prefer_second(ev1, ev2)
    rows = idx[take]
    for j, a in enumerate(rt.names):
        out[j, rows] = ev2.values[a][take]
    branch[rows] = -1
    if singular is not None and ev2.singular is not None:
        singular[rows] = ev2.singular[take]
