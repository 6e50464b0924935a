"""The invariants of a constructed :class:`~drillrivet.models.machine.Machine`, checked on
every construction (also after :meth:`~drillrivet.models.machine.Machine.replace`): unique
names, unit axes, points on revolute axes, ordered limits, chains of known joints (each joint
in one chain), locked and reported axes that exist, and printed lengths that agree with the
points they join (within :data:`LENGTH_TOL`)."""

from __future__ import annotations

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.names import check_machine_names

#: Tolerance (mm) of the distance checks of printed lengths against points.
LENGTH_TOL = 1e-6


def _validate(m) -> None:
    src = m.source
    check_machine_names(m)
    names: dict[str, str] = {}
    for kind, keys in (("points", m.points), ("joints", m.joints), ("columns", m.columns)):
        for k in keys:
            if k in names:
                raise DescriptionError(f"{kind}.{k}", f"name {k!r} is already used in {names[k]}", src)
            names[k] = kind
    for j, jt in m.joints.items():
        if jt.type not in ("prismatic", "revolute"):
            raise DescriptionError(f"joints.{j}.type", f"expected 'prismatic' or 'revolute', got {jt.type!r}", src)
        if abs(float(np.linalg.norm(jt.axis)) - 1) > 1e-9:
            raise DescriptionError(f"joints.{j}.axis", f"expected a unit vector, norm is "
                                   f"{float(np.linalg.norm(jt.axis)):.12g}", src)
        if jt.revolute and jt.point is None:
            raise DescriptionError(f"joints.{j}.point", "a revolute joint needs a point on its axis", src)
        if not jt.limits[0] < jt.limits[1]:
            raise DescriptionError(f"joints.{j}.limits", "min is not below max", src)
    for cname, chain in (("tool_chain", m.tool_chain), ("work_chain", m.work_chain)) + (
            (("opposed_tool.chain", m.opposed_tool.chain),) if m.opposed_tool else ()):
        seen = set()
        for jn in chain:
            if jn not in m.joints:
                raise DescriptionError(cname, f"unknown joint {jn!r} (joints: {', '.join(m.joints)})", src)
            if jn in seen:
                raise DescriptionError(cname, f"joint {jn!r} appears twice", src)
            seen.add(jn)
    both = set(m.tool_chain) & set(m.work_chain)
    if both:
        raise DescriptionError("work_chain", f"joint(s) {sorted(both)} are in the tool chain too", src)
    chained = set(m.tool_chain) | set(m.work_chain) | set(m.opposed_tool.chain if m.opposed_tool else ())
    for j in m.joints:
        if j not in chained:
            raise DescriptionError(f"joints.{j}", "the joint is in no chain (tool_chain, work_chain or "
                                   "opposed_tool.chain): list it in one, or remove it", src)
    for k in m.locked:
        if k not in m.joints:
            raise DescriptionError(f"locked.{k}", "no such joint", src)
    known = set(m.joints) | set(m.columns)
    for a in m.report:
        if a not in known:
            raise DescriptionError("report", f"unknown axis {a!r}", src)
    if len(set(m.report)) != len(m.report):
        raise DescriptionError("report", "an axis is listed twice", src)
    for k, (a, b) in m.checks.items():
        if k not in m.lengths:
            raise DescriptionError(f"checks.{k}", f"unknown length {k!r}", src)
        for p in (a, b):
            if p not in m.points:
                raise DescriptionError(f"checks.{k}", f"unknown point {p!r}", src)
        dist = float(np.linalg.norm(m.points[b] - m.points[a]))
        if abs(dist - m.lengths[k]) > LENGTH_TOL:
            raise DescriptionError(f"lengths.{k}", f"{m.lengths[k]:g} mm disagrees with "
                                   f"|{b} - {a}| = {dist:.6f} mm", src)

