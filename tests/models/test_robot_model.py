"""The robot description (drillrivet.models.robot): YAML forms, DH conversion, limits, tool frame,
forward kinematics against an independent DH product of 4x4 transforms."""

import math

import numpy as np
import pytest

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.robot import forward_pose, load_robot, robot_from_dict, shipped_robots

UR5_DH = [(89.159, 0, 0, 90), (0, 0, -425, 0), (0, 0, -392.25, 0), (109.15, 0, 0, 90),
          (94.65, 0, 0, -90), (82.3, 0, 0, 0)]      # d, theta, a, alpha (mm, deg)


def _dh_fk(rows, q, modified=False):
    """An independent FK: the product of the DH transforms (not the PoE)."""
    T = np.eye(4)
    for (d, th, a, al), qi in zip(rows, q):
        t, al = math.radians(th) + qi, math.radians(al)
        ct, st, ca, sa = math.cos(t), math.sin(t), math.cos(al), math.sin(al)
        if modified:
            T = T @ np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * d],
                              [st * sa, ct * sa, ca, ca * d], [0, 0, 0, 1]])
        else:
            T = T @ np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                              [0, sa, ca, d], [0, 0, 0, 1]])
    return T


def test_shipped_robots_load():
    for name in shipped_robots():
        r = load_robot(name)
        assert r.n == 6 and np.allclose(np.linalg.norm(r.H, axis=1), 1)
        assert np.allclose(r.R_NT @ r.R_NT.T, np.eye(3)) and np.isclose(np.linalg.det(r.R_NT), 1)


def test_irb6640_is_ikgeo_geometry():
    r = load_robot("irb6640")
    # IK-Geo's IRB_6640 kinematics (m), here in mm
    P = np.array([[0, 0, 0], [.32, 0, .78], [0, 0, 1.075], [1.1425, 0, .2], [0, 0, 0], [0, 0, 0], [.2, 0, 0]]) * 1000
    H = np.array([[0, 0, 1], [0, 1, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]])
    assert np.array_equal(r.H, H) and np.allclose(r.P, P, atol=1e-12)
    assert np.allclose(np.degrees(r.upper), [170, 85, 70, 300, 120, 360])


@pytest.mark.parametrize("modified", [False, True])
def test_dh_conversion_matches_dh_product(modified):
    key = "mdh" if modified else "dh"
    rows = [{"name": f"J{i + 1}", "d": d, "theta": th, "a": a, "alpha": al, "limits": "continuous"}
            for i, (d, th, a, al) in enumerate(UR5_DH)]
    r = robot_from_dict({"kind": "robot", "name": "t", key: rows})
    rng = np.random.default_rng(1)
    for q in rng.uniform(-np.pi, np.pi, (50, 6)):
        R, p = forward_pose(r, q)
        T = _dh_fk(UR5_DH, q, modified)
        assert np.allclose(R, T[:3, :3], atol=1e-12) and np.allclose(p, T[:3, 3], atol=1e-9)
    assert np.all(np.isinf(r.lower)) and np.all(r.upper == np.inf)


def test_tool_frame_and_batch_fk():
    d = {"kind": "robot", "name": "t", "flange": [100, 0, 0],
         "joints": [{"name": "A1", "axis": [0, 0, 1], "point": [0, 0, 0], "limits": [-400, 400]}],
         "tool": {"point": [0, 0, 50], "axis": [1, 0, 0], "reference": [0, 0, -1]}}
    r = robot_from_dict(d)
    assert np.isclose(np.degrees(r.upper[0]), 400)
    R, p = forward_pose(r, [np.pi / 2])
    assert np.allclose(R[:, 2], [0, 1, 0]) and np.allclose(R[:, 0], [0, 0, -1])
    assert np.allclose(p, [0, 100, 50])
    Rb, pb = forward_pose(r, np.array([[np.pi / 2], [0.0]]))
    assert np.allclose(Rb[0], R) and np.allclose(pb[1], [100, 0, 50])


def test_canonical_keeps_kinematics():
    rng = np.random.default_rng(2)
    for name in shipped_robots():
        r = load_robot(name)
        c = r.canonical()
        q = rng.uniform(-3, 3, (20, 6))
        assert np.allclose(forward_pose(r, q)[1], forward_pose(c, q)[1], atol=1e-9)
        assert np.allclose(forward_pose(r, q)[0], forward_pose(c, q)[0], atol=1e-12)
    k = load_robot("kr_quantec").canonical()
    assert not k.P[4].any() and not k.P[5].any()        # the spherical wrist's common point


@pytest.mark.parametrize("change, field", [
    ({"name": "1bad"}, "name"),
    ({"kind": "machine"}, "kind"),
    ({"joints": [{"name": "A 1", "axis": [0, 0, 1], "point": [0, 0, 0], "limits": [0, 1]}]}, "joints[0].name"),
    ({"joints": [{"name": "A1", "axis": [0, 0, 2], "point": [0, 0, 0], "limits": [0, 1]}]}, "joints[0].axis"),
    ({"joints": [{"name": "A1", "axis": [0, 0, 1], "point": [0, 0, 0], "limits": [1, 0]}]}, "joints[0].limits"),
    ({"tool": {"axis": [0, 0, 1], "reference": [0, 0.5, 0.8660254037844386]}}, "tool.reference"),
    ({"extra": 1}, "extra"),
])
def test_bad_descriptions_name_the_field(change, field):
    d = {"kind": "robot", "name": "t", "flange": [1, 0, 0],
         "joints": [{"name": "A1", "axis": [0, 0, 1], "point": [0, 0, 0], "limits": [-1, 1]}]}
    d.update(change)
    with pytest.raises(DescriptionError) as e:
        robot_from_dict(d, "r.yaml")
    assert f"'{field}'" in str(e.value)


def test_yaml_file_through_the_strict_reader(tmp_path):
    f = tmp_path / "r.yaml"
    f.write_text("kind: robot\nname: t\nname: u\n")
    with pytest.raises(DescriptionError, match="duplicate key 'name'"):
        load_robot(f)


def _urdf_of(robot_rows):
    """A URDF of a 6R arm from standard DH rows (an rpy origin per joint), written here."""
    links = "".join(f'<link name="l{i}"/>' for i in range(8))
    joints = []
    prev = (0.0, 0.0, 0.0, 0.0)          # the previous row's (d, theta, a, alpha) places the next joint
    for i, (d, th, a, al) in enumerate(robot_rows):
        pd, pth, pa, pal = prev
        # frame i-1 from frame i-2: Rz(theta) Tz(d) Tx(a) Rx(alpha), as rpy = (alpha, 0, theta) and xyz
        xyz = (pa * math.cos(math.radians(pth)) / 1000, pa * math.sin(math.radians(pth)) / 1000, pd / 1000)
        rpy = (math.radians(pal), 0.0, math.radians(pth))
        joints.append(f'<joint name="J{i + 1}" type="{"continuous" if i == 5 else "revolute"}">'
                      f'<parent link="l{i}"/><child link="l{i + 1}"/>'
                      f'<origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="{rpy[0]!r} {rpy[1]!r} {rpy[2]!r}"/>'
                      f'<axis xyz="0 0 1"/><limit lower="-6.2" upper="6.2"/></joint>')
        prev = (d, th, a, al)
    pd, pth, pa, pal = prev
    xyz = (pa * math.cos(math.radians(pth)) / 1000, pa * math.sin(math.radians(pth)) / 1000, pd / 1000)
    joints.append(f'<joint name="flange" type="fixed"><parent link="l6"/><child link="l7"/>'
                  f'<origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}" rpy="{math.radians(pal)!r} 0 {math.radians(pth)!r}"/></joint>')
    return f'<robot name="ur">{links}{"".join(joints)}</robot>'


def test_urdf_robot_equals_the_dh_robot(tmp_path):
    (tmp_path / "ur5.urdf").write_text(_urdf_of(UR5_DH))
    (tmp_path / "task.yaml").write_text("kind: robot\nname: ur5u\nurdf: ur5.urdf\ntip_link: l7\n"
                                        "limits: {J1: [-90, 90]}\n")
    r = load_robot(tmp_path / "task.yaml")
    assert r.joints == ("J1", "J2", "J3", "J4", "J5", "J6")
    assert np.isclose(np.degrees(r.upper[0]), 90) and np.isclose(r.upper[1], 6.2) and r.upper[5] == np.inf
    rng = np.random.default_rng(4)
    for q in rng.uniform(-np.pi, np.pi, (30, 6)):
        R, p = forward_pose(r, q)
        T = _dh_fk(UR5_DH, q)
        assert np.allclose(R, T[:3, :3], atol=1e-12) and np.allclose(p, T[:3, 3], atol=1e-9)
