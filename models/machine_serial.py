"""A :class:`~drillrivet.models.machine.Machine` written back as a description (mm, degrees):
plain data that ``yaml.safe_dump`` writes into a file that loads into an equal machine.

Example
-------
>>> from drillrivet.models.machine import load_machine, machine_from_dict
>>> m = load_machine("xyzac")
>>> d = machine_to_dict(m)
>>> d["tool_chain"], d["work_chain"], machine_from_dict(d).structure_key() == m.structure_key()
(['X', 'Y', 'Z'], ['A', 'C'], True)
"""

from __future__ import annotations

import math

__all__ = ["machine_to_dict"]


def machine_to_dict(m) -> dict:
    """The description of ``m`` (mm, degrees) as plain data (named points and lengths are
    kept as names)."""
    def lst(v):
        return [float(x) for x in v]

    def lim(lo_hi, rotary):
        return [math.degrees(x) if rotary else float(x) for x in lo_hi]

    d: dict = {"name": m.name}
    if isinstance(m.raw.get("source"), str):
        d["source"] = m.raw["source"]
    if m.points:
        d["points"] = {k: lst(v) for k, v in m.points.items()}
    if m.lengths:
        d["lengths"] = {k: float(v) for k, v in m.lengths.items()}
    if m.checks:
        d["checks"] = {k: list(v) for k, v in m.checks.items()}
    joints = {}
    for j, jt in m.joints.items():
        e = {"type": jt.type, "axis": lst(jt.axis)}
        if jt.revolute:
            e["point"] = jt.point_name or lst(jt.point)
        e["limits"] = lim(jt.limits, jt.revolute)
        for k, default in (("virtual", False), ("reported", True), ("assumed", False)):
            if getattr(jt, k) != default:
                e[k] = getattr(jt, k)
        joints[j] = e
    d["joints"] = joints
    d["tool_chain"] = list(m.tool_chain)
    d["work_chain"] = list(m.work_chain)
    d["tool"] = {"point": m.tool_point_name or lst(m.tool_point), "axis": lst(m.tool_axis)}
    d["work"] = {"origin": m.work_origin_name or lst(m.work_origin)}
    if m.report:
        d["report"] = list(m.report)
    if m.locked:
        d["locked"] = {k: (math.degrees(v) if m.is_rotary(k) else float(v))
                       for k, v in m.locked.items()}
    ot = m.opposed_tool
    if ot is not None:
        e = {"chain": list(ot.chain)}
        if ot.point_name:
            e["point"] = ot.point_name
            if ot.offset_name or ot.offset:
                e["offset"] = ot.offset_name or float(ot.offset)
        else:
            e["point"] = lst(ot.tip)
        e["axis"] = lst(ot.axis)
        e["on_axis"] = float(ot.on)
        d["opposed_tool"] = e
    if m.supports is not None:
        d["supports"] = {"direction": lst(m.supports.direction), "columns": {
            c: {"at": [e if e is not None else float(v) for e, v in zip(col.at_lengths, col.at)],
                "limits": lim(col.limits, False),
                **({"assumed": True} if col.assumed else {})}
            for c, col in m.supports.columns.items()}}
    return d

