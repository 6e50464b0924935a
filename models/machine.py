"""Machine description: load and validate the YAML (or URDF + YAML) file that is the single
source of a machine's geometry. Format: ``docs/machine-format.md``.

A description names its joints (prismatic or revolute; axis, point on a revolute axis and
limits at the zero pose, base frame), the serial ``tool_chain`` and ``work_chain`` from the base
to the tool link and to the work link, the tool (point and axis at the zero pose) and the work
frame (base axes at the zero pose, origin given). The task: the tool point on the target point
and the tool axis along the target direction, the target given in the work frame. Dependent
mechanisms, solved after the main task: ``opposed_tool`` (a second tool coaxial with and opposite
to the main one, its tip on the main tool axis) and ``supports`` (parallel columns under the work
link whose heights follow from its pose).

It is loaded into an immutable :class:`Machine` whose numbers are in mm and radians, with named
accessors for the roles (``tool_point``, ``tool_axis``, ``work_origin``, ``axes``, ...) and a
validating :meth:`Machine.replace`.

Example
-------
>>> m = load_machine()
>>> m.name, m.work_origin.tolist(), m.tool_chain
('seed000-gantry', [2205.0, -481.27, 1502.977], ('X', 'Y2', 'A2'))
>>> round(float(m.joints["A2"].limits[1]), 6)   # radians inside
0.610865
>>> m.axes[:3], m.rotary_axes
(('X', 'Y1', 'Y2'), ('A1', 'A2', 'B'))
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import (check_keys, data_file, named_root, number, parse_yaml,
                                      read_text, read_yaml, unit_vector, vector)
from drillrivet.models.names import check_machine_names

__all__ = ["Joint", "Column", "Supports", "OpposedTool", "Machine", "Example", "load_machine",
           "machine_from_dict", "load_example", "default_machine", "shipped_machines",
           "resolve_machine", "DEFAULT_MACHINE", "DEFAULT_EXAMPLE"]

DEFAULT_MACHINE = "seed000_gantry.yaml"
DEFAULT_EXAMPLE = "seed000_example.yaml"
#: Tolerance (mm) of the distance checks of printed lengths against points.
LENGTH_TOL = 1e-6
#: components of an axis read from a URDF within this of 0 or +-1 are made exact
AXIS_SNAP = 1e-12
#: an axis off unit length by at most this (typed to 4 digits: [0, 0.7071, 0.7071]) is
#: normalised with a DescriptionWarning naming the field; beyond it, refused
AXIS_NORMALIZE_TOL = 1e-4

_TOP_KEYS = ("name", "source", "points", "lengths", "checks", "joints", "tool_chain", "work_chain",
             "tool", "work", "report", "locked", "opposed_tool", "supports", "urdf", "limits")
_JOINT_KEYS = ("type", "axis", "point", "limits", "assumed", "virtual", "reported")
_TOOL_KEYS = ("point", "offset", "axis", "link")
_WORK_KEYS = ("origin", "link")
_OPPOSED_KEYS = ("chain", "point", "offset", "axis", "on_axis")
_SUPPORT_KEYS = ("direction", "columns")
_COLUMN_KEYS = ("at", "limits", "assumed")


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint: ``type`` 'prismatic' or 'revolute'; ``limits`` in mm or radians.

    ``axis`` is a unit vector and ``point`` a point on a revolute axis, both in the base frame at
    the zero pose (mm). ``virtual``: realised by other actuators (the supports), not commanded;
    ``reported``: part of the solver's output.
    """

    name: str
    type: str
    axis: np.ndarray
    limits: tuple[float, float]
    point: np.ndarray | None = None
    point_name: str | None = None
    virtual: bool = False
    assumed: bool = False
    reported: bool = True

    def __post_init__(self):
        _freeze_fields(self, ("axis", "point"))

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"

    @property
    def unit(self) -> str:
        return "deg" if self.revolute else "mm"


@dataclass(frozen=True, eq=False)
class Column:
    """A support column: ball point ``at`` in the work frame relative to the work origin (mm).
    ``at_lengths``: per coordinate the length name it was written with ('l12', '-l12') or None
    (a number), so that :meth:`Machine.replace` with ``lengths=`` moves the column too."""

    name: str
    at: np.ndarray
    limits: tuple[float, float]
    assumed: bool = False
    at_lengths: tuple = (None, None, None)

    def __post_init__(self):
        _freeze_fields(self, ("at",))


@dataclass(frozen=True, eq=False)
class Supports:
    """Parallel columns under the work link; a column's height is the displacement of its ball
    point along ``direction`` (base frame) when the work chain moves."""

    direction: np.ndarray
    columns: Mapping[str, Column]

    def __post_init__(self):
        _freeze_fields(self, ("direction",))
        if not isinstance(self.columns, MappingProxyType):
            object.__setattr__(self, "columns", _frozen(self.columns))


@dataclass(frozen=True, eq=False)
class OpposedTool:
    """A second tool, coaxial with and opposite to the main one, its tip ``on`` mm along the
    main tool axis from the main tool point. ``tip``: at the zero pose, base frame (mm)."""

    chain: tuple[str, ...]
    tip: np.ndarray
    axis: np.ndarray
    on: float = 0.0
    point_name: str | None = None        # tip = points[point_name] + offset * axis
    offset_name: str | None = None       # a length name, or None for a number
    offset: float = 0.0

    def __post_init__(self):
        _freeze_fields(self, ("tip", "axis"))
        object.__setattr__(self, "chain", tuple(self.chain))

    @property
    def symbolic(self) -> bool:
        """Whether the tip enters the derivation as (named point, named length) symbols."""
        return self.point_name is not None and (self.offset_name is not None or self.offset == 0.0)


def _frozen(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


def _readonly(a):
    """A read-only float array (the Machine's numbers cannot be changed in place)."""
    if a is None:
        return None
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _freeze_fields(obj, names) -> None:
    for n in names:
        v = getattr(obj, n)
        if isinstance(v, np.ndarray) and v.flags.writeable or isinstance(v, (list, tuple)) and n != "chain":
            object.__setattr__(obj, n, _readonly(v))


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
        def lst(v):
            return [float(x) for x in v]

        def lim(lo_hi, rotary):
            return [math.degrees(x) if rotary else float(x) for x in lo_hi]

        d: dict = {"name": self.name}
        if isinstance(self.raw.get("source"), str):
            d["source"] = self.raw["source"]
        if self.points:
            d["points"] = {k: lst(v) for k, v in self.points.items()}
        if self.lengths:
            d["lengths"] = {k: float(v) for k, v in self.lengths.items()}
        if self.checks:
            d["checks"] = {k: list(v) for k, v in self.checks.items()}
        joints = {}
        for j, jt in self.joints.items():
            e = {"type": jt.type, "axis": lst(jt.axis)}
            if jt.revolute:
                e["point"] = jt.point_name or lst(jt.point)
            e["limits"] = lim(jt.limits, jt.revolute)
            for k, default in (("virtual", False), ("reported", True), ("assumed", False)):
                if getattr(jt, k) != default:
                    e[k] = getattr(jt, k)
            joints[j] = e
        d["joints"] = joints
        d["tool_chain"] = list(self.tool_chain)
        d["work_chain"] = list(self.work_chain)
        d["tool"] = {"point": self.tool_point_name or lst(self.tool_point), "axis": lst(self.tool_axis)}
        d["work"] = {"origin": self.work_origin_name or lst(self.work_origin)}
        if self.report:
            d["report"] = list(self.report)
        if self.locked:
            d["locked"] = {k: (math.degrees(v) if self.is_rotary(k) else float(v))
                           for k, v in self.locked.items()}
        ot = self.opposed_tool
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
        if self.supports is not None:
            d["supports"] = {"direction": lst(self.supports.direction), "columns": {
                c: {"at": [e if e is not None else float(v) for e, v in zip(col.at_lengths, col.at)],
                    "limits": lim(col.limits, False),
                    **({"assumed": True} if col.assumed else {})}
                for c, col in self.supports.columns.items()}}
        return d

    # -- changes ----------------------------------------------------------------------------
    def replace(self, **changes) -> "Machine":
        """A validated copy with some fields changed (the fields of the dataclass; internal
        units). ``limits={axis: (lo, hi)}`` (mm / degrees, like the file) changes limits;
        ``points={name: xyz}`` moves named points and everything defined by them (joint axis
        points, tool point, work origin, opposed tip); ``lengths={name: value}`` likewise.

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


# ---------------------------------------------------------------------------------------------
# validation of a constructed Machine (also after replace())
def _validate(m: Machine) -> None:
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


# ---------------------------------------------------------------------------------------------
# parsing
def _limits(value: Any, fld: str, src: str | None, to_rad: bool) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise DescriptionError(fld, f"expected [min, max], got {value!r}", src)
    lo = number(value[0], f"{fld}[0]", src)
    hi = number(value[1], f"{fld}[1]", src)
    if not lo < hi:
        raise DescriptionError(fld, f"min {lo:g} is not below max {hi:g}", src)
    if to_rad:
        lo, hi = math.radians(lo), math.radians(hi)
    return (lo, hi)


def _length_ref(value: Any, lengths: Mapping[str, float], fld: str, src: str | None) -> float:
    """A number, a length name, or a negated length name ('-l12')."""
    if isinstance(value, str):
        sign, name = (-1.0, value[1:]) if value.startswith("-") else (1.0, value)
        if name not in lengths:
            raise DescriptionError(fld, f"unknown length {name!r} (known: {sorted(lengths)})", src)
        return sign * lengths[name]
    return number(value, fld, src)


def _point_ref(value: Any, points: Mapping[str, np.ndarray], fld: str, src: str | None):
    """(point, name or None): a point name or [x, y, z]."""
    if isinstance(value, str):
        if value not in points:
            raise DescriptionError(fld, f"unknown point {value!r} (points: {', '.join(points) or 'none'})", src)
        return points[value], value
    return vector(value, 3, fld, src), None


def _axis(value: Any, fld: str, src: str | None) -> np.ndarray:
    """A unit axis; off unit length by <= AXIS_NORMALIZE_TOL: normalised, with a warning."""
    import warnings

    from drillrivet.foundation.errors import DescriptionWarning
    from drillrivet.models.fields import UNIT_TOL

    v = vector(value, 3, fld, src)
    norm = float(np.linalg.norm(v))
    if abs(norm - 1.0) <= UNIT_TOL:
        return v
    if abs(norm - 1.0) <= AXIS_NORMALIZE_TOL:
        warnings.warn(f"{src or '<description>'}: field '{fld}': norm {norm:.12g}, normalised to "
                      f"unit length (accepted within {AXIS_NORMALIZE_TOL:g})", DescriptionWarning,
                      stacklevel=2)
        return v / norm
    raise DescriptionError(fld, f"expected a unit vector, norm is {norm:.12g} (an axis off unit "
                           f"length by at most {AXIS_NORMALIZE_TOL:g} is normalised)", src)


def _section(d: Mapping, key: str, src: str | None, required: bool = True) -> Mapping:
    if key not in d:
        if not required:
            return {}
        raise DescriptionError(key, "missing section", src)
    sec = d[key]
    from collections.abc import Mapping as _M
    if not isinstance(sec, _M) or (required and not sec):
        raise DescriptionError(key, "expected a non-empty mapping", src)
    return sec


def _chain(d: Mapping, key: str, src: str | None, required: bool = True) -> tuple[str, ...]:
    seq = d.get(key, None)
    if seq is None:
        if required:
            raise DescriptionError(key, "missing (a list of joint names, base first)", src)
        return ()
    if not isinstance(seq, (list, tuple)) or not all(isinstance(s, str) for s in seq):
        raise DescriptionError(key, f"expected a list of joint names, got {seq!r}", src)
    return tuple(seq)


def _bool(spec: Mapping, key: str, default: bool, fld: str, src) -> bool:
    v = spec.get(key, default)
    if not isinstance(v, bool):
        raise DescriptionError(f"{fld}.{key}", f"expected true or false, got {v!r}", src)
    return v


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


def shipped_machines() -> dict[str, str]:
    """Short name -> file name of the machines shipped in ``models/data`` (``*_machine.yaml``
    and seed 000's gantry)."""
    out = {"seed000": DEFAULT_MACHINE}
    for f in sorted(data_file("").iterdir(), key=lambda t: t.name):
        if f.name.endswith("_machine.yaml"):
            out[f.name[: -len("_machine.yaml")]] = f.name
    return out


def load_machine(path: Path | str | None = None) -> Machine:
    """Load a machine description; ``None`` gives the embedded machine of seed 000.

    A path, or the short name of a shipped machine (``shipped_machines()``: 'xyzac', ...).
    """
    if path is not None and not isinstance(path, Path) and str(path) in shipped_machines():
        path_name, path = shipped_machines()[str(path)], None
        if path_name == DEFAULT_MACHINE:
            return default_machine()
        text, src = read_text(None, path_name)
        return machine_from_dict(parse_yaml(text, src), source=src)
    if path is None:
        text, src = read_text(None, DEFAULT_MACHINE)
        return machine_from_dict(parse_yaml(text, src), source=src)
    text, src = read_text(path, DEFAULT_MACHINE)
    return machine_from_dict(parse_yaml(text, src), source=src, base_dir=Path(path).parent)


@lru_cache(maxsize=1)
def default_machine() -> Machine:
    """Seed 000's gantry, loaded once (the embedded default)."""
    return load_machine()


def resolve_machine(machine: Machine | Path | str | None) -> Machine:
    """A Machine, a path, a shipped machine's short name, or None (seed 000)."""
    if machine is None:
        return default_machine()
    if isinstance(machine, Machine):
        return machine
    if not isinstance(machine, (str, Path)) and not hasattr(machine, "__fspath__"):
        from drillrivet.foundation.errors import ArgumentError

        raise ArgumentError("machine", "expected a Machine, a description file or a shipped "
                                       f"machine's name, got {type(machine).__name__}")
    return load_machine(machine)


def __getattr__(name: str):
    # the reported axes of the default machine (seed 000), read from its description
    if name == "AXES":
        return default_machine().axes
    if name == "COLUMN_NAMES":
        return tuple(default_machine().columns)
    raise AttributeError(name)


@dataclass(frozen=True, eq=False)
class Example:
    """The published example: target (bracket frame) and the printed Tables 1 and 2."""

    point: np.ndarray
    normal: np.ndarray
    table1: Mapping[str, tuple[float, int]]      # axis -> (value, printed decimals)
    table2: Mapping[str, np.ndarray]


def load_example(path: Path | str | None = None) -> Example:
    """Seed 000's CATIA example (target and published tables)."""
    d, src = read_yaml(path, DEFAULT_EXAMPLE)
    check_keys(d, ("machine", "target", "table1", "table2"), "", src, required=("target", "table1", "table2"))
    tgt = _section(d, "target", src)
    check_keys(tgt, ("point", "normal"), "target", src, required=("point", "normal"))
    t1 = {}
    for k, v in _section(d, "table1", src).items():
        check_keys(v, ("value", "decimals"), f"table1.{k}", src, required=("value", "decimals"))
        dec = v["decimals"]
        if isinstance(dec, bool) or not isinstance(dec, int) or not 0 <= dec <= 15:
            raise DescriptionError(f"table1.{k}.decimals", f"expected an integer 0..15, got {dec!r}", src)
        t1[str(k)] = (number(v["value"], f"table1.{k}.value", src), dec)
    t2 = {str(k): vector(v, 3, f"table2.{k}", src) for k, v in _section(d, "table2", src).items()}
    return Example(vector(tgt["point"], 3, "target.point", src), vector(tgt["normal"], 3, "target.normal", src),
                   t1, t2)
