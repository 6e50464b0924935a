"""A robot's YAML description read into a :class:`~drillrivet.models.robot.Robot`: the joints' axes
and points (the product-of-exponentials form, IK-Geo's H and P) or a ``dh:`` / ``mdh:`` table
converted on load, the tool (TCP) frame, limits (degrees or ``continuous``), optional identified
deviations (:mod:`drillrivet.models.robot_deviations`); axes a little off a derivable class are
made nominal by :func:`drillrivet.models.robot_nominal.nominalize`. Format: ``docs/robot-format.md``.

Example
-------
>>> r = robot_from_dict({"kind": "robot", "name": "two", "flange": [100, 0, 0],
...                      "joints": [{"name": "J1", "axis": [0, 0, 1], "point": [0, 0, 0], "limits": "continuous"},
...                                 {"name": "J2", "axis": [0, 1, 0], "point": [50, 0, 0], "limits": [-90, 90]}]})
>>> r.P.tolist(), r.limits_deg[1]
([[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [50.0, 0.0, 0.0]], (-90.0, 90.0))
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import check_keys, number, unit_vector, vector
from drillrivet.models.robot import AXIS_SNAP, JOINT_RE, NAME_RE, PERP_TOL, Robot

__all__ = ["robot_from_dict"]

_TOP = ("kind", "name", "source", "joints", "flange", "tool", "dh", "mdh", "deviations")
_JOINT = ("name", "axis", "point", "limits", "assumed")
_DH = ("name", "d", "theta", "a", "alpha", "limits", "assumed")
_TOOL = ("point", "axis", "reference")


def _name(value: Any, fld: str, src, pattern=NAME_RE) -> str:
    """A robot's name (models/names.py's machine-name rule: [A-Za-z][A-Za-z0-9_.-]{0,63}) or a
    joint's (its identifier rule: ASCII, not a keyword, builtin or generated-module name); a
    :class:`~drillrivet.foundation.errors.NameRuleError` naming the field, file and line."""
    from drillrivet.models.names import check_identifier, check_machine_name, find_line

    if pattern is JOINT_RE:
        line = find_line(src, value, fld) if isinstance(value, str) and value.isprintable() else None
        check_identifier(value, fld, src, line)
    else:
        line = find_line(src, str(value), "name") if fld == "name" else None
        check_machine_name(value, src, line)
    if not isinstance(value, str) or not pattern.match(value):
        raise DescriptionError(fld, f"expected a name matching {pattern.pattern[:-2]!s}, got {value!r}", src)
    return value


def _limits(value: Any, fld: str, src) -> tuple[float, float]:
    if value == "continuous":
        return (-math.inf, math.inf)
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise DescriptionError(fld, f"expected [min, max] in degrees or 'continuous', got {value!r}", src)
    lo, hi = number(value[0], f"{fld}[0]", src), number(value[1], f"{fld}[1]", src)
    if not lo < hi:
        raise DescriptionError(fld, f"min {lo:g} is not below max {hi:g}", src)
    return (math.radians(lo), math.radians(hi))


def _snap(a: np.ndarray) -> np.ndarray:
    r = np.round(a)
    a = np.where(np.abs(a - r) < AXIS_SNAP, r, a)
    return a + 0.0          # no negative zeros


def _tool(spec: Any, src, R_pre: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    if spec is None:
        R, p = np.eye(3), np.zeros(3)
    else:
        check_keys(spec, _TOOL, "tool", src)
        p = vector(spec.get("point", [0, 0, 0]), 3, "tool.point", src)
        z = unit_vector(spec.get("axis", [0, 0, 1]), 3, "tool.axis", src)
        default_ref = [1, 0, 0] if abs(z[0]) < 0.9 else [0, 1, 0]
        if "reference" not in spec and "axis" in spec and not np.allclose(z, [0, 0, 1]):
            raise DescriptionError("tool.reference", "a tool axis other than [0, 0, 1] needs a roll "
                                   "reference (a unit vector perpendicular to it)", src)
        x = unit_vector(spec.get("reference", default_ref), 3, "tool.reference", src)
        if abs(float(x @ z)) > PERP_TOL:
            raise DescriptionError("tool.reference", f"not perpendicular to tool.axis (cosine "
                                   f"{float(x @ z):.3g})", src)
        x = x - (x @ z) * z
        x = x / np.linalg.norm(x)
        R = np.column_stack([x, np.cross(z, x), z])
    if R_pre is not None:     # tool given in a DH flange frame: carry it into N
        R, p = R_pre @ R, R_pre @ p
    return _snap(R), p


def _dh_rows(rows: Any, key: str, src) -> tuple[list, np.ndarray, np.ndarray, list, list]:
    """(names, H, P, limits, assumed) of a DH / MDH table, and the last frame's rotation."""
    if not isinstance(rows, list) or not rows:
        raise DescriptionError(key, "expected a non-empty list of rows {name, d, theta, a, alpha, limits}", src)
    T = np.eye(4)
    names, axes, origins, limits, assumed = [], [], [], [], []

    def rz(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def rx(t):
        c, s = math.cos(t), math.sin(t)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def tr(x, z):
        m = np.eye(4)
        m[0, 3], m[2, 3] = x, z
        return m

    for i, row in enumerate(rows):
        f = f"{key}[{i}]"
        check_keys(row, _DH, f, src, required=("name", "d", "a", "alpha", "limits"))
        names.append(_name(row["name"], f"{f}.name", src, JOINT_RE))
        d, a = number(row["d"], f"{f}.d", src), number(row["a"], f"{f}.a", src)
        alpha = math.radians(number(row["alpha"], f"{f}.alpha", src))
        theta = math.radians(number(row.get("theta", 0), f"{f}.theta", src))
        limits.append(_limits(row["limits"], f"{f}.limits", src))
        assumed.append(_assumed(row, f, src))
        if key == "dh":          # joint i turns about z of frame i-1
            axes.append(T[:3, 2].copy()); origins.append(T[:3, 3].copy())
            T = T @ rz(theta) @ tr(0, d) @ tr(a, 0) @ rx(alpha)
        else:                    # mdh: joint i turns about z of frame i
            T = T @ rx(alpha) @ tr(a, 0)
            T = T @ rz(theta)
            axes.append(T[:3, 2].copy()); origins.append(T[:3, 3].copy())
            T = T @ tr(0, d)
    pts = np.array(origins + [T[:3, 3]])
    P = np.diff(np.vstack([np.zeros(3), pts]), axis=0)
    # a DH joint point may sit anywhere on its axis: none is moved; offsets snapped to 1e-9 mm
    P = np.where(np.abs(P) < 1e-9, 0.0, P)
    return names, _snap(np.array(axes)), P + 0.0, limits, assumed, _snap(T[:3, :3])


def _assumed(spec, f, src) -> bool:
    v = spec.get("assumed", False)
    if not isinstance(v, bool):
        raise DescriptionError(f"{f}.assumed", f"expected true or false, got {v!r}", src)
    return v


def robot_from_dict(d: Any, source: str | None = None) -> Robot:
    """Validate a parsed robot description (a mapping as in the YAML file) into a :class:`Robot`."""
    src = source
    if not isinstance(d, Mapping):
        raise DescriptionError("<root>", "expected a mapping at the top level", src)
    check_keys(d, _TOP, "", src, required=("kind", "name"))
    if d["kind"] != "robot":
        raise DescriptionError("kind", f"expected 'robot', got {d['kind']!r}", src)
    name = _name(d["name"], "name", src)
    if d.get("source") is not None and not isinstance(d.get("source"), str):
        raise DescriptionError("source", "expected a string", src)
    given = [k for k in ("joints", "dh", "mdh") if k in d]
    if len(given) != 1:
        raise DescriptionError("joints", "give exactly one of joints (axes and points), dh or mdh; "
                               f"got {', '.join(given) or 'none'}", src)
    key = given[0]
    if key == "joints":
        rows = d["joints"]
        if not isinstance(rows, list) or not rows:
            raise DescriptionError("joints", "expected a non-empty list of {name, axis, point, limits}", src)
        names, axes, pts, limits, assumed = [], [], [], [], []
        for i, row in enumerate(rows):
            f = f"joints[{i}]"
            check_keys(row, _JOINT, f, src, required=("name", "axis", "point", "limits"))
            names.append(_name(row["name"], f"{f}.name", src, JOINT_RE))
            axes.append(unit_vector(row["axis"], 3, f"{f}.axis", src))
            pts.append(vector(row["point"], 3, f"{f}.point", src))
            limits.append(_limits(row["limits"], f"{f}.limits", src))
            assumed.append(_assumed(row, f, src))
        if "flange" not in d:
            raise DescriptionError("flange", "missing (the flange point, base frame, zero pose, mm)", src)
        flange = vector(d["flange"], 3, "flange", src)
        H = np.array(axes)
        P = np.diff(np.vstack([np.zeros(3), np.array(pts), flange]), axis=0)
        R_pre = None
    else:
        if "flange" in d:
            raise DescriptionError("flange", f"a {key} table ends at its last frame; give a tool "
                                   "point instead", src)
        names, H, P, limits, assumed, R_pre = _dh_rows(d[key], key, src)
    seen = set()
    for i, jn in enumerate(names):
        if jn in seen:
            raise DescriptionError(f"{key}[{i}].name", f"joint name {jn!r} is repeated", src)
        seen.add(jn)
    R_NT, p_NT = _tool(d.get("tool"), src, R_pre)
    lo = np.array([a for a, _ in limits])
    hi = np.array([b for _, b in limits])
    robot = Robot(name=name, joints=tuple(names), H=H, P=P, lower=lo, upper=hi, R_NT=R_NT,
                  p_NT=p_NT, source=src, assumed=tuple(assumed))
    return _finish(robot, d, src)


def _finish(robot: Robot, d: Mapping, src) -> Robot:
    """Identified deviations (issue 21: models/robot_deviations.py), then the nominal class of
    axes a little off one (models/robot_nominal.py)."""
    from drillrivet.models.robot_nominal import nominalize

    if "deviations" in d:
        from drillrivet.models.robot_deviations import with_deviations
        robot = with_deviations(robot, d["deviations"], source=src)
    return nominalize(robot)


