"""Six-axis (serial revolute) robot description: the product-of-exponentials form of IK-Geo.

A robot is ``n`` revolute joints with unit axes ``H[i]`` at the zero pose (base frame) and the
offsets ``P`` between consecutive joint points (mm): ``P[0]`` base origin -> joint 1 point,
``P[i]`` joint i point -> joint i+1 point, ``P[n]`` joint n point -> flange. The flange frame N
is the frame at the flange point whose orientation is the base's at the zero pose (IK-Geo's
convention); the tool (TCP) frame T is given in it: ``R_NT`` (the tool axis, i.e. the drill
axis, is ``R_NT[:, 2]``; the roll reference ``R_NT[:, 0]``) and ``p_NT``. Forward kinematics:

    R_0N = R(h1, q1) ... R(hn, qn),
    p_0N = P0 + R(h1, q1) (P1 + R(h2, q2) (P2 + ... + R(hn, qn) Pn)),
    R_0T = R_0N R_NT,  p_0T = p_0N + R_0N p_NT.

YAML (``kind: robot``; mm and degrees; format in ``docs/robot-format.md``; or ``urdf: FILE`` with
``tip_link``, see :func:`robot_from_urdf_description`)::

    kind: robot
    name: irb6640
    joints:                         # base first; point: on the axis, zero pose, base frame
      - {name: A1, axis: [0, 0, 1], point: [0, 0, 0], limits: [-170, 170]}
      ...
    flange: [1762.5, 0, 2055]       # base frame, zero pose
    tool: {point: [0, 0, 0], axis: [1, 0, 0], reference: [0, 0, -1]}   # flange frame

or a ``dh:`` (standard, ``T = Rz(theta) Tz(d) Tx(a) Rx(alpha)``) or ``mdh:`` (Craig's modified,
``T = Rx(alpha) Tx(a) Rz(theta) Tz(d)``) table of rows ``{name, d, theta, a, alpha, limits}``
converted on load; there the tool is given in the table's last frame and carried into N.
Limits: ``[lo, hi]`` degrees (a range may exceed 360 degrees), or ``continuous`` (no limit).

Example
-------
>>> r = load_robot("irb6640")
>>> r.joints, r.P[1].tolist()
(('A1', 'A2', 'A3', 'A4', 'A5', 'A6'), [320.0, 0.0, 780.0])
>>> R, p = forward_pose(r, np.zeros(6))
>>> p.tolist()
[1662.5, 0.0, 2055.0]
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import (check_keys, data_file, number, parse_yaml, read_text,
                                      unit_vector, vector)

__all__ = ["Robot", "load_robot", "robot_from_dict", "robot_from_urdf_description", "forward_pose", "shipped_robots",
           "is_robot_description", "is_robot_source", "NAME_RE", "AXIS_SNAP"]

#: a robot's and a joint's name
NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*\Z")
JOINT_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
#: axis components (and converted offsets) within this of an integer are made exact
AXIS_SNAP = 1e-12
#: tolerance on the perpendicularity of a tool's axis and roll reference
PERP_TOL = 1e-9

_TOP = ("kind", "name", "source", "joints", "flange", "tool", "dh", "mdh", "deviations")
_URDF_TOP = ("kind", "name", "source", "urdf", "base_link", "tip_link", "tool", "limits", "deviations")
_JOINT = ("name", "axis", "point", "limits", "assumed")
_DH = ("name", "d", "theta", "a", "alpha", "limits", "assumed")
_TOOL = ("point", "axis", "reference")


@dataclass(frozen=True, eq=False)
class Robot:
    """A serial revolute robot in IK-Geo's PoE form (mm, radians inside)."""

    name: str
    joints: tuple[str, ...]
    H: np.ndarray            # (n, 3) unit axes at the zero pose, base frame
    P: np.ndarray            # (n+1, 3) mm
    lower: np.ndarray        # (n,) rad, inclusive; -inf for a continuous joint
    upper: np.ndarray
    R_NT: np.ndarray         # (3, 3) tool frame in the flange frame
    p_NT: np.ndarray         # (3,) mm
    source: str | None = None
    #: per joint True where a limit value is assumed (not from a datasheet)
    assumed: tuple[bool, ...] = ()
    #: identified deviations (issue 21); None: the nominal robot
    deviations: Any = None

    def __post_init__(self):
        for f in ("H", "P", "lower", "upper", "R_NT", "p_NT"):
            a = np.array(getattr(self, f), float)
            a.setflags(write=False)
            object.__setattr__(self, f, a)
        n = len(self.joints)
        if self.H.shape != (n, 3) or self.P.shape != (n + 1, 3):
            raise DescriptionError("joints", f"H must be ({n}, 3) and P ({n + 1}, 3), got "
                                   f"{self.H.shape} and {self.P.shape}", self.source)

    @property
    def n(self) -> int:
        return len(self.joints)

    @property
    def limits_deg(self) -> list[tuple[float, float]]:
        return [(math.degrees(lo), math.degrees(hi)) for lo, hi in zip(self.lower, self.upper)]

    def points(self) -> np.ndarray:
        """(n, 3) joint points at the zero pose, base frame (the cumulative sums of P)."""
        return np.cumsum(self.P[:-1], axis=0)

    def flange_point(self) -> np.ndarray:
        return self.P.sum(axis=0)

    def structure(self) -> dict:
        """What a derivation assumes: the name, joint names, the exact axes and which offset
        components are zero (the others are parameters of the generated module)."""
        def num(x):
            x = float(x)
            return int(x) if x.is_integer() else x
        return {"kind": "robot", "joints": tuple(self.joints),
                "H": tuple(tuple(num(x) for x in h) for h in self.H),
                "P_nonzero": tuple("".join("xyz"[i] for i in range(3) if p[i] != 0.0) for p in self.P)}

    def structure_key(self) -> str:
        text = json.dumps(self.structure(), sort_keys=True, default=list)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def flat_parameters(self) -> dict[str, float]:
        """Geometry as a flat name -> value mapping (mm; the tool rotation's entries): the
        symbols of the derivation, ``P0_x`` ... ``P6_z``, ``NT_R00`` ... ``NT_R22``, ``NT_p_x``..."""
        out = {}
        for i, p in enumerate(self.P):
            for ax, x in zip("xyz", p):
                out[f"P{i}_{ax}"] = float(x)
        for i in range(3):
            for j in range(3):
                out[f"NT_R{i}{j}"] = float(self.R_NT[i, j])
        for ax, x in zip("xyz", self.p_NT):
            out[f"NT_p_{ax}"] = float(x)
        return out

    def within_limits(self, q) -> np.ndarray:
        q = np.asarray(q, float)
        return np.all((q >= self.lower) & (q <= self.upper), axis=-1)

    def canonical(self) -> "Robot":
        """The same robot with each joint point slid along its axis to a canonical place:
        the foot of the common normal with the next axis (the previous one for the last joint,
        or where the next is parallel); a point stays where both neighbours are parallel.
        Consecutive intersecting axes then share their point, so a spherical wrist has
        ``P[4] = P[5] = 0``. The kinematics is unchanged (a joint turns about a line)."""
        pts = self.points()
        new = pts.copy()
        for i in range(self.n):
            for j in (i + 1, i - 1):
                if 0 <= j < self.n:
                    foot = _foot(pts[i], self.H[i], pts[j], self.H[j])
                    if foot is not None:
                        new[i] = foot
                        break
        new = np.where(np.abs(new - np.round(new, 9)) < 1e-9, np.round(new, 9), new)
        P = np.diff(np.vstack([np.zeros(3), new, self.flange_point()]), axis=0)
        P = np.where(np.abs(P) < 1e-9, 0.0, P) + 0.0
        return self.replace(P=P)

    def replace(self, **changes) -> "Robot":
        import dataclasses
        return dataclasses.replace(self, **changes)


def _foot(p, h, q, k, tol=1e-12):
    """The point of line (p, h) nearest to line (q, k); None where they are parallel."""
    c = float(h @ k)
    den = 1.0 - c * c
    if den < tol:
        return None
    w = q - p
    t = (float(h @ w) - c * float(k @ w)) / den
    return p + t * h


# ---------------------------------------------------------------------------------------------
def _rot(k: np.ndarray, theta) -> np.ndarray:
    """Rodrigues rotation(s) about unit k; theta scalar or (N,) -> (3,3) or (N,3,3)."""
    theta = np.asarray(theta, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    s, c = np.sin(theta)[..., None, None], np.cos(theta)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def forward_pose(robot: Robot, q) -> tuple[np.ndarray, np.ndarray]:
    """(R_0T, p_0T): the tool frame in the base frame (mm) at joint values q (rad).

    q (n,) -> (3, 3), (3,); q (N, n) -> (N, 3, 3), (N, 3).

    >>> r = load_robot("ur5")
    >>> R, p = forward_pose(r, np.zeros((2, 6)))
    >>> R.shape, p.shape
    ((2, 3, 3), (2, 3))
    """
    q = np.asarray(q, float)
    if q.shape[-1] != robot.n or q.ndim not in (1, 2):
        from drillrivet.foundation.errors import ArgumentError
        raise ArgumentError("q", f"expected ({robot.n},) or (N, {robot.n}) joint values, got shape {q.shape}")
    lead = q.shape[:-1]
    R = np.broadcast_to(np.eye(3), lead + (3, 3)).copy()
    p = np.broadcast_to(robot.P[0], lead + (3,)).copy()
    for i in range(robot.n):
        R = R @ _rot(robot.H[i], q[..., i])
        p = p + np.einsum("...ij,j->...i", R, robot.P[i + 1])
    return R @ robot.R_NT, p + np.einsum("...ij,j->...i", R, robot.p_NT)


# ---------------------------------------------------------------------------------------------
# YAML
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


def is_robot_description(d: Any) -> bool:
    return isinstance(d, Mapping) and d.get("kind") == "robot"


def is_robot_source(source: Any) -> bool:
    """Whether a description source is a robot: a shipped robot's name, a Robot, or a YAML file
    whose top level says ``kind: robot`` (an unreadable file is not: its loader says why)."""
    if isinstance(source, Robot):
        return True
    if isinstance(source, str) and source in _SHIPPED:
        return True
    if not isinstance(source, (str, Path)) or not Path(source).is_file():
        return False
    try:
        text, src = read_text(source, "")
        return is_robot_description(parse_yaml(text, src))
    except DescriptionError:
        return False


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
    if "deviations" in d:       # issue 21: identified kinematics (models/robot_deviations.py)
        from drillrivet.models.robot_deviations import with_deviations
        robot = with_deviations(robot, d["deviations"], source=src)
    return robot


_SHIPPED = {"irb6640": "irb6640_robot.yaml", "kr_quantec": "kr_quantec_robot.yaml", "ur5": "ur5_robot.yaml"}


def shipped_robots() -> dict[str, str]:
    """Short name -> file name of the robots shipped in ``models/data``."""
    return dict(_SHIPPED)


def load_robot(source: Path | str | Robot | None = None) -> Robot:
    """A shipped robot's name ('irb6640', 'kr_quantec', 'ur5'), a robot YAML path, or a Robot
    (returned as is). ``None``: the IRB 6640."""
    if isinstance(source, Robot):
        return source
    if source is None:
        source = "irb6640"
    if isinstance(source, str) and source in _SHIPPED:
        text, src = read_text(None, _SHIPPED[source])
    elif isinstance(source, (str, Path)):
        text, src = read_text(source, "")
    else:
        from drillrivet.foundation.errors import ArgumentError
        raise ArgumentError("robot", f"expected a Robot, a description file or a shipped robot's "
                                     f"name, got {type(source).__name__}")
    d = parse_yaml(text, src)
    if isinstance(d, Mapping) and "urdf" in d:
        base_dir = Path(source).parent if isinstance(source, (str, Path)) and source not in _SHIPPED else Path(".")
        return robot_from_urdf_description(d, src, base_dir)
    return robot_from_dict(d, src)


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
    if "deviations" in d:       # issue 21: identified kinematics (models/robot_deviations.py)
        from drillrivet.models.robot_deviations import with_deviations
        robot = with_deviations(robot, d["deviations"], source=src)
    return robot


def _data(name: str):
    return data_file(name)
