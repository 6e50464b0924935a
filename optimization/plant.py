"""The machine as a Drake ``MultibodyPlant``, generated from any machine description.

Two sources of the plant:

* a description of joints and chains (:class:`~drillrivet.optimization.spec.KinematicSpec`):
  the URDF text is written by code and parsed with ``Parser(plant).AddModelsFromString(text,
  "urdf")``; no geometric number is typed here. Joint origins come from the description's
  points, joint axes and limits from its joints; the visual geometry is sized from the
  description's own distances so that the plant can be drawn;
* a URDF description (``urdf: FILE``): Drake's own ``Parser`` reads the file, the description's
  limits are set on its joints, and fixed frames mark the tool (on the tool link) and the work
  frame (on the work link).

Units. Every function of this module that takes or returns machine values speaks mm and
radians (``values`` dicts; :meth:`MachinePlant.world_points` returns mm). Inside the plant (URDF
text, Drake positions vector ``q``) everything is SI: metres and radians. Prismatic joint values
are multiplied by ``M_PER_MM`` on the way in and divided on the way out.

Tree. Each chain (the tool chain, the opposed tool's chain, the work chain) is walked from the
world; a joint shared by two chains (seed 000's X) is one joint. The link after a revolute
joint has its frame on the joint's axis point; the link after a prismatic joint has its frame
where the next revolute joint's point is (or the chain's end point), so every link frame is
world-aligned at the zero pose, like the product-of-exponentials model of the description.
Fixed frames mark the ends: ``tool`` at the tool point with its z axis along the tool axis,
``opposed_tool`` likewise for the opposed tool, ``work`` at the work origin (world-aligned at
the zero pose).

Work link, two ways (``bracket=``):

``"serial"``
    The work chain's joints as they are (seed 000: Z prismatic, then B revolute about the B axis
    through its point O_w). Column heights, if any, follow by forward kinematics of the ball
    points.

``"pogo"`` (a description with ``supports``)
    The closed chain of the support columns holding the work link. Column ``Zi`` is a prismatic
    joint along the lift axis standing under its ball point ``work_origin + at_i`` (zero pose);
    its value is the column height, the displacement of the ball point along the lift axis. The
    work link is carried by the *master* column, the first one whose ball point lies on the
    tilt axis line, through a passive revolute joint about the tilt axis at its ball point
    (named after the tilt joint). Every other column holds the work link through a ball joint,
    a Drake ball constraint between the column head and the point ``at_i``
    (``<drake:ball_constraint>``), which ``InverseKinematics`` imposes itself.

    Why some columns slide: a column whose ball point is off the tilt axis cannot follow the
    work link along the lift axis alone, because that point moves sideways when it tilts (a
    point at distance ``l`` from the axis moves by ``l (1 - cos B)`` across; 0.148 mm at seed
    000's Table 1). Such a column gets a passive, unlimited slide along ``tilt axis x lift
    axis`` between the ram and the ball head. The closed chain then has exactly the motions of
    the serial work chain.

    Why a hinge at the master column and not a free work link on four ball joints: that variant
    (12 ball rows) was built and measured; its loop rows become tangent-degenerate at every
    consistent configuration: from perturbed or zero-pose guesses SNOPT solved only 14 to 42 of
    100 whole-machine targets. With the hinge the rows left redundant are identically zero, not
    degenerate, and SNOPT solves every target (``drillrivet crosscheck``, case ``pogo``).

Example
-------
>>> mp = build_plant(bracket="serial")
>>> mp.joint_names
('X', 'Y2', 'A2', 'Y1', 'Z5', 'A1', 'Z', 'B')
>>> pts = mp.world_points(mp.positions({}))
>>> [round(float(v), 3) for v in pts["tool"]]
[-600.35, 637.486, 1838.823]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping
from xml.sax.saxutils import quoteattr

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.systems.framework import DiagramBuilder

from drillrivet.errors import DescriptionError, InputFileError
from drillrivet.optimization.spec import KinematicSpec, spec_of

__all__ = ["M_PER_MM", "BRACKETS", "TOOL", "OPPOSED", "WORK", "MachinePlant", "build_plant",
           "urdf_text", "pogo_master", "ball_heads", "default_machine", "drawn_lengths"]

#: metres per millimetre: Drake works in SI, the description in mm
M_PER_MM = 1e-3
BRACKETS = ("serial", "pogo")
MODEL_NAME = "drillrivet_machine"

#: names of the fixed frames at the chain ends
TOOL = "tool"
OPPOSED = "opposed_tool"
WORK = "work"

# Drawing proportions (dimensionless fractions of the description's distances; they only size
# the visual geometry and the nominal inertias, never the kinematics).
CARRIAGE_FRACTION = 0.25      # carriage box side, of the shortest effector
EFFECTOR_RADIUS = 0.12        # effector cylinder radius, of its length
MARKER_RADIUS = 0.03          # tool point sphere radius, of the shortest effector
BRACKET_THICKNESS = 0.05      # work plate thickness, of its shorter side
BRACKET_MARGIN = 0.1          # plate overhang past the column rectangle, of its shorter side
COLUMN_RADIUS = 0.03          # support column radius, of the plate's shorter side
SPREAD_FRACTION = 0.25        # effector length, of the spread of the points, if it has none
TABLE_FRACTION = 1.0          # side of a plain work table, of the effector length
NOMINAL_MASS_KG = 1.0         # kinematics only: every moving link gets this nominal mass
#: distance (mm) below which a column's ball point counts as on the tilt axis line
ON_AXIS_TOL_MM = 1e-9
#: the colours a viewer sees: main tool, opposed tool, work plate, carriages, columns, markers
RGBA = {"tool": "0.2 0.4 0.8 1", "opposed": "0.8 0.4 0.2 1", "work": "0.3 0.7 0.3 0.6",
        "carriage": "0.5 0.5 0.5 1", "column": "0.4 0.4 0.4 1", "marker": "0.9 0.1 0.1 1",
        "ball": "0.2 0.2 0.2 1"}


def default_machine():
    """Seed 000's machine, the embedded default (owned by ``drillrivet.models``)."""
    from drillrivet.models.machine import default_machine as models_default

    return models_default()


def _f(v: float) -> str:
    return repr(float(v))


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def rpy_z_to(axis) -> np.ndarray:
    """Roll-pitch-yaw of a rotation taking the z axis to ``axis``.

    >>> [round(float(a), 6) for a in rpy_z_to([1, 0, 0])]
    [0.0, 1.570796, 0.0]
    """
    z = np.array([0.0, 0.0, 1.0])
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    v = np.cross(z, a)
    s, c = float(np.linalg.norm(v)), float(z @ a)
    if s < 1e-15:
        R = RotationMatrix() if c > 0 else RotationMatrix.MakeXRotation(math.pi)
    else:
        R = RotationMatrix(AngleAxis(math.atan2(s, c), v / s))
    return R.ToRollPitchYaw().vector()




def _inertial_box(size_m) -> str:
    a, b, c = (max(float(x), 1e-6) for x in size_m)
    m = NOMINAL_MASS_KG
    return (f'<inertial><mass value="{_f(m)}"/><inertia ixx="{_f(m * (b*b + c*c) / 12)}" ixy="0" '
            f'ixz="0" iyy="{_f(m * (a*a + c*c) / 12)}" iyz="0" izz="{_f(m * (a*a + b*b) / 12)}"/>'
            f'</inertial>')


def _visual(geometry: str, xyz_m=(0, 0, 0), rpy=(0, 0, 0), rgba="0.6 0.6 0.6 1") -> str:
    return (f'<visual><origin xyz="{_vec(xyz_m)}" rpy="{_vec(rpy)}"/><geometry>{geometry}'
            f'</geometry><material><color rgba="{rgba}"/></material></visual>')


def _box(size_m) -> str:
    return f'<box size="{_vec(size_m)}"/>'


def _cylinder(radius_m, length_m) -> str:
    return f'<cylinder radius="{_f(radius_m)}" length="{_f(length_m)}"/>'


def _sphere(radius_m) -> str:
    return f'<sphere radius="{_f(radius_m)}"/>'


@dataclass(frozen=True)
class _Layout:
    """Where each link frame sits (world, zero pose, mm) and who its parent is."""

    position: dict[str, np.ndarray]     # joint name -> frame position of its child link
    parent: dict[str, str | None]        # joint name -> parent joint (None: world)
    last: dict[str, str | None]          # chain role -> its last joint (None: empty chain)


def _chains(spec: KinematicSpec, bracket: str) -> dict[str, tuple[tuple[str, ...], np.ndarray]]:
    """Chain role -> (joints, end point): tool, opposed (if any), work (serial bracket only)."""
    out = {"tool": (spec.tool_chain, spec.tool_point)}
    if spec.opposed is not None:
        out["opposed"] = (spec.opposed.chain, spec.opposed.point)
    if bracket == "serial":
        out["work"] = (spec.work_chain, spec.work_origin)
    return out


def _layout(spec: KinematicSpec, bracket: str) -> _Layout:
    position: dict[str, np.ndarray] = {}
    parent: dict[str, str | None] = {}
    last: dict[str, str | None] = {}
    for role, (seq, end) in _chains(spec, bracket).items():
        last[role] = seq[-1] if seq else None
        for i, j in enumerate(seq):
            par = seq[i - 1] if i else None
            if j not in spec.joints:
                raise DescriptionError(f"{role}_chain", f"unknown joint {j!r}", spec.source)
            if j in parent:
                if parent[j] != par:
                    raise DescriptionError(
                        f"{role}_chain", f"joint {j!r} follows {parent[j]!r} in one chain and "
                        f"{par!r} in another: the chains do not form a tree", spec.source)
                continue
            parent[j] = par
            nxt = next((k for k in seq[i:] if spec.joints[k].revolute), None)
            position[j] = spec.joints[nxt].point if nxt else np.asarray(end, float)
    return _Layout(position, parent, last)


def _link(j: str | None) -> str:
    return "world" if j is None else f"link_{j}"


def _effector_lengths(spec: KinematicSpec, lay: _Layout) -> dict[str, float]:
    """Length (mm) of each effector: from its link frame to its tool point."""
    out = {}
    for role, (seq, end) in _chains(spec, "serial").items():
        if role == "work":
            continue
        j = lay.last.get(role)
        p = lay.position[j] if j is not None else np.zeros(3)
        out[role] = float(np.linalg.norm(np.asarray(end) - p)) if j is not None else 0.0
    return out


def _spread(spec: KinematicSpec) -> float:
    pts = [j.point for j in spec.joints.values() if j.point is not None]
    pts += [p for p in (spec.tool_point, spec.work_origin) if p is not None]
    pts = np.array(pts)
    return float(np.max(np.linalg.norm(pts[:, None] - pts[None], axis=-1))) if len(pts) > 1 else 0.0


def _sizes(spec: KinematicSpec, lay: _Layout) -> tuple[dict[str, float], float]:
    """Drawn effector lengths (mm; a fallback where the link frame is at the tool point) and the
    carriage size (mm)."""
    eff = _effector_lengths(spec, lay)
    fallback = SPREAD_FRACTION * _spread(spec) or 500.0
    drawn = {k: (v if v > 1e-6 else fallback) for k, v in eff.items()}
    return drawn, CARRIAGE_FRACTION * min(drawn.values())


def drawn_lengths(machine) -> dict[str, float]:
    """Drawn length (mm) of each effector ('tool', 'opposed'): from its link frame to its tool
    point, or a fraction of the spread of the description's points where that is 0 (a
    generated plant; a URDF description: the spread of the joint points)."""
    spec = spec_of(machine)
    if spec.urdf is not None:
        return {"tool": SPREAD_FRACTION * _spread(spec) or 500.0}
    return _sizes(spec, _layout(spec, "serial"))[0]


def _column_slide_axis(spec: KinematicSpec, at_world: np.ndarray) -> np.ndarray | None:
    """Slide direction of a column whose ball point is off the tilt axis line, else None."""
    sup = spec.supports
    jb = spec.joints[sup.tilt]
    rel = at_world - jb.point
    dist = np.linalg.norm(rel - (rel @ jb.axis) * jb.axis)
    if dist <= ON_AXIS_TOL_MM:
        return None
    s = np.cross(jb.axis, sup.direction)
    n = np.linalg.norm(s)
    if n < 1e-12:
        raise DescriptionError(f"joints.{sup.tilt}", f"the {sup.tilt} axis is parallel to the "
                               "support direction: no column slide direction", spec.source)
    return s / n


def _require_supports(spec: KinematicSpec) -> None:
    sup = spec.supports
    if sup is None or not sup.columns:
        raise DescriptionError("supports", "the closed-chain (pogo) plant needs support columns; "
                               "this machine has none", spec.source)
    if sup.lift is None or sup.tilt is None or tuple(spec.work_chain) != (sup.lift, sup.tilt):
        raise DescriptionError("work_chain", f"the closed-chain plant models support columns under a "
                               f"work chain of one prismatic (lift) then one revolute (tilt) joint, "
                               f"got {list(spec.work_chain)}", spec.source)
    if np.linalg.norm(np.cross(spec.joints[sup.lift].axis, sup.direction)) > 1e-12:
        raise DescriptionError("supports.direction", f"the closed-chain plant needs the columns "
                               f"along the {sup.lift} axis", spec.source)


def pogo_master(machine) -> str:
    """The support column that carries the work link's hinge: the first one on the tilt axis."""
    spec = spec_of(machine)
    _require_supports(spec)
    master = next((n for n, c in spec.supports.columns.items()
                   if _column_slide_axis(spec, spec.work_origin + c.at) is None), None)
    if master is None:
        raise DescriptionError("supports", f"the POGO model needs a column whose ball point lies "
                               f"on the {spec.supports.tilt} axis (it carries the hinge); the B axis "
                               "line has none", spec.source)
    return master


def ball_heads(machine) -> dict[str, str]:
    """POGO: column -> name of the body whose origin is ball-constrained to the work link."""
    spec = spec_of(machine)
    master = pogo_master(spec)
    out = {}
    for name, col in spec.supports.columns.items():
        if name == master:
            continue
        slide = _column_slide_axis(spec, spec.work_origin + col.at)
        out[name] = f"{name}_head" if slide is not None else f"{name}_ram"
    return out


def _joint_xml(name, jtype, parent, child, origin_m, axis, limits_si=None) -> str:
    lim = ""
    if limits_si is not None:
        lim = (f'<limit lower="{_f(limits_si[0])}" upper="{_f(limits_si[1])}" effort="0" '
               f'velocity="0"/>')
    return (f'  <joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_vec(origin_m)}" rpy="0 0 0"/><axis xyz="{_vec(axis)}"/>{lim}</joint>')


def urdf_text(machine=None, bracket: str = "serial") -> str:
    """The URDF text of the whole machine (SI units), written from the description."""
    spec = spec_of(machine if machine is not None else default_machine())
    if bracket not in BRACKETS:
        raise DescriptionError("bracket", f"expected one of {BRACKETS}, got {bracket!r}")
    if spec.urdf is not None:
        raise DescriptionError("urdf", "a URDF description is parsed as it is; no URDF text is "
                               "generated for it", spec.source)
    if bracket == "pogo":
        _require_supports(spec)
    mm = M_PER_MM
    lay = _layout(spec, bracket)
    drawn, carriage_mm = _sizes(spec, lay)
    carriage = [carriage_mm * mm] * 3
    out = ['<?xml version="1.0"?>',
           f'<robot name={quoteattr(MODEL_NAME)} xmlns:drake="http://drake.mit.edu">']
    tools = {"tool": (spec.tool_point, spec.tool_axis)}
    if spec.opposed is not None:
        tools["opposed"] = (spec.opposed.point, spec.opposed.axis)
    last_of = {j: role for role, j in lay.last.items() if j is not None}
    work_joints = set(spec.work_chain)
    supported = spec.supports is not None and spec.supports.columns

    for j, par in lay.parent.items():
        jt = spec.joints[j]
        visuals = ""
        size = carriage
        role = last_of.get(j)
        if role in tools:
            point, axis = tools[role]
            L = drawn[role] * mm
            offset = (np.asarray(point) - lay.position[j]) * mm
            # the effector between its link frame and the tool point; where they coincide, a
            # spindle behind the tool point (the format's tool axis points into the spindle)
            centre = offset / 2 if np.linalg.norm(offset) > 0 else np.asarray(axis) * L / 2
            visuals = _visual(_cylinder(EFFECTOR_RADIUS * L, L), centre, rpy_z_to(axis), RGBA[role])
            size = [2 * EFFECTOR_RADIUS * L] * 2 + [L]
        elif not (j in work_joints and supported) and role != "work":
            visuals = _visual(_box(carriage), rgba=RGBA["carriage"])
        out.append(f'  <link name="{_link(j)}">{_inertial_box(size)}{visuals}</link>')
        p_par = lay.position[par] if par else np.zeros(3)
        scale = 1.0 if jt.revolute else mm
        out.append(_joint_xml(j, jt.type, _link(par), _link(j), (lay.position[j] - p_par) * mm,
                              jt.axis, (jt.limits[0] * scale, jt.limits[1] * scale)))

    marker = _visual(_sphere(MARKER_RADIUS * min(drawn.values()) * mm), rgba=RGBA["marker"])
    for role, fname in (("tool", TOOL), ("opposed", OPPOSED)):
        if role not in tools:
            continue
        point, axis = tools[role]
        j = lay.last[role]
        p_par = lay.position[j] if j is not None else np.zeros(3)
        out.append(f'  <link name="{fname}">{marker}</link>')
        out.append(f'  <joint name="{fname}_weld" type="fixed"><parent link="{_link(j)}"/>'
                   f'<child link="{fname}"/><origin xyz="{_vec((np.asarray(point) - p_par) * mm)}" '
                   f'rpy="{_vec(rpy_z_to(axis))}"/></joint>')

    # the work plate: covers the support columns, else a square table under the work origin
    if supported:
        at = np.array([c.at for c in spec.supports.columns.values()]) * mm
        lo_at, hi_at = at.min(axis=0), at.max(axis=0)
        ext = hi_at - lo_at
        short = float(min(v for v in ext[:2] if v > 0)) if np.any(ext[:2] > 0) else drawn["tool"] * mm
        margin = BRACKET_MARGIN * short
        thick = BRACKET_THICKNESS * short
        plate = [ext[0] + 2 * margin, ext[1] + 2 * margin, thick]
        plate_c = np.array([(hi_at[0] + lo_at[0]) / 2, (hi_at[1] + lo_at[1]) / 2, -thick / 2])
    else:
        side = TABLE_FRACTION * drawn["tool"] * mm
        short = side
        thick = BRACKET_THICKNESS * side
        plate = [side, side, thick]
        plate_c = np.array([0.0, 0.0, -thick / 2])

    def plate_vis_at(offset):
        return _visual(_box(plate), plate_c + offset, rgba=RGBA["work"])

    inertial = _inertial_box(plate)
    if bracket == "serial":
        j = lay.last["work"]
        p_par = lay.position[j] if j is not None else np.zeros(3)
        out.append(f'  <link name="{WORK}">{inertial}{plate_vis_at(np.zeros(3))}</link>')
        out.append(f'  <joint name="{WORK}_weld" type="fixed"><parent link="{_link(j)}"/>'
                   f'<child link="{WORK}"/><origin xyz="{_vec((spec.work_origin - p_par) * mm)}" '
                   f'rpy="0 0 0"/></joint>')
    else:
        out.extend(_pogo_xml(spec, plate_vis_at, inertial, short))
    out.append("</robot>")
    return "\n".join(out) + "\n"


def _pogo_xml(spec: KinematicSpec, plate_vis_at, inertial: str, short_m: float) -> list[str]:
    mm = M_PER_MM
    sup = spec.supports
    jb = spec.joints[sup.tilt]
    up = sup.direction
    r_col = COLUMN_RADIUS * short_m
    master = pogo_master(spec)
    heads = ball_heads(spec)
    out, balls = [], []
    for name, col in sup.columns.items():
        ball0 = spec.work_origin + col.at
        lo, hi = col.limits
        travel = (hi - lo) * mm
        ram_vis = _visual(_cylinder(r_col, travel), -up * travel / 2, rpy_z_to(up), RGBA["column"])
        out.append(f'  <link name="{name}_ram">{_inertial_box([2 * r_col, 2 * r_col, travel])}'
                   f'{ram_vis}</link>')
        out.append(_joint_xml(name, "prismatic", "world", f"{name}_ram", ball0 * mm, up,
                              (lo * mm, hi * mm)))
        if name == master:
            # the hinge about the tilt axis through the master column's ball point
            out.append(f'  <link name="{_link(sup.tilt)}">{inertial}{plate_vis_at(-col.at * mm)}</link>')
            out.append(_joint_xml(sup.tilt, "revolute", f"{name}_ram", _link(sup.tilt), np.zeros(3),
                                  jb.axis, jb.limits))
            out.append(f'  <link name="{WORK}"/>')
            out.append(f'  <joint name="{WORK}_weld" type="fixed"><parent link="{_link(sup.tilt)}"/>'
                       f'<child link="{WORK}"/><origin xyz="{_vec(-col.at * mm)}" rpy="0 0 0"/>'
                       f'</joint>')
            continue
        head = heads[name]
        slide = _column_slide_axis(spec, ball0)
        if slide is not None:
            out.append(f'  <link name="{head}">{_inertial_box([r_col] * 3)}'
                       f'{_visual(_sphere(r_col), rgba=RGBA["ball"])}</link>')
            out.append(_joint_xml(f"{name}_slide", "prismatic", f"{name}_ram", head, np.zeros(3),
                                  slide))
        balls.append(
            f'  <drake:ball_constraint><drake:ball_constraint_body_A name="{head}"/>'
            f'<drake:ball_constraint_body_B name="{WORK}"/>'
            f'<drake:ball_constraint_p_AP value="0 0 0"/>'
            f'<drake:ball_constraint_p_BQ value="{_vec(col.at * mm)}"/></drake:ball_constraint>')
    return out + balls


def _any_perpendicular(a) -> np.ndarray:
    a = np.asarray(a, float)
    e = np.eye(3)[int(np.argmin(np.abs(a)))]
    u = np.cross(a, e)
    return u / np.linalg.norm(u)


@dataclass
class MachinePlant:
    """A finalized plant of the machine and the maps between machine values and Drake's ``q``.

    Machine values are mm and radians, keyed by joint name (the description's joints; POGO: the
    columns and the passive slides ``Zi_slide``). ``q`` is Drake's positions vector (SI).
    """

    spec: KinematicSpec
    bracket: str
    text: str
    plant: MultibodyPlant
    diagram: object = None
    scene_graph: object = None
    machine: object = None
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        p = self.plant
        joints = [p.get_joint(i) for i in p.GetJointIndices() if p.get_joint(i).num_positions() == 1]
        self.joint_names = tuple(j.name() for j in joints)
        self._start = {j.name(): j.position_start() for j in joints}
        self._scale = {j.name(): M_PER_MM if j.type_name() == "prismatic" else 1.0 for j in joints}
        self.revolute = tuple(j.name() for j in joints if j.type_name() != "prismatic")
        self.ball_heads = ball_heads(self.spec) if self.bracket == "pogo" else {}
        self._context = p.CreateDefaultContext()

    # -- frames -----------------------------------------------------------------------------
    def frame(self, name: str):
        return self.plant.GetFrameByName(name)

    @property
    def has_opposed(self) -> bool:
        return self.spec.opposed is not None

    @property
    def num_positions(self) -> int:
        return self.plant.num_positions()

    def start(self, joint: str) -> int:
        """Index of a joint in Drake's q."""
        return self._start[joint]

    # -- values <-> q -----------------------------------------------------------------------
    def work_pose(self, values: Mapping[str, float]) -> RigidTransform:
        """World pose (SI) of the work frame for work-chain joint values (mm, rad; missing 0).

        Product of exponentials of the work chain applied to the work origin (a generated
        plant's work frame is world-aligned at the zero pose).
        """
        s = self.spec
        R = np.eye(3)
        p = np.zeros(3)
        for name in s.work_chain:
            j, v = s.joints[name], float(values.get(name, 0.0))
            if j.revolute:
                Rj = RotationMatrix(AngleAxis(v, j.axis)).matrix()
                tj = j.point - Rj @ j.point
            else:
                Rj, tj = np.eye(3), v * j.axis
            p = p + R @ tj
            R = R @ Rj
        return RigidTransform(RotationMatrix(R), (p + R @ s.work_origin) * M_PER_MM)

    def column_values_for(self, values: Mapping[str, float]) -> dict[str, float]:
        """Column heights Zi and slides Zi_slide (mm) that hold the work link at ``values``."""
        s = self.spec
        X = self.work_pose(values)
        lift = s.supports.direction
        out = {}
        for name, col in s.supports.columns.items():
            ball0 = s.work_origin + col.at
            d = (X.multiply(col.at * M_PER_MM) / M_PER_MM) - ball0
            out[name] = float(d @ lift)
            slide = _column_slide_axis(s, ball0)
            if slide is not None:
                out[f"{name}_slide"] = float(d @ slide)
        return out

    def positions(self, values: Mapping[str, float]) -> np.ndarray:
        """Drake ``q`` (SI) from machine values (mm, rad); missing joints are 0.

        POGO: the work link is placed from the lift and tilt values if given (default 0), and
        columns not given are set to the heights and slides that hold it there.
        """
        q = np.zeros(self.num_positions)
        vals = dict(values)
        if self.bracket == "pogo":
            lift = self.spec.supports.lift
            for k, v in self.column_values_for(vals).items():
                vals.setdefault(k, v)
            vals.pop(lift, None)
        for name, v in vals.items():
            if name not in self._start:
                raise DescriptionError(name, f"no such joint in the {self.bracket} plant "
                                       f"(joints: {', '.join(self.joint_names)})")
            q[self._start[name]] = float(v) * self._scale[name]
        return q

    def values(self, q: np.ndarray) -> dict[str, float]:
        """Machine values (mm, rad) from Drake ``q``; POGO also gives the lift and tilt values."""
        out = {n: float(q[self._start[n]]) / self._scale[n] for n in self.joint_names}
        if self.bracket == "pogo":
            lift, tilt = self.work_values(q)
            out[self.spec.supports.lift], out[self.spec.supports.tilt] = lift, tilt
        return out

    def work_values(self, q: np.ndarray) -> tuple[float, float]:
        """POGO: the work link's (lift mm, tilt rad) from its world pose."""
        s = self.spec
        X = self.work_world(q)
        R = X.rotation().matrix()
        jb, jz = s.joints[s.supports.tilt], s.joints[s.supports.lift]
        u = _any_perpendicular(jb.axis)
        B = math.atan2(float(jb.axis @ np.cross(u, R @ u)), float(u @ R @ u))
        Rb = RotationMatrix(AngleAxis(B, jb.axis)).matrix()
        p0 = jb.point + Rb @ (s.work_origin - jb.point)
        Z = float((X.translation() / M_PER_MM - p0) @ jz.axis)
        return Z, B

    # -- forward kinematics -----------------------------------------------------------------
    def _set(self, q):
        self.plant.SetPositions(self._context, np.asarray(q, float))

    def work_world(self, q) -> RigidTransform:
        """World pose of the work frame (SI)."""
        self._set(q)
        return self.frame(WORK).CalcPoseInWorld(self._context)

    def world_points(self, q, work_point_mm=None) -> dict[str, np.ndarray]:
        """World coordinates (mm) of the tool point and, if any, the opposed tool point, their
        world axes (``tool_axis``, ``opposed_tool_axis``) and (if given) a work-frame point
        (``work_point``, mm), at Drake positions ``q``."""
        self._set(q)
        c, W = self._context, self.plant.world_frame()
        out = {}
        for fname in (TOOL, OPPOSED) if self.has_opposed else (TOOL,):
            X = self.frame(fname).CalcPoseInWorld(c)
            out[fname] = X.translation() / M_PER_MM
            out[f"{fname}_axis"] = X.rotation().matrix()[:, 2].copy()
        if work_point_mm is not None:
            p = self.plant.CalcPointsPositions(c, self.frame(WORK),
                                               np.asarray(work_point_mm, float).reshape(3, 1) * M_PER_MM, W)
            out["work_point"] = p[:, 0] / M_PER_MM
        return out

    def tool_in_work(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The tool point (mm) and unit tool axis in the work frame: the task's target at ``q``."""
        self._set(q)
        X = self.frame(TOOL).CalcPose(self._context, self.frame(WORK))
        return X.translation() / M_PER_MM, X.rotation().matrix()[:, 2].copy()

    def column_heights(self, q) -> dict[str, float]:
        """Support column heights (mm): the displacement of each ball point along the lift axis,
        by forward kinematics of the work link (either bracket model); {} without supports."""
        s = self.spec
        if s.supports is None:
            return {}
        X = self.work_world(q)
        lift = s.supports.direction
        out = {}
        for name, col in s.supports.columns.items():
            ball0 = s.work_origin + col.at
            ball = X.multiply(col.at * M_PER_MM) / M_PER_MM
            out[name] = float((ball - ball0) @ lift)
        return out


def _parse_urdf(spec: KinematicSpec, plant: MultibodyPlant) -> str:
    from drillrivet.strict import read_bytes

    path = Path(spec.urdf)
    try:
        text = read_bytes(path).decode("utf-8", errors="replace")    # kept with the plant
    except InputFileError as exc:
        raise DescriptionError("urdf", f"{path}: {exc.reason}", spec.source) from None
    try:
        (model,) = Parser(plant).AddModels(str(path))
    except (RuntimeError, ValueError) as exc:      # Drake refuses the file: name it, one line
        why = " ".join(str(exc).split())
        raise DescriptionError("urdf", f"Drake cannot parse {path}: {why[:300]}", spec.source) from None
    # the URDF's root link is the machine base: weld it to the world (else Drake floats it)
    roots = [b for b in plant.GetBodyIndices(model)
             if not any(plant.get_joint(j).child_body().index() == b for j in plant.GetJointIndices(model))]
    if len(roots) != 1:
        raise DescriptionError("urdf", f"{path} has {len(roots)} root links, expected one", spec.source)
    plant.WeldFrames(plant.world_frame(), plant.get_body(roots[0]).body_frame())
    missing = [j for j in spec.joints if not plant.HasJointNamed(j)]
    if missing:
        raise DescriptionError("urdf", f"joints {missing} are not in {path}", spec.source)
    for name, j in spec.joints.items():          # the description's limits (e.g. widened)
        scale = 1.0 if j.revolute else M_PER_MM
        plant.GetJointByName(name).set_position_limits([j.limits[0] * scale], [j.limits[1] * scale])
    if spec.opposed is not None:
        raise DescriptionError("opposed_tool", "an opposed tool is not supported with a URDF "
                               "description", spec.source)
    for fname in (TOOL, WORK):
        if plant.HasFrameNamed(fname):
            raise DescriptionError("urdf", f"{path} already has a frame named {fname!r}", spec.source)
    for fname, chain, link, point, axis in ((TOOL, spec.tool_chain, spec.tool_link, spec.tool_point,
                                             spec.tool_axis),
                                            (WORK, spec.work_chain, spec.work_link, None, None)):
        if link is not None:
            if not plant.HasBodyNamed(link):
                raise DescriptionError(f"{fname}.link", f"no link {link!r} in {path}", spec.source)
            X = RigidTransform()
            if point is not None:
                X = RigidTransform(RotationMatrix(_rpy_matrix(rpy_z_to(axis))),
                                   np.asarray(point, float) * M_PER_MM)
            plant.AddFrame(FixedOffsetFrame(fname, plant.GetBodyByName(link).body_frame(), X))
            continue
        raise DescriptionError(f"{fname}.link", "the URDF task file (tool.link, work.link) could "
                               "not be read", spec.source)
    return text


def _urdf_visuals(spec: KinematicSpec, plant: MultibodyPlant) -> None:
    """Visual geometry for a parsed URDF (kinematics only, usually without any): a spindle along
    the tool axis behind the tool point, a plate under the work origin, a box on every other
    moving link. Sizes from the spread of the description's points."""
    from pydrake.geometry import Box, Cylinder, Sphere

    L = drawn_lengths(spec)["tool"] * M_PER_MM
    rgba = {k: np.array([float(x) for x in v.split()]) for k, v in RGBA.items()}
    tool_f, work_f = plant.GetFrameByName(TOOL), plant.GetFrameByName(WORK)
    X_BT = tool_f.GetFixedPoseInBodyFrame()
    a = X_BT.rotation().matrix()[:, 2]
    # the spindle on the side of the tool point where its link's origin is (else behind it)
    side_sign = -1.0 if float(-X_BT.translation() @ a) < 0 else 1.0
    spindle = RigidTransform(X_BT.rotation(), X_BT.translation() + side_sign * a * L / 2)
    plant.RegisterVisualGeometry(tool_f.body(), spindle, Cylinder(EFFECTOR_RADIUS * L, L), "tool",
                                 rgba["tool"])
    plant.RegisterVisualGeometry(tool_f.body(), X_BT, Sphere(MARKER_RADIUS * L), "tool_point",
                                 rgba["marker"])
    X_BW = work_f.GetFixedPoseInBodyFrame()
    side = TABLE_FRACTION * L
    plate = RigidTransform(X_BW.rotation(), X_BW.translation() - X_BW.rotation().matrix()[:, 2]
                           * BRACKET_THICKNESS * side / 2)
    plant.RegisterVisualGeometry(work_f.body(), plate, Box(side, side, BRACKET_THICKNESS * side), "work",
                                 rgba["work"])
    done = {tool_f.body().index(), work_f.body().index()}
    c = CARRIAGE_FRACTION * L
    for name in spec.joints:
        body = plant.GetJointByName(name).child_body()
        if body.index() not in done:
            done.add(body.index())
            plant.RegisterVisualGeometry(body, RigidTransform(), Box(c, c, c), f"{name}_link",
                                         rgba["carriage"])


def _rpy_matrix(rpy) -> np.ndarray:
    from pydrake.math import RollPitchYaw

    return RollPitchYaw(rpy).ToRotationMatrix().matrix()


def build_plant(machine=None, bracket: str = "serial", scene_graph: bool = False) -> MachinePlant:
    """Parse the machine into a finalized continuous-time ``MultibodyPlant``.

    ``machine``: a description (default seed 000's). ``scene_graph=True`` builds it inside a
    diagram with a ``SceneGraph`` so that the visual geometry is registered (for drawing);
    kinematics do not need it.
    """
    machine = machine if machine is not None else default_machine()
    spec = spec_of(machine)
    if bracket not in BRACKETS:
        raise DescriptionError("bracket", f"expected one of {BRACKETS}, got {bracket!r}")
    diagram = sg = None
    if scene_graph:
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlantSceneGraph(builder, 0.0)
    else:
        plant = MultibodyPlant(0.0)
    if spec.urdf is not None:
        if bracket != "serial":
            raise DescriptionError("bracket", "a URDF description has no support columns", spec.source)
        text = _parse_urdf(spec, plant)
        if scene_graph:
            _urdf_visuals(spec, plant)
    else:
        text = urdf_text(spec, bracket)
        Parser(plant).AddModelsFromString(text, "urdf")
    plant.Finalize()
    if scene_graph:
        diagram = builder.Build()
    return MachinePlant(spec, bracket, text, plant, diagram, sg, machine)
