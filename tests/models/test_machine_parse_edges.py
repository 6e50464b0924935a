"""Issue 25, the machine description's parsing and serialisation edges (models/machine_parse.py,
machine_values.py, machine_serial.py): each test fails on a mutant that the description's other
tests let live (``make mutation``). The machines (conftest.py) and helpers (_machine_edits.py) as in
test_machine_edges.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.machine import load_machine
from _machine_edits import _edited, _field


# --- parsing: the sections of a plain description ---------------------------------------------

@pytest.mark.parametrize("edit, field", [
    (lambda d: d["tool"].__setitem__("link", "spindle"), "tool.link"),
    (lambda d: d.__setitem__("report", "X"), "report"),
    (lambda d: d.__setitem__("report", ["X", 1]), "report"),
    (lambda d: d.__setitem__("limits", {"X": [-1, 1]}), "limits"),
    (lambda d: d.__setitem__("source", 3), "source"),
    (lambda d: d.__setitem__("checks", {"l": ["A_pivot"]}), "checks.l"),
    (lambda d: d.__setitem__("checks", {"l": ["A_pivot", 3]}), "checks.l"),
    (lambda d: d["joints"]["X"].pop("axis"), "joints.X.axis"),
    (lambda d: d["joints"]["X"].__setitem__("point", [0, 0, 0]), "joints.X.point"),
    (lambda d: d["joints"]["A"].pop("point"), "joints.A.point"),
    (lambda d: d["joints"]["A"].__setitem__("limits", [1, 2, 3]), "joints.A.limits"),
    (lambda d: d["joints"]["A"].__setitem__("limits", "wide"), "joints.A.limits"),
    (lambda d: d.__setitem__("tool", []), "tool"),
    (lambda d: d.__setitem__("tool", {}), "tool"),
    (lambda d: d.pop("work"), "work"),
    (lambda d: d.__setitem__("points", [1, 2, 3]), "points"),
    (lambda d: d["joints"]["X"].__setitem__("reported", 1), "joints.X.reported"),
    (lambda d: d["joints"]["X"].__setitem__("assumed", "no"), "joints.X.assumed"),
    (lambda d: d.__setitem__("locked", {"X": 700}), "locked.X"),
])
def test_malformed_sections_name_the_field(xyzac, edit, field):
    assert _field(lambda: _edited(xyzac, edit)) == field


def test_a_tool_offset_moves_the_tool_point_along_the_tool_axis(xyzac):
    m = _edited(xyzac, lambda d: d["tool"].__setitem__("offset", 10.0))
    assert m.tool_point.tolist() == [0.0, 0.0, 660.0] and m.tool_point_name is None
    assert m.point_parameter("tool")[0] == "tool_point"
    m2 = _edited(xyzac, lambda d: (d.__setitem__("lengths", {"l": 4.0}), d["tool"].__setitem__("offset", "-l")))
    assert m2.tool_point.tolist() == [0.0, 0.0, 646.0]
    assert m2.to_dict()["tool"]["point"] == [0.0, 0.0, 646.0]           # written as the point it is


def test_a_prismatic_joint_is_locked_in_mm(xyzac):
    m = _edited(xyzac, lambda d: d.__setitem__("locked", {"Y": 12.5}))
    assert m.locked == {"Y": 12.5} and m.axes == ("X", "Z", "A", "C")
    assert m.to_dict()["locked"] == {"Y": 12.5}


def test_an_axis_typed_to_four_digits_is_normalised_with_a_warning(xyzac):
    import warnings

    from drillrivet.foundation.errors import DescriptionWarning

    with warnings.catch_warnings():
        warnings.simplefilter("error", DescriptionWarning)        # unit axes: no warning
        assert load_machine("xyzac").joints["A"].axis.tolist() == [1.0, 0.0, 0.0]

    with pytest.warns(DescriptionWarning, match=r"edited.yaml: field 'joints.A.axis': norm 0.999990409954, normalised"):
        m = _edited(xyzac, lambda d: d["joints"]["A"].__setitem__("axis", [0, 0.7071, 0.7071]))
    assert abs(np.linalg.norm(m.joints["A"].axis) - 1.0) < 1e-15
    assert m.joints["A"].axis[1] == m.joints["A"].axis[2] == pytest.approx(math.sqrt(0.5), abs=1e-15)
    with pytest.raises(DescriptionError, match="norm is 1.001"):
        _edited(xyzac, lambda d: d["joints"]["A"].__setitem__("axis", [0, 0, 1.001]))


def test_supports_sections(seed):
    def bad(edit):
        return _field(lambda: _edited(seed, edit))
    assert bad(lambda d: d["supports"]["columns"]["Z3"].__setitem__("at", [0, 0])) == "supports.columns.Z3.at"
    assert bad(lambda d: d["supports"]["columns"]["Z3"].__setitem__("at", "l12")) == "supports.columns.Z3.at"
    assert bad(lambda d: d["supports"]["columns"]["Z3"].__setitem__("limits", [1, -1])) == "supports.columns.Z3.limits"
    assert bad(lambda d: d["supports"]["columns"]["Z3"].pop("limits")) == "supports.columns.Z3.limits"
    assert bad(lambda d: d["supports"].__setitem__("columns", {})) == "columns"
    m = _edited(seed, lambda d: d["supports"]["columns"]["Z3"].pop("assumed"))
    assert m.columns["Z3"].assumed is False and m.columns["Z2"].assumed is True
    assert "assumed" not in m.to_dict()["supports"]["columns"]["Z3"]
    assert m.columns["Z3"].at_lengths == ("-l12", "l23", None)


def test_to_dict_writes_only_what_differs_from_the_defaults(seed, xyzac):
    d = seed.to_dict()
    assert d["source"] == "seed 000, Sect. 3 and Fig. 2" and d["checks"] == {"l_T2": ["P_A2", "O_t"]}
    assert d["joints"]["Z"] == {"type": "prismatic", "axis": [0.0, 0.0, 1.0], "limits": [-800.0, 300.0],
                                "virtual": True, "reported": False, "assumed": True}
    assert d["joints"]["A1"]["limits"] == pytest.approx([-35.0, 35.0], abs=1e-12)
    assert d["opposed_tool"] == {"chain": ["X", "Y1", "Z5", "A1"], "point": "P_A1", "offset": "l_T1",
                                 "axis": [0.0, 0.0, -1.0], "on_axis": 0.0}
    assert d["report"][:3] == ["X", "Y1", "Y2"] and d["supports"]["direction"] == [0.0, 0.0, 1.0]
    assert d["supports"]["columns"]["Z3"]["limits"] == [-800.0, 300.0]            # mm, not degrees
    x = xyzac.to_dict()
    assert "report" not in x and "locked" not in x and "opposed_tool" not in x and "supports" not in x
    assert "checks" not in x and "lengths" not in x and x["joints"]["X"] == {
        "type": "prismatic", "axis": [1.0, 0.0, 0.0], "limits": [-600.0, 600.0], "assumed": True}
    nosource = _edited(xyzac, lambda d: d.pop("source"))
    assert "source" not in nosource.to_dict()
    bare = _edited(seed, lambda d: d["opposed_tool"].pop("offset"))
    assert "offset" not in bare.to_dict()["opposed_tool"]

