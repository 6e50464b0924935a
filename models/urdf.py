"""Machine kinematics from a URDF file (stdlib XML parser): ``urdf: FILE`` in a description.

The URDF's joint names are the axis names; its metres and radians become mm and degrees at the
description's edge (mm and radians inside); fixed joints are folded into the links they join.
The task YAML adds ``tool: {link, point, axis}`` (mm, tool link frame), ``work: {link}`` and
optional ``limits: {JOINT: [lo, hi]}`` overrides (mm / degrees), plus the optional sections of a
plain description (report, locked, ...). Only the kinematics is read here; Drake parses the same
file for its plant.

Example
-------
>>> xml = '''<robot name="r"><link name="base"/><link name="a"/>
... <joint name="X" type="prismatic"><parent link="base"/><child link="a"/>
... <axis xyz="1 0 0"/><limit lower="-1" upper="1"/></joint></robot>'''
>>> joints, links = parse_urdf(xml, "r.urdf")
>>> joints["X"].limits, links["a"].parent_joint
((-1000.0, 1000.0), 'X')
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import DescriptionError, InputFileError
from drillrivet.models.fields import check_keys, number, unit_vector, vector
from drillrivet.io.strict import decode, number_problem, read_bytes
from drillrivet.foundation.units import MM_PER_M

__all__ = ["parse_urdf", "read_urdf", "machine_from_urdf_description", "UrdfJoint", "UrdfLink"]

_KEYS = ("name", "source", "urdf", "tool", "work", "limits", "report", "locked", "opposed_tool",
         "supports", "points", "lengths")


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str                 # revolute | continuous | prismatic | fixed
    parent: str
    child: str
    xyz: np.ndarray           # origin translation, mm
    R: np.ndarray             # origin rotation (3, 3)
    axis: np.ndarray          # unit, joint frame
    limits: tuple[float, float] | None   # mm or radians; None for continuous / fixed


@dataclass(frozen=True)
class UrdfLink:
    name: str
    parent_joint: str | None


def _rpy(r, p, y) -> np.ndarray:
    """URDF rpy: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
                     [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
                     [-sp_, cp * sr, cp * cr]])


def _floats(text: str | None, n: int, fld: str, src: str) -> list[float]:
    if text is None:
        return [0.0] * n
    try:
        vals = [float(t) for t in text.split()]
    except ValueError:
        raise DescriptionError(fld, f"expected {n} numbers, got {text!r}", src) from None
    if len(vals) != n or not all(math.isfinite(v) for v in vals):
        raise DescriptionError(fld, f"expected {n} finite numbers, got {text!r}", src)
    for v in vals:
        why = number_problem(v)
        if why is not None:
            raise DescriptionError(fld, why, src)
    return vals


#: joint couplings and constraints the closed form does not model: a joint that mimics another
#: moves with it (solving it as an independent axis would be wrong), a loop or ball
#: constraint closes a chain, a bushing adds compliance
_COUPLINGS = ("loop_joint", "drake:joint", "drake:ball_constraint", "drake:linear_bushing_rpy",
              "drake:weld_constraint", "drake:distance_constraint", "drake:mimic")
_DRAKE_NS = "{http://drake.mit.edu}"


def _tag(el) -> str:
    return el.tag.replace(_DRAKE_NS, "drake:") if isinstance(el.tag, str) else str(el.tag)


def _xml_declares_other_encoding(raw: bytes) -> bool:
    """Whether the XML declaration names an encoding other than UTF-8 (then expat decodes)."""
    import re

    m = re.match(rb"\s*<\?xml[^>]*?encoding\s*=\s*[\"']([A-Za-z0-9._-]+)[\"']", raw[:200])
    return bool(m) and m.group(1).lower().replace(b"_", b"-") not in (b"utf-8", b"utf8")


def read_urdf(path, src: str | None = None) -> tuple[dict[str, "UrdfJoint"], dict[str, "UrdfLink"]]:
    """:func:`parse_urdf` of a file read by the strict reader: a regular file within the size
    bound, in UTF-8 or the encoding its XML declaration names."""
    path = str(path)
    try:
        raw = read_bytes(path)
        if not _xml_declares_other_encoding(raw):
            decode(raw, path)                       # UTF-8: a bad byte names its line
    except InputFileError as exc:
        where = f"line {exc.line}" if exc.line is not None else "urdf"
        raise DescriptionError(where, f"{path}: {exc.reason}", src) from None
    return parse_urdf(raw, path)


def _snap(v: np.ndarray) -> np.ndarray:
    """Components within 1e-12 of 0 or +-1 made exact (rpy rotations leave 6e-17)."""
    out = np.array(v, float)
    for t in (0.0, 1.0, -1.0):
        out[np.abs(out - t) < 1e-12] = t
    return out


def parse_urdf(text: str | bytes, src: str) -> tuple[dict[str, UrdfJoint], dict[str, UrdfLink]]:
    """Joints and links of a URDF (text, or bytes in their declared encoding; mm, radians);
    errors name the joint and the file. Couplings the closed form does not model (``<mimic>``,
    loop joints, Drake's constraints) are refused by name."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise DescriptionError(f"line {exc.position[0]}", f"not valid XML: {exc}", src) from None
    except (ValueError, LookupError) as exc:    # an encoding Python does not know
        raise DescriptionError("<xml>", f"not valid XML: {exc}", src) from None
    if root.tag != "robot":
        raise DescriptionError("<robot>", f"expected a <robot> root element, got <{root.tag}>", src)
    for el in root:
        if _tag(el) in _COUPLINGS:
            raise DescriptionError(f"<{_tag(el)}>", "not supported: the closed form solves "
                                   "independent joints of a tree (no couplings or constraints)", src)
    links = {}
    for el in root.findall("link"):
        name = el.get("name")
        if not name:
            raise DescriptionError("<link>", "a link without a name", src)
        if name in links:
            raise DescriptionError(f"link {name}", "link name used twice", src)
        links[name] = None
    joints: dict[str, UrdfJoint] = {}
    for el in root.findall("joint"):
        name, jtype = el.get("name"), el.get("type")
        f = f"joint {name}"
        if not name:
            raise DescriptionError("<joint>", "a joint without a name", src)
        if name in joints:
            raise DescriptionError(f, "joint name used twice", src)
        if jtype not in ("revolute", "continuous", "prismatic", "fixed"):
            raise DescriptionError(f"{f}.type", f"unsupported joint type {jtype!r} (revolute, "
                                   "continuous, prismatic, fixed)", src)
        mimic = el.find("mimic")
        if mimic is not None:
            raise DescriptionError(f"{f}.mimic", f"a joint that mimics joint {mimic.get('joint')!r} "
                                   "is not supported: it is not an independent axis", src)
        par, chi = el.find("parent"), el.find("child")
        if par is None or chi is None or par.get("link") not in links or chi.get("link") not in links:
            raise DescriptionError(f, "parent and child must name links of the file", src)
        org = el.find("origin")
        xyz = np.array(_floats(None if org is None else org.get("xyz"), 3, f"{f}.origin.xyz", src)) * MM_PER_M
        R = _rpy(*_floats(None if org is None else org.get("rpy"), 3, f"{f}.origin.rpy", src))
        ax_el = el.find("axis")
        axis = np.array(_floats("1 0 0" if ax_el is None else ax_el.get("xyz"), 3, f"{f}.axis", src))
        if jtype != "fixed":
            n = float(np.linalg.norm(axis))
            if abs(n - 1) > 1e-9:
                raise DescriptionError(f"{f}.axis", f"expected a unit vector, norm is {n:.12g}", src)
        limits = None
        if jtype in ("revolute", "prismatic"):
            lim = el.find("limit")
            if lim is None or lim.get("lower") is None or lim.get("upper") is None:
                raise DescriptionError(f"{f}.limit", "a revolute or prismatic joint needs lower and upper limits", src)
            lo, hi = _floats(lim.get("lower"), 1, f"{f}.limit.lower", src)[0], \
                _floats(lim.get("upper"), 1, f"{f}.limit.upper", src)[0]
            if not lo < hi:
                raise DescriptionError(f"{f}.limit", f"lower {lo:g} is not below upper {hi:g}", src)
            scale = MM_PER_M if jtype == "prismatic" else 1.0
            limits = (lo * scale, hi * scale)
        joints[name] = UrdfJoint(name, jtype, par.get("link"), chi.get("link"), xyz, R, axis, limits)
    parent_of: dict[str, str] = {}
    for j in joints.values():
        if j.child in parent_of:
            raise DescriptionError(f"joint {j.name}", f"link {j.child!r} has two parent joints "
                                   f"({parent_of[j.child]}, {j.name}): not a tree", src)
        parent_of[j.child] = j.name
    return joints, {k: UrdfLink(k, parent_of.get(k)) for k in links}


def _path_to(link: str, joints, links, fld: str, src: str) -> list[str]:
    """Joint names from the root to ``link`` (root first)."""
    if link not in links:
        raise DescriptionError(fld, f"unknown link {link!r} (links: {', '.join(links)})", src)
    out, seen = [], set()
    while links[link].parent_joint is not None:
        j = links[link].parent_joint
        if j in seen:
            raise DescriptionError(fld, "the joints form a loop", src)
        seen.add(j)
        out.append(j)
        link = joints[j].parent
    return out[::-1]


def _zero_pose(path: list[str], joints) -> tuple[np.ndarray, np.ndarray]:
    """(R, p) of the end link of a root-first joint path at the zero pose (mm)."""
    R, p = np.eye(3), np.zeros(3)
    for j in path:
        jt = joints[j]
        p = p + R @ jt.xyz
        R = R @ jt.R
    return R, p


def machine_from_urdf_description(d: Mapping, src: str | None, base_dir: Path):
    """A :class:`~drillrivet.models.machine.Machine` from a task YAML naming a URDF file."""
    from drillrivet.models import machine as mm
    from drillrivet.models.machine_parse import _assemble
    from drillrivet.models.machine_values import _limits

    src = src or "<description>"
    check_keys(d, _KEYS, "", src, required=("urdf", "tool", "work"))
    ufile = d["urdf"]
    if not isinstance(ufile, str):
        raise DescriptionError("urdf", f"expected a file name, got {ufile!r}", src)
    upath = (base_dir / ufile) if not Path(ufile).is_absolute() else Path(ufile)
    ujoints, links = read_urdf(upath, src)

    tool = d["tool"]
    check_keys(tool, ("link", "point", "axis"), "tool", src, required=("link", "point", "axis"))
    work = d["work"]
    check_keys(work, ("link",), "work", src, required=("link",))
    tool_path = _path_to(tool.get("link"), ujoints, links, "tool.link", src)
    work_path = _path_to(work.get("link"), ujoints, links, "work.link", src)
    roots = {_root(tool.get("link"), ujoints, links), _root(work.get("link"), ujoints, links)}
    if len(roots) != 1:
        raise DescriptionError("work.link", f"the tool and work links hang from different roots {sorted(roots)}", src)

    overrides = d.get("limits", {}) or {}
    check_keys(overrides, tuple(ujoints), "limits", src)
    joints: dict[str, mm.Joint] = {}
    for path in (tool_path, work_path):
        for k, jn in enumerate(path):
            uj = ujoints[jn]
            if uj.type == "fixed" or jn in joints:
                continue
            R, p = _zero_pose(path[:k], ujoints)
            p = p + R @ uj.xyz
            R = R @ uj.R
            axis = _snap(R @ uj.axis)
            axis = axis / np.linalg.norm(axis)
            revolute = uj.type in ("revolute", "continuous")
            if jn in overrides:
                lim = _limits(overrides[jn], f"limits.{jn}", src, to_rad=revolute)
            elif uj.limits is None:
                lim = (-math.pi, math.pi) if uj.type == "continuous" else None
                if lim is None:
                    raise DescriptionError(f"limits.{jn}", "no limits", src)
            else:
                lim = uj.limits
            joints[jn] = mm.Joint(jn, "revolute" if revolute else "prismatic", axis, lim,
                                  _snap(p) if revolute else None, None)
    if len(set(tool_path) & set(work_path)):
        shared = [j for j in tool_path if j in work_path]
        tool_path = [j for j in tool_path if j not in shared]
        work_path = [j for j in work_path if j not in shared]
        if any(ujoints[j].type != "fixed" for j in shared):
            raise DescriptionError("work.link", f"moving joints {shared} carry both the tool and the work link", src)
    order = [j for j in ujoints if j in joints]          # file order
    joints = {j: joints[j] for j in order}
    R_t, p_t = _zero_pose(tool_path_full := _path_to(tool["link"], ujoints, links, "tool.link", src), ujoints)
    del tool_path_full
    tool_point = _snap(p_t + R_t @ vector(tool["point"], 3, "tool.point", src))
    tool_axis = _snap(R_t @ unit_vector(tool["axis"], 3, "tool.axis", src))
    R_w, p_w = _zero_pose(_path_to(work["link"], ujoints, links, "work.link", src), ujoints)
    if not np.allclose(R_w, np.eye(3), atol=1e-12):
        raise DescriptionError("work.link", f"link {work['link']!r} is rotated with respect to the base "
                               "at the zero pose; the work frame must have the base's axes", src)
    rest = {k: v for k, v in d.items() if k in ("report", "locked", "opposed_tool", "supports")}
    points = {k: vector(v, 3, f"points.{k}", src) for k, v in (d.get("points") or {}).items()}
    lengths = {k: number(v, f"lengths.{k}", src, positive=True) for k, v in (d.get("lengths") or {}).items()}
    rest["tool_chain"] = [j for j in tool_path if j in joints]
    rest["work_chain"] = [j for j in work_path if j in joints]
    return _assemble(rest | {"source": d.get("source")}, d["name"], src, points, lengths, {}, joints,
                        tool_point=tool_point, tool_axis=tool_axis, work_origin=_snap(p_w),
                        urdf=str(upath))


def _root(link, joints, links):
    while links[link].parent_joint is not None:
        link = joints[links[link].parent_joint].parent
    return link
