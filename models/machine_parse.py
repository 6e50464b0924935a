"""Parsing a machine description (a mapping as in the YAML file) into a validated
:class:`~drillrivet.models.machine_core.Machine`: the joints, points, lengths and checks of a
plain description, and the sections shared with the URDF variant (chains, tool, work, report,
locked, opposed tool, supports)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import check_keys, named_root, number, vector
from drillrivet.models.machine_core import Machine
from drillrivet.models.machine_parts import Column, Joint, OpposedTool, Supports, _frozen
from drillrivet.models.machine_values import (_axis, _bool, _chain, _length_ref, _limits,
                                              _point_ref, _section)

__all__ = ["machine_from_dict"]

_TOP_KEYS = ("name", "source", "points", "lengths", "checks", "joints", "tool_chain", "work_chain",
             "tool", "work", "report", "locked", "opposed_tool", "supports", "urdf", "limits")
_JOINT_KEYS = ("type", "axis", "point", "limits", "assumed", "virtual", "reported")
_TOOL_KEYS = ("point", "offset", "axis", "link")
_WORK_KEYS = ("origin", "link")
_OPPOSED_KEYS = ("chain", "point", "offset", "axis", "on_axis")
_SUPPORT_KEYS = ("direction", "columns")
_COLUMN_KEYS = ("at", "limits", "assumed")

def _parse_joint(jname: str, spec: Any, points, src) -> Joint:
    f = f"joints.{jname}"
    check_keys(spec, _JOINT_KEYS, f, src)
    jtype = spec.get("type")
    if jtype not in ("prismatic", "revolute"):
        raise DescriptionError(f"{f}.type", f"expected 'prismatic' or 'revolute', got {jtype!r}", src)
    if "axis" not in spec:
        raise DescriptionError(f"{f}.axis", "missing axis", src)
    axis = _axis(spec["axis"], f"{f}.axis", src)
    if "limits" not in spec:
        raise DescriptionError(f"{f}.limits", "missing limits", src)
    limits = _limits(spec["limits"], f"{f}.limits", src, to_rad=(jtype == "revolute"))
    point = point_name = None
    if jtype == "revolute":
        if spec.get("point") is None:
            raise DescriptionError(f"{f}.point", "a revolute joint needs a point on its axis", src)
        point, point_name = _point_ref(spec["point"], points, f"{f}.point", src)
    elif "point" in spec:
        raise DescriptionError(f"{f}.point", "only a revolute joint has a point", src)
    return Joint(jname, jtype, axis, limits, point, point_name,
                 _bool(spec, "virtual", False, f, src), _bool(spec, "assumed", False, f, src),
                 _bool(spec, "reported", True, f, src))


def machine_from_dict(d: Any, source: str | None = None, *, base_dir: Path | None = None) -> Machine:
    """Validate a parsed description (a mapping as in the YAML file) into a :class:`Machine`.

    ``base_dir``: where a ``urdf:`` file is looked up (the YAML file's folder).
    """
    src = source
    name = named_root(d, src)
    check_keys(d, _TOP_KEYS, "", src)
    if "urdf" in d:
        from drillrivet.models.urdf import machine_from_urdf_description
        return machine_from_urdf_description(d, src, base_dir or Path("."))
    if "limits" in d:
        raise DescriptionError("limits", "limit overrides go with a urdf: description; "
                               "give limits in the joints", src)
    if d.get("source") is not None and not isinstance(d.get("source"), str):
        raise DescriptionError("source", "expected a string", src)

    pts_raw = _section(d, "points", src, required=False)
    points = {k: vector(v, 3, f"points.{k}", src) for k, v in pts_raw.items()}
    len_raw = _section(d, "lengths", src, required=False)
    lengths = {k: number(v, f"lengths.{k}", src, positive=True) for k, v in len_raw.items()}
    checks = {}
    for k, v in _section(d, "checks", src, required=False).items():
        if not isinstance(v, (list, tuple)) or len(v) != 2 or not all(isinstance(x, str) for x in v):
            raise DescriptionError(f"checks.{k}", f"expected [POINT, POINT], got {v!r}", src)
        checks[k] = (v[0], v[1])

    j_raw = _section(d, "joints", src)
    for jname in j_raw:
        if jname in points:
            raise DescriptionError(f"joints.{jname}", f"name {jname!r} is already used in points", src)
    joints = {jn: _parse_joint(jn, spec, points, src) for jn, spec in j_raw.items()}
    return _assemble(d, name, src, points, lengths, checks, joints)


def _assemble(d, name, src, points, lengths, checks, joints, tool_point=None, tool_axis=None,
              work_origin=None, urdf=None) -> Machine:
    """The sections shared by the YAML and the URDF variant: chains, tool, work, report,
    locked, opposed_tool, supports."""
    tool_chain = _chain(d, "tool_chain", src, required=tool_point is None)
    work_chain = _chain(d, "work_chain", src, required=False)
    tool_point_name = work_origin_name = None
    if tool_point is None:
        tool = _section(d, "tool", src)
        check_keys(tool, _TOOL_KEYS, "tool", src, required=("point", "axis"))
        if "link" in tool:
            raise DescriptionError("tool.link", "a link names the tool in a urdf: description only", src)
        tool_axis = _axis(tool["axis"], "tool.axis", src)
        tool_point, tool_point_name = _point_ref(tool["point"], points, "tool.point", src)
        if "offset" in tool:
            tool_point = tool_point + _length_ref(tool["offset"], lengths, "tool.offset", src) * tool_axis
            tool_point_name = None
    if work_origin is None:
        work = _section(d, "work", src)
        check_keys(work, _WORK_KEYS, "work", src, required=("origin",))
        work_origin, work_origin_name = _point_ref(work["origin"], points, "work.origin", src)

    report = d.get("report", [])
    if not isinstance(report, (list, tuple)) or not all(isinstance(a, str) for a in report):
        raise DescriptionError("report", f"expected a list of axis names, got {report!r}", src)
    locked = {}
    for k, v in _section(d, "locked", src, required=False).items():
        if k not in joints:
            raise DescriptionError(f"locked.{k}", f"no such joint (joints: {', '.join(joints)})", src)
        val = number(v, f"locked.{k}", src)
        lo, hi = joints[k].limits
        locked[k] = math.radians(val) if joints[k].revolute else val
        if not lo <= locked[k] <= hi:
            raise DescriptionError(f"locked.{k}", f"{val:g} {joints[k].unit} is outside the joint's limits", src)

    opposed = None
    if "opposed_tool" in d:
        ot = _section(d, "opposed_tool", src)
        check_keys(ot, _OPPOSED_KEYS, "opposed_tool", src, required=("chain", "point", "axis"))
        chain = _chain(ot, "chain", src)
        axis = _axis(ot["axis"], "opposed_tool.axis", src)
        p, pname = _point_ref(ot["point"], points, "opposed_tool.point", src)
        oname, off = None, 0.0
        if "offset" in ot:
            raw_off = ot["offset"]
            oname = raw_off if isinstance(raw_off, str) and not raw_off.startswith("-") else None
            off = _length_ref(raw_off, lengths, "opposed_tool.offset", src)
        on = number(ot.get("on_axis", 0.0), "opposed_tool.on_axis", src)
        opposed = OpposedTool(chain, p + off * axis, axis, on, pname, oname, off)

    supports = None
    if "supports" in d:
        sup = _section(d, "supports", src)
        check_keys(sup, _SUPPORT_KEYS, "supports", src, required=("direction", "columns"))
        direction = _axis(sup["direction"], "supports.direction", src)
        cols = {}
        for cname, spec in _section(sup, "columns", src).items():
            f = f"supports.columns.{cname}"
            check_keys(spec, _COLUMN_KEYS, f, src, required=("at", "limits"))
            for kind, keys in (("points", points), ("joints", joints)):
                if cname in keys:
                    raise DescriptionError(f, f"name {cname!r} is already used in {kind}", src)
            at = spec["at"]
            if not isinstance(at, (list, tuple)) or len(at) != 3:
                raise DescriptionError(f"{f}.at", f"expected [x, y, z], got {at!r}", src)
            at_v = np.array([_length_ref(v, lengths, f"{f}.at[{i}]", src) for i, v in enumerate(at)])
            cols[cname] = Column(cname, at_v, _limits(spec["limits"], f"{f}.limits", src, False),
                                 _bool(spec, "assumed", False, f, src),
                                 tuple(v if isinstance(v, str) else None for v in at))
        supports = Supports(direction, _frozen(cols))

    return Machine(name=name, joints=_frozen(joints), tool_chain=tool_chain, work_chain=work_chain,
                   tool_point=tool_point, tool_axis=tool_axis, work_origin=work_origin,
                   points=_frozen(points), lengths=_frozen(lengths), report=tuple(report),
                   locked=_frozen(locked), opposed_tool=opposed, supports=supports,
                   checks=_frozen(checks), tool_point_name=tool_point_name,
                   work_origin_name=work_origin_name, source=src, urdf=urdf,
                   raw=_frozen(d))

