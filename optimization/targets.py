"""Seeded reachable targets of any machine, from the Drake plant's forward kinematics.

No closed form is involved (this is the independent side): the joints of the main task (tool
and work chains) are drawn uniformly in a box ``shrink`` times their limits about the centres
(``numpy.random.default_rng(seed)``), and the target is the tool point and tool axis in the work
frame by the serial plant's forward kinematics. The dependents must be inside their limits too:
the opposed tool's own joints come from a Drake solve with the main joints held
(:func:`~drillrivet.optimization.ik_dependents.solve_dependents`), the support heights from the
work link's forward kinematics; a draw with any axis outside its limits is redrawn. So is a
draw near a singular configuration (:func:`~drillrivet.optimization.ik_dependents.task_conditioning`
below ``MIN_CONDITIONING``: the target direction within about 0.6 deg of an axis that then
turns freely), where the joint values follow from the target only to (the solver's residual,
1e-12 rad) / conditioning and no two methods can be compared joint by joint to 1e-6 (singular
directions are a case of their own). About 1 % of the draws on the machine-tool layouts, none
on seed 000's (its free axis would need A2 = +-90 deg).

"Near" is relative to the machine: a machine whose best conditioning is low everywhere (a
measured tool axis 1 mrad from its last rotary axis: conditioning ~1e-3 over the whole
workspace) would otherwise have no draw to offer. The best conditioning is estimated on
``SCALE_DRAWS`` draws of a second generator (``default_rng([seed, 1])``: the main draws are
the same as without it), and below ``SCALE_REF`` the threshold scales with it.

Example
-------
>>> t = sample_targets(None, 3, seed=1)
>>> t.points.shape, t.draws >= 3
((3, 3), True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillrivet.foundation.errors import DrillrivetError
from drillrivet.optimization import ik_program as dik
from drillrivet.optimization import ik_dependents

__all__ = ["SHRINK", "MIN_CONDITIONING", "SCALE_DRAWS", "SCALE_REF", "Targets", "sample_targets"]

#: the drawn joints stay inside this fraction of each range about its centre
SHRINK = 0.8
#: draws whose task Jacobian is this close to singular (relative) are redrawn
MIN_CONDITIONING = 1e-2
#: draws (of a second generator) estimating the machine's best conditioning
SCALE_DRAWS = 64
#: a machine whose best conditioning reaches this keeps ``MIN_CONDITIONING`` as it is; below,
#: the threshold is ``MIN_CONDITIONING * best / SCALE_REF``. Why 0.5: every shipped machine and
#: every orthogonal layout reaches ~1 (measured: seed 000 0.99+), so their draws are unchanged,
#: while a 1-mrad tool axis (best ~1e-3) is still kept 1/50 of its best away from singular
SCALE_REF = 0.5
#: revolute ranges wider than a turn are drawn within +-pi of their centre (the same poses)
_TURN = 2 * np.pi


@dataclass(frozen=True)
class Targets:
    """``n`` targets (work frame) and the joint values they were made from."""

    points: np.ndarray               # (N, 3) mm
    directions: np.ndarray           # (N, 3) unit
    values: dict[str, np.ndarray]    # joint and column -> (N,) mm / rad, as drawn / derived
    drawn: tuple[str, ...]           # the joints drawn (main task)
    draws: int                       # draws made (accepted + rejected)
    rejected: int                    # draws with a dependent axis outside its limits
    near_singular: int = 0           # draws redrawn as nearly singular

    @property
    def normals(self) -> np.ndarray:
        """The directions (seed 000 calls them rivet normals)."""
        return self.directions


def sample_targets(machine, n: int, seed: int = 0, shrink: float = SHRINK,
                   max_draws: int | None = None) -> Targets:
    """``n`` reachable targets of ``machine`` (None: seed 000's); see the module doc."""
    if n < 1:
        raise DrillrivetError(f"samples must be at least 1, got {n}")
    mp = dik.machine_plant(machine, "serial")
    s = mp.spec
    rng = np.random.default_rng(seed)
    drawn = s.main_joints
    max_draws = max_draws if max_draws is not None else 50 * n + 100

    def draw(gen):
        v = {}
        for j in drawn:
            lo, hi = s.joints[j].limits
            c, r = (lo + hi) / 2, (hi - lo) / 2 * shrink
            if s.joints[j].revolute:
                r = min(r, _TURN / 2)
            v[j] = float(gen.uniform(c - r, c + r)) if r > 0 else c
        return v

    scale_rng = np.random.default_rng([seed, 1])
    best = max(ik_dependents.task_conditioning(mp, mp.positions(draw(scale_rng))) for _ in range(SCALE_DRAWS))
    threshold = MIN_CONDITIONING * min(1.0, best / SCALE_REF)
    pts, dirs, vals = [], [], {k: [] for k in list(s.joints) + list(s.supports.columns if s.supports else ())}
    draws = rejected = singular = 0
    while len(pts) < n:
        if draws >= max_draws:
            raise DrillrivetError(f"only {len(pts)} of {n} drawn poses were reachable in {draws} "
                                  f"draws (machine {s.name})")
        draws += 1
        v = draw(rng)
        if ik_dependents.task_conditioning(mp, mp.positions(v)) < threshold:
            singular += 1
            continue
        dep = ik_dependents.solve_dependents(mp, v)
        if dep is None:
            rejected += 1
            continue
        v.update(dep)
        q = mp.positions(v)
        v.update(mp.column_heights(q))
        if any(not (s.limits(k)[0] <= val <= s.limits(k)[1]) for k, val in v.items()):
            rejected += 1
            continue
        P, d = mp.tool_in_work(q)
        pts.append(P)
        dirs.append(d)
        for k in vals:
            vals[k].append(v.get(k, 0.0))
    return Targets(np.array(pts), np.array(dirs), {k: np.array(x) for k, x in vals.items()},
                   drawn, draws, rejected, singular)
