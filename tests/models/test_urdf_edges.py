"""Issue 25, the URDF reader's edges (models/urdf.py): each test fails on a mutant that the
reader's other tests let live (``make mutation``; tests/mutation/equivalents.txt lists the rest).

The machine is tests/data/tabletable.urdf edited in one place; every expected number is worked
out by hand from the URDF (metres -> mm) or by scipy's rotation, not by the reader.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.machine import load_machine
from drillrivet.models.urdf import parse_urdf

DATA = Path(__file__).parents[1] / "data"
URDF = (DATA / "tabletable.urdf").read_text()
TASK = (DATA / "tabletable.yaml").read_text()


def _load(tmp_path, urdf=URDF, task=TASK, urdf_bytes=None):
    u = tmp_path / "tabletable.urdf"
    if urdf_bytes is not None:
        u.write_bytes(urdf_bytes)
    else:
        u.write_text(urdf)
    (tmp_path / "t.yaml").write_text(task)
    return load_machine(tmp_path / "t.yaml")


def _one_joint(joint: str) -> str:
    return f'<robot name="r"><link name="a"/><link name="b"/>{joint}</robot>'


def test_a_fixed_joint_before_the_moving_ones_is_folded_and_the_rest_still_read(tmp_path):
    # a fixed column between the base and the X carriage: the tool path starts with it
    text = URDF.replace('<link name="x_carriage"/>', '<link name="x_carriage"/><link name="column"/>')
    text = text.replace('<parent link="base"/><child link="x_carriage"/>',
                        '<parent link="column"/><child link="x_carriage"/>')
    text = text.replace("</robot>", '<joint name="column_mount" type="fixed"><parent link="base"/>'
                                    '<child link="column"/><origin xyz="0.2 0 0"/></joint></robot>')
    m = _load(tmp_path, text)
    assert m.tool_chain == ("X", "Y", "Z") and m.work_chain == ("A", "C")
    # by hand: the column adds 200 mm along x to the tool side only
    assert np.allclose(m.tool_point, [210.0, -20.0, 950.0], atol=1e-9)
    assert np.allclose(m.work_origin, [80.0, 80.0, 400.0], atol=1e-9)


def test_a_moving_joint_carrying_both_the_tool_and_the_work_is_refused(tmp_path):
    # the cradle hangs from the Z ram: X, Y and Z would move the tool and the work together
    text = URDF.replace('<parent link="base"/><child link="cradle"/>', '<parent link="z_ram"/><child link="cradle"/>')
    with pytest.raises(DescriptionError, match=r"moving joints \['X', 'Y', 'Z'\] carry both") as e:
        _load(tmp_path, text)
    assert e.value.field == "work.link"


def test_a_shared_fixed_mount_is_allowed(tmp_path):
    # both trees stand on a fixed floor plate: only fixed joints are shared
    text = URDF.replace('<link name="base"/>', '<link name="base"/><link name="plate"/>')
    for child in ("x_carriage", "cradle"):
        text = text.replace(f'<parent link="base"/><child link="{child}"/>',
                            f'<parent link="plate"/><child link="{child}"/>')
    text = text.replace("</robot>", '<joint name="plate_mount" type="fixed"><parent link="base"/>'
                                    '<child link="plate"/><origin xyz="0 0 0.01"/></joint></robot>')
    m = _load(tmp_path, text)
    assert m.tool_chain == ("X", "Y", "Z") and m.work_chain == ("A", "C")
    assert np.allclose(m.tool_point, [10.0, -20.0, 960.0], atol=1e-9)
    assert np.allclose(m.work_origin, [80.0, 80.0, 410.0], atol=1e-9)


def test_an_axis_within_the_unit_tolerance_is_made_unit(tmp_path):
    # norm 1 + 8e-10 is accepted (within 1e-9) and normalised: the machine's own check (1e-9)
    # would refuse the axis scaled once more instead
    text = URDF.replace('<axis xyz="0 0 1"/>\n    <limit lower="-6.3"', '<axis xyz="0 0 1.0000000008"/>\n    <limit lower="-6.3"')
    assert text != URDF
    m = _load(tmp_path, text)
    assert abs(np.linalg.norm(m.joints["C"].axis) - 1.0) < 1e-15


@pytest.mark.parametrize("limit", ['<limit lower="1" upper="1"/>'])
def test_equal_lower_and_upper_limits_are_refused(limit):
    with pytest.raises(DescriptionError, match="lower 1 is not below upper 1"):
        parse_urdf(_one_joint(f'<joint name="J" type="prismatic"><parent link="a"/><child link="b"/>'
                              f'<axis xyz="1 0 0"/>{limit}</joint>'), "r.urdf")


@pytest.mark.parametrize("limit", ['<limit lower="-1"/>', '<limit upper="1"/>', "", '<limit/>'])
def test_a_missing_lower_or_upper_limit_is_refused(limit):
    with pytest.raises(DescriptionError, match="needs lower and upper limits") as e:
        parse_urdf(_one_joint(f'<joint name="J" type="revolute"><parent link="a"/><child link="b"/>'
                              f'<axis xyz="1 0 0"/>{limit}</joint>'), "r.urdf")
    assert e.value.field == "joint J.limit"


def test_a_word_among_the_numbers_names_the_field():
    with pytest.raises(DescriptionError, match="expected 3 numbers") as e:
        parse_urdf(_one_joint('<joint name="J" type="fixed"><parent link="a"/><child link="b"/>'
                              '<origin xyz="0 a 0"/></joint>'), "r.urdf")
    assert e.value.field == "joint J.origin.xyz"


def test_invalid_xml_names_its_line():
    text = '<robot name="r">\n<link name="a"/>\n  <link name="b">\n</robot>\n'
    with pytest.raises(DescriptionError, match="not valid XML") as e:
        parse_urdf(text, "r.urdf")
    assert e.value.field == "line 4"          # the mismatched tag (column 2: not the line)


@pytest.mark.parametrize("encoding", ["bogus-enc", "shift_jis"])
def test_an_encoding_expat_cannot_use_is_a_description_error(encoding):
    # an unknown name (LookupError) or a multi-byte one (ValueError)
    raw = f'<?xml version="1.0" encoding="{encoding}"?><robot name="r"/>'.encode()
    with pytest.raises(DescriptionError, match="not valid XML") as e:
        parse_urdf(raw, "r.urdf")
    assert e.value.field == "<xml>"


@pytest.mark.parametrize("roll, axis", [(np.pi / 2, [0.0, -1.0, 0.0]), (-np.pi / 2, [0.0, 1.0, 0.0]),
                                        (np.pi, [0.0, 0.0, -1.0])])
def test_a_rotated_joint_axis_is_snapped_to_exact_components(tmp_path, roll, axis):
    # the C table mounted with a roll: R @ z leaves 6e-17 / 1 - 1e-16 that the reader makes exact
    from scipy.spatial.transform import Rotation

    r = repr(float(roll))
    text = URDF.replace('<origin xyz="0.03 -0.04 0.08"/><axis xyz="0 0 1"/>',
                        f'<origin xyz="0.03 -0.04 0.08" rpy="{r} 0 0"/><axis xyz="0 0 1"/>')
    text = text.replace('<origin xyz="0 0 0.02"/>', f'<origin xyz="0 0 0.02" rpy="{repr(-float(roll))} 0 0"/>')
    m = _load(tmp_path, text)
    raw = Rotation.from_euler("x", roll).as_matrix() @ [0.0, 0.0, 1.0]
    assert not np.array_equal(raw, axis)                 # the rotation alone is not exact
    assert m.joints["C"].axis.tolist() == axis


def test_points_and_lengths_of_a_urdf_description_are_read_and_checked(tmp_path):
    m = _load(tmp_path, task=TASK + "points: {P: [1, 2, 3]}\nlengths: {l1: 5}\n")
    assert m.points["P"].tolist() == [1.0, 2.0, 3.0] and m.lengths["l1"] == 5.0
    with pytest.raises(DescriptionError) as e:
        _load(tmp_path, task=TASK + "lengths: {l1: -5}\n")
    assert e.value.field == "lengths.l1"


def test_urdf_joints_and_links_are_immutable():
    joints, links = parse_urdf(_one_joint('<joint name="J" type="fixed"><parent link="a"/><child link="b"/></joint>'),
                               "r.urdf")
    with pytest.raises(dataclasses.FrozenInstanceError):
        joints["J"].parent = "b"
    with pytest.raises(dataclasses.FrozenInstanceError):
        links["b"].parent_joint = None


@pytest.mark.parametrize("xyz", ["0 0", "0 0 0 0", "0 nan 0", "0 inf 0"])
def test_a_wrong_count_or_a_non_finite_number_names_the_field(xyz):
    with pytest.raises(DescriptionError, match="expected 3 finite numbers") as e:
        parse_urdf(_one_joint(f'<joint name="J" type="fixed"><parent link="a"/><child link="b"/>'
                              f'<origin xyz="{xyz}"/></joint>'), "r.urdf")
    assert e.value.field == "joint J.origin.xyz"


@pytest.mark.parametrize("ends", ['<child link="b"/>', '<parent link="a"/>',
                                  '<parent link="q"/><child link="b"/>'])
def test_a_joint_must_name_a_parent_and_a_child_link_of_the_file(ends):
    with pytest.raises(DescriptionError, match="parent and child must name links") as e:
        parse_urdf(_one_joint(f'<joint name="J" type="fixed">{ends}</joint>'), "r.urdf")
    assert e.value.field == "joint J"


def test_errors_of_a_task_yaml_name_the_yaml_file(tmp_path):
    with pytest.raises(DescriptionError) as e:
        _load(tmp_path, task=TASK.replace("link: table_top", "link: tabel"))
    assert e.value.field == "work.link" and str(tmp_path / "t.yaml") in str(e.value)


def test_a_rotated_work_link_is_refused(tmp_path):
    with pytest.raises(DescriptionError, match="is rotated with respect to the base") as e:
        _load(tmp_path, URDF.replace('<origin xyz="0 0 0.02"/>', '<origin xyz="0 0 0.02" rpy="0 0 0.3"/>'))
    assert e.value.field == "work.link"


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_tool_axis_through_two_rotations_is_snapped_to_exact_components(tmp_path, sign):
    # the spindle rolled by 0.15 rad and rolled back by an adapter: the product leaves
    # +-0.9999999999999999 and 1e-18 that the reader makes exact
    text = URDF.replace('<link name="spindle"/>', '<link name="spindle"/><link name="adapter"/>')
    text = text.replace('<parent link="z_ram"/><child link="spindle"/>\n    <origin xyz="0.01 -0.02 0.15" rpy="0 0 0.3"/>',
                        '<parent link="z_ram"/><child link="adapter"/>\n    <origin xyz="0.01 -0.02 0.15" rpy="0.15 0 0.3"/>')
    text = text.replace("</robot>", '<joint name="adapter_mount" type="fixed"><parent link="adapter"/>'
                                    '<child link="spindle"/><origin rpy="-0.15 0 0"/></joint></robot>')
    assert text.count("adapter") == 4
    m = _load(tmp_path, text, TASK.replace("axis: [0, 0, 1]}", f"axis: [0, 0, {sign:g}]}}"))
    def Rx(t):
        return np.array([[1, 0, 0], [0, np.cos(t), -np.sin(t)], [0, np.sin(t), np.cos(t)]])
    Rz = np.array([[np.cos(0.3), -np.sin(0.3), 0], [np.sin(0.3), np.cos(0.3), 0], [0, 0, 1]])
    raw = Rz @ Rx(0.15) @ Rx(-0.15) @ [0.0, 0.0, sign]      # the matrices multiplied in doubles
    assert raw[2] != sign and abs(raw[2] - sign) < 1e-12 and raw[0] != 0.0  # not exact unsnapped
    assert m.tool_axis.tolist() == [0.0, 0.0, sign]
