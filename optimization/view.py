"""3-D view of the machine in Drake's Meshcat: the plant generated from the description, animated
from the zero pose to an adjusted pose, with the rivet point and normal drawn, saved as one
self-contained HTML file (``Meshcat.StaticHtml()``; no server needed afterwards). Any machine:
the plant is the generic one of ``optimization.plant``, the adjusted pose Drake's own IK.

    python -m drillrivet.optimization.view [--out reports/adjustment.html] [--machine FILE|NAME]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Mapping

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatVisualizer, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from drillrivet.optimization.plant import MachinePlant
from drillrivet.optimization.urdf_writer import (EFFECTOR_RADIUS, M_PER_MM, default_machine, drawn_lengths,
                                                 urdf_text)
from drillrivet.optimization.spec import spec_of

#: animation: frames per second and duration (s) of the move from the zero pose
FPS = 30
DURATION_S = 3.0


class MachineView:
    """The machine's plant in a diagram with a MeshcatVisualizer: the closed-chain plant (columns
    drawn) for a machine with support columns, else the serial one (a URDF description: Drake's
    parse of the file).

    Positions are set directly from joint values (the columns from the work chain), so no solve
    is needed to draw a pose.
    """

    def __init__(self, machine=None, meshcat: Meshcat | None = None):
        self.machine = machine if machine is not None else default_machine()
        self.spec = spec_of(self.machine)
        self.meshcat = meshcat or Meshcat()
        bracket = "pogo" if self.spec.supports is not None and self.spec.urdf is None else "serial"
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        if self.spec.urdf is None:
            text = urdf_text(self.machine, bracket)
            Parser(plant).AddModelsFromString(text, "urdf")
        else:
            from drillrivet.optimization.plant import _parse_urdf

            from drillrivet.optimization.plant import _urdf_visuals

            text = _parse_urdf(self.spec, plant)
            _urdf_visuals(self.spec, plant)
        plant.Finalize()
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, self.meshcat)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant = plant
        self.mp = MachinePlant(self.spec, bracket, text, plant, self.diagram, scene_graph, self.machine)
        # marker sizes from the description: the point wider than the tool, the direction a
        # line through it longer than the tools
        L = drawn_lengths(self.spec)
        self.reach_m = sum(L.values()) * M_PER_MM
        self.point_radius_m = 1.3 * EFFECTOR_RADIUS * L["tool"] * M_PER_MM
        self.normal_length_m = 1.6 * self.reach_m
        self.normal_radius_m = 0.01 * L["tool"] * M_PER_MM

    def publish(self, values: Mapping[str, float], time_s: float = 0.0) -> None:
        """Draw the machine at joint values (mm, rad)."""
        self.context.SetTime(time_s)
        pc = self.plant.GetMyContextFromRoot(self.context)
        self.plant.SetPositions(pc, self.mp.positions(values))
        self.diagram.ForcedPublish(self.context)

    def draw_target(self, point_mm, normal, values: Mapping[str, float], time_s=None) -> None:
        """Rivet point (sphere) and normal (arrow along it) carried by the bracket."""
        X_WB = self.mp.work_pose(values)
        p_W = X_WB.multiply(np.asarray(point_mm, float) * M_PER_MM)
        n_W = X_WB.rotation().matrix() @ np.asarray(normal, float)
        R = RotationMatrix.MakeFromOneVector(n_W, 2)
        kw = {} if time_s is None else {"time_in_recording": time_s}
        self.meshcat.SetTransform("target/point", RigidTransform(p_W), **kw)
        self.meshcat.SetTransform("target/normal", RigidTransform(R, p_W), **kw)

    def add_target_geometry(self) -> None:
        red = Rgba(0.85, 0.1, 0.1, 1)
        self.meshcat.SetObject("target/point", Sphere(self.point_radius_m), Rgba(0.85, 0.1, 0.1, 0.5))
        self.meshcat.SetObject("target/normal", Cylinder(self.normal_radius_m, self.normal_length_m), red)

    def animate(self, values: Mapping[str, float], point_mm, normal) -> None:
        """Record the move from the zero pose to ``values`` (mm, rad), linearly in joint space."""
        zero = {k: 0.0 for k in values}
        self.zero_values = zero
        self.add_target_geometry()
        self.meshcat.StartRecording(frames_per_second=FPS)
        n = int(FPS * DURATION_S)
        for i in range(n + 1):
            t = i / n
            v = {k: (1 - t) * zero[k] + t * values[k] for k in values}
            self.publish(v, time_s=t * DURATION_S)
            self.draw_target(point_mm, normal, v, time_s=t * DURATION_S)
        self.meshcat.StopRecording()
        self.meshcat.PublishRecording()
        # the scene outside the animation shows the adjusted pose
        self.publish(values, time_s=DURATION_S)
        self.draw_target(point_mm, normal, values)
        self.frame_camera(values, point_mm, normal)

    def frame_camera(self, values: Mapping[str, float], point_mm, normal=(0.0, 0.0, 1.0),
                     fov_deg: float = 75.0) -> None:
        """Look from the front-left at the whole machine at ``values``: the centre of its bodies'
        frames, the base and the target point, from far enough that a sphere around them all
        (plus the tools' reach) fits the camera's field of view (Meshcat's 75° by default)."""
        self.camera_target_m, self.camera_eye_m = self.camera_pose(values, point_mm, normal, fov_deg)
        self.meshcat.SetCameraPose(self.camera_eye_m, self.camera_target_m)

    def camera_pose(self, values: Mapping[str, float], point_mm, normal=(0.0, 0.0, 1.0),
                    fov_deg: float = 75.0):
        """(target, eye) of :meth:`frame_camera`, in m."""
        from pydrake.multibody.tree import BodyIndex

        X_WB = self.mp.work_pose(values)
        p_W = X_WB.multiply(np.asarray(point_mm, float) * M_PER_MM)
        n_W = X_WB.rotation().matrix() @ np.asarray(normal, float)
        # the target, the tip of its normal's arrow (view_scene draws it 1.6 reach long), the base
        points = [p_W, p_W + 1.7 * self.reach_m * n_W / np.linalg.norm(n_W), np.zeros(3)]
        pc = self.plant.GetMyContextFromRoot(self.context)
        keep = self.plant.GetPositions(pc).copy()
        self.plant.SetPositions(pc, self.mp.positions(values))
        for b in range(self.plant.num_bodies()):
            points.append(self.plant.EvalBodyPoseInWorld(pc, self.plant.get_body(BodyIndex(b))).translation())
        self.plant.SetPositions(pc, keep)
        pts = np.array(points)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = (lo + hi) / 2
        radius = 0.5 * float(np.linalg.norm(hi - lo)) + 0.1 * self.reach_m
        distance = radius / np.sin(np.radians(fov_deg) / 2)
        direction = np.array([-1.6, -2.4, 0.9])
        return centre, centre + distance * direction / np.linalg.norm(direction)

    def static_html(self) -> str:
        return self.meshcat.StaticHtml()


def adjustment_values(machine=None, example=None) -> tuple[dict, np.ndarray, np.ndarray]:
    """Joint values (mm, rad) of an adjusted pose and its target: seed 000's example for seed
    000's machine (or ``example``), solved by Drake's IK from the zero pose; for another machine
    the joints three quarters of the way from their lower limit to the middle of their range,
    and the target at which they put the tool (Drake FK)."""
    from drillrivet.foundation.errors import ConvergenceError
    from drillrivet.optimization import ik_program as dik
    from drillrivet.optimization import ik_dependents

    machine = machine if machine is not None else default_machine()
    mp = dik.machine_plant(machine, "serial")
    if example is None and machine is default_machine():
        from drillrivet.models.machine import load_example

        example = load_example()
    if example is not None:
        point, direction = np.asarray(example.point, float), np.asarray(example.normal, float)
        direction = direction / np.linalg.norm(direction)
    else:
        s = mp.spec
        mid = {j: 0.25 * s.joints[j].limits[0] + 0.75 * (s.joints[j].limits[0] + s.joints[j].limits[1]) / 2
               for j in s.main_joints}
        mid.update(ik_dependents.solve_dependents(mp, mid) or {})
        point, direction = mp.tool_in_work(mp.positions(mid))
        return mid, point, direction
    sol = dik.solve_ik(point, direction, plant=mp, guess_q=mp.positions({}))
    if not sol.success:
        raise ConvergenceError(f"Drake found no adjusted pose for the view: {sol.reason}")
    values = {j: sol.values[j] for j in spec_of(machine).joints}
    return values, point, direction


def write_adjustment_html(out: Path, machine=None) -> Path:
    """Animate an adjustment (seed 000's example by default) and save the self-contained HTML."""
    view = MachineView(machine)
    values, point, normal = adjustment_values(view.machine)
    view.animate(values, point, normal)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(view.static_html())
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m drillrivet.optimization.view", description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("reports/adjustment.html"))
    ap.add_argument("--machine", help="machine description YAML or a shipped machine's name")
    args = ap.parse_args(argv)
    machine = None
    if args.machine:
        from drillrivet.models.machine import load_machine

        machine = load_machine(args.machine)
    path = write_adjustment_html(args.out, machine)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
