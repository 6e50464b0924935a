"""A panel of holes on a six-axis robot (issue 21): roll and branch per hole, the sequence continuous.

:func:`solve_drilling_panel` sweeps every hole's roll at ``roll_step_deg`` over every branch
(the holes in blocks, each block one batch of the closed form: :func:`drillrivet.runtime.drilling_sweep.sweep`),
keeps the admissible candidates (limits less ``margin_deg``, ``|sin q5| >= min_sin_q5``) and
chooses one per hole by a dynamic programme over holes x (roll samples x branches) that
minimises

    sum over consecutive solved holes  d(q_a, q_b)  +  weight * sum over holes  e(hole's value),

* ``d(q_a, q_b) = sum_j |q_b,j - q_a,j| / span_j`` the range-normalised joint motion (span the
  joint's range; a joint whose range is 2 pi or more moves by the 2 pi-wrapped difference: its
  winding is then chosen, hole after hole, nearest the previous hole's value inside the limits);
* ``e`` the candidate's criterion excess over the hole's best candidate, relative to that best
  (``(v - best) / |best|``, or ``(best - v) / |best|`` for a maximised criterion; ``|best|``
  taken as 1 where it is 0).

``weight=0`` is the least joint motion among admissible candidates; a large weight tends to
the hole-by-hole best. With ``current``, the first hole's motion is counted from it.
``method="hole"`` picks each hole's best candidate alone (the hole-by-hole choice on the same
grid). ``refine=True`` then refines each hole's roll by Brent's method on its criterion between
the neighbouring samples on the same branch, as :func:`drillrivet.runtime.drilling.solve_drilling`
does (with ``method="hole"``, ``roll_step_deg=1``: its answers, the sweeps batched over the
holes; with the programme the roll then moves by less than a step from the programme's). The
chosen joints are verified by the forward kinematics.

Failures per hole (a refused input row, no admissible candidate): ``errors="raise"`` raises
the first one's typed error (its index is ``start`` + the hole's); ``errors="mask"`` answers
every hole, with ``ok`` False, NaN joints and the reason in ``status``; the programme then
joins the neighbouring solved holes.

Example
-------
>>> from drillrivet.models.robot import load_robot, forward_pose
>>> robot = load_robot("irb6640")
>>> R, p = forward_pose(robot, np.radians([[10, 20, 30, 40, 50, 60], [12, 20, 30, 40, 50, 60]]))
>>> sol = solve_drilling_panel(p, R[:, :, 2], robot, criterion="margin")
>>> sol.ok.tolist(), sol.status, bool(sol.total_motion < 0.1)
([True, True], ['ok', 'ok'], True)
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import DrillrivetError, InvalidTargetError, OptionError
from drillrivet.io.validate import as_array
from drillrivet.runtime import drilling_sweep as _sw

__all__ = ["DrillingPanel", "solve_drilling_panel", "joint_motion"]

#: poses (holes x rolls) per batch of the sweep
BLOCK_POSES = 16384


@dataclass(frozen=True)
class DrillingPanel:
    """N holes: ``q`` (N, n) rad and ``joints`` {joint: (N,) degrees} (NaN where not ok),
    ``roll_deg`` (N,), ``branch`` (N,) 1-based (0 where not ok), ``value`` (N,) the criterion,
    ``ok`` (N,), ``status`` ("ok" or the reason), ``motion`` (N,) the range-normalised joint
    motion from the previous solved hole (from ``current`` for the first, else 0)."""

    robot: str
    joint_names: tuple[str, ...]
    criterion: str
    method: str
    q: np.ndarray
    roll_deg: np.ndarray
    branch: np.ndarray
    value: np.ndarray
    ok: np.ndarray
    status: list[str]
    motion: np.ndarray
    start: int = 0
    failures: dict = field(default_factory=dict)

    @property
    def joints(self) -> dict[str, np.ndarray]:
        d = np.degrees(self.q)
        return {j: d[:, i] for i, j in enumerate(self.joint_names)}

    @property
    def total_motion(self) -> float:
        """The sum of :attr:`motion` (range-normalised: 1 = one joint across its whole range)."""
        return float(self.motion.sum())


def _spans(c) -> tuple[np.ndarray, np.ndarray]:
    """(1 / span per joint, whether its winding is free: range >= 2 pi)."""
    return 1.0 / c.span, c.span >= 2 * math.pi - 1e-12


def _wrap(d: np.ndarray) -> np.ndarray:
    """d wrapped to [-pi, pi] (by the nearest multiple of 2 pi)."""
    return d - (2 * math.pi) * np.rint(d * (0.5 / math.pi))


def _dist(A: np.ndarray, B: np.ndarray, inv: np.ndarray, free: np.ndarray) -> np.ndarray:
    """(len(A), len(B)) range-normalised L1 joint motion, wrapped where the winding is free."""
    D = np.zeros((len(A), len(B)))
    for j in range(A.shape[1]):
        d = B[None, :, j] - A[:, None, j]
        if free[j]:
            d = _wrap(d)
        D += np.abs(d) * inv[j]
    return D


def joint_motion(robot, q: np.ndarray, current_rad=None) -> np.ndarray:
    """(N,) the range-normalised joint motion of a sequence q (N, n) rad from row to row (the
    first from ``current_rad`` if given, else 0; NaN rows skipped: the motion is counted from
    the previous finite row); a continuous joint's by its 2 pi-wrapped difference."""
    from drillrivet.runtime.robot import _consts

    c = _consts(robot)
    inv = 1.0 / c.span
    cont = ~np.isfinite(c.hi - c.lo)
    out = np.zeros(len(q))
    prev = None if current_rad is None else np.where(np.isnan(current_rad), np.nan, current_rad)
    for i, row in enumerate(np.asarray(q, float)):
        if not np.isfinite(row).all():
            continue
        if prev is not None:
            d = row - prev
            d = np.where(cont, _wrap(d), d)
            out[i] = float(np.nansum(np.abs(d) * inv))
        prev = row
    return out


def _inputs(points, axes, start: int):
    P = as_array(points, "points", None, error=InvalidTargetError)
    A = as_array(axes, "axes", None, error=InvalidTargetError)
    if P.ndim != 2 or P.shape[1] != 3 or A.shape != P.shape:
        raise InvalidTargetError(f"points and axes: expected two (N, 3) arrays, got {P.shape} and {A.shape}")
    bad: dict[int, InvalidTargetError] = {}
    norm = np.linalg.norm(A, axis=1)
    for i in range(len(P)):
        msg = None
        if not np.isfinite(P[i]).all():
            msg = f"point {P[i].tolist()} is not finite"
        elif not math.isfinite(norm[i]) or abs(norm[i] - 1) > 1e-6:
            msg = f"axis has norm {norm[i]:.9g}; expected a unit vector (within 1e-06)"
        if msg:                       # raised in order, with the holes that fail to solve
            bad[i] = InvalidTargetError(f"hole {i + start}: {msg}", i + start)
    A = np.where(np.isfinite(norm)[:, None] & (norm[:, None] > 0), A / np.where(norm > 0, norm, 1)[:, None], 0.0)
    A[list(bad)] = (0.0, 0.0, 1.0)
    P = P.copy()
    P[list(bad)] = 0.0
    return P, A, bad


def solve_drilling_panel(points, axes, machine, *, criterion: str = "deflection",
                         current: Mapping[str, float] | None = None, roll_step_deg: float = 5.0,
                         margin_deg: float = 0.0, min_sin_q5: float = _sw.MIN_SIN_Q5,
                         stiffness=None, thrust_n: float = 200.0, weight: float = 1.0, method: str = "dp",
                         refine: bool = False, errors: str = "raise", start: int = 0) -> DrillingPanel:
    """Joints for a sequence of holes (points (N, 3) mm, unit outward axes (N, 3)): per hole a
    roll and branch, the sequence continuous (see the module)."""
    from drillrivet.runtime.drilling import _roll_step, no_roll

    if errors not in ("raise", "mask"):
        raise OptionError("errors", f"expected 'raise' or 'mask', got {errors!r}")
    if method not in ("dp", "hole"):
        raise OptionError("method", f"expected 'dp' or 'hole', got {method!r}")
    if isinstance(weight, bool) or not isinstance(weight, (int, float)) or not math.isfinite(weight) or weight < 0:
        raise OptionError("weight", f"expected a finite number >= 0, got {weight!r}")
    robot = machine
    k = _roll_step(roll_step_deg)
    tk = _sw.task(robot, criterion=criterion, current=current, margin_deg=margin_deg, min_sin_q5=min_sin_q5,
                  stiffness=stiffness, thrust_n=thrust_n)
    P, A, bad = _inputs(points, axes, start)
    N = len(P)
    rolls = np.arange(k) * (2 * math.pi / k)
    failures: dict[int, DrillrivetError] = {i + start: e for i, e in bad.items()}
    nodes: list = [None] * N            # per hole: Q (m, n), excess, roll, branch, value, R, neighbours' scores
    block = max(1, BLOCK_POSES // k)
    for s0 in range(0, N, block):
        sw = _sw.sweep(tk, P[s0:s0 + block], A[s0:s0 + block], rolls)
        for h in range(len(sw.points)):
            i = s0 + h
            if i in bad:
                if errors == "raise":
                    raise bad[i]
                continue
            ok = sw.ok[h]
            if not ok.any():
                try:
                    no_roll(tk, sw, h, margin_deg, i + start)
                except DrillrivetError as exc:
                    if errors == "raise":
                        raise
                    failures[i + start] = exc
                continue
            ir, ib = np.nonzero(ok)
            v = sw.value[h][ir, ib]
            best = np.max(v) if tk.sign < 0 else np.min(v)
            scale = abs(best) if best != 0 else 1.0
            excess = tk.sign * (v - best) / scale
            sc = np.where(ok, tk.sign * sw.value[h], np.inf)          # the neighbours' scores (Brent's bracket)
            nodes[i] = (sw.Q[h][ir, ib], excess, rolls[ir], ib, v, sw.R[h][ir], sc[(ir - 1) % k, ib], sc[(ir + 1) % k, ib])
    for _ in range(4):                   # a chosen answer the FK refutes is dropped, and again
        pick = _choose(tk, nodes, weight, method)
        wrong = _refuted(tk, nodes, pick, P)
        if not wrong:
            break
        for i, j in wrong:
            keep = np.arange(len(nodes[i][0])) != j
            nodes[i] = tuple(a[keep] for a in nodes[i])
            if not len(nodes[i][0]):
                nodes[i] = None
                exc = InvalidTargetError(f"hole {i + start}: no candidate verified by the forward kinematics",
                                         i + start)
                if errors == "raise":
                    raise exc
                failures[i + start] = exc
    return _result(tk, nodes, pick, failures, start, method, (P, A, 2 * math.pi / k) if refine else None)


def _choose(tk, nodes, weight: float, method: str) -> dict[int, int]:
    """{hole: node index}: the dynamic programme (or each hole's best)."""
    solved = [i for i, nd in enumerate(nodes) if nd is not None]
    if method == "hole" or not solved:
        return {i: int(np.argmin(nodes[i][1])) for i in solved}
    inv, free = _spans(tk.c)
    first = nodes[solved[0]]
    cost = weight * first[1]
    if tk.cur_rad is not None:          # the joints given in current count from it, the others not
        given = ~np.isnan(tk.cur_rad)
        cost = cost + _dist(np.where(given, tk.cur_rad, 0.0)[None], first[0], inv * given, free)[0]
    back = {}
    for a, b in zip(solved, solved[1:]):
        D = cost[:, None] + _dist(nodes[a][0], nodes[b][0], inv, free)
        arg = np.argmin(D, axis=0)
        back[b] = arg
        cost = D[arg, np.arange(D.shape[1])] + weight * nodes[b][1]
    pick = {solved[-1]: int(np.argmin(cost))}
    for a, b in zip(reversed(solved[:-1]), reversed(solved[1:])):
        pick[a] = int(back[b][pick[b]])
    return pick


def _rewound(tk, chosen: dict) -> dict[int, np.ndarray]:
    """The chosen q per hole, each free-winding joint's winding nearest the previous hole's."""
    from drillrivet.runtime.robot import _windings_k

    c, m = tk.c, tk.margin
    out, prev = {}, None if tk.cur_rad is None else tk.cur_rad
    for i in sorted(chosen):
        q = chosen[i][0].copy()
        if prev is not None:
            w = _windings_k(c, q[None, None], prev)[0, 0]
            if ((w >= c.lo + m) & (w <= c.hi - m)).all():
                q = w
        out[i] = q
        prev = q
    return out


def _refuted(tk, nodes, pick, P) -> list[tuple[int, int]]:
    if not pick:
        return []
    idx = sorted(pick)
    Q = np.array([nodes[i][0][pick[i]] for i in idx])
    R = np.array([nodes[i][5][pick[i]] for i in idx])
    ok = _sw.verified(tk, Q, R, P[idx])
    return [(i, pick[i]) for i, good in zip(idx, ok) if not good]


def _result(tk, nodes, pick, failures, start, method, refine) -> DrillingPanel:
    robot = tk.robot
    N = len(nodes)
    q = np.full((N, robot.n), np.nan)
    roll = np.full(N, np.nan)
    branch = np.zeros(N, np.int64)
    value = np.full(N, np.nan)
    chosen = {i: (nodes[i][0][j], float(nodes[i][2][j]), int(nodes[i][3][j]), float(nodes[i][4][j]),
                  (float(nodes[i][6][j]), float(nodes[i][7][j]))) for i, j in pick.items()}
    if refine is not None:              # Brent on each hole's criterion around its sample (same branch)
        from drillrivet.runtime.drilling import _brent

        P, A, step = refine
        for i, (qi, r, b, v, around) in chosen.items():
            r2, q2, v2, _ = _brent(tk, P[i], A[i], b, r, step, (r, qi, v, False), around)
            chosen[i] = (q2, r2, b, v2, around)
    for i, qi in _rewound(tk, chosen).items():
        _, r, b, v, _ = chosen[i]
        q[i], roll[i], branch[i], value[i] = qi, math.degrees(r) % 360.0, b + 1, v
    ok = branch > 0
    status = ["ok" if ok[i] else re.sub(r"^(hole|pose|target) \d+: ", "", str(failures[i + start])) for i in range(N)]
    return DrillingPanel(robot.name, tuple(robot.joints), tk.criterion, method, q, roll, branch, value, ok, status,
                         joint_motion(robot, q, tk.cur_rad), start, failures)
