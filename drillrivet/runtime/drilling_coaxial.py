"""A drill axis coaxial with the last joint (issue 21): the roll is that joint's angle, no sweep.

When the tool z axis is the last joint's axis and the TCP is on it
(:func:`drillrivet.runtime.drilling_sweep.coaxial`), turning the last joint by d turns the tool
frame about the drill axis by sigma d (sigma = +-1, the sign of ``R_NT[:, 2] . h_n`` in the
flange frame) and moves nothing else: every joint but the last, the TCP, the Jacobian's columns
and so the deflection, the manipulability and ``|sin q5|`` are the same at every roll. One pose
(roll 0) through the closed form gives every branch's q1..q(n-1); the last joint is then free
over its limits (less the margin) and is set to ``current``'s value when given (clipped into
that interval), else to the middle of its range (which is also the best joint-limit margin the
last joint can have). The roll follows from it: psi = sigma (q_n - q_n(0)).

The candidates are the branches (one row each, at the chosen last joint); the choice is the
best admissible branch by the criterion, verified by the forward kinematics.
"""

from __future__ import annotations

import math

import numpy as np

from drillrivet.runtime import drilling_sweep as _sw

__all__ = ["solve_coaxial"]


def solve_coaxial(tk, p, nrm, margin_deg: float, solution):
    """The drilling task of one hole for a coaxial tool (see the module); ``solution`` builds the
    :class:`~drillrivet.runtime.drilling.DrillingSolution`."""
    from drillrivet.runtime.drilling import no_roll

    robot, c = tk.robot, tk.c
    j = robot.n - 1
    sw = _sw.sweep(tk, p, nrm, np.zeros(1))
    lo, hi = c.lo[j] + tk.margin, c.hi[j] - tk.margin
    if not (math.isfinite(lo) and math.isfinite(hi)):
        lo, hi = -math.pi, math.pi
    cur = tk.cur_rad[j] if tk.cur_rad is not None and not math.isnan(tk.cur_rad[j]) else 0.5 * (lo + hi)
    q_last = min(max(cur, lo), hi)
    Q0 = sw.Q[0, 0].copy()                                   # (B, n) at roll 0
    Q = Q0.copy()
    Q[:, j] = q_last
    sw.Q[0, 0] = Q
    sw.ok[0, 0] = _sw._admissible(tk, Q, sw.exact[0, 0]) & (lo <= hi)
    ok = sw.ok[0, 0]
    sigma = 1.0 if float(np.asarray(robot.R_NT)[:, 2] @ np.asarray(robot.H[j])) > 0 else -1.0
    rolls = sigma * (q_last - Q0[:, j])                      # (B,) rad
    vals = np.full(len(Q), np.nan)
    if ok.any():
        vals[ok] = _sw.values(tk, Q[ok], nrm)
    score = np.where(ok, tk.sign * vals, np.inf)
    B = len(Q)
    cand = {"roll_deg": np.degrees(rolls) % 360.0, "branch": np.arange(1, B + 1), "feasible": ok.copy(),
            "value": vals, "q": Q.copy()}
    while True:
        if not np.isfinite(score).any():
            no_roll(tk, sw, 0, margin_deg)
        b = int(np.argmin(score))
        R = _sw.frames(nrm[None], np.array([rolls[b]]))[0]
        if _sw.verified(tk, Q[b][None], R, p[None])[0]:
            break
        score[b] = np.inf
        cand["feasible"][b] = False
    return solution(tk, float(rolls[b]), b, Q[b].copy(), vals[b], False, cand, True)

