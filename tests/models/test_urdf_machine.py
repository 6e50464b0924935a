"""A machine given as URDF + task YAML (tests/data/tabletable.*): the loader folds fixed joints,
converts metres/radians to mm/degrees and names the URDF's joints as the axes."""

from pathlib import Path

import numpy as np
import pytest

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.machine import load_machine

DATA = Path(__file__).parents[1] / "data"


@pytest.fixture(scope="module")
def urdf_machine():
    return load_machine(DATA / "tabletable.yaml")


def test_urdf_kinematics_in_mm_at_the_zero_pose(urdf_machine):
    m = urdf_machine
    assert m.tool_chain == ("X", "Y", "Z") and m.work_chain == ("A", "C")
    assert m.axes == ("X", "Y", "Z", "A", "C")
    # by hand from the URDF: spindle origin (0.01, -0.02, 0.8 + 0.1 + 0.15) m, tip 100 mm below
    assert np.allclose(m.tool_point, [10.0, -20.0, 950.0], atol=1e-9)
    assert m.tool_axis.tolist() == [0.0, 0.0, 1.0]
    assert np.allclose(m.work_origin, [80.0, 80.0, 400.0], atol=1e-9)
    assert np.allclose(m.joints["A"].point, [50.0, 120.0, 300.0], atol=1e-9)
    assert np.allclose(m.joints["C"].point, [80.0, 80.0, 380.0], atol=1e-9)
    assert m.joints["X"].limits == pytest.approx((-600.0, 600.0))
    assert m.limits("A") == pytest.approx(np.radians((-100.0, 100.0)))     # YAML override, degrees
    assert m.limits("C") == pytest.approx((-6.3, 6.3))                      # URDF radians


@pytest.mark.parametrize("edit, field", [
    (lambda t: t.replace('0.3"/><axis xyz="1 0 0"/>', '0.3"/><axis xyz="1 1 0"/>'), "joint A.axis"),
    (lambda t: t.replace('type="prismatic">\n    <parent link="x_carriage"', 'type="screw">\n    <parent link="x_carriage"'), "joint Y.type"),
    (lambda t: t.replace('<child link="table"/>', '<child link="nowhere"/>'), "joint C"),
])
def test_malformed_urdf_names_the_joint(tmp_path, edit, field):
    (tmp_path / "tabletable.urdf").write_text(edit((DATA / "tabletable.urdf").read_text()))
    (tmp_path / "t.yaml").write_text((DATA / "tabletable.yaml").read_text())
    with pytest.raises(DescriptionError) as e:
        load_machine(tmp_path / "t.yaml")
    assert e.value.field == field


@pytest.mark.parametrize("edit, field", [
    (lambda t: t.replace("link: spindle", "link: spindel"), "tool.link"),
    (lambda t: t.replace("A: [-100, 100]", "Q: [-100, 100]"), "limits.Q"),
    (lambda t: t + "colour: red\n", "colour"),
])
def test_malformed_task_yaml_names_the_field(tmp_path, edit, field):
    (tmp_path / "tabletable.urdf").write_text((DATA / "tabletable.urdf").read_text())
    (tmp_path / "t.yaml").write_text(edit((DATA / "tabletable.yaml").read_text()))
    with pytest.raises(DescriptionError) as e:
        load_machine(tmp_path / "t.yaml")
    assert e.value.field == field


def _angle(a, b):
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))


def test_1000_targets_both_branches_reproduced_by_the_numeric_poe(urdf_machine):
    """Solutions of the derived closed form, carried through the numeric PoE forward kinematics
    of the URDF's kinematics (independent of the derivation), reproduce every target."""
    import drillrivet.application.api
    from drillrivet.runtime.branches import evaluate_branch
    from drillrivet.runtime.fk import forward
    from drillrivet.application.workspace import sample_targets

    m = urdf_machine
    kin = drillrivet.application.api.kinematics(m)          # derived into the test cache on first use
    assert kin.free_axis == "C"
    P, O, q = sample_targets(m, 1000, np.random.default_rng(9))
    worst_mm = worst_rad = 0.0
    for s in (1, -1):
        ev = evaluate_branch(kin, P, O, s)
        pose = forward(m, ev.values)
        worst_mm = max(worst_mm, float(np.abs(pose.point - P).max()))
        worst_rad = max(worst_rad, float(_angle(pose.normal, O).max()))
    assert worst_mm < 1e-9 and worst_rad < 1e-12, (worst_mm, worst_rad)
    # and the API picks a feasible branch reproducing each target
    sol = drillrivet.application.api.solve_batch(P, O, m)
    pose = forward(m, sol.q)
    assert np.abs(pose.point - P).max() < 1e-9 and _angle(pose.normal, O).max() < 1e-12
    assert set(sol.axes) == {"X", "Y", "Z", "A", "C"}


def test_cli_ik_on_the_urdf_machine(capsys):
    import json
    from drillrivet.cli.main import main
    assert main(["ik", "--machine", str(DATA / "tabletable.yaml"), "--point", "10", "20", "30",
                 "--normal", "0", "0.6", "0.8", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert list(d) == ["X", "Y", "Z", "A", "C"]
