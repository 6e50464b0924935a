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

Reading: :mod:`drillrivet.models.robot_yaml` (the YAML, PoE or DH/MDH tables),
:mod:`drillrivet.models.robot_urdf` (a URDF and a task YAML), then
:mod:`drillrivet.models.robot_nominal` (axes within a stated tolerance of a derivable class:
the nominal class, the rest as identified deviations).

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
from drillrivet.models.fields import data_file, parse_yaml, read_text

__all__ = ["Robot", "load_robot", "robot_from_dict", "robot_from_urdf_description", "forward_pose", "shipped_robots",
           "is_robot_description", "is_robot_source", "NAME_RE", "AXIS_SNAP"]

#: a robot's and a joint's name
NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*\Z")
JOINT_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
#: axis components (and converted offsets) within this of an integer are made exact
AXIS_SNAP = 1e-12
#: tolerance on the perpendicularity of a tool's axis and roll reference
PERP_TOL = 1e-9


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
    """Validate a parsed robot description (a mapping as in the YAML file) into a :class:`Robot`
    (:func:`drillrivet.models.robot_yaml.robot_from_dict`)."""
    from drillrivet.models.robot_yaml import robot_from_dict as read

    return read(d, source)


def robot_from_urdf_description(d: Any, source: str | None, base_dir: Path) -> Robot:
    """A robot from a task YAML naming a URDF
    (:func:`drillrivet.models.robot_urdf.robot_from_urdf_description`)."""
    from drillrivet.models.robot_urdf import robot_from_urdf_description as read

    return read(d, source, base_dir)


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


def _data(name: str):
    return data_file(name)
