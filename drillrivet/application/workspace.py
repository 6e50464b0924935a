"""Seeded random targets in the machine's workspace.

The workspace is the image, under the forward kinematics, of the joint configurations whose
every axis (the derived ones included: Y1, Z5, A1 and the POGO columns Z1-Z4) lies within its
limits. ``sample_configurations`` draws the independent joints (X, Y2, A2, Z, B) uniformly in
a box ``shrink`` times the limits about their centres, derives the rest from the target and
keeps the configurations that are feasible.

Example
-------
>>> import numpy as np
>>> from drillrivet.models.machine import load_machine
>>> P, O, q = sample_targets(load_machine(), 5, np.random.default_rng(0))
>>> P.shape, bool(np.allclose(np.linalg.norm(O, axis=1), 1))
((5, 3), True)
"""

from __future__ import annotations

import numpy as np

from drillrivet.foundation.errors import DrillrivetError
from drillrivet.runtime.fk import forward
from drillrivet.models.machine import Machine

def __getattr__(name: str):
    if name == "INDEPENDENT":       # seed 000's (the former constant)
        from drillrivet.models.machine import default_machine
        return independent(default_machine())
    raise AttributeError(name)


def independent(machine: Machine) -> tuple[str, ...]:
    """The joints of the main task (tool and work chains): drawn, the rest derived.

    >>> from drillrivet.models.machine import load_machine
    >>> independent(load_machine())
    ('X', 'Y2', 'A2', 'Z', 'B')
    """
    return tuple(j for j in machine.tool_chain + machine.work_chain if j not in machine.locked)


#: wide limits (mm, deg) under which both closed-form branches are feasible in the workspace
WIDE_ROTARY_DEG = 200.0
WIDE_LINEAR_MM = 20000.0


def wide_limits(machine: Machine) -> Machine:
    """A copy of ``machine`` with every limit opened (rotary +-200 deg, linear +-20 m).

    >>> from drillrivet.models.machine import load_machine
    >>> round(float(np.degrees(wide_limits(load_machine()).limits("A2")[1])), 6)
    200.0
    """
    lim = {}
    for name, j in machine.joints.items():
        lim[name] = (-WIDE_ROTARY_DEG, WIDE_ROTARY_DEG) if j.revolute else (-WIDE_LINEAR_MM, WIDE_LINEAR_MM)
    for name in machine.columns:
        lim[name] = (-WIDE_LINEAR_MM, WIDE_LINEAR_MM)
    return machine.with_limits(**lim)


def sample_targets(machine: Machine, n: int, rng: np.random.Generator, shrink: float = 0.98,
                   max_rounds: int = 100, stats: dict | None = None):
    """(points (n, 3), normals (n, 3), q) of n feasible configurations, bracket frame, mm.

    ``q`` maps every joint to its (n,) values (mm, rad) as drawn. ``stats``, if given, receives
    ``draws``: the configurations drawn, accepted and rejected.
    """
    from drillrivet.application.api import kinematics
    from drillrivet.runtime.branches import evaluate_branch

    kin = kinematics(machine)
    indep = independent(machine)
    P_all, O_all, q_all = [], [], {j: [] for j in machine.joints}
    got = draws = 0
    for _ in range(max_rounds):
        m = max(2 * (n - got), 64)
        draws += m
        q = {}
        for j, jt in machine.joints.items():
            lo, hi = jt.limits
            c, r = (lo + hi) / 2, (hi - lo) / 2 * shrink
            q[j] = rng.uniform(c - r, c + r, size=m) if j not in machine.locked \
                else np.full(m, machine.locked[j])
        pose = forward(machine, q)
        ev = evaluate_branch(kin, pose.point, pose.normal, 1)
        ok = ev.feasible
        for j in machine.joints:
            q[j] = ev.values[j] if j not in indep else q[j]
        P_all.append(pose.point[ok]); O_all.append(pose.normal[ok])
        for j in machine.joints:
            q_all[j].append(q[j][ok])
        got += int(ok.sum())
        if got >= n:
            break
    else:
        raise DrillrivetError(f"only {got} of {n} drawn poses were reachable in {draws} draws")
    if stats is not None:
        stats["draws"] = draws
    P = np.concatenate(P_all)[:n]
    O = np.concatenate(O_all)[:n]
    return P, O, {j: np.concatenate(v)[:n] for j, v in q_all.items()}
