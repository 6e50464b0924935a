"""The :class:`Machine`: a validated machine description (mm, radians), immutable, with named
accessors for the roles (``tool_point``, ``tool_axis``, ``work_origin``, ``axes``, ...), what a
derivation assumes (:meth:`Machine.structure`, its geometry as :meth:`Machine.flat_parameters`)
and a validating :meth:`Machine.replace`. Loading and the catalogue: ``models/machine.py``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import number, vector
from drillrivet.models.machine_parts import (Column, Joint, OpposedTool, Supports, _freeze_fields,
                                             _frozen, _readonly)
from drillrivet.models.machine_validate import _validate
from drillrivet.models.machine_values import _length_ref, _limits

__all__ = ["Machine"]


@dataclass(frozen=True, eq=False)
class Machine:
    """A validated machine description (mm, radians). Immutable; compared and hashed by
    identity (it holds arrays), so it can key a cache. Change it with :meth:`replace`."""

    name: str
    joints: Mapping[str, Joint]
    tool_chain: tuple[str, ...]
    work_chain: tuple[str, ...]
    tool_point: np.ndarray
    tool_axis: np.ndarray
    work_origin: np.ndarray
    points: Mapping[str, np.ndarray] = field(default_factory=dict)
    lengths: Mapping[str, float] = field(default_factory=dict)
    report: tuple[str, ...] = ()
    locked: Mapping[str, float] = field(default_factory=dict)
    opposed_tool: OpposedTool | None = None
    supports: Supports | None = None
    checks: Mapping[str, tuple[str, str]] = field(default_factory=dict)
    tool_point_name: str | None = None
    work_origin_name: str | None = None
    source: str | None = None
    urdf: str | None = None
    #: the description as parsed (for reference; never used to rebuild the machine)
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False)

    def __post_init__(self):
        _freeze_fields(self, ("tool_point", "tool_axis", "work_origin"))
        for n in ("joints", "points", "lengths", "locked", "checks", "raw"):
            v = getattr(self, n)
            if not isinstance(v, MappingProxyType):
                object.__setattr__(self, n, _frozen(v))
        object.__setattr__(self, "points", _frozen({k: v if isinstance(v, np.ndarray) and not v.flags.writeable
                                                    else _readonly(v) for k, v in self.points.items()}))
        for n in ("tool_chain", "work_chain", "report"):
            object.__setattr__(self, n, tuple(getattr(self, n)))
        _validate(self)

    def _axis_rows(self):
        from drillrivet.foundation.display import limits_text

        chain = {**{j: "work" for j in self.work_chain}, **{j: "tool" for j in self.tool_chain}}
        for j, jt in self.joints.items():
            role = ("locked" if j in self.locked else
                    "virtual" if jt.virtual else chain.get(j, "opposed"))
            yield j, jt.type, jt.axis, limits_text(*jt.limits, jt.revolute), role
        for c, col in self.columns.items():
            yield c, "column", self.supports.direction, limits_text(*col.limits, False), "support"

    def __repr__(self) -> str:
        from drillrivet.foundation.display import limits_text

        lim = ", ".join(f"{a} {limits_text(*self.limits(a), self.is_rotary(a))}" for a in self.axes)
        return (f"Machine({self.name!r}: tool chain {', '.join(self.tool_chain) or '-'}; work chain "
                f"{', '.join(self.work_chain) or '-'}; axes {lim})")

    def _repr_html_(self) -> str:
        from drillrivet.foundation.display import html_table, vec

        from drillrivet.foundation.rotations import axis_label

        rows = [(j, t, axis_label(a) if len(axis_label(a)) <= 2 else vec(a, 4), lim, role)
                for j, t, a, lim, role in self._axis_rows()]
        cap = (f"{self.name}: tool point {vec(self.tool_point, 3)} mm, tool axis "
               f"{axis_label(self.tool_axis)}, work origin {vec(self.work_origin, 3)} mm (zero pose, "
               f"base frame)")
        return html_table(rows, ["joint", "type", "axis", "limits", "chain"], cap)

    # -- roles ---------------------------------------------------------------------------
    @property
    def axes(self) -> tuple[str, ...]:
        """The reported axes, in output order (joints and support columns)."""
        if self.report:
            return self.report
        cols = tuple(self.supports.columns) if self.supports else ()
        return tuple(j for j, jt in self.joints.items() if jt.reported and j not in self.locked) + cols

    @property
    def checked_axes(self) -> tuple[str, ...]:
        """Every axis whose limits are checked, in the order reasons are listed: the reported
        axes, with the unreported unlocked joints inserted before the first support column (or
        appended)."""
        hidden = [j for j, jt in self.joints.items()
                  if j not in self.locked and j not in self.axes]
        out, done = [], False
        cols = set(self.supports.columns) if self.supports else set()
        for a in self.axes:
            if a in cols and not done:
                out += hidden
                done = True
            out.append(a)
        if not done:
            out += hidden
        return tuple(out)

    @property
    def rotary_axes(self) -> tuple[str, ...]:
        """The revolute joints among the checked axes (degrees at the edges, 2 pi-equivalents)."""
        return tuple(a for a in self.checked_axes if self.is_rotary(a))

    @property
    def columns(self) -> Mapping[str, Column]:
        """The support columns (empty without supports)."""
        return self.supports.columns if self.supports else MappingProxyType({})

    @property
    def opposed_tip(self) -> np.ndarray | None:
        return None if self.opposed_tool is None else self.opposed_tool.tip

    def limits(self, axis: str) -> tuple[float, float]:
        """Limits of an axis (mm or radians): a joint or a support column."""
        if axis in self.columns:
            return self.columns[axis].limits
        if axis not in self.joints:
            raise DescriptionError(axis, f"no such joint or column in machine {self.name!r}", self.source)
        return self.joints[axis].limits

    def is_rotary(self, axis: str) -> bool:
        return axis in self.joints and self.joints[axis].revolute

    def unit(self, axis: str) -> str:
        return "deg" if self.is_rotary(axis) else "mm"

    # -- compatibility accessors of seed 000's former format (optimization/, adjust) ---------
    @property
    def chains(self) -> Mapping[str, tuple[str, ...]]:
        """{'lower': tool chain, 'bracket': work chain, 'upper': opposed tool chain}."""
        out = {"lower": self.tool_chain, "bracket": self.work_chain}
        if self.opposed_tool is not None:
            out["upper"] = self.opposed_tool.chain
        return out

    @property
    def tool_axes(self) -> Mapping[str, np.ndarray]:
        """{'lower': tool axis, 'upper': opposed tool axis}."""
        out = {"lower": self.tool_axis}
        if self.opposed_tool is not None:
            out["upper"] = self.opposed_tool.axis
        return out

    @property
    def upper_tool_tip(self) -> np.ndarray:
        """The opposed (upper) tool tip at the zero pose (seed 000: P_A1 + l_T1 * upper axis)."""
        if self.opposed_tool is None:
            raise DescriptionError("opposed_tool", "this machine has no opposed tool", self.source)
        return self.opposed_tool.tip

    # -- derivation inputs ----------------------------------------------------------------
    def structure(self) -> dict:
        """What a derivation assumes: joint types, axes and named axis points, chains, tool and
        opposed axes, locked joints, support direction and column names. Geometry (points,
        lengths, column positions) is a parameter of the generated module, not structure."""
        def num(x):
            x = float(x)
            return int(x) if x.is_integer() else x
        out = {
            "joints": {j: (jt.type, tuple(num(x) for x in jt.axis), jt.point_name)
                       for j, jt in sorted(self.joints.items())},
            "tool_chain": tuple(self.tool_chain),
            "work_chain": tuple(self.work_chain),
            "tool_axis": tuple(num(x) for x in self.tool_axis),
        }
        if self.locked:
            out["locked"] = {k: num(v) for k, v in sorted(self.locked.items())}
        if self.opposed_tool is not None:
            ot = self.opposed_tool
            out["opposed_tool"] = (tuple(ot.chain), tuple(num(x) for x in ot.axis), num(ot.on))
        if self.supports is not None:
            out["supports"] = (tuple(num(x) for x in self.supports.direction),
                               tuple(self.supports.columns))
        # every name the module reads from the geometry mapping (tool-point and work-origin
        # names, named axis points, the opposed tool's point and offset)
        out["parameters"] = tuple(sorted(self.flat_parameters()))
        return out

    def structure_key(self) -> str:
        """A short hash of :meth:`structure` (keys the generated-module cache)."""
        text = json.dumps(self.structure(), sort_keys=True, default=list)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def point_parameter(self, role: str) -> tuple[str, np.ndarray]:
        """(symbol prefix, value) of a geometric point of a role: 'tool', 'work', 'opposed',
        a revolute joint's name, or a column's name. Named points keep their name."""
        if role == "tool":
            return (self.tool_point_name or "tool_point", self.tool_point)
        if role == "work":
            return (self.work_origin_name or "work_origin", self.work_origin)
        if role in self.columns:
            return (f"{role}_at", self.columns[role].at)
        jt = self.joints[role]
        return (jt.point_name or f"{role}_point", jt.point)

    def flat_parameters(self) -> dict[str, float]:
        """Geometry as a flat name -> mm mapping; the names are the symbols of the derivation.

        >>> from drillrivet.models.machine import load_machine
        >>> load_machine().flat_parameters()["Z3_at_x"]
        -4420.0
        """
        vals: dict[str, float] = {}

        def put(prefix, v):
            for ax, x in zip("xyz", v):
                vals[f"{prefix}_{ax}"] = float(x)

        put(*self.point_parameter("tool"))
        put(*self.point_parameter("work"))
        for j, jt in self.joints.items():
            if jt.revolute:
                put(*self.point_parameter(j))
        for c in self.columns:
            put(*self.point_parameter(c))
        ot = self.opposed_tool
        if ot is not None:
            if ot.symbolic:
                put(ot.point_name, self.points[ot.point_name])
                if ot.offset_name:
                    vals[ot.offset_name] = float(self.lengths[ot.offset_name])
            else:
                put("opposed_tip", ot.tip)
        return vals

    def to_dict(self) -> dict:
        """The description (mm, degrees) as plain data: ``yaml.safe_dump(m.to_dict())`` is a
        file that loads into an equal machine (named points and lengths are kept as names)."""
        from drillrivet.models.machine_serial import machine_to_dict

        return machine_to_dict(self)

    # -- changes ----------------------------------------------------------------------------
    def replace(self, **changes) -> "Machine":
        """A validated copy with some fields changed (the fields of the dataclass; internal
        units). ``limits={axis: (lo, hi)}`` (mm / degrees, like the file) changes limits;
        ``points={name: xyz}`` moves named points and everything defined by them (joint axis
        points, tool point, work origin, opposed tip); ``lengths={name: value}`` likewise.

        >>> import math
        >>> from drillrivet.models.machine import load_machine
        >>> m = load_machine(); m2 = m.replace(limits={"A2": (-10, 10)})
        >>> round(math.degrees(m2.limits("A2")[1]), 9), m2 is not m
        (10.0, True)
        """
        limits = changes.pop("limits", None)
        new_points = changes.pop("points", None)
        new_lengths = changes.pop("lengths", None)
        m = self
        if new_points is not None or new_lengths is not None:
            m = _move_geometry(m, new_points or {}, new_lengths or {})
        if limits:
            joints = dict(m.joints)
            supports = m.supports
            cols = dict(m.columns)
            for axis, lim in limits.items():
                if axis in cols:
                    cols[axis] = dataclasses.replace(cols[axis], limits=_limits(
                        list(lim), f"limits.{axis}", m.source, False))
                elif axis in joints:
                    jt = joints[axis]
                    joints[axis] = dataclasses.replace(jt, limits=_limits(
                        list(lim), f"limits.{axis}", m.source, jt.revolute))
                else:
                    raise DescriptionError(axis, "no such joint or column", m.source)
            if supports is not None:
                supports = Supports(supports.direction, _frozen(cols))
            changes = {"joints": _frozen(joints), "supports": supports, **changes}
        if not changes:
            changes = {}
        for k in changes:
            if k not in {f.name for f in dataclasses.fields(Machine)}:
                raise DescriptionError(k, "not a field of Machine", self.source)
        return dataclasses.replace(m, **changes)

    def with_limits(self, **limits_deg_or_mm: tuple[float, float]) -> "Machine":
        """A copy with some limits replaced (mm / degrees, like the file)."""
        return self.replace(limits=limits_deg_or_mm)


def _move_geometry(m: Machine, points: Mapping, lengths: Mapping) -> Machine:
    pts = dict(m.points)
    for k, v in points.items():
        if k not in pts:
            raise DescriptionError(f"points.{k}", "no such point", m.source)
        pts[k] = vector(list(np.asarray(v, float)), 3, f"points.{k}", m.source)
    lens = dict(m.lengths)
    for k, v in lengths.items():
        if k not in lens:
            raise DescriptionError(f"lengths.{k}", "no such length", m.source)
        lens[k] = number(float(v), f"lengths.{k}", m.source, positive=True)
    joints = {j: (dataclasses.replace(jt, point=pts[jt.point_name]) if jt.point_name else jt)
              for j, jt in m.joints.items()}
    ch = {}
    if m.tool_point_name:
        ch["tool_point"] = pts[m.tool_point_name]
    if m.work_origin_name:
        ch["work_origin"] = pts[m.work_origin_name]
    ot = m.opposed_tool
    if ot is not None and ot.point_name:
        off = lens[ot.offset_name] if ot.offset_name else ot.offset
        ch["opposed_tool"] = dataclasses.replace(ot, tip=pts[ot.point_name] + off * ot.axis, offset=off)
    if m.supports is not None and any(any(c.at_lengths) for c in m.supports.columns.values()):
        cols = {}
        for c, col in m.supports.columns.items():
            at = [col.at[i] if e is None else _length_ref(e, lens, f"supports.columns.{c}.at[{i}]", m.source)
                  for i, e in enumerate(col.at_lengths)]
            cols[c] = dataclasses.replace(col, at=np.array(at, float))
        ch["supports"] = Supports(m.supports.direction, _frozen(cols))
    return dataclasses.replace(m, points=_frozen(pts), lengths=_frozen(lens), joints=_frozen(joints), **ch)

