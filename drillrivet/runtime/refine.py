"""Solutions the closed form gets wrong in floating point, solved again (numpy only).

Near the free-axis direction the printed closed form cancels: its radicands are differences of
numbers near 1 whose true value is of the order of delta^2 (delta = |O x k|, the sine of the
angle between the target direction and the free axis k), so the free axis comes out wrong by
~eps / delta^2 -- or NaN. The problem itself is only ill-conditioned like 1 / delta (the
free axis moves by 1 / delta per radian of direction), and the rest of the solution given
the free axis is well-conditioned: the module's ``inverse_singular(..., free)`` solves the other
rotary axis by subproblem 1 and every position for any value of the free axis. So a row that
fails the residual check (:mod:`drillrivet.runtime.residual`) is solved again as a
one-dimensional problem in the free axis value c:

1. a first value of c: the closed form's, or -- near the free axis, where it is unreliable --
   the closed form's at the target lifted to :data:`LIFT` rad from the free axis along the same
   azimuth (the free axis is a smooth function of the direction along it), or the best of a
   grid of 16 values;
2. Gauss-Newton on the direction residual ``r(c) = n_W(inverse_singular(c)) - O`` (the numeric
   forward kinematics, central differences), which converges to the root near the start;
3. the joint values of ``inverse_singular(c)``; the caller checks them again.

Example
-------
>>> import numpy as np
>>> from drillrivet.models.machine import load_machine
>>> from drillrivet.runtime.modules import kinematics
>>> kin = kinematics(load_machine("xyzac"))
>>> O = np.array([[0.0, np.sin(3e-8), np.cos(3e-8)]])        # 3e-8 rad from the free axis C (z)
>>> q = solve_free(kin, np.array([[10.0, 20.0, 30.0]]), O, 1, None)
>>> bool(abs(q["A"][0] - (-3e-8)) < 1e-12 or abs(q["A"][0] - 3e-8) < 1e-12)
True
"""

from __future__ import annotations

import numpy as np

from drillrivet.runtime.residual import direction, plan_of

__all__ = ["solve_free", "LIFT"]

#: the lifted target's angle from the free axis (rad): the closed form is accurate there
LIFT = 1e-3
#: central-difference step in the free axis (rad)
_H = 1e-5
_ITER = 12


def _at(kin, P, O, c):
    """inverse_singular at free value(s) c: every output as an (n,) array."""
    with np.errstate(all="ignore"):
        raw = kin.module.inverse_singular(kin.params, P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2], c)
    n = len(P)
    return {k: np.array(np.broadcast_to(v, (n,)), dtype=float) for k, v in raw.items()}


def _r(kin, plan, P, O, c):
    q = _at(kin, P, O, c)
    n = direction(plan, q)
    return q, np.stack([n[i] - O[:, i] for i in range(3)])


def _closed_form_free(kin, P, O, s):
    with np.errstate(all="ignore"):
        raw = kin.module.inverse(kin.params, P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2], float(s))
    return np.array(np.broadcast_to(raw[kin.free_axis], (len(P),)), dtype=float)


def first_values(kin, P, O, s, c0):
    """The starting free-axis values: ``c0`` where given and finite, else the closed form's
    at the lifted target (near the free axis), else the best of a grid."""
    c = np.array(np.broadcast_to(np.nan if c0 is None else c0, (len(P),)), dtype=float)
    k = np.asarray(kin.free_vector, float)
    cos_t = O @ k
    dev = O - cos_t[:, None] * k
    delta = np.linalg.norm(dev, axis=1)
    lift = np.isnan(c) & (delta < LIFT) & (delta > 0)
    if lift.any():
        t = dev[lift] / delta[lift, None]
        sigma = np.where(cos_t[lift] >= 0, 1.0, -1.0)
        Ol = sigma[:, None] * k * np.cos(LIFT) + t * np.sin(LIFT)
        c[lift] = _closed_form_free(kin, P[lift], Ol, s)
    rest = np.flatnonzero(np.isnan(c))
    if len(rest):
        plan = plan_of(kin)
        grid = np.linspace(-np.pi, np.pi, 16, endpoint=False)
        best = np.full(len(rest), np.inf)
        for g in grid:
            _, r = _r(kin, plan, P[rest], O[rest], np.full(len(rest), g))
            e = np.sqrt((r * r).sum(axis=0))
            take = e < best
            best[take] = e[take]
            c[rest[take]] = g
    return c


def solve_free(kin, P, O, s, c0):
    """Joint values (every output of ``inverse_singular``, (n,) arrays) for targets ``P``, ``O``
    ((n, 3), unit directions) on branch ``s``, by Gauss-Newton in the free axis from
    :func:`first_values`. Rows it cannot solve keep what they reached (the residual check
    rejects them)."""
    plan = plan_of(kin)
    c = first_values(kin, P, O, s, c0)
    for _ in range(_ITER):
        _, r = _r(kin, plan, P, O, c)
        _, rp = _r(kin, plan, P, O, c + _H)
        _, rm = _r(kin, plan, P, O, c - _H)
        J = (rp - rm) / (2 * _H)
        jj = (J * J).sum(axis=0)
        with np.errstate(all="ignore"):
            step = np.where(jj > 0, -(J * r).sum(axis=0) / jj, 0.0)
        step = np.clip(np.nan_to_num(step), -0.5, 0.5)
        c = c + step
        if np.all(np.abs(step) < 1e-15):
            break
    return _at(kin, P, O, c)
