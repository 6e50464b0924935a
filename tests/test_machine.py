"""Machine description: loading, validation errors that name the field, documented choices."""

import copy

import numpy as np
import pytest
import yaml

from drillrivet.errors import DescriptionError
from drillrivet.models.machine import load_machine, machine_from_dict


def raw(machine):
    return copy.deepcopy(dict(machine.raw))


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


def test_column_layout_reads_the_named_lengths(machine):
    assert machine.columns["Z3"].at.tolist() == [-4420.0, 1400.0, 0.0]
    assert machine.columns["Z1"].at.tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d["points"].pop("O_w"), "points.O_w"),
    (lambda d: d["points"].__setitem__("P_A2", [1, 2]), "points.P_A2"),
    (lambda d: d["points"].__setitem__("P_A2", [1, "a", 3]), "points.P_A2[1]"),
    (lambda d: d["lengths"].__setitem__("l_T1", -3), "lengths.l_T1"),
    (lambda d: d["lengths"].__setitem__("l_T2", 560), "lengths.l_T2"),
    (lambda d: d["joints"]["A2"].__setitem__("type", "screw"), "joints.A2.type"),
    (lambda d: d["joints"]["A2"].__setitem__("axis", [1, 1, 0]), "joints.A2.axis"),
    (lambda d: d["joints"]["A2"].__setitem__("point", "P_nowhere"), "joints.A2.point"),
    (lambda d: d["joints"]["X"].__setitem__("limits", [5, -5]), "joints.X.limits"),
    (lambda d: d["joints"]["X"].pop("limits"), "joints.X.limits"),
    (lambda d: d["joints"].pop("Z5"), "joints.Z5"),
    (lambda d: d["chains"].__setitem__("lower", ["X", "Q"]), "chains.lower"),
    (lambda d: d["columns"]["Z3"].__setitem__("at", ["-l99", 0, 0]), "columns.Z3.at[0]"),
    (lambda d: d["tool_axes"].__setitem__("upper", [0, 0, -2]), "tool_axes.upper"),
    (lambda d: d.pop("name"), "name"),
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
    assert m2.structure() == machine.structure()


def test_printed_P_A1_contradicts_coaxiality(machine):
    """With the printed x = 630.35 the derived compatibility condition fails (Eq. 15)."""
    from drillrivet import closed_form
    params = machine.flat_parameters()
    params["P_A1_x"] = 630.35
    (expr, value), = closed_form.compatibility(params)
    assert value == pytest.approx(630.35 - (-600.35))   # 1230.7 mm beside the bucking bar


def test_machine_is_hashable_and_compared_by_identity(machine):
    assert machine == machine and hash(machine) == hash(machine)
    assert {machine: 1}[machine] == 1
    other = machine.with_limits()
    assert other != machine
