"""Issue 25, the machine description's edges (models/machine*.py): each test fails on a mutant
that the description's other tests let live (``make mutation``; tests/mutation/equivalents.txt
lists the rest).

The machines are the shipped seed 000 gantry (opposed tool, supports, named points and lengths)
and the XYZAC table-table (none of those), edited in one place; every expected number is read
off the YAML files by hand (models/data/*.yaml).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.machine import load_machine
from _machine_edits import _edited, _field


# --- roles ------------------------------------------------------------------------------------

def test_a_machine_without_an_opposed_tool_has_no_upper_roles(xyzac, seed):
    assert xyzac.opposed_tip is None and xyzac.opposed_tool is None
    assert dict(xyzac.chains) == {"lower": ("X", "Y", "Z"), "bracket": ("A", "C")}
    assert list(xyzac.tool_axes) == ["lower"]
    assert _field(lambda: xyzac.upper_tool_tip) == "opposed_tool"
    # seed 000: P_A1 + l_T1 * (0, 0, -1)
    assert seed.opposed_tip.tolist() == [-600.35, 106.23, 2524.891 - 478.5]
    assert seed.chains["upper"] == ("X", "Y1", "Z5", "A1")
    assert seed.tool_axes["upper"].tolist() == [0.0, 0.0, -1.0]


def test_unreported_and_locked_joints_leave_the_axes(xyzac):
    def edit(d):
        d["joints"]["B"] = {"type": "revolute", "axis": [0, 1, 0], "point": [0, 0, 650], "limits": [-30, 30]}
        d["tool_chain"] = ["X", "Y", "Z", "B"]
        d["locked"] = {"B": 10}
        d["joints"]["Y"]["reported"] = False
    m = _edited(xyzac, edit)
    assert m.axes == ("X", "Z", "A", "C")
    assert m.checked_axes == ("X", "Z", "A", "C", "Y")      # no columns: the hidden Y appended
    assert m.rotary_axes == ("A", "C")
    assert m.structure()["locked"] == {"B": math.radians(10)}
    assert m.to_dict()["locked"] == {"B": pytest.approx(10.0, abs=1e-12)}
    assert m.to_dict()["joints"]["Y"]["reported"] is False


def test_limits_units_and_rotary_of_joints_and_columns(seed):
    assert seed.limits("Z3") == (-800.0, 300.0) and seed.unit("Z3") == "mm" and not seed.is_rotary("Z3")
    assert seed.unit("A1") == "deg" and seed.is_rotary("A1") and seed.unit("X") == "mm"
    assert not seed.is_rotary("Q")
    assert _field(lambda: seed.limits("Q")) == "Q"


def test_repr_and_html_show_the_description(xyzac):
    text = repr(xyzac)
    assert text.startswith("Machine('xyzac-table-table': tool chain X, Y, Z; work chain A, C; axes X [-600, 600] mm")
    assert "A [-115, 115] deg" in text
    tilted = _edited(xyzac, lambda d: d["joints"]["A"].__setitem__("axis", [0.6, 0.8, 0.0]))
    html = tilted._repr_html_()
    assert "tool point (0.000, 0.000, 650.000) mm" in html and "work origin (0.000, 35.000, 230.000) mm" in html
    assert "<td>x</td>" in html                                   # X: an axis of the base
    assert "(0.6000, 0.8000, 0.0000)" in html and "<td>tool</td>" in html and "<td>work</td>" in html


def test_the_roles_of_a_machine_without_names(xyzac):
    def edit(d):
        d["tool"]["point"] = [0.0, 0.0, 650.0]
        d["work"]["origin"] = [0.0, 35.0, 230.0]
        d["joints"]["A"]["point"] = [0.0, 20.0, 150.0]
    m = _edited(xyzac, edit)
    assert m.point_parameter("tool")[0] == "tool_point" and m.point_parameter("work")[0] == "work_origin"
    assert m.point_parameter("A")[0] == "A_point" and m.point_parameter("C")[0] == "C_centre"
    p = m.flat_parameters()
    assert p["tool_point_z"] == 650.0 and p["work_origin_y"] == 35.0 and p["A_point_y"] == 20.0
    assert set(m.structure()["parameters"]) == set(p)
    # numbers written where names were: the description round-trips as numbers
    d = m.to_dict()
    assert d["tool"]["point"] == [0.0, 0.0, 650.0] and d["joints"]["A"]["point"] == [0.0, 20.0, 150.0]


def test_an_opposed_tool_given_by_numbers(seed):
    def edit(d):
        d["opposed_tool"]["point"] = [-600.35, 106.23, 2046.391]
        d["opposed_tool"].pop("offset")
        d["opposed_tool"]["on_axis"] = 2.5
    m = _edited(seed, edit)
    assert not m.opposed_tool.symbolic and m.opposed_tool.on == 2.5
    p = m.flat_parameters()
    assert [p["opposed_tip_x"], p["opposed_tip_y"], p["opposed_tip_z"]] == [-600.35, 106.23, 2046.391]
    assert "l_T1" not in p
    assert m.structure()["opposed_tool"] == (("X", "Y1", "Z5", "A1"), (0, 0, -1), 2.5)
    d = m.to_dict()["opposed_tool"]
    assert d["point"] == [-600.35, 106.23, 2046.391] and "offset" not in d and d["on_axis"] == 2.5


def test_an_opposed_tool_offset_by_a_number_or_a_negated_length(seed):
    m = _edited(seed, lambda d: d["opposed_tool"].__setitem__("offset", 400.0))
    assert m.opposed_tip.tolist() == [-600.35, 106.23, 2524.891 - 400.0]
    assert m.to_dict()["opposed_tool"]["offset"] == 400.0
    assert not m.opposed_tool.symbolic and "opposed_tip_z" in m.flat_parameters()
    m2 = _edited(seed, lambda d: d["opposed_tool"].__setitem__("offset", "-l_T1"))
    assert m2.opposed_tip.tolist() == [-600.35, 106.23, 2524.891 + 478.5]
    assert m2.opposed_tool.offset_name is None


def test_structure_numbers_are_ints_where_integral(seed):
    s = seed.structure()
    assert s["tool_axis"] == (0, 0, 1) and all(type(x) is int for x in s["tool_axis"])
    assert s["supports"] == ((0, 0, 1), ("Z1", "Z2", "Z3", "Z4"))
    assert all(type(x) is int for x in s["joints"]["A1"][1])
    key = seed.structure_key()
    assert len(key) == 16 and int(key, 16) >= 0


def test_the_shipped_machines_keys_find_their_committed_modules():
    # drillrivet/generated's registry was written by codegen from the keys: a key computed
    # differently (another serialisation of the structure) would miss every shipped module
    from drillrivet.generated import MODULES
    from drillrivet.models.machine import shipped_machines

    keys = {load_machine(short).structure_key(): short for short in shipped_machines()}
    assert {MODULES[k][1] for k in keys if k in MODULES} == {load_machine(s).name for s in keys.values()}


# --- replace ------------------------------------------------------------------------------

def test_replace_lengths_moves_the_opposed_tip(seed):
    m = seed.replace(lengths={"l_T1": 500.0})
    assert m.opposed_tip.tolist() == [-600.35, 106.23, 2524.891 - 500.0]
    assert m.opposed_tool.offset == 500.0 and seed.opposed_tool.offset == 478.5
    m2 = seed.replace(points={"P_A1": [-600.35, 100.0, 2500.0]})
    assert m2.opposed_tip.tolist() == [-600.35, 100.0, 2500.0 - 478.5]
    assert m2.joints["A1"].point.tolist() == [-600.35, 100.0, 2500.0]
    assert m2.work_origin.tolist() == seed.work_origin.tolist()


def test_replace_refuses_unknown_names_and_bad_values(seed):
    assert _field(lambda: seed.replace(points={"Q": [0, 0, 0]})) == "points.Q"
    assert _field(lambda: seed.replace(lengths={"Q": 1.0})) == "lengths.Q"
    assert _field(lambda: seed.replace(lengths={"l12": -1.0})) == "lengths.l12"
    assert _field(lambda: seed.replace(points={"O_w": [0, 0]})) == "points.O_w"
    assert _field(lambda: seed.replace(colour="red")) == "colour"
    assert _field(lambda: seed.replace(lengths={"l_T2": 560.0})) == "lengths.l_T2"    # the check


def test_replace_moves_the_work_origin_by_its_name(xyzac):
    m = xyzac.replace(points={"O_table": [1.0, 2.0, 3.0]})
    assert m.work_origin.tolist() == [1.0, 2.0, 3.0] and m.tool_point.tolist() == [0.0, 0.0, 650.0]
    same = xyzac.replace()
    assert same is not xyzac and same.structure() == xyzac.structure()


def test_replace_limits_of_a_machine_without_supports(xyzac):
    m = xyzac.replace(limits={"X": (-10, 10), "A": (-20, 20)})
    assert m.limits("X") == (-10.0, 10.0) and m.supports is None
    assert m.limits("A") == pytest.approx((math.radians(-20), math.radians(20)))
    assert m.with_limits(C=(-90, 90)).limits("C") == pytest.approx((-math.pi / 2, math.pi / 2))


def test_columns_written_as_numbers_stay_put(seed):
    m = _edited(seed, lambda d: d["supports"]["columns"]["Z3"].__setitem__("at", [-4420.0, 1400.0, 0.0]))
    m2 = m.replace(lengths={"l12": 4000.0})
    assert m2.columns["Z3"].at.tolist() == [-4420.0, 1400.0, 0.0]      # a number, not l12
    assert m2.columns["Z4"].at.tolist() == [-4000.0, 0.0, 0.0]         # written -l12
    assert m.to_dict()["supports"]["columns"]["Z3"]["at"] == [-4420.0, 1400.0, 0.0]


# --- invariants of a constructed Machine (checked after replace too) --------------------------

def test_invariants_are_checked_after_replace(seed, xyzac):
    j = dict(xyzac.joints)

    def with_joint(name, **kw):
        return lambda: xyzac.replace(joints={**j, name: dataclasses.replace(j[name], **kw)})
    assert _field(with_joint("A", type="screw")) == "joints.A.type"
    assert _field(with_joint("A", axis=np.array([1.0 + 2e-9, 0.0, 0.0]))) == "joints.A.axis"
    xyzac.replace(joints={**j, "A": dataclasses.replace(j["A"], axis=np.array([1.0 + 5e-10, 0.0, 0.0]))})
    assert _field(with_joint("A", point=None)) == "joints.A.point"
    assert _field(with_joint("X", limits=(1.0, 1.0))) == "joints.X.limits"
    assert _field(lambda: xyzac.replace(tool_chain=("X", "Y", "Z", "X"))) == "tool_chain"
    assert _field(lambda: xyzac.replace(work_chain=("A", "C", "Z"))) == "work_chain"
    assert _field(lambda: xyzac.replace(work_chain=("A",))) == "joints.C"            # in no chain
    assert _field(lambda: xyzac.replace(locked={"Q": 0.0})) == "locked.Q"
    assert _field(lambda: xyzac.replace(report=("X", "X"))) == "report"
    assert _field(lambda: xyzac.replace(report=("X", "Q"))) == "report"
    assert _field(lambda: dataclasses.replace(xyzac, points={**xyzac.points, "X": np.zeros(3)})) == "joints.X"
    assert _field(lambda: seed.replace(checks={"l_T2": ("P_A2", "Q")})) == "checks.l_T2"
    assert _field(lambda: seed.replace(checks={"l99": ("P_A2", "O_t")})) == "checks.l99"
    assert _field(lambda: seed.replace(opposed_tool=dataclasses.replace(
        seed.opposed_tool, chain=("X", "Y1", "Z5", "Q")))) == "opposed_tool.chain"
    # a printed length within LENGTH_TOL (1e-6 mm) of its points is accepted, beyond refused
    seed.replace(lengths={"l_T2": 567.0 + 0.9e-6})
    assert _field(lambda: seed.replace(lengths={"l_T2": 567.0 + 2e-6})) == "lengths.l_T2"
    # every joint in a chain: the opposed chain counts
    assert seed.joints["Y1"] and "Y1" not in seed.tool_chain + seed.work_chain


def test_points_given_as_writeable_arrays_are_copied_read_only(xyzac):
    p = np.array([1.0, 2.0, 3.0])
    m = dataclasses.replace(xyzac, points={**xyzac.points, "P_new": p})
    p[0] = 99.0
    assert m.points["P_new"].tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError, match="read-only"):
        m.points["P_new"][0] = 5.0
    m2 = dataclasses.replace(xyzac, points={**xyzac.points, "P_list": [1, 2, 3]})   # a list too
    assert m2.points["P_list"].tolist() == [1.0, 2.0, 3.0] and not m2.points["P_list"].flags.writeable


def test_joint_flags_default_when_not_written(xyzac):
    m = _edited(xyzac, lambda d: d["joints"]["X"].pop("assumed"))
    x = m.joints["X"]
    assert (x.assumed, x.virtual, x.reported) == (False, False, True) and m.joints["Y"].assumed is True


def test_html_rows_name_each_joints_chain(seed, xyzac):
    html = seed._repr_html_()
    assert "<tr><td>Z</td><td>prismatic</td><td>z</td><td>[-800, 300] mm</td><td>virtual</td></tr>" in html
    assert "<tr><td>Y1</td><td>prismatic</td><td>y</td><td>[-1200, 800] mm</td><td>opposed</td></tr>" in html
    assert "<tr><td>Z3</td><td>column</td><td>z</td><td>[-800, 300] mm</td><td>support</td></tr>" in html
    assert "<tr><td>A</td><td>revolute</td><td>x</td><td>[-115, 115] deg</td><td>work</td></tr>" in xyzac._repr_html_()
    down = _edited(xyzac, lambda d: d["joints"]["Z"].__setitem__("axis", [0, 0, -1]))
    assert "<tr><td>Z</td><td>prismatic</td><td>-z</td>" in down._repr_html_()       # a signed label
    locked = _edited(xyzac, lambda d: d.__setitem__("locked", {"C": 0}))
    assert "<td>C</td><td>revolute</td><td>z</td><td>[-360, 360] deg</td><td>locked</td>" in locked._repr_html_()


# --- loading, the catalogue and the paper's example ------------------------------------------

def test_a_file_is_loaded_by_a_string_path_and_a_path_is_never_a_short_name(tmp_path):
    from pathlib import Path

    import yaml

    f = tmp_path / "m.yaml"
    f.write_text(yaml.safe_dump(load_machine("xyzac").to_dict()))
    assert load_machine(str(f)).name == "xyzac-table-table"
    with pytest.raises(DescriptionError, match="cannot read"):
        load_machine(Path("xyzac"))          # a Path is a file, not a shipped machine's name


def test_resolve_machine_takes_a_name_a_path_or_a_machine(tmp_path, xyzac):
    import yaml

    from drillrivet.foundation.errors import ArgumentError
    from drillrivet.models.machine import default_machine, resolve_machine

    f = tmp_path / "m.yaml"
    f.write_text(yaml.safe_dump(xyzac.to_dict()))
    assert resolve_machine("xyzac").name == "xyzac-table-table"
    assert resolve_machine(f).name == resolve_machine(str(f)).name == "xyzac-table-table"
    assert resolve_machine(xyzac) is xyzac and resolve_machine(None) is default_machine()
    with pytest.raises(ArgumentError, match="got int"):
        resolve_machine(42)


def test_the_example_has_the_papers_numbers():
    from drillrivet.models.machine import load_example

    ex = load_example()
    assert ex.point.tolist() == [-3009.117, 533.120, 522.966]
    assert ex.normal.tolist() == [-0.0077771, -0.310949, 0.950395]
    assert len(ex.table1) == 10 and ex.table1["X"] == (-199.387, 3) and ex.table1["A1"] == (18.1164, 4)
    assert ex.table2["bucking_bar"].tolist() == [-799.922, 51.851, 1810.715] and len(ex.table2) == 3
    assert hash(ex) == hash(ex) and ex != load_example()        # compared by identity
    with pytest.raises(dataclasses.FrozenInstanceError):
        ex.point = None


@pytest.mark.parametrize("dec, ok", [(0, True), (15, True), (16, False), (-1, False), (True, False),
                                     (1.5, False), ("3", False)])
def test_example_decimals_are_an_integer_0_to_15(tmp_path, dec, ok):
    import yaml

    from drillrivet.models.fields import data_file
    from drillrivet.models.machine import load_example

    d = yaml.safe_load(data_file("seed000_example.yaml").read_text())
    d["table1"]["X"]["decimals"] = dec
    f = tmp_path / "ex.yaml"
    f.write_text(yaml.safe_dump(d))
    if ok:
        assert load_example(f).table1["X"] == (-199.387, dec)
    else:
        with pytest.raises(DescriptionError) as e:
            load_example(f)
        assert e.value.field == "table1.X.decimals"


@pytest.mark.parametrize("key, value, field", [("point", [1, 2], "target.point"),
                                               ("normal", [0, 0, 1, 0], "target.normal")])
def test_example_target_vectors_have_three_components(tmp_path, key, value, field):
    import yaml

    from drillrivet.models.fields import data_file
    from drillrivet.models.machine import load_example

    d = yaml.safe_load(data_file("seed000_example.yaml").read_text())
    d["target"][key] = value
    f = tmp_path / "ex.yaml"
    f.write_text(yaml.safe_dump(d))
    with pytest.raises(DescriptionError) as e:
        load_example(f)
    assert e.value.field == field


# --- the parts and the value readers -----------------------------------------------------------

def test_parts_are_immutable_and_compared_by_identity(seed):
    from drillrivet.models.machine import Column, Supports

    j, col, ot = seed.joints["A1"], seed.columns["Z3"], seed.opposed_tool
    for part, name in ((j, "name"), (col, "name"), (seed.supports, "direction"), (ot, "on")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(part, name, None)
        assert hash(part) == hash(part) and part != dataclasses.replace(part)
    from drillrivet.models.machine import Joint

    jd = Joint("J", "prismatic", [1.0, 0.0, 0.0], (-1.0, 1.0))            # a list: frozen to an array
    assert isinstance(jd.axis, np.ndarray) and not jd.axis.flags.writeable
    assert (jd.point, jd.point_name, jd.virtual, jd.assumed, jd.reported) == (None, None, False, False, True)
    assert jd.unit == "mm" and not jd.revolute
    c = Column("c", np.zeros(3), (-1.0, 1.0))
    assert c.assumed is False and c.at_lengths == (None, None, None)
    s = Supports(np.array([0.0, 0.0, 1.0]), {"c": c})
    with pytest.raises(TypeError):
        s.columns["d"] = c                              # a plain dict is frozen too


def test_an_opposed_tool_on_a_named_point_without_offset_is_symbolic(seed):
    m = _edited(seed, lambda d: d["opposed_tool"].pop("offset"))
    assert m.opposed_tool.symbolic and m.opposed_tool.offset == 0.0
    assert m.opposed_tip.tolist() == [-600.35, 106.23, 2524.891]
    p = m.flat_parameters()
    assert p["P_A1_z"] == 2524.891 and "l_T1" not in p and "opposed_tip_z" not in p


def test_equal_limits_and_bad_chains_are_refused(xyzac):
    def bad(edit):
        return _field(lambda: _edited(xyzac, edit))
    assert bad(lambda d: d["joints"]["X"].__setitem__("limits", [5, 5])) == "joints.X.limits"
    with pytest.raises(DescriptionError, match="min 5 is not below max 5"):       # the reader's own check
        _edited(xyzac, lambda d: d["joints"]["X"].__setitem__("limits", [5, 5]))
    assert bad(lambda d: d.__setitem__("tool_chain", "XYZ")) == "tool_chain"
    assert bad(lambda d: d.__setitem__("tool_chain", ["X", 1])) == "tool_chain"
    assert bad(lambda d: d.pop("tool_chain")) == "tool_chain"


def test_an_unknown_point_message_lists_the_points_or_none(xyzac):
    def edit(d):
        d.pop("points")
        d["tool"]["point"] = "T_tip"
        d["work"]["origin"] = [0, 35, 230]
        for j in ("A", "C"):
            d["joints"][j]["point"] = [0, 0, 0]
    with pytest.raises(DescriptionError, match=r"unknown point 'T_tip' \(points: none\)"):
        _edited(xyzac, edit)
    with pytest.raises(DescriptionError, match=r"\(points: A_pivot, C_centre, O_table, T_tip\)"):
        _edited(xyzac, lambda d: d["tool"].__setitem__("point", "Q"))


def test_an_opposed_tool_without_on_axis_has_its_tip_on_the_main_tool_point(seed):
    from drillrivet.models.machine import OpposedTool

    m = _edited(seed, lambda d: d["opposed_tool"].pop("on_axis"))
    assert m.opposed_tool.on == 0.0 and m.structure()["opposed_tool"][2] == 0
    ot = OpposedTool(("X",), np.zeros(3), np.array([0.0, 0.0, -1.0]))
    assert ot.on == 0.0 and ot.offset == 0.0 and ot.point_name is None and not ot.symbolic
