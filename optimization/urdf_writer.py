"""The URDF text of a machine, written by code from its description (see ``optimization.plant``).

No geometric number is typed here: joint origins come from the description's points, joint
axes and limits from its joints; the visual geometry is sized from the description's own
distances so that the plant can be drawn. Everything written is SI (metres, radians).

Tree. Each chain (the tool chain, the opposed tool's chain, the work chain) is walked from the
world; a joint shared by two chains (seed 000's X) is one joint. The link after a revolute
joint has its frame on the joint's axis point; the link after a prismatic joint has its frame
where the next revolute joint's point is (or the chain's end point), so every link frame is
world-aligned at the zero pose, like the product-of-exponentials model of the description.
Fixed frames mark the ends: ``tool`` at the tool point with its z axis along the tool axis,
``opposed_tool`` likewise for the opposed tool, ``work`` at the work origin (world-aligned at
the zero pose).

The closed-chain work link (``bracket="pogo"``) is described in ``optimization.pogo``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RotationMatrix

from drillrivet.foundation.errors import DescriptionError
from drillrivet.optimization.pogo import ball_heads, column_slide_axis, pogo_master, require_supports
from drillrivet.optimization.spec import KinematicSpec, spec_of

__all__ = ["M_PER_MM", "BRACKETS", "TOOL", "OPPOSED", "WORK", "urdf_text", "default_machine",
           "drawn_lengths", "rpy_z_to"]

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
        require_supports(spec)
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
        slide = column_slide_axis(spec, ball0)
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

