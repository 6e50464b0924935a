"""What ``drillrivet.solve`` needs of a machine for one target on Python floats (numpy only):
the per-Kinematics table (:class:`_OnePose`: limits, reported axes, locked joints, the free
vector, the one-pose residual check of :mod:`drillrivet.runtime.residual_one`), built once and
kept on the Kinematics, and the closed form of branch +1 on floats (the module's
``inverse_one``, else ``inverse``).

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> from drillrivet.runtime.modules import kinematics
>>> t = _one_pose(kinematics(load_machine()))
>>> t.one, t.check.printed, t.checked[:3]
(True, True, ('X', 'Y1', 'Y2'))
"""

from __future__ import annotations

import math

import numpy as np

from drillrivet.runtime.branches import checked_axes
from drillrivet.runtime.modules import Kinematics
from drillrivet.runtime.residual_one import one_pose_check, one_pose_order

_2PI = 2 * math.pi


class _OnePose:
    """What solve() needs of a Kinematics for one target on floats (built once, kept on it):
    whether the module's ``inverse_one`` serves (else ``inverse``'s dict) and its parameter
    tuple, per checked axis (lo, hi, kind: 0 linear, 1 rotary range < 2 pi, 2 wider), the reported axes
    as (index into the checked values, rotary), the locked joints, the free vector, the
    one-pose residual check. ``quiet``: inverse() may meet a negative radicand for a unit
    direction off the free axis, so it runs under np.errstate (the dict path only)."""

    __slots__ = ("one", "g", "limits", "reported", "locked", "free", "check", "quiet", "units", "checked",
                 "q_index")

    def __init__(self, kin: Kinematics):
        m, mod = kin.machine, kin.module
        order = one_pose_order(kin)                 # the module's ONE_OUTPUTS, or the runtime's
        self.checked = order
        self.one = tuple(getattr(mod, "ONE_OUTPUTS", None) or ()) == order and \
            getattr(mod, "inverse_one", None) is not None
        try:
            self.g = tuple(kin.params[n] for n in mod.PARAMETERS) if self.one else None
        except KeyError:                            # inverse() would refuse these parameters alike
            self.one, self.g = False, None

        def kind(a):
            lo, hi = m.limits(a)
            return 0 if a not in kin.rotary else (1 if hi - lo < _2PI else 2)

        self.limits = tuple((*m.limits(a), kind(a)) for a in order)
        index = {a: i for i, a in enumerate(order)}
        runtime = checked_axes(kin)
        #: None where the order is the runtime's (q built by zip), else (axis, index) in its order
        self.q_index = None if tuple(runtime) == tuple(order) else tuple((a, index[a]) for a in runtime)
        self.reported = tuple((a, index[a], a in kin.rotary) for a in m.axes)
        self.locked = tuple(m.locked.items())
        self.free = tuple(float(x) for x in kin.free_vector)
        self.check = one_pose_check(kin)
        rot = [m.joints[j].axis for j in (*m.tool_chain, *m.work_chain)
               if m.joints[j].revolute and j not in m.locked]
        perpendicular = len(rot) == 2 and float(abs(np.dot(rot[0], rot[1]))) == 0.0
        self.quiet = not perpendicular or tuple(getattr(mod, "FREE_REACHABLE", (1, -1))) != (1, -1)
        self.units = {a: "deg" if a in kin.rotary else "mm" for a in m.axes}


def _one_pose(kin: Kinematics) -> _OnePose:
    t = kin.__dict__.get("_one_pose")
    if t is None:
        t = _OnePose(kin)
        kin.__dict__["_one_pose"] = t          # a Kinematics is frozen: its derived table, once
    return t


def _raw(kin: Kinematics, t: _OnePose, px, py, pz, dx, dy, dz):
    """The checked axes of branch +1 (floats, in the order ``t.checked``) or None (the general path)."""
    if t.one:                                    # the module's own function, looked up per call
        try:
            return kin.module.inverse_one(t.g, px, py, pz, dx, dy, dz, 1.0)
        except (ArithmeticError, ValueError):    # a zero denominator, a negative radicand
            return None
    if t.quiet:
        with np.errstate(all="ignore"):          # a NaN of the module is judged by the checks
            raw = kin.module.inverse(kin.params, px, py, pz, dx, dy, dz, 1.0)
    else:                                        # errstate would slow every numpy scalar operation
        raw = kin.module.inverse(kin.params, px, py, pz, dx, dy, dz, 1.0)
    return [raw[a] for a in t.checked]
