"""The roll refinement of the drilling task (issue 21): between the sweep's samples, on the
chosen branch, one roll at a time in Python floats.

* :func:`one`: branch ``b`` at roll psi through the module's ``inverse_one``, the windings and
  the admissibility of the sweep, and the criterion (:func:`drillrivet.runtime.drilling_criteria.value_one`).
* :func:`refine_roll`: the minimum of a function of the roll near the best sample x0 of a
  sweep of step h. With both neighbouring samples admissible (x0 - h, x0, x0 + h bracket the
  minimum: the best sample is no worse than its neighbours) it is Brent's iteration started
  from those three points instead of golden-section probes: the vertex of the parabola through
  the best three points so far is evaluated, the bracket shrinks around the best, and it stops
  when the next vertex is within ``xatol`` of the best point (2 evaluations on average on
  report 05's panel: the criterion is smooth in the roll there) or after ``max_steps``
  evaluations. A vertex outside the bracket, or a step not under half the step before last,
  is replaced by a golden-section step into the larger part of the bracket (Brent's
  safeguard).
  With a neighbour not admissible (the minimum may be at the edge of the feasible rolls) it is
  Brent's method, bounded, on the two neighbouring steps (``scipy.optimize.minimize_scalar``,
  to ``brent_xatol``). Either way the result is only taken when it is better than the sample.
"""

from __future__ import annotations

import math

import numpy as np

from drillrivet.runtime import robot as _rt
from drillrivet.runtime.drilling_criteria import value_one

__all__ = ["XATOL_RAD", "BRENT_XATOL_RAD", "MAX_STEPS", "one", "refine_roll"]

#: the parabolic refinement stops when its next step is below this (rad; 0.0006 degrees): on
#: report 05's 200-hole panel the result is then within 5e-8 of its value with 1e-6 rad
XATOL_RAD = 1e-5
#: Brent's tolerance on the roll where a neighbouring sample is not admissible (rad)
BRENT_XATOL_RAD = 1e-4
#: at most this many evaluations of the parabolic refinement
MAX_STEPS = 12
_GOLD = 0.3819660112501051          # (3 - sqrt(5)) / 2
_2PI = 2.0 * math.pi


def refine_roll(f, x0: float, f0: float, fm: float, fp: float, h: float, *, xatol: float = XATOL_RAD,
                brent_xatol: float = BRENT_XATOL_RAD, max_steps: int = MAX_STEPS):
    """(x, f(x), evaluations): the minimum of ``f`` near ``x0`` (see the module); ``f0 = f(x0)``,
    ``fm``, ``fp`` the values at ``x0 -+ h`` (inf where not admissible)."""
    if not (math.isfinite(fm) and math.isfinite(fp)):
        from scipy.optimize import minimize_scalar

        r = minimize_scalar(f, bounds=(x0 - h, x0 + h), method="bounded", options={"xatol": brent_xatol})
        return float(r.x), float(r.fun), int(r.nfev)
    a, b = x0 - h, x0 + h                             # the bracket
    x, fx = x0, f0                                    # the best point, the second best, the one before
    w, fw, v, fv = (x0 - h, fm, x0 + h, fp) if fm <= fp else (x0 + h, fp, x0 - h, fm)
    before, last = 2.0 * h, 2.0 * h                   # the step before last and the last step
    evals = 0
    while evals < max_steps:
        r, s = (x - w) * (fx - fv), (x - v) * (fx - fw)
        num, den = (x - v) * s - (x - w) * r, 2.0 * (s - r)
        if den > 0.0:
            num = -num
        den = abs(den)
        if den == 0.0:                                # flat: x is the minimum found
            break
        d = num / den                                 # to the vertex of the parabola through x, w, v
        u = x + d
        if abs(d) < xatol and a < u < b:              # converged
            break
        if not (a < u < b and abs(d) < 0.5 * before):     # not shrinking fast: golden section instead
            u = x + _GOLD * ((b - x) if b - x > x - a else (a - x))
        before, last = last, abs(u - x)
        fu = f(u)
        evals += 1
        if fu <= fx:                                  # u the new best: the bracket around it
            if u < x:
                b = x
            else:
                a = x
            v, fv, w, fw, x, fx = w, fw, x, fx, u, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, fv, w, fw = w, fw, u, fu
            elif fu <= fv or v == x or v == w:
                v, fv = u, fu
    return x, fx, evals


def one(tk, point, normal, e12, psi: float, b: int):
    """Branch ``b`` at roll ``psi`` (rad), in Python floats (what the refinement evaluates):
    (q (n,) or None if not admissible, value); ``e12`` the basis (e1, e2) of ``normal``
    (:func:`drillrivet.runtime.drilling_sweep.basis`)."""
    (a0, a1, a2), (b0, b1, b2) = e12
    c, s = math.cos(psi), math.sin(psi)
    R = np.array([[c * a0 + s * b0, c * b0 - s * a0, normal[0]], [c * a1 + s * b1, c * b1 - s * a1, normal[1]],
                  [c * a2 + s * b2, c * b2 - s * a2, normal[2]]])
    f = getattr(tk.mod, "inverse_one", None)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        Q, LS, SING = f(tk.c.params, R, point) if f is not None else tk.mod.inverse_all(tk.c.params, R, point)
    if bool(np.asarray(LS)[b]):
        return None, math.nan
    if bool(np.asarray(SING)[b]):                  # rare: the array path keeps the wrist
        Qb = _rt._keep_wrist(tk.robot, np.asarray(Q, float)[b:b + 1][None], np.ones((1, 1), bool), tk.cur_rad,
                             getattr(tk.mod, "WRIST", (3, 4, 5)), math.sqrt(getattr(tk.mod, "FREE_TOL", 1e-28)))
        q = Qb[0, 0].tolist()
    else:
        q = np.asarray(Q, float)[b].tolist()
    c_ = tk.c
    ref = tk.cur_rad.tolist() if tk.cur_rad is not None else None
    m = tk.margin
    for j in range(len(q)):
        v = q[j]
        if not math.isfinite(v):
            return None, math.nan
        lo, hi = c_.lo_list[j], c_.hi_list[j]
        k_lo, k_hi = (math.ceil((lo - v) / _2PI), math.floor((hi - v) / _2PI)) if math.isfinite(hi - lo) else (0, 0)
        if math.isfinite(hi - lo) and k_lo <= k_hi:
            r = 0.0 if ref is None or math.isnan(ref[j]) else ref[j]
            v += _2PI * min(max(round((r - v) / _2PI), k_lo), k_hi)
        elif not math.isfinite(hi - lo):
            if ref is not None and not math.isnan(ref[j]):
                v += _2PI * round((ref[j] - v) / _2PI)
        if not (lo + m <= v <= hi - m):
            return None, math.nan
        q[j] = v
    if abs(math.sin(q[tk.wrist])) < tk.min_sin:
        return None, math.nan
    return np.array(q), value_one(tk, q, normal)
