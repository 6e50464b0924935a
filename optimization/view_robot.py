"""3-D view of a six-axis robot in Drake's Meshcat: the arm at joint values (a pose or a hole
solved by the caller), the tool (TCP) frame, an optional panel of holes, as one self-contained
HTML page (``Meshcat.StaticHtml()``) with labels, a legend and a time slider
(:func:`drillrivet.optimization.view_page.annotate_html`).

The plant is written from the description alone (:func:`drillrivet.optimization.robot_plant.robot_urdf_text`,
the identified H, P of a calibrated robot included); each link is drawn from the description:

* a joint housing: a cylinder along the joint's axis through its point;
* the link: a cylinder from the joint's point to the next joint's point (the offset ``P[i]``),
  the last one to the flange;
* the end effector: a bar from the flange to the tool point, the drill along the tool axis
  ending at the tool point, and the tool frame's axes (x the roll reference red, y green, z the
  drill axis blue).

The holes (points and outward normals, base frame, mm) are small spheres with a short line
along each normal; the target hole (or the pose's tool point) is red with a long arrow.
Joint values never come from a closed form here (this package does not import one): the
caller (``drillrivet view``, :mod:`drillrivet.cli.commands.view`) solves the pose or the hole.

Example
-------
>>> from drillrivet.models.robot import load_robot
>>> import numpy as np
>>> html = robot_view_html(load_robot("ur5"), np.radians([0, -60, 60, -90, -90, 0]))  # doctest: +SKIP
"""

from __future__ import annotations

import numpy as np

__all__ = ["RobotView", "robot_view_html", "ROBOT_LEGEND"]

_LINK = (0.93, 0.55, 0.13, 1.0)        # the arm (links)
_JOINT = (0.36, 0.17, 0.51, 1.0)       # joint housings
_BASE = (0.40, 0.40, 0.40, 1.0)
_TOOL = (0.12, 0.47, 0.71, 1.0)        # end effector and drill
_HOLE = (0.69, 0.77, 0.87, 1.0)
_TARGET = (0.84, 0.15, 0.16, 1.0)
_TRIAD = ((0.84, 0.15, 0.16, 1.0), (0.2, 0.63, 0.17, 1.0), (0.12, 0.47, 0.71, 1.0))

#: the legend: (CSS colour, what it is)
ROBOT_LEGEND = (
    ("#ed8c21", "links (joint point to joint point, from the description)"),
    ("#5b2b83", "joint housings, along each joint's axis"),
    ("#1f78b4", "end effector: flange to tool point, drill along the tool axis"),
    ("#d62728", "target: tool point / hole and its drill axis (arrow)"),
    ("#b0c4de", "panel holes and their normals"),
)


def _hex(c) -> str:
    return "#" + "".join(f"{int(round(255 * v)):02x}" for v in c[:3])


class RobotView:
    """The robot's plant (visual geometry from the description) in a diagram with a
    MeshcatVisualizer; :meth:`publish` draws joint values (rad)."""

    def __init__(self, robot, meshcat=None):
        from pydrake.geometry import Meshcat, MeshcatVisualizer
        from pydrake.math import RigidTransform, RotationMatrix
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
        from pydrake.multibody.tree import FixedOffsetFrame
        from pydrake.systems.framework import DiagramBuilder

        from drillrivet.optimization.robot_plant import BASE, FLANGE, M_PER_MM, TOOL, robot_urdf_text

        self.robot = robot
        self.meshcat = meshcat or Meshcat()
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        self.model = Parser(plant).AddModelsFromString(robot_urdf_text(robot), "urdf")[0]
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE))
        P = np.asarray(robot.P, float)
        self.reach_m = float(np.linalg.norm(P, axis=1).sum() + np.linalg.norm(robot.p_NT)) * M_PER_MM
        last = plant.GetFrameByName(f"link{robot.n}")
        flange = plant.AddFrame(FixedOffsetFrame(FLANGE, last, RigidTransform(P[-1] * M_PER_MM)))
        plant.AddFrame(FixedOffsetFrame(TOOL, flange, RigidTransform(RotationMatrix(np.asarray(robot.R_NT, float)),
                                                                     np.asarray(robot.p_NT, float) * M_PER_MM)))
        self._draw_links(plant)
        plant.Finalize()
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, self.meshcat)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant = plant
        self._start = np.array([plant.GetJointByName(j).position_start() for j in robot.joints])

    # -- geometry ---------------------------------------------------------------------------
    def _cyl(self, plant, body, a_m, b_m, radius_m, colour, name):
        """A cylinder from a to b (body frame, m); nothing for a zero length."""
        from pydrake.geometry import Cylinder
        from pydrake.math import RigidTransform, RotationMatrix

        d = np.asarray(b_m, float) - np.asarray(a_m, float)
        L = float(np.linalg.norm(d))
        if L < 1e-9:
            return
        X = RigidTransform(RotationMatrix.MakeFromOneVector(d / L, 2), (np.asarray(a_m) + np.asarray(b_m)) / 2)
        plant.RegisterVisualGeometry(body, X, Cylinder(radius_m, L), name, np.array(colour))

    def _draw_links(self, plant) -> None:
        from pydrake.geometry import Cylinder, Sphere
        from pydrake.math import RigidTransform, RotationMatrix

        from drillrivet.optimization.robot_plant import BASE, M_PER_MM

        r = self.robot
        s = self.reach_m
        self.link_radius_m = 0.028 * s
        H, P = np.asarray(r.H, float), np.asarray(r.P, float) * M_PER_MM
        base = plant.GetBodyByName(BASE)
        plant.RegisterVisualGeometry(base, RigidTransform([0, 0, -0.01 * s]), Cylinder(0.09 * s, 0.02 * s),
                                     "base_plate", np.array(_BASE))
        self._cyl(plant, base, np.zeros(3), P[0], 0.04 * s, _BASE, "base_post")
        for i in range(1, r.n + 1):
            body = plant.GetBodyByName(f"link{i}")
            h = H[i - 1] / np.linalg.norm(H[i - 1])
            plant.RegisterVisualGeometry(body, RigidTransform(RotationMatrix.MakeFromOneVector(h, 2), np.zeros(3)),
                                         Cylinder(0.042 * s, 0.1 * s), f"joint{i}", np.array(_JOINT))
            self._cyl(plant, body, np.zeros(3), P[i], self.link_radius_m, _LINK, f"link{i}_bar")
        # the end effector, in the last link's frame (base-aligned at the zero pose, on joint n)
        body = plant.GetBodyByName(f"link{r.n}")
        R_NT, p_NT = np.asarray(r.R_NT, float), np.asarray(r.p_NT, float) * M_PER_MM
        flange, tcp = P[-1], P[-1] + p_NT
        plant.RegisterVisualGeometry(body, RigidTransform(flange), Sphere(0.022 * s), "flange", np.array(_TOOL))
        self._cyl(plant, body, flange, tcp, 0.014 * s, _TOOL, "effector")
        z = R_NT[:, 2]
        self._cyl(plant, body, tcp - 0.06 * s * z, tcp, 0.006 * s, _TOOL, "drill")
        for k in range(3):
            self._cyl(plant, body, tcp, tcp + 0.07 * s * R_NT[:, k], 0.003 * s, _TRIAD[k], f"tool_{'xyz'[k]}")

    # -- drawing ----------------------------------------------------------------------------
    def publish(self, q, time_s: float = 0.0) -> None:
        """Draw the robot at joint values q (rad, the description's order)."""
        self.context.SetTime(time_s)
        pc = self.plant.GetMyContextFromRoot(self.context)
        x = np.zeros(self.plant.num_positions())
        x[self._start] = np.asarray(q, float)
        self.plant.SetPositions(pc, x)
        self.diagram.ForcedPublish(self.context)

    def animate(self, q, *, fps: int = 30, duration_s: float = 3.0) -> None:
        """Record the move from the zero pose to q (linear in joint space); the scene outside
        the recording shows q."""
        q = np.asarray(q, float)
        self.meshcat.StartRecording(frames_per_second=fps)
        n = int(fps * duration_s)
        for i in range(n + 1):
            self.publish(q * i / n, time_s=duration_s * i / n)
        self.meshcat.StopRecording()
        self.meshcat.PublishRecording()
        self.publish(q, time_s=duration_s)

    def draw_holes(self, points_mm, normals, target=None) -> None:
        """Spheres at the holes with a line along each normal; ``target`` (point mm, axis) a red
        sphere and a long arrow (base frame)."""
        from pydrake.geometry import Cylinder, MeshcatCone, Rgba, Sphere
        from pydrake.math import RigidTransform, RotationMatrix

        from drillrivet.optimization.robot_plant import M_PER_MM

        mc, s = self.meshcat, self.reach_m
        pts = np.asarray(points_mm, float).reshape(-1, 3) * M_PER_MM
        nrm = np.asarray(normals, float).reshape(-1, 3)
        for k, (p, n) in enumerate(zip(pts, nrm)):
            n = n / np.linalg.norm(n)
            mc.SetObject(f"/holes/{k}/point", Sphere(0.006 * s), Rgba(*_HOLE))
            mc.SetTransform(f"/holes/{k}/point", RigidTransform(p))
            mc.SetObject(f"/holes/{k}/normal", Cylinder(0.0015 * s, 0.04 * s), Rgba(*_HOLE))
            mc.SetTransform(f"/holes/{k}/normal", RigidTransform(RotationMatrix.MakeFromOneVector(n, 2), p + 0.02 * s * n))
        if target is not None:
            p, n = np.asarray(target[0], float) * M_PER_MM, np.asarray(target[1], float)
            n = n / np.linalg.norm(n)
            R = RotationMatrix.MakeFromOneVector(n, 2)
            shaft = 0.2 * s
            mc.SetObject("/target/point", Sphere(0.012 * s), Rgba(*_TARGET))
            mc.SetTransform("/target/point", RigidTransform(p))
            mc.SetObject("/target/arrow/shaft", Cylinder(0.004 * s, shaft), Rgba(*_TARGET))
            mc.SetTransform("/target/arrow", RigidTransform(R, p))
            mc.SetTransform("/target/arrow/shaft", RigidTransform([0, 0, shaft / 2]))
            mc.SetObject("/target/arrow/head", MeshcatCone(0.04 * s, 0.015 * s, 0.015 * s), Rgba(*_TARGET))
            mc.SetTransform("/target/arrow/head", RigidTransform(RotationMatrix.MakeXRotation(np.pi),
                                                                 [0, 0, shaft + 0.04 * s]))

    def joint_points_m(self, q) -> np.ndarray:
        """(n + 3, 3): base, every joint's point, the flange and the tool point at q (m, Drake FK)."""
        pc = self.plant.GetMyContextFromRoot(self.context)
        keep = self.plant.GetPositions(pc).copy()
        x = np.zeros(self.plant.num_positions())
        x[self._start] = np.asarray(q, float)
        self.plant.SetPositions(pc, x)
        world = self.plant.world_frame()
        out = [np.zeros(3)]
        for i in range(1, self.robot.n + 1):
            out.append(self.plant.CalcRelativeTransform(pc, world, self.plant.GetFrameByName(f"link{i}")).translation())
        for f in ("flange", "tool"):
            out.append(self.plant.CalcRelativeTransform(pc, world, self.plant.GetFrameByName(f)).translation())
        self.plant.SetPositions(pc, keep)
        return np.array(out)

    def frame_camera(self, points_m, tool_m=None, fov_deg: float = 75.0) -> tuple[np.ndarray, np.ndarray]:
        """Look at every point given from the side of the arm (across the horizontal line from
        the base to ``tool_m``, a little behind the base and above), from far enough that a
        sphere around them (at least half the robot's reach) fits Meshcat's field of view;
        returns (target, eye) in m."""
        pts = np.vstack([np.asarray(points_m, float).reshape(-1, 3), np.zeros(3)])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
        radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.5 * self.reach_m) + 0.08 * self.reach_m
        distance = 0.95 * radius / np.sin(np.radians(fov_deg) / 2)
        d = np.zeros(3) if tool_m is None else np.array([tool_m[0], tool_m[1], 0.0])
        d = d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-6 else np.array([1.0, 0.0, 0.0])
        side = np.cross([0.0, 0.0, 1.0], d)
        direction = -0.45 * d - side + 0.6 * np.array([0.0, 0.0, 1.0])
        eye = centre + distance * direction / np.linalg.norm(direction)
        self.meshcat.SetCameraPose(eye, centre)
        self.meshcat.SetProperty("/Axes", "visible", False)      # the world triad would cross the base
        return centre, eye

    def link_rotation(self, i: int, q) -> np.ndarray:
        """R_WB (3, 3) of link i (0: the base) at joint values q (rad), Drake's kinematics."""
        pc = self.plant.GetMyContextFromRoot(self.context)
        keep = self.plant.GetPositions(pc).copy()
        x = np.zeros(self.plant.num_positions())
        x[self._start] = np.asarray(q, float)
        self.plant.SetPositions(pc, x)
        frame = self.plant.GetFrameByName("base" if i == 0 else f"link{i}")
        R = self.plant.CalcRelativeTransform(pc, self.plant.world_frame(), frame).rotation().matrix()
        self.plant.SetPositions(pc, keep)
        return R

    def body_path(self, i: int) -> str:
        """The Meshcat path of link i (0: the base)."""
        model = self.plant.GetModelInstanceName(self.model)
        return f"/drake/visualizer/{model}/{'base' if i == 0 else f'link{i}'}"


def robot_view_html(robot, q, *, holes=None, target=None, title: str | None = None,
                    fps: int = 30, duration_s: float = 3.0) -> str:
    """The self-contained page of ``robot`` moving from its zero pose to ``q`` (rad), with the
    ``holes`` ((points (N, 3) mm, normals (N, 3)) or None) and the ``target`` ((point mm, drill
    axis) or None: the tool point and axis at q are drawn), labels of the joints, the base and
    the tool frame, a legend and a time slider."""
    from drillrivet.optimization.robot_plant import M_PER_MM
    from drillrivet.optimization.view_page import Decorations, annotate_html
    from drillrivet.optimization.view_scene import axis_text

    view = RobotView(robot)
    q = np.asarray(q, float)
    view.animate(q, fps=fps, duration_s=duration_s)
    pts = view.joint_points_m(q)
    if target is None:
        pc = view.plant.GetMyContextFromRoot(view.context)
        X = view.plant.CalcRelativeTransform(pc, view.plant.world_frame(), view.plant.GetFrameByName("tool"))
        target = (X.translation() / M_PER_MM, X.rotation().matrix()[:, 2])
    hp = np.zeros((0, 3)) if holes is None else np.asarray(holes[0], float).reshape(-1, 3)
    hn = np.zeros((0, 3)) if holes is None else np.asarray(holes[1], float).reshape(-1, 3)
    view.draw_holes(hp, hn, target)
    tp = np.asarray(target[0], float) * M_PER_MM
    view.frame_camera(np.vstack([pts, hp * M_PER_MM, tp[None]]), tool_m=pts[-1])
    s = view.reach_m
    dec = Decorations(duration_s=float(duration_s), scale_m=s, legend=list(ROBOT_LEGEND))
    dec.labels.append((view.body_path(0), [0.1 * s, 0.0, 0.02 * s], f"base ({robot.name})", "#000000"))
    P = np.asarray(robot.P, float) * M_PER_MM
    label_h = 0.03 * s
    stack = 0                      # joints sharing a point (a wrist): their labels one above another
    for i, jn in enumerate(robot.joints, start=1):
        lo, hi = robot.limits_deg[i - 1]
        lim = "continuous" if not np.isfinite(lo) else f"{lo:g}..{hi:g}\u00b0"
        stack = stack + 1 if i > 1 and np.linalg.norm(P[i - 1]) < 1e-9 else 0
        # the offset is in the base frame at q (up, one label height per joint of a stack),
        # carried into the link's frame, which the label then follows through the move
        off_W = np.array([0.05 * s, -0.05 * s, 0.04 * s + 1.3 * label_h * stack])
        R_WB = view.link_rotation(i, q)
        dec.labels.append((view.body_path(i), list(R_WB.T @ off_W), f"{jn} ({axis_text(robot.H[i - 1])}, {lim})",
                           "#5b2c83"))
    tcp = P[-1] + np.asarray(robot.p_NT, float) * M_PER_MM
    R_Wn = view.link_rotation(robot.n, q)
    dec.labels.append((view.body_path(robot.n), list(tcp + R_Wn.T @ (np.array([0.04, 0, -0.07]) * s)),
                       "T (tool point; z = drill axis)", "#1f78b4"))
    dec.labels.append(("/target", list(tp + np.array([0.03, 0.03, -0.08]) * s), "target", "#d62728"))
    if len(hp):
        below = 0.1 * s + 0.5 * float(np.ptp(hp[:, 2])) * M_PER_MM       # under the panel's holes
        dec.labels.append(("/holes", list(hp.mean(axis=0) * M_PER_MM - np.array([0, 0, below])),
                           f"panel: {len(hp)} holes", "#4a6fa5"))
    if title is None:
        title = f"{robot.name}: q = ({', '.join(f'{v:.1f}' for v in np.degrees(q))}) deg"
    return annotate_html(view.meshcat.StaticHtml(), dec, title, label_height=0.03)
