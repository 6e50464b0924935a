"""What the 3-D view says and where it looks: an oblique axis named by its direction, a URDF
machine's tool point in the base frame (where drillrivet's own reader puts it), a camera that
sees every body of the machine and the target."""

from pathlib import Path

import numpy as np
import pytest

from drillrivet.models.machine import load_machine

pytestmark = [pytest.mark.slow, pytest.mark.drake]

ROOT = Path(__file__).resolve().parents[2]


def _decorated(machine):
    from drillrivet.optimization.view import MachineView, adjustment_values
    from drillrivet.optimization.view_scene import decorate

    view = MachineView(machine)
    values, point, normal = adjustment_values(view.machine)
    view.animate(values, point, normal)
    return view, values, point, normal, decorate(view, point, normal)


def test_an_oblique_axis_is_named_by_its_direction():
    m = load_machine(ROOT / "tests/data/nutating_table.yaml")
    oblique = [n for n, j in m.joints.items() if np.sum(np.abs(np.asarray(j.axis)) > 1e-9) > 1]
    assert oblique, "the nutating table has an oblique axis"
    *_, dec = _decorated(m)
    texts = [t for _, _, t, _ in dec.labels]
    for n in oblique:
        a = np.asarray(m.joints[n].axis, float)
        want = "(" + ", ".join("0" if abs(v) < 5e-4 else f"{v:.3f}".rstrip("0").rstrip(".") for v in a) + ")"
        assert f"{n} (rotation about {want})" in texts, texts
    assert "C (rotation about z)" in texts


def test_a_urdf_tool_point_is_drawn_in_the_base_frame():
    from drillrivet.optimization.urdf_writer import M_PER_MM

    m = load_machine(ROOT / "tests/data/tabletable.yaml")
    view, values, point, normal, dec = _decorated(m)
    # drillrivet's own URDF reader gives the tool point at the zero pose in the base frame
    assert np.allclose(dec.tool_point_m, np.asarray(m.tool_point, float) * M_PER_MM, atol=1e-9)
    assert not np.allclose(np.asarray(view.mp.spec.tool_point, float) * M_PER_MM, dec.tool_point_m, atol=1e-3), \
        "the link-frame point differs from the base-frame one on this machine (else the test says nothing)"


@pytest.mark.parametrize("name", [None, "tests/data/nutating_table.yaml", "tests/data/tabletable.yaml"])
def test_the_camera_sees_every_body_and_the_target(name):
    """Every body frame at the adjusted pose and the target lie inside the camera's cone."""
    from pydrake.multibody.tree import BodyIndex

    from drillrivet.optimization.urdf_writer import M_PER_MM

    m = load_machine(ROOT / name) if name else None
    view, values, point, normal, _ = _decorated(m)
    target, eye = view.camera_target_m, view.camera_eye_m
    axis = (target - eye) / np.linalg.norm(target - eye)
    pc = view.plant.GetMyContextFromRoot(view.context)
    view.plant.SetPositions(pc, view.mp.positions(values))
    pts = [view.plant.EvalBodyPoseInWorld(pc, view.plant.get_body(BodyIndex(b))).translation()
           for b in range(view.plant.num_bodies())]
    pts.append(view.mp.work_pose(values).multiply(np.asarray(point, float) * M_PER_MM))
    half_fov = np.radians(75.0) / 2
    for p in pts:
        d = p - eye
        angle = np.arccos(np.clip(d @ axis / np.linalg.norm(d), -1, 1))
        assert angle < half_fov, (p, np.degrees(angle))
