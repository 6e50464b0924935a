"""The 3-D view of a six-axis robot: the arm drawn by Drake from its description at the closed
form's answer for a pose or a hole, with the tool frame and a panel of holes; refusals as
`derive`'s."""

import re
from pathlib import Path

import numpy as np
import pytest

from _robot_oracle import robot_fk
from drillrivet.cli.main import main
from drillrivet.models.robot import forward_pose, load_robot
from drillrivet.runtime.robot import matrix_quaternion

DATA = Path(__file__).parents[1] / "data"


def _holes(path, n=12):
    from drillrivet.reports.robot_study import panel

    P, N = panel(n, seed=3)
    np.savetxt(path, np.c_[P, N], delimiter=",", header="x,y,z,dx,dy,dz", comments="")
    return P, N


@pytest.mark.parametrize("name", ["irb6640", "ur5", "kr_quantec"])
def test_drake_draws_the_description(name):
    """Every joint's frame, the flange and the tool point of the drawn plant, against the
    oracle's forward kinematics (written in the tests), at random joint values."""
    from drillrivet.optimization.view_robot import RobotView

    robot = load_robot(name)
    view = RobotView(robot)
    rng = np.random.default_rng(5)
    for _ in range(3):
        q = rng.uniform(-2.0, 2.0, robot.n)
        pts = view.joint_points_m(q) * 1e3
        R, p = robot_fk(robot, q)
        assert np.allclose(pts[-1], p, atol=1e-9)
        # joint i's frame is on its axis: the point moved by the joints before it
        cum = np.cumsum(robot.P[:-1], axis=0)
        for i in range(robot.n):
            Ri, pi = robot_fk(robot.replace(P=np.vstack([robot.P[:i + 1], np.zeros((robot.n - i, 3))]),
                                            R_NT=np.eye(3), p_NT=np.zeros(3)), q)
            assert np.allclose(pts[i + 1], pi, atol=1e-9), (i, cum[i])
    names = {view.plant.GetBodyFromFrameId(view.plant.GetBodyFrameIdOrThrow(view.plant.GetBodyByName(b).index())).name()
             for b in ["base", *(f"link{i}" for i in range(1, robot.n + 1))]}
    assert len(names) == robot.n + 1


def test_view_at_a_hole_with_a_panel(tmp_path, capsys):
    holes = tmp_path / "holes.csv"
    P, N = _holes(holes)
    out = tmp_path / "irb.html"
    assert main(["view", "--machine", "irb6640", "--holes", str(holes), "--out", str(out)]) == 0
    msg = capsys.readouterr().out
    q = np.radians([float(v) for v in re.search(r"q = \(([^)]*)\) deg", msg).group(1).split(",")])
    R, p = robot_fk(load_robot("irb6640"), q)
    # printed to 3 decimals of a degree: the tool point within a few hundredths of a mm of hole 1
    assert np.linalg.norm(p - P[0]) < 0.1 and float(R[:, 2] @ N[0]) > 1 - 1e-6
    text = out.read_text()
    assert len(text) > 500_000 and "ws://" not in text.split("</script>")[-1]
    for needle in ('id="dr-legend"', 'id="dr-slider"', "A1 (z, -170..170", "panel: 12 holes",
                   "T (tool point; z = drill axis)", "irb6640 at the hole, roll"):
        assert needle in text, needle


def test_view_at_a_point_and_normal(tmp_path, capsys):
    from drillrivet.reports.robot_study import panel

    P, N = panel(3, seed=8)
    out = tmp_path / "hole.html"
    assert main(["view", "--machine", "irb6640", "--point", *map(repr, map(float, P[1])),
                 "--normal", *map(repr, map(float, N[1])), "--criterion", "singularity", "--out", str(out)]) == 0
    msg = capsys.readouterr().out
    q = np.radians([float(v) for v in re.search(r"q = \(([^)]*)\) deg", msg).group(1).split(",")])
    R, p = robot_fk(load_robot("irb6640"), q)
    assert np.linalg.norm(p - P[1]) < 0.1 and float(R[:, 2] @ N[1]) > 1 - 1e-6
    assert "singularity" in msg and "panel:" not in out.read_text()


def test_view_at_a_pose(tmp_path, capsys):
    robot = load_robot("ur5")
    R, p = forward_pose(robot, np.radians([20, -70, 80, -100, -90, 30]))
    pose = [*p, *matrix_quaternion(R)]
    out = tmp_path / "ur5.html"
    assert main(["view", "--machine", "ur5", "--pose", *map(repr, map(float, pose)), "--out", str(out)]) == 0
    msg = capsys.readouterr().out
    q = np.radians([float(v) for v in re.search(r"q = \(([^)]*)\) deg", msg).group(1).split(",")])
    R2, p2 = robot_fk(robot, q)
    assert np.linalg.norm(p2 - p) < 0.05 and np.abs(R2 - R).max() < 1e-4
    assert "ur5 at the tool pose, branch" in out.read_text()


@pytest.mark.parametrize("path", [DATA / "robot_6r_general.yaml", DATA / "robot_7r.yaml"])
def test_view_refuses_what_derive_refuses(path, tmp_path, capsys):
    out = tmp_path / "v.html"
    assert main(["derive", str(path)]) == 1
    derive_err = capsys.readouterr().err
    assert main(["view", "--machine", str(path), "--out", str(out)]) == 1
    view_err = capsys.readouterr().err
    assert view_err.count("\n") == 1 and "StructureError" not in view_err
    assert view_err.replace("drillrivet view:", "") == derive_err.replace("drillrivet derive:", "")
    assert main(["crosscheck", "--machine", str(path), "--samples", "2"]) == 1
    cc_err = capsys.readouterr().err
    assert cc_err.replace("drillrivet crosscheck:", "") == derive_err.replace("drillrivet derive:", "")
    assert not out.exists() and not list(tmp_path.iterdir())


def test_view_bad_inputs_write_nothing(tmp_path, capsys):
    bad = tmp_path / "holes.csv"
    bad.write_text("x,y,z,dx,dy,dz\n1900,0,1300,-1,0.5,0\n")
    out = tmp_path / "v.html"
    assert main(["view", "--machine", "irb6640", "--holes", str(bad), "--out", str(out)]) == 1
    assert "unit" in capsys.readouterr().err
    assert main(["view", "--pose", "0", "0", "0", "1", "0", "0", "0", "--out", str(out)]) == 1
    assert "--pose is for a six-axis robot" in capsys.readouterr().err
    assert main(["view", "--machine", "irb6640", "--holes", str(bad), "--out", str(bad)]) == 1   # an input
    assert "input" in capsys.readouterr().err
    assert not out.exists() and bad.read_text().startswith("x,y,z")


def test_view_does_not_overwrite_a_robots_urdf(tmp_path, capsys):
    """A robot from a URDF and a task YAML: neither file may be the page."""
    from drillrivet.optimization.robot_plant import robot_urdf_text

    r = load_robot("ur5")
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(robot_urdf_text(r))
    task = tmp_path / "arm.yaml"
    task.write_text("kind: robot\nname: arm\nurdf: arm.urdf\ntip_link: link6\n")
    before = urdf.read_text()
    for target in (urdf, task):
        assert main(["view", "--machine", str(task), "--out", str(target)]) == 1
        assert "input" in capsys.readouterr().err
    assert urdf.read_text() == before


def test_headless_screenshot_shows_the_robot(tmp_path):
    from drillrivet.reports.build import find_chromium, screenshot

    chromium = find_chromium()
    if chromium is None:
        pytest.skip("no headless chromium here")
    import matplotlib.image as mpimg

    holes = tmp_path / "holes.csv"
    _holes(holes)
    out = tmp_path / "irb.html"
    assert main(["view", "--machine", "irb6640", "--holes", str(holes), "--out", str(out)]) == 0
    img = mpimg.imread(screenshot(out, tmp_path / "v.png", chromium=chromium))[..., :3]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    orange = np.mean((r > 0.75) & (g > 0.35) & (g < 0.75) & (b < 0.35))       # the links
    purple = np.mean((r > 0.2) & (r < 0.6) & (b > r + 0.05) & (g < r - 0.05))  # joint housings
    red = np.mean((r > 0.7) & (g < 0.3) & (b < 0.3))                          # the target's arrow
    assert orange > 0.01 and purple > 0.003 and red > 1e-4, (orange, purple, red)
