"""Issue 25's reader-module mutation gaps (each test fails on the named mutant), and issue 24's
calibrate() argument checks (complex readings, empty arrays, numpy reprs in messages).

The URDF gaps (a joint loop, two unrelated trees, a continuous joint, roll and pitch) and the
Parquet gaps (a string column, a null in a later row group) are in test_hostile_readers.py and
test_hostile_batchio.py.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

import drillrivet
from drillrivet.foundation.errors import DescriptionError, MeasurementError
from drillrivet.models.machine import load_machine, machine_from_dict

TOL = 1e-9


# --- Machine.replace(points=, lengths=) on machines other than seed 000 --------------------------

def _independent(m, edit):
    d = copy.deepcopy(m.to_dict())
    edit(d)
    return machine_from_dict(d, "edited.yaml")


def test_replace_points_on_a_table_table_machine_equals_the_edited_description():
    m = load_machine("xyzac")
    moved = {"C_centre": [1.0, 36.0, 181.0], "T_tip": [0.5, -0.5, 640.0], "O_table": [2.0, 30.0, 228.0]}
    m2 = m.replace(points=moved)

    def edit(d):
        d["points"].update(moved)
    ref = _independent(m, edit)
    assert np.array_equal(m2.joints["C"].point, ref.joints["C"].point)
    assert np.array_equal(m2.joints["C"].point, moved["C_centre"])
    assert np.array_equal(m2.tool_point, moved["T_tip"]) and np.array_equal(m2.work_origin, moved["O_table"])
    assert np.array_equal(m2.joints["A"].point, m.joints["A"].point)        # untouched
    # and it solves like the edited description
    P, O = [10.0, -20.0, 5.0], [0.1, 0.2, math.sqrt(1 - 0.05)]
    a, b = drillrivet.solve(P, O, machine=m2), drillrivet.solve(P, O, machine=ref)
    assert a.axes == b.axes


def test_replace_lengths_on_a_machine_other_than_seed_000():
    from pathlib import Path

    m = load_machine(Path(__file__).parents[1] / "data" / "golden_wide_machine.yaml")
    assert m.lengths
    name = sorted(m.lengths)[0]
    m2 = m.replace(lengths={name: m.lengths[name] + 12.5})

    def edit(d):
        d["lengths"][name] = m.lengths[name] + 12.5
    ref = _independent(m, edit)
    assert m2.lengths[name] == m.lengths[name] + 12.5
    for j in m.joints:
        assert np.array_equal(m2.joints[j].point, ref.joints[j].point) if m.joints[j].point is not None else True
    assert np.array_equal(m2.tool_point, ref.tool_point)
    if m.supports is not None:
        for c in m.supports.columns:
            assert np.array_equal(m2.supports.columns[c].at, ref.supports.columns[c].at)
    with pytest.raises(DescriptionError):
        m.replace(lengths={"no_such_length": 1.0})


# --- Solution.__getitem__ ------------------------------------------------------------------------

def test_solution_getitem_is_the_axis_value():
    sol = drillrivet.solve([10.0, -20.0, 5.0], [0.0, 0.0, 1.0], machine="xyzac")
    for a, v in sol.axes.items():
        assert sol[a] == v
    assert sol["Z"] != sol["X"] or sol.axes["Z"] == sol.axes["X"]
    with pytest.raises(KeyError):
        sol["no_such_axis"]


# --- a joint locked exactly at its limit ------------------------------------------------------------

@pytest.mark.parametrize("value", [30.0, -30.0])
def test_a_joint_locked_exactly_at_its_limit_is_accepted(value):
    d = copy.deepcopy(load_machine("xyzac").to_dict())
    d["joints"]["B"] = {"type": "revolute", "axis": [0, 1, 0], "point": [0, 0, 650], "limits": [-30, 30]}
    d["tool_chain"] = ["X", "Y", "Z", "B"]
    d["locked"] = {"B": value}
    m = machine_from_dict(d, "six-axis.yaml")
    assert m.locked["B"] == math.radians(value) == m.limits("B")[value > 0]
    d["locked"] = {"B": value * (1 + 1e-12)}
    with pytest.raises(DescriptionError) as e:
        machine_from_dict(d, "six-axis.yaml")
    assert e.value.field == "locked.B"


# --- symbolic/check.py: a counterexample only where the formula fails --------------------------------

@pytest.fixture(scope="module")
def subset_results():
    from drillrivet.symbolic.check import check_formulas

    spec = {"machine": "xyzac", "formulas": [
        {"id": "C = atan(dx/dy)", "axis": "C", "printed": "atan(dx/dy)"},
        {"id": "A both roots", "axis": "A", "branch": "both", "printed": "acos(dz)"}]}
    return {r.formula.id: r for r in check_formulas(spec, samples=1000).results}


def test_half_space_subset_counterexample_is_where_it_fails(subset_results):
    r = subset_results["C = atan(dx/dy)"]
    assert r.verdict == "holds on a subset" and r.subset.startswith("dy > 0")
    cx = r.counterexample
    assert cx["normal"][1] < 0 and abs(cx["diff"]) > TOL
    # an independent look: atan(dx/dy) differs from atan2(dx, dy) by pi there
    dx, dy = cx["normal"][0], cx["normal"][1]
    assert abs(abs(math.atan(dx / dy) - math.atan2(dx, dy)) - math.pi) < 1e-9


def test_branch_subset_counterexample_is_on_the_failing_branch(subset_results):
    r = subset_results["A both roots"]
    assert r.verdict == "holds on a subset" and r.subset == "branch +1 only"
    cx = r.counterexample
    assert cx["branch"] == -1 and abs(cx["diff"]) > TOL


# --- calibrate(): typed errors, no numpy reprs ---------------------------------------------------------

@pytest.fixture(scope="module")
def design():
    from drillrivet.calibration.example import design_planes, nominal_rig, simulate, true_rig

    t = true_rig()
    P = design_planes(t)
    return P, simulate(t, P), nominal_rig()


def test_calibrate_refuses_complex_readings(design):
    from drillrivet.calibration import calibrate

    P, L, nominal = design
    with pytest.raises(MeasurementError) as e:
        calibrate(P, L + 0.5j, nominal)
    assert "complex" in str(e.value)
    with pytest.raises(MeasurementError) as e:
        calibrate(P + 0j, L, nominal)
    assert "complex" in str(e.value)


def test_calibrate_refuses_empty_arrays(design):
    from drillrivet.calibration import calibrate

    _, L, nominal = design
    with pytest.raises(MeasurementError) as e:
        calibrate(np.zeros((0, 4)), L[:0], nominal)
    assert "no datum-plane poses" in str(e.value)


def test_no_numpy_repr_in_a_reading_message(design):
    from drillrivet.calibration import calibrate

    P, L, nominal = design
    L = L.copy()
    L[2, 1] = 0.0
    with pytest.raises(MeasurementError) as e:
        calibrate(P, L, nominal)
    assert "np.float64" not in str(e.value) and "distances[2, 1] = 0.0" in str(e.value)


def test_no_numpy_repr_in_a_parquet_message(tmp_path):
    import pyarrow as pa
    import pyarrow.parquet as pq

    from drillrivet.io.batch import BatchReader
    from drillrivet.foundation.errors import InputFileError

    cols = [pa.array([1.0])] * 6
    cols[4] = pa.array([float("inf")])
    pq.write_table(pa.Table.from_arrays(cols, names=["x", "y", "z", "dx", "dy", "dz"]), tmp_path / "a.parquet")
    with pytest.raises(InputFileError) as e:
        list(BatchReader(str(tmp_path / "a.parquet"), ("x", "y", "z", "dx", "dy", "dz")))
    assert "np.float64" not in str(e.value) and "not finite: inf" in str(e.value)
