"""What the Drake side reads from a machine description: joints, chains, tool, work, dependents.

A :class:`KinematicSpec` is a plain view of a :class:`~drillrivet.models.machine.Machine` in the
terms the plant builder and the IK program use, so that neither of them looks at the
description's own field names:

* ``joints``: name -> :class:`JointSpec` (type, unit axis and, for a revolute joint, a point on
  it; base frame at the zero pose; limits in mm or radians), in description order;
* ``tool_chain`` and ``work_chain``: serial joint lists from the base to the tool link and to
  the work link;
* the tool: its point and unit axis at the zero pose (base frame, mm), and the work frame's
  origin (the work frame is world-aligned at the zero pose);
* ``opposed``: an optional second tool (:class:`OpposedSpec`), coaxial with and opposite to the
  main one, its tip on the point ``offset_mm`` along the main tool axis from the target;
* ``supports``: optional parallel columns (:class:`SupportsSpec`) that hold the work link, each
  a ball point relative to the work origin, its height the ball point's displacement along
  ``direction``; for the closed-chain plant the work chain is one prismatic (lift) and one
  revolute (tilt) joint which the columns realise;
* ``axes``: the names the machine reports (joints and columns), in the description's order;
* for a URDF description, ``urdf`` (the file Drake parses), ``tool_link`` / ``work_link`` and the
  tool point and axis in the tool link's frame (as written in the task YAML, so that Drake's
  forward kinematics does not depend on drillrivet's own reading of the URDF);
* locked joints (``locked: {C: 0}``) get the limits [value, value].

No closed-form runtime is imported here (the Drake side is the independent method).

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> s = spec_of(load_machine())
>>> s.tool_chain, s.work_chain, s.opposed.chain
(('X', 'Y2', 'A2'), ('Z', 'B'), ('X', 'Y1', 'Z5', 'A1'))
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np


__all__ = ["JointSpec", "OpposedSpec", "SupportsSpec", "ColumnSpec", "KinematicSpec", "spec_of"]


@dataclass(frozen=True, eq=False)
class JointSpec:
    """One joint: ``type`` 'prismatic' | 'revolute', unit ``axis``, ``point`` on a revolute axis
    (base frame, zero pose, mm), ``limits`` (mm or rad)."""

    name: str
    type: str
    axis: np.ndarray
    limits: tuple[float, float]
    point: np.ndarray | None = None

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"


@dataclass(frozen=True, eq=False)
class OpposedSpec:
    """A dependent second tool: chain from the base, tip and unit axis at the zero pose (mm);
    in the task its tip is at target + ``offset_mm`` * direction and its axis along -direction."""

    chain: tuple[str, ...]
    point: np.ndarray
    axis: np.ndarray
    offset_mm: float = 0.0


@dataclass(frozen=True, eq=False)
class ColumnSpec:
    """A support column: ball point ``at`` in the work frame relative to its origin (mm)."""

    name: str
    at: np.ndarray
    limits: tuple[float, float]


@dataclass(frozen=True, eq=False)
class SupportsSpec:
    """Parallel columns standing along ``direction`` and holding the work link; ``lift`` and
    ``tilt`` are the prismatic and revolute joints of the work chain (None if absent)."""

    columns: Mapping[str, ColumnSpec]
    lift: str | None
    tilt: str | None
    direction: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class KinematicSpec:
    """The Drake side's view of a machine (see the module doc). Lengths in mm, angles in rad."""

    name: str
    joints: Mapping[str, JointSpec]
    tool_chain: tuple[str, ...]
    work_chain: tuple[str, ...]
    tool_point: np.ndarray | None
    tool_axis: np.ndarray
    work_origin: np.ndarray | None
    axes: tuple[str, ...]
    opposed: OpposedSpec | None = None
    supports: SupportsSpec | None = None
    urdf: Path | None = None
    tool_link: str | None = None
    work_link: str | None = None
    source: str | None = None
    rotary: tuple[str, ...] = field(default=())

    def limits(self, axis: str) -> tuple[float, float]:
        """Limits (mm or rad) of a reported axis: a joint or a support column."""
        if self.supports is not None and axis in self.supports.columns:
            return self.supports.columns[axis].limits
        return self.joints[axis].limits

    def is_rotary(self, axis: str) -> bool:
        return axis in self.joints and self.joints[axis].revolute

    @property
    def main_joints(self) -> tuple[str, ...]:
        """The joints of the main task (tool and work chains), each once, base first."""
        return tuple(dict.fromkeys(self.tool_chain + self.work_chain))

    @property
    def dependent_joints(self) -> tuple[str, ...]:
        """Joints that only the opposed tool moves."""
        main = set(self.main_joints)
        return tuple(j for j in (self.opposed.chain if self.opposed else ()) if j not in main)


def spec_of(machine) -> KinematicSpec:
    """The :class:`KinematicSpec` of a :class:`~drillrivet.models.machine.Machine` (cached per
    machine object; a Machine is immutable)."""
    if isinstance(machine, KinematicSpec):
        return machine
    hit = _SPECS.get(id(machine))
    if hit is not None and hit[0] is machine:
        return hit[1]
    spec = _spec_of(machine)
    if len(_SPECS) > 64:
        _SPECS.clear()
    _SPECS[id(machine)] = (machine, spec)
    return spec


_SPECS: dict[int, tuple[object, KinematicSpec]] = {}


def _urdf_task(source: str | None):
    """(tool link, tool point mm, unit tool axis, work link) from a URDF task YAML, or None."""
    from drillrivet.foundation.errors import InputFileError
    from drillrivet.io.strict import load_yaml, read_text

    try:
        path = str(source)
        d = load_yaml(read_text(path), path)        # the strict reader (the machine's own file)
        tool, work = d["tool"], d["work"]
        point = np.asarray(tool["point"], float).reshape(3)
        axis = np.asarray(tool["axis"], float).reshape(3)
        return str(tool["link"]), point, axis / np.linalg.norm(axis), str(work["link"])
    except (InputFileError, TypeError, KeyError, ValueError):
        return None


def _spec_of(m) -> KinematicSpec:
    src = m.source
    locked = dict(getattr(m, "locked", {}) or {})
    joints = {}
    for n, j in m.joints.items():
        lim = tuple(float(x) for x in j.limits)
        if n in locked:                               # a locked joint stays at its value
            lim = (float(locked[n]), float(locked[n]))
        joints[n] = JointSpec(n, j.type, np.asarray(j.axis, float), lim,
                              None if j.point is None else np.asarray(j.point, float))
    opposed = None
    ot = m.opposed_tool
    if ot is not None:
        opposed = OpposedSpec(tuple(ot.chain), np.asarray(ot.tip, float), np.asarray(ot.axis, float),
                              float(ot.on))
    supports = None
    if m.supports is not None and m.supports.columns:
        work = tuple(m.work_chain)
        lift = next((j for j in work if not m.joints[j].revolute), None)
        tilt = next((j for j in work if m.joints[j].revolute), None)
        supports = SupportsSpec({c: ColumnSpec(c, np.asarray(col.at, float), tuple(col.limits))
                                 for c, col in m.supports.columns.items()}, lift, tilt,
                                np.asarray(m.supports.direction, float))
    urdf = tool_link = work_link = None
    tool_point, tool_axis = np.asarray(m.tool_point, float), np.asarray(m.tool_axis, float)
    work_origin = np.asarray(m.work_origin, float)
    if getattr(m, "urdf", None):
        urdf = Path(m.urdf)
        task = _urdf_task(src)
        if task is not None:
            # Drake parses the file itself: the tool as written in the task YAML, in its link's
            # frame, so that Drake's forward kinematics owes nothing to drillrivet's URDF reader
            tool_link, tool_point, tool_axis, work_link = task
        else:
            tool_link = work_link = None       # the plant says which field it lacks
    axes = tuple(m.axes)
    return KinematicSpec(m.name, joints, tuple(m.tool_chain), tuple(m.work_chain), tool_point,
                         tool_axis, work_origin, axes, opposed, supports, urdf, tool_link,
                         work_link, src, tuple(a for a in axes if m.is_rotary(a)))
