"""The whole machine as a Drake ``MultibodyPlant``, generated from the machine description.

The URDF text is written by code from a :class:`~drillrivet.models.machine.Machine` and parsed
with ``Parser(plant).AddModelsFromString(text, "urdf")``; no geometric number is typed here.
Joint origins come from the description's points, joint axes and limits from its joints, the
visual boxes and cylinders are sized as fractions of its lengths (``l_T1``, ``l_T2``, ``l12``,
``l23``) so that the plant can be drawn.

Units. The description and every function of this module that takes or returns machine values
speak mm and radians (``values``/``q`` dicts; :func:`MachinePlant.world_points` returns mm).
Inside the plant (URDF text, Drake positions vector ``q``) everything is SI: metres and radians.
The conversion is ``M_PER_MM`` both ways; prismatic joint values are divided by 1000 on the way
in and multiplied on the way out.

Tree. Each chain of the description (``lower: [X, Y2, A2]``, ``upper: [X, Y1, Z5, A1]``,
``bracket: [Z, B]``) is walked from the world; a joint shared by two chains (X) is one joint.
The link after a revolute joint has its frame on the joint's axis point (P_A2, P_A1, O_w); the
link after a prismatic joint has its frame where the next revolute joint's point is (or the
chain's end point), so every link frame sits on a named point and is world-aligned at the zero
pose, like the product-of-exponentials model of ``drillrivet.kinematics``. Fixed frames mark
the ends: ``bucking_bar`` at O_t and ``tool_tip`` at P_A1 + l_T1 * upper tool axis, both with
their z axis along their tool axis; ``bracket`` at O_w (the bracket frame O_w-XwYwZw).

Bracket, two ways (``bracket=``):

``"serial"``
    The virtual joints of the description, Z (prismatic) then B (revolute about the B axis
    through its point O_w). Column heights follow by forward kinematics of the ball points.

``"pogo"``
    The closed chain of the four POGO columns holding the bracket. Column ``Zi`` is a prismatic
    joint along the Z axis standing under its ball point ``O_w + at_i`` (zero pose); its value is
    the column height, the vertical displacement of the ball point, as the description defines
    it. The bracket is carried by the *master* column, the first one whose ball point lies on
    the B axis line (Z1), through a passive revolute joint about the B axis at its ball point
    (named ``B``: its value is the bracket's B). Every other column holds the bracket through a
    ball joint, a Drake ball constraint between the column head and the bracket point ``at_i``
    (``<drake:ball_constraint>`` in the URDF text), which ``InverseKinematics`` imposes itself.
    Nothing else places the bracket: its height comes from the master column, its B from the
    loop closure with the others (Z3, Z4), and Z2 = Z1 follows from the Z2 ball.

    Why some columns slide: a purely vertical column whose ball point is off the B axis cannot
    follow the bracket, because that point moves sideways when B != 0 (a point at distance
    ``l12`` from the axis moves by ``l12 (1 - cos B)`` across; 0.148 mm at Table 1's B). A column
    whose ball point lies on the B axis line (Z1, Z2) is a plain vertical column; the others
    (Z3, Z4) get a passive, unlimited slide along ``B axis x Z axis`` (x here) between the ram
    and the ball head. With this layout the closed chain has exactly the motions of the serial
    bracket (Z along the column axis, rotation B about the axis through O_w), which is what the
    description and the closed form assume (the description's bracket has no A: both columns
    on the B axis are vertical and a fixed distance apart, so they stand at equal heights).

    Why a hinge at the master column and not a free bracket on four ball joints: that variant
    (bracket as a floating body, 12 ball rows) was built and measured; its loop rows become
    tangent-degenerate at every consistent configuration (e.g. the Z1-Z2 distance holds only
    to second order in Z2 - Z1): from perturbed or zero-pose guesses SNOPT solved only 14 to 42
    of 100 whole-machine targets (all 100 only when started at the answer). With the hinge the
    rows left redundant are identically zero (e.g. the Z2 ball's x and y rows), not degenerate,
    and SNOPT solves every target (``drillrivet crosscheck``, case ``pogo``).

Example
-------
>>> mp = build_plant(bracket="serial")
>>> mp.joint_names
('X', 'Y2', 'A2', 'Y1', 'Z5', 'A1', 'Z', 'B')
>>> pts = mp.world_points(mp.positions({}))
>>> [round(float(v), 3) for v in pts["bucking_bar"]]
[-600.35, 637.486, 1838.823]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping
from xml.sax.saxutils import quoteattr

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from drillrivet.errors import DescriptionError
from drillrivet.ik import default_machine
from drillrivet.models.machine import Machine

#: metres per millimetre: Drake works in SI, the description in mm
M_PER_MM = 1e-3
BRACKETS = ("serial", "pogo")
MODEL_NAME = "drillrivet_machine"

#: names of the fixed frames at the chain ends
BUCKING_BAR = "bucking_bar"
TOOL_TIP = "tool_tip"
BRACKET = "bracket"

# Drawing proportions (dimensionless fractions of the description's lengths; they only size
# the visual geometry and the nominal inertias, never the kinematics).
CARRIAGE_FRACTION = 0.25      # carriage box side, of l_T1
EFFECTOR_RADIUS = 0.12        # effector cylinder radius, of its length (l_T2 or l_T1)
MARKER_RADIUS = 0.03          # tool tip / bucking bar sphere radius, of l_T1
BRACKET_THICKNESS = 0.05      # bracket plate thickness, of l23
BRACKET_MARGIN = 0.1          # bracket plate overhang past the column rectangle, of l23
COLUMN_RADIUS = 0.03          # POGO column radius, of l23
NOMINAL_MASS_KG = 1.0         # kinematics only: every moving link gets this nominal mass
#: distance (mm) below which a column's ball point counts as on the B axis line
ON_AXIS_TOL_MM = 1e-9


def _f(v: float) -> str:
    return repr(float(v))


def _vec(v) -> str:
    return " ".join(_f(x) for x in v)


def _rpy_z_to(axis: np.ndarray) -> np.ndarray:
    """Roll-pitch-yaw of a rotation taking the z axis to ``axis`` (unit)."""
    z = np.array([0.0, 0.0, 1.0])
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    v = np.cross(z, a)
    s, c = np.linalg.norm(v), float(z @ a)
    if s < 1e-15:
        R = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = v / s
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        R = np.eye(3) + s * K + (1 - c) * (K @ K)
    return RotationMatrix(R).ToRollPitchYaw().vector()


def _inertial_box(size_m) -> str:
    a, b, c = size_m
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
    chain_end: dict[str, np.ndarray]     # chain -> end point (O_t, tool tip, O_w)


def _layout(machine: Machine, chains: tuple[str, ...]) -> _Layout:
    pts = machine.points
    chain_end = {"lower": pts["O_t"], "upper": machine.upper_tool_tip, "bracket": pts["O_w"]}
    position: dict[str, np.ndarray] = {}
    parent: dict[str, str | None] = {}
    for chain in chains:
        seq = machine.chains[chain]
        for i, j in enumerate(seq):
            par = seq[i - 1] if i else None
            if j in parent:
                if parent[j] != par:
                    raise DescriptionError(
                        f"chains.{chain}", f"joint {j!r} follows {parent[j]!r} in one chain and "
                        f"{par!r} in another: the chains do not form a tree", machine.source)
                continue
            parent[j] = par
            nxt = next((k for k in seq[i:] if machine.joints[k].revolute), None)
            position[j] = machine.joints[nxt].point if nxt else chain_end[chain]
    return _Layout(position, parent, chain_end)


def _link(j: str) -> str:
    return f"link_{j}"


def _column_slide_axis(machine: Machine, at_world: np.ndarray) -> np.ndarray | None:
    """Slide direction of a column whose ball point is off the B axis line, else None."""
    jb, jz = machine.joints["B"], machine.joints["Z"]
    rel = at_world - jb.point
    dist = np.linalg.norm(rel - (rel @ jb.axis) * jb.axis)
    if dist <= ON_AXIS_TOL_MM:
        return None
    s = np.cross(jb.axis, jz.axis)
    n = np.linalg.norm(s)
    if n < 1e-12:
        raise DescriptionError("joints.B", "the B axis is parallel to the Z axis: no column slide "
                               "direction", machine.source)
    return s / n


def pogo_master(machine: Machine) -> str:
    """The POGO column that carries the bracket's hinge: the first one on the B axis line."""
    master = next((n for n, c in machine.columns.items()
                   if _column_slide_axis(machine, machine.points["O_w"] + c.at) is None), None)
    if master is None:
        raise DescriptionError("columns", "the POGO model needs a column whose ball point lies "
                               "on the B axis (it carries the bracket's hinge)", machine.source)
    return master


def ball_heads(machine: Machine) -> dict[str, str]:
    """POGO: column -> name of the body whose origin is ball-constrained to the bracket."""
    master = pogo_master(machine)
    out = {}
    for name, col in machine.columns.items():
        if name == master:
            continue
        slide = _column_slide_axis(machine, machine.points["O_w"] + col.at)
        out[name] = f"{name}_head" if slide is not None else f"{name}_ram"
    return out


def urdf_text(machine: Machine | None = None, bracket: str = "serial") -> str:
    """The URDF text of the whole machine (SI units), written from the description."""
    machine = machine or default_machine()
    if bracket not in BRACKETS:
        raise DescriptionError("bracket", f"expected one of {BRACKETS}, got {bracket!r}")
    mm = M_PER_MM
    L = machine.lengths
    l_T1, l_T2 = L["l_T1"] * mm, L["l_T2"] * mm
    l23 = L.get("l23", L["l_T2"]) * mm
    chains = ("lower", "upper", "bracket") if bracket == "serial" else ("lower", "upper")
    lay = _layout(machine, chains)
    out = ['<?xml version="1.0"?>',
           f'<robot name={quoteattr(MODEL_NAME)} xmlns:drake="http://drake.mit.edu">']
    carriage = [CARRIAGE_FRACTION * l_T1] * 3
    last = {c: machine.chains[c][-1] for c in chains}

    for j, par in lay.parent.items():
        jt = machine.joints[j]
        visuals = ""
        size = carriage
        if j == last.get("lower"):
            axis = machine.tool_axes["lower"]
            visuals = _visual(_cylinder(EFFECTOR_RADIUS * l_T2, l_T2),
                              (machine.points["O_t"] - lay.position[j]) * mm / 2, _rpy_z_to(axis),
                              "0.2 0.4 0.8 1")
            size = [2 * EFFECTOR_RADIUS * l_T2] * 2 + [l_T2]
        elif j == last.get("upper"):
            axis = machine.tool_axes["upper"]
            visuals = _visual(_cylinder(EFFECTOR_RADIUS * l_T1, l_T1),
                              (machine.upper_tool_tip - lay.position[j]) * mm / 2, _rpy_z_to(axis),
                              "0.8 0.4 0.2 1")
            size = [2 * EFFECTOR_RADIUS * l_T1] * 2 + [l_T1]
        elif not jt.virtual:
            visuals = _visual(_box(carriage), rgba="0.5 0.5 0.5 1")
        out.append(f'  <link name="{_link(j)}">{_inertial_box(size)}{visuals}</link>')
        p_par = lay.position[par] if par else np.zeros(3)
        origin = (lay.position[j] - p_par) * mm
        lo, hi = jt.limits
        scale = 1.0 if jt.revolute else mm
        out.append(
            f'  <joint name="{j}" type="{jt.type}"><parent link="{_link(par) if par else "world"}"/>'
            f'<child link="{_link(j)}"/><origin xyz="{_vec(origin)}" rpy="0 0 0"/>'
            f'<axis xyz="{_vec(jt.axis)}"/><limit lower="{_f(lo * scale)}" upper="{_f(hi * scale)}" '
            f'effort="0" velocity="0"/></joint>')

    marker = _visual(_sphere(MARKER_RADIUS * l_T1), rgba="0.9 0.1 0.1 1")
    for name, chain, point, axis in ((BUCKING_BAR, "lower", machine.points["O_t"], machine.tool_axes["lower"]),
                                     (TOOL_TIP, "upper", machine.upper_tool_tip, machine.tool_axes["upper"])):
        j = last[chain]
        out.append(f'  <link name="{name}">{marker}</link>')
        out.append(f'  <joint name="{name}_weld" type="fixed"><parent link="{_link(j)}"/>'
                   f'<child link="{name}"/><origin xyz="{_vec((point - lay.position[j]) * mm)}" '
                   f'rpy="{_vec(_rpy_z_to(axis))}"/></joint>')

    # bracket plate: covers the column rectangle (ball points relative to O_w)
    at = np.array([c.at for c in machine.columns.values()]) * mm
    lo_at, hi_at = at.min(axis=0), at.max(axis=0)
    margin = BRACKET_MARGIN * l23
    thick = BRACKET_THICKNESS * l23
    plate = [hi_at[0] - lo_at[0] + 2 * margin, hi_at[1] - lo_at[1] + 2 * margin, thick]
    plate_c = [(hi_at[0] + lo_at[0]) / 2, (hi_at[1] + lo_at[1]) / 2, -thick / 2]
    def plate_vis_at(offset):
        return _visual(_box(plate), np.asarray(plate_c) + offset, rgba="0.3 0.7 0.3 0.6")
    plate_vis = plate_vis_at(np.zeros(3))
    balls: list[str] = []
    inertial = _inertial_box(plate)
    if bracket == "serial":
        j = last["bracket"]
        out.append(f'  <link name="{BRACKET}">{inertial}{plate_vis}</link>')
        out.append(f'  <joint name="{BRACKET}_weld" type="fixed"><parent link="{_link(j)}"/>'
                   f'<child link="{BRACKET}"/><origin xyz="{_vec((machine.points["O_w"] - lay.position[j]) * mm)}" '
                   f'rpy="0 0 0"/></joint>')
    else:
        jz, jb = machine.joints["Z"], machine.joints["B"]
        r_col = COLUMN_RADIUS * l23
        master = pogo_master(machine)
        for name, col in machine.columns.items():
            ball0 = machine.points["O_w"] + col.at
            lo, hi = col.limits
            travel = (hi - lo) * mm
            ram_vis = _visual(_cylinder(r_col, travel), -jz.axis * travel / 2, _rpy_z_to(jz.axis),
                              "0.4 0.4 0.4 1")
            out.append(f'  <link name="{name}_ram">{_inertial_box([2 * r_col, 2 * r_col, travel])}'
                       f'{ram_vis}</link>')
            out.append(
                f'  <joint name="{name}" type="prismatic"><parent link="world"/>'
                f'<child link="{name}_ram"/><origin xyz="{_vec(ball0 * mm)}" rpy="0 0 0"/>'
                f'<axis xyz="{_vec(jz.axis)}"/><limit lower="{_f(lo * mm)}" upper="{_f(hi * mm)}" '
                f'effort="0" velocity="0"/></joint>')
            if name == master:
                # the hinge about the B axis through the master column's ball point
                lo_b, hi_b = jb.limits
                out.append(f'  <link name="{_link("B")}">{inertial}{plate_vis_at(-col.at * mm)}</link>')
                out.append(
                    f'  <joint name="B" type="revolute"><parent link="{name}_ram"/>'
                    f'<child link="{_link("B")}"/><origin xyz="0 0 0" rpy="0 0 0"/>'
                    f'<axis xyz="{_vec(jb.axis)}"/><limit lower="{_f(lo_b)}" upper="{_f(hi_b)}" '
                    f'effort="0" velocity="0"/></joint>')
                out.append(f'  <link name="{BRACKET}"/>')
                out.append(f'  <joint name="{BRACKET}_weld" type="fixed"><parent link="{_link("B")}"/>'
                           f'<child link="{BRACKET}"/><origin xyz="{_vec(-col.at * mm)}" rpy="0 0 0"/>'
                           f'</joint>')
                continue
            head = ball_heads(machine)[name]
            slide = _column_slide_axis(machine, ball0)
            if slide is not None:
                out.append(f'  <link name="{head}">{_inertial_box([r_col] * 3)}'
                           f'{_visual(_sphere(r_col), rgba="0.2 0.2 0.2 1")}</link>')
                out.append(f'  <joint name="{name}_slide" type="prismatic"><parent link="{name}_ram"/>'
                           f'<child link="{head}"/><origin xyz="0 0 0" rpy="0 0 0"/>'
                           f'<axis xyz="{_vec(slide)}"/></joint>')
            balls.append(
                f'  <drake:ball_constraint><drake:ball_constraint_body_A name="{head}"/>'
                f'<drake:ball_constraint_body_B name="{BRACKET}"/>'
                f'<drake:ball_constraint_p_AP value="0 0 0"/>'
                f'<drake:ball_constraint_p_BQ value="{_vec(col.at * mm)}"/></drake:ball_constraint>')
        out.extend(balls)
    out.append("</robot>")
    return "\n".join(out) + "\n"


@dataclass
class MachinePlant:
    """A finalized plant of the machine and the maps between machine values and Drake's ``q``.

    Machine values are mm and radians, keyed by joint name (X, Y1, Y2, Z5, A1, A2; serial: Z, B;
    POGO: Z1..Z4 and the passive slides ``Zi_slide``). ``q`` is Drake's positions vector (SI).
    """

    machine: Machine
    bracket: str
    text: str
    plant: MultibodyPlant
    diagram: object = None
    scene_graph: object = None

    def __post_init__(self):
        p = self.plant
        self.joint_names = tuple(p.get_joint(i).name() for i in p.GetJointIndices()
                                 if p.get_joint(i).num_positions() == 1)
        self._start = {n: p.GetJointByName(n).position_start() for n in self.joint_names}
        self._scale = {n: 1.0 if n in self.machine.joints and self.machine.joints[n].revolute
                       else M_PER_MM for n in self.joint_names}
        self.ball_heads = ball_heads(self.machine) if self.bracket == "pogo" else {}
        self._context = p.CreateDefaultContext()

    # -- frames -----------------------------------------------------------------------------
    def frame(self, name: str):
        return self.plant.GetFrameByName(name)

    @property
    def num_positions(self) -> int:
        return self.plant.num_positions()

    # -- values <-> q -----------------------------------------------------------------------
    def bracket_pose(self, Z: float, B: float) -> RigidTransform:
        """World pose (SI) of the bracket frame for virtual joint values Z (mm), B (rad).

        Product of exponentials of the bracket chain Z then B applied to O_w (as in
        ``drillrivet.kinematics``): rotation about the B axis through its point, then
        translation along the Z axis.
        """
        m = self.machine
        jz, jb = m.joints["Z"], m.joints["B"]
        R = RotationMatrix(AngleAxis(B, jb.axis))
        p = Z * jz.axis + jb.point + R.matrix() @ (m.points["O_w"] - jb.point)
        return RigidTransform(R, p * M_PER_MM)

    def column_values_for(self, Z: float, B: float) -> dict[str, float]:
        """Column heights Zi and slides Zi_slide (mm) that hold the bracket at (Z, B)."""
        m = self.machine
        X = self.bracket_pose(Z, B)
        out = {}
        for name, col in m.columns.items():
            ball0 = m.points["O_w"] + col.at
            d = (X.multiply(col.at * M_PER_MM) / M_PER_MM) - ball0
            out[name] = float(d @ m.joints["Z"].axis)
            slide = _column_slide_axis(m, ball0)
            if slide is not None:
                out[f"{name}_slide"] = float(d @ slide)
        return out

    def positions(self, values: Mapping[str, float]) -> np.ndarray:
        """Drake ``q`` (SI) from machine values (mm, rad); missing joints are 0.

        POGO: the bracket free body is placed from ``Z`` and ``B`` if given (default 0), and
        columns not given are set to the heights and slides that hold it there.
        """
        q = np.zeros(self.num_positions)
        vals = dict(values)
        if self.bracket == "pogo":
            Z = float(vals.pop("Z", 0.0))
            for k, v in self.column_values_for(Z, float(vals.get("B", 0.0))).items():
                vals.setdefault(k, v)
        for name, v in vals.items():
            if name not in self._start:
                raise DescriptionError(name, f"no such joint in the {self.bracket} plant "
                                       f"(joints: {', '.join(self.joint_names)})")
            q[self._start[name]] = float(v) * self._scale[name]
        return q

    def values(self, q: np.ndarray) -> dict[str, float]:
        """Machine values (mm, rad) from Drake ``q``; POGO also gives the bracket's Z and B."""
        out = {n: float(q[self._start[n]]) / self._scale[n] for n in self.joint_names}
        if self.bracket == "pogo":
            Z, B = self.bracket_ZB(q)
            out["Z"], out["B"] = Z, B
        return out

    def bracket_ZB(self, q: np.ndarray) -> tuple[float, float]:
        """The bracket's (Z mm, B rad) from its world pose: B about the B axis, Z along Z."""
        m = self.machine
        X = self.bracket_world(q)
        R = X.rotation().matrix()
        jb, jz = m.joints["B"], m.joints["Z"]
        # angle of R about the B axis (R is a rotation about it when the loop closes)
        u = _any_perpendicular(jb.axis)
        B = math.atan2(float(jb.axis @ np.cross(u, R @ u)), float(u @ R @ u))
        Rb = RotationMatrix(AngleAxis(B, jb.axis)).matrix()
        p0 = jb.point + Rb @ (m.points["O_w"] - jb.point)
        Z = float((X.translation() / M_PER_MM - p0) @ jz.axis)
        return Z, B

    # -- forward kinematics -----------------------------------------------------------------
    def _set(self, q):
        self.plant.SetPositions(self._context, np.asarray(q, float))

    def bracket_world(self, q) -> RigidTransform:
        """World pose of the bracket frame (SI)."""
        self._set(q)
        return self.frame(BRACKET).CalcPoseInWorld(self._context)

    def world_points(self, q, rivet_point_mm=None) -> dict[str, np.ndarray]:
        """World coordinates (mm) of the tool tip, the bucking bar and (if given) the rivet point
        (bracket frame, mm), and the world tool axes, at Drake positions ``q``."""
        self._set(q)
        c, W = self._context, self.plant.world_frame()
        out = {}
        for key, fname in (("tool_tip", TOOL_TIP), ("bucking_bar", BUCKING_BAR)):
            X = self.frame(fname).CalcPoseInWorld(c)
            out[key] = X.translation() / M_PER_MM
            out[key.replace("tool_tip", "upper").replace("bucking_bar", "lower") + "_axis"] = \
                X.rotation().matrix()[:, 2].copy()
        if rivet_point_mm is not None:
            p = self.plant.CalcPointsPositions(c, self.frame(BRACKET),
                                               np.asarray(rivet_point_mm, float).reshape(3, 1) * M_PER_MM, W)
            out["rivet_point"] = p[:, 0] / M_PER_MM
        return out

    def column_heights(self, q) -> dict[str, float]:
        """POGO column heights (mm): the vertical displacement of each ball point on the bracket,
        by forward kinematics of the bracket (either bracket model)."""
        m = self.machine
        X = self.bracket_world(q)
        out = {}
        for name, col in m.columns.items():
            ball0 = m.points["O_w"] + col.at
            ball = X.multiply(col.at * M_PER_MM) / M_PER_MM
            out[name] = float((ball - ball0) @ m.joints["Z"].axis)
        return out


def _any_perpendicular(a) -> np.ndarray:
    a = np.asarray(a, float)
    e = np.eye(3)[int(np.argmin(np.abs(a)))]
    u = np.cross(a, e)
    return u / np.linalg.norm(u)


def build_plant(machine: Machine | None = None, bracket: str = "serial",
                scene_graph: bool = False) -> MachinePlant:
    """Parse the generated URDF into a finalized continuous-time ``MultibodyPlant``.

    ``scene_graph=True`` builds it inside a diagram with a ``SceneGraph`` so that the visual
    geometry is registered (for drawing); kinematics do not need it.
    """
    machine = machine or default_machine()
    text = urdf_text(machine, bracket)
    diagram = sg = None
    if scene_graph:
        builder = DiagramBuilder()
        plant, sg = AddMultibodyPlantSceneGraph(builder, 0.0)
    else:
        plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(text, "urdf")
    plant.Finalize()
    if scene_graph:
        diagram = builder.Build()
    return MachinePlant(machine, bracket, text, plant, diagram, sg)
