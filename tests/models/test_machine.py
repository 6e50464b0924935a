"""Machine description: loading, validation errors that name the field, documented choices."""

import copy

import numpy as np
import pytest
import yaml

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.machine import load_machine, machine_from_dict


def raw(machine):
    return machine.to_dict()


def test_embedded_machine_has_the_papers_numbers(machine):
    # seed 000, Sect. 3 (P_A1 x corrected to the coaxial value, see the YAML notes)
    assert machine.points["P_A2"].tolist() == [-600.35, 637.486, 1271.823]
    assert machine.points["O_t"].tolist() == [-600.35, 637.486, 1838.823]
    assert machine.points["O_w"].tolist() == [2205.0, -481.27, 1502.977]
    assert machine.points["P_A1"][1:].tolist() == [106.23, 2524.891]
    assert machine.lengths == {"l_T1": 478.5, "l_T2": 567.0, "l12": 4420.0, "l23": 1400.0}
    # limits admit the envelope around the example
    for a in ("A1", "A2"):
        lo, hi = machine.limits(a)
        assert lo <= np.radians(-30) and hi >= np.radians(30)
    lo, hi = machine.limits("B")
    assert lo <= np.radians(-3) and hi >= np.radians(3)


def test_every_limit_is_marked_assumed(machine):
    assert all(j.assumed for j in machine.joints.values())
    assert all(c.assumed for c in machine.columns.values())
    assert machine.supports.direction.tolist() == [0, 0, 1]


def test_column_layout_reads_the_named_lengths(machine):
    assert machine.columns["Z3"].at.tolist() == [-4420.0, 1400.0, 0.0]
    assert machine.columns["Z1"].at.tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["points"].pop("O_w"), "joints.B.point"),
    (lambda d: d["work"].__setitem__("origin", "O_x"), "work.origin"),
    (lambda d: d["points"].__setitem__("P_A2", [1, 2]), "points.P_A2"),
    (lambda d: d["points"].__setitem__("P_A2", [1, "a", 3]), "points.P_A2[1]"),
    (lambda d: d["lengths"].__setitem__("l_T1", -3), "lengths.l_T1"),
    (lambda d: d["lengths"].__setitem__("l_T2", 560), "lengths.l_T2"),
    (lambda d: d["joints"]["A2"].__setitem__("type", "screw"), "joints.A2.type"),
    (lambda d: d["joints"]["A2"].__setitem__("axis", [1, 1, 0]), "joints.A2.axis"),
    (lambda d: d["joints"]["A2"].__setitem__("point", "P_nowhere"), "joints.A2.point"),
    (lambda d: d["joints"]["X"].__setitem__("limits", [5, -5]), "joints.X.limits"),
    (lambda d: d["joints"]["X"].pop("limits"), "joints.X.limits"),
    (lambda d: d["joints"].pop("Z5"), "opposed_tool.chain"),
    (lambda d: d.__setitem__("tool_chain", ["X", "Q"]), "tool_chain"),
    (lambda d: d["supports"]["columns"]["Z3"].__setitem__("at", ["-l99", 0, 0]), "supports.columns.Z3.at[0]"),
    (lambda d: d["opposed_tool"].__setitem__("axis", [0, 0, -2]), "opposed_tool.axis"),
    (lambda d: d["tool"].__setitem__("axis", [0, 0, 0.5]), "tool.axis"),
    (lambda d: d.pop("name"), "name"),
    (lambda d: d.__setitem__("colour", "red"), "colour"),
    (lambda d: d["joints"]["X"].__setitem__("speed", 3), "joints.X.speed"),
    (lambda d: d["tool"].__setitem__("tip", [0, 0, 0]), "tool.tip"),
    (lambda d: d["supports"]["columns"].__setitem__("Z", {"at": [0, 0, 0], "limits": [-1, 1]}),
     "supports.columns.Z"),
    (lambda d: d["points"].__setitem__("A1", [0, 0, 0]), "joints.A1"),
    (lambda d: d["supports"]["columns"].__setitem__("O_t", {"at": [0, 0, 0], "limits": [-1, 1]}),
     "supports.columns.O_t"),
    (lambda d: d.__setitem__("work_chain", ["Z", "B", "Z"]), "work_chain"),
    (lambda d: d.__setitem__("work_chain", ["X", "B"]), "work_chain"),
    (lambda d: d.__setitem__("report", ["X", "Q"]), "report"),
    (lambda d: d.__setitem__("locked", {"Q": 0}), "locked.Q"),
    (lambda d: d["joints"]["X"].__setitem__("virtual", "yes"), "joints.X.virtual"),
])
def test_malformed_description_names_the_field(machine, mutate, field):
    d = raw(machine)
    mutate(d)
    with pytest.raises(DescriptionError) as e:
        machine_from_dict(d, source="m.yaml")
    assert e.value.field == field
    assert field in str(e.value) and "m.yaml" in str(e.value)


def test_bad_yaml_file_names_the_line(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("name: x\npoints: [1, 2\n")
    with pytest.raises(DescriptionError, match="line"):
        load_machine(f)


def test_missing_file(tmp_path):
    with pytest.raises(DescriptionError, match="cannot read"):
        load_machine(tmp_path / "nope.yaml")


def test_round_trip_through_yaml(machine, tmp_path):
    f = tmp_path / "m.yaml"
    f.write_text(yaml.safe_dump(raw(machine)))
    m2 = load_machine(f)
    assert m2.flat_parameters() == machine.flat_parameters()
    assert m2.axes == machine.axes and m2.checked_axes == machine.checked_axes
    assert m2.structure() == machine.structure()


def test_printed_P_A1_contradicts_coaxiality(machine):
    """With the printed x = 630.35 the derived compatibility condition fails (Eq. 15)."""
    from drillrivet.generated import seed000_gantry as closed_form
    params = machine.flat_parameters()
    params["P_A1_x"] = 630.35
    (expr, value), = closed_form.compatibility(params)
    assert value == pytest.approx(630.35 - (-600.35))   # 1230.7 mm beside the bucking bar


def test_machine_is_hashable_and_compared_by_identity(machine):
    assert machine == machine and hash(machine) == hash(machine)
    assert {machine: 1}[machine] == 1
    other = machine.with_limits()
    assert other != machine


def test_duplicate_yaml_key_names_key_and_line(tmp_path):
    f = tmp_path / "dup.yaml"
    text = (load_text := __import__("drillrivet.models.fields", fromlist=["data_file"]).data_file(
        "seed000_gantry.yaml").read_text())
    lines = text.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("  Y2:"))
    lines.insert(k + 1, lines[k])        # Y2 given twice
    f.write_text("\n".join(lines) + "\n")
    with pytest.raises(DescriptionError) as e:
        load_machine(f)
    assert e.value.field == f"line {k + 2}" and "'Y2'" in str(e.value) and f"line {k + 1}" in str(e.value)
    del load_text


def test_roles_and_accessors(machine):
    assert machine.tool_point.tolist() == machine.points["O_t"].tolist()
    assert machine.tool_axis.tolist() == [0, 0, 1]
    assert machine.work_origin.tolist() == machine.points["O_w"].tolist()
    assert machine.axes == ("X", "Y1", "Y2", "Z1", "Z2", "Z3", "Z4", "Z5", "A1", "A2", "B")
    assert machine.checked_axes == ("X", "Y1", "Y2", "Z", "Z1", "Z2", "Z3", "Z4", "Z5", "A1", "A2", "B")
    assert machine.rotary_axes == ("A1", "A2", "B")
    # the opposed tip P_A1 + l_T1 * axis, computed independently
    tip = np.array([-600.35, 106.23, 2524.891]) + 478.5 * np.array([0, 0, -1.0])
    assert np.allclose(machine.upper_tool_tip, tip, atol=0)


def test_machine_is_immutable_and_replace_validates(machine):
    import dataclasses
    with pytest.raises(dataclasses.FrozenInstanceError):
        machine.name = "x"
    with pytest.raises(TypeError):
        machine.joints["X"] = None
    for arr in (machine.tool_point, machine.points["O_w"], machine.joints["A2"].axis,
                machine.columns["Z3"].at, machine.opposed_tool.tip):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 1.0
    import dataclasses as dc
    m3 = machine.replace(joints={**machine.joints, "X": dc.replace(machine.joints["X"], assumed=False)})
    with pytest.raises(TypeError):
        m3.joints["X"] = None
    m2 = machine.replace(limits={"A2": (-10, 10), "Z3": (-100, 100)})
    assert m2.limits("A2") == pytest.approx((np.radians(-10), np.radians(10)))
    assert m2.limits("Z3") == (-100.0, 100.0) and machine.limits("Z3") == (-800.0, 300.0)
    with pytest.raises(DescriptionError, match="min 10 is not below max -10"):
        machine.replace(limits={"A2": (10, -10)})
    with pytest.raises(DescriptionError, match="no such joint"):
        machine.replace(limits={"Q": (0, 1)})
    with pytest.raises(DescriptionError, match="unknown joint"):
        machine.replace(tool_chain=("X", "Q"))
    with pytest.raises(DescriptionError, match="l_T2"):       # the distance check still runs
        machine.replace(points={"O_t": [-600.35, 637.486, 1838.0]})
    moved = machine.replace(points={"P_A2": [-600.35, 637.486, 1272.0], "O_t": [-600.35, 637.486, 1839.0]})
    assert moved.joints["A2"].point.tolist() == [-600.35, 637.486, 1272.0]
    assert moved.tool_point.tolist() == [-600.35, 637.486, 1839.0]
    assert machine.tool_point.tolist() == [-600.35, 637.486, 1838.823]


def test_structure_key_ignores_geometry_but_not_structure(machine):
    moved = machine.replace(points={"O_w": [2000.0, 0.0, 1500.0]})
    assert moved.structure_key() == machine.structure_key()
    import dataclasses
    joints = dict(machine.joints)
    joints["A2"] = dataclasses.replace(joints["A2"], axis=np.array([0.0, 1.0, 0.0]))
    assert machine.replace(joints=joints).structure_key() != machine.structure_key()


def test_yaml_1_1_booleans_are_not_read_from_words(machine):
    # YAML 1.1 reads on/off/yes/no as booleans; the loader reads only true/false
    from drillrivet.models.fields import parse_yaml
    assert parse_yaml("on: yes\n", "t") == {"on": "yes"}
    assert machine.opposed_tool.on == 0.0
