"""A robot from a URDF and a task YAML (``urdf: FILE``, ``tip_link``, ``base_link``, ``tool``,
``limits``, ``deviations``): the serial chain base -> tip read by the one strict URDF reader
(:mod:`drillrivet.models.urdf`), fixed joints folded, into a :class:`~drillrivet.models.robot.Robot`.
A CAD export's axes (components a few 1e-12 off) or a calibration's (a few mrad) are classified
with a stated tolerance (:mod:`drillrivet.models.robot_nominal`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import check_keys, read_text
from drillrivet.models.robot import JOINT_RE, Robot
from drillrivet.models.robot_yaml import _finish, _limits, _name, _snap, _tool

__all__ = ["robot_from_urdf_description"]

_URDF_TOP = ("kind", "name", "source", "urdf", "base_link", "tip_link", "tool", "limits", "deviations")


def robot_from_urdf_description(d: Any, source: str | None, base_dir: Path) -> Robot:
    """A robot from a task YAML naming a URDF: ``urdf: FILE``, ``tip_link`` (the flange link),
    optional ``base_link`` (default: the root), ``tool`` (in the tip link's frame) and ``limits``
    overrides (degrees or ``continuous``). The serial path base -> tip must have only revolute,
    continuous and fixed joints (fixed ones are folded); URDF limits (radians) are kept,
    a continuous joint has none."""
    from drillrivet.models.urdf import _path_to, _snap as _usnap, _zero_pose, parse_urdf

    src = source or "<description>"
    check_keys(d, _URDF_TOP, "", src, required=("kind", "name", "urdf", "tip_link"))
    if d["kind"] != "robot":
        raise DescriptionError("kind", f"expected 'robot', got {d['kind']!r}", src)
    name = _name(d["name"], "name", src)
    ufile = d["urdf"]
    if not isinstance(ufile, str):
        raise DescriptionError("urdf", f"expected a file name, got {ufile!r}", src)
    upath = Path(ufile) if Path(ufile).is_absolute() else base_dir / ufile
    utext, usrc = read_text(upath, "")
    ujoints, links = parse_urdf(utext, usrc)
    path = _path_to(d["tip_link"], ujoints, links, "tip_link", src)
    R0, p0 = np.eye(3), np.zeros(3)
    if d.get("base_link") is not None:
        bpath = _path_to(d["base_link"], ujoints, links, "base_link", src)
        if path[:len(bpath)] != bpath:
            raise DescriptionError("base_link", f"{d['base_link']!r} is not on the path to {d['tip_link']!r}", src)
        R0, p0 = _zero_pose(bpath, ujoints)
        path = path[len(bpath):]
    overrides = d.get("limits") or {}
    check_keys(overrides, tuple(ujoints), "limits", src)
    names, axes, pts, limits = [], [], [], []
    for k, jn in enumerate(path):
        uj = ujoints[jn]
        if uj.type == "fixed":
            continue
        if uj.type == "prismatic":
            raise DescriptionError(f"joint {jn}", "a prismatic joint on the robot's chain; a robot "
                                   "has revolute joints only", usrc)
        R, p = _zero_pose(path[:k], ujoints)
        R, p = R0.T @ R, R0.T @ (p - p0)
        p = p + R @ uj.xyz
        R = R @ uj.R
        names.append(_name(jn, f"joint {jn}", usrc, JOINT_RE))
        h = _usnap(R @ uj.axis)
        axes.append(h / np.linalg.norm(h))
        pts.append(_usnap(p))
        if jn in overrides:
            limits.append(_limits(overrides[jn], f"limits.{jn}", src))
        elif uj.type == "continuous":
            limits.append((-math.inf, math.inf))
        else:
            limits.append(tuple(uj.limits))
    if not names:
        raise DescriptionError("tip_link", "no revolute joint between the base and the tip link", src)
    R_tip, p_tip = _zero_pose(_path_to(d["tip_link"], ujoints, links, "tip_link", src), ujoints)
    R_tip, flange = _snap(R0.T @ R_tip), _usnap(R0.T @ (p_tip - p0))
    H = _snap(np.array(axes))
    P = np.diff(np.vstack([np.zeros(3), np.array(pts), flange]), axis=0)
    P = np.where(np.abs(P) < 1e-9, 0.0, P) + 0.0
    R_NT, p_NT = _tool(d.get("tool"), src, R_tip)
    robot = Robot(name=name, joints=tuple(names), H=H, P=P, lower=np.array([a for a, _ in limits]),
                  upper=np.array([b for _, b in limits]), R_NT=R_NT, p_NT=p_NT, source=src,
                  assumed=tuple(False for _ in names))
    return _finish(robot, d, src)
