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

The URDF text is written by ``optimization.urdf_writer`` (its tree of link frames), the
closed chain of support columns (``bracket="pogo"``) is described in ``optimization.pogo``.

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

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.systems.framework import DiagramBuilder

from drillrivet.foundation.errors import DescriptionError, InputFileError
from drillrivet.optimization.pogo import ball_heads, column_slide_axis
from drillrivet.optimization.spec import KinematicSpec, spec_of
from drillrivet.optimization.urdf_writer import (BRACKET_THICKNESS, BRACKETS, CARRIAGE_FRACTION,
                                                 EFFECTOR_RADIUS, M_PER_MM, MARKER_RADIUS, OPPOSED,
                                                 RGBA, TABLE_FRACTION, TOOL, WORK, default_machine,
                                                 drawn_lengths, rpy_z_to, urdf_text)

__all__ = ["MachinePlant", "build_plant"]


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
            slide = column_slide_axis(s, ball0)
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
    from drillrivet.io.strict import read_bytes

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
