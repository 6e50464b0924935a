"""3-D view of the machine in Drake's Meshcat: the plant generated from the description, animated
from the zero pose to an adjusted pose, with the rivet point and normal drawn, saved as one
self-contained HTML file (``Meshcat.StaticHtml()``; no server needed afterwards).

    python -m drillrivet.optimization.view [--out reports/adjustment.html]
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

from drillrivet.models.machine import Machine, load_example, load_machine
from drillrivet.optimization.plant import EFFECTOR_RADIUS, M_PER_MM, MachinePlant, urdf_text

#: animation: frames per second and duration (s) of the move from the zero pose
FPS = 30
DURATION_S = 3.0


class MachineView:
    """The closed-chain POGO plant (columns drawn) in a diagram with a MeshcatVisualizer.

    Positions are set directly from the closed form's values (the columns from Z and B), so
    no solve is needed to draw a pose.
    """

    def __init__(self, machine: Machine | None = None, meshcat: Meshcat | None = None):
        self.machine = machine or load_machine()
        self.meshcat = meshcat or Meshcat()
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        text = urdf_text(self.machine, "pogo")
        Parser(plant).AddModelsFromString(text, "urdf")
        plant.Finalize()
        MeshcatVisualizer.AddToBuilder(builder, scene_graph, self.meshcat)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant = plant
        self.mp = MachinePlant(self.machine, "pogo", text, plant, self.diagram, scene_graph)
        # marker sizes from the description: the point wider than the effectors, the normal a
        # line through it longer than both tools
        L = self.machine.lengths
        self.point_radius_m = 1.3 * EFFECTOR_RADIUS * L["l_T2"] * M_PER_MM
        self.normal_length_m = 1.6 * (L["l_T1"] + L["l_T2"]) * M_PER_MM
        self.normal_radius_m = 0.01 * L["l_T2"] * M_PER_MM

    def publish(self, values: Mapping[str, float], time_s: float = 0.0) -> None:
        """Draw the machine at joint values (mm, rad)."""
        self.context.SetTime(time_s)
        pc = self.plant.GetMyContextFromRoot(self.context)
        self.plant.SetPositions(pc, self.mp.positions(values))
        self.diagram.ForcedPublish(self.context)

    def draw_target(self, point_mm, normal, values: Mapping[str, float], time_s=None) -> None:
        """Rivet point (sphere) and normal (arrow along it) carried by the bracket."""
        X_WB = self.mp.bracket_pose(values.get("Z", 0.0), values.get("B", 0.0))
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
        self.frame_camera(values, point_mm)

    def frame_camera(self, values: Mapping[str, float], point_mm) -> None:
        """Look at the rivet point from the front-left, far enough to see both effectors."""
        X_WB = self.mp.bracket_pose(values.get("Z", 0.0), values.get("B", 0.0))
        target = X_WB.multiply(np.asarray(point_mm, float) * M_PER_MM)
        reach = (self.machine.lengths["l_T1"] + self.machine.lengths["l_T2"]) * M_PER_MM
        eye = target + reach * np.array([-1.6, -2.4, 0.9])
        self.meshcat.SetCameraPose(eye, target)

    def static_html(self) -> str:
        return self.meshcat.StaticHtml()


def adjustment_values(machine: Machine | None = None, example=None) -> tuple[dict, np.ndarray, np.ndarray]:
    """The closed form's joint values (mm, rad) at seed 000's example, and its target."""
    from drillrivet.ik import solve

    machine = machine or load_machine()
    example = example or load_example()
    sol = solve(example.point, example.normal, machine)
    values = {j: sol.q[j] for j in machine.joints}
    return values, example.point, sol.normal


def write_adjustment_html(out: Path, machine: Machine | None = None) -> Path:
    """Animate seed 000's adjustment and save the self-contained HTML."""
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
    args = ap.parse_args(argv)
    path = write_adjustment_html(args.out)
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
