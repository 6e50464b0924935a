"""The API's type and shape checks (drillrivet.io.validate), one test per class of hostile value."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from drillrivet.foundation.errors import ArgumentError, DrillrivetError, InvalidTargetError
from drillrivet.io.validate import (as_array, as_axis_values, as_current, as_joint_values,
                                 as_normals, as_points)


@pytest.mark.parametrize("value, match", [
    ("1,2,3", "expected an array of numbers, got str"),
    (b"123", "got bytes"),
    ({"x": 1, "y": 2, "z": 3}, "got dict"),
    (None, "got NoneType"),
    ({1, 2, 3}, "got set"),
    ([[1, 2, 3], [1, 2]], "ragged"),
    ([1, "2", 3], "expected numbers, got an array of dtype <U"),
    ([1 + 0j, 2, 3], "complex values are not accepted"),
    (np.array([1, 2, 3], dtype=complex), "complex values are not accepted"),
    ([True, False, True], "booleans are not numbers"),
    (np.zeros((0, 3)), "empty array"),
    ([], "empty array"),
    ([[[1, 2, 3]]], "must have 3 components"),
    ([1, 2], "must have 3 components"),
    ([1e200, 0, 0], "value 1e\\+200 is too large"),
    ([10 ** 400, 0, 0], "too large"),
    (np.array([1, None, 3], dtype=object), "got an element of type NoneType"),
])
def test_points_refused_with_the_argument_named(value, match):
    with pytest.raises(InvalidTargetError, match=r"^point: |^point must") as e:
        as_points(value)
    assert e.match(match)


def test_points_accepted_forms():
    ref = [[1.0, 2.0, 3.0]]
    for v in ([1, 2, 3], (1, 2, 3), np.array([1, 2, 3], np.int32), np.array([1, 2, 3], np.float16),
              np.array([1, 2, 3], ">f8"), [[1, 2, 3]], np.array([1, 2, 3], dtype=object)):
        got = as_points(v)
        assert got.tolist() == ref and got.dtype == np.float64
    frozen = np.array([[1.0, 2.0, 3.0]])
    frozen.setflags(write=False)
    out = as_points(frozen)
    out[0, 0] = 9    # a fresh copy: the caller's (read-only) array is untouched
    assert frozen[0, 0] == 1
    assert as_normals([0, 0, np.nan]).shape == (1, 3)    # non-finite: for the domain check


@pytest.mark.parametrize("value, err, match", [
    ([0, 0, 0], ArgumentError, "current: expected a mapping"),
    ("X=1", ArgumentError, "got str"),
    (np.zeros(3), ArgumentError, "got ndarray"),
    ({"Q": 1}, InvalidTargetError, "unknown axis 'Q'"),
    ({"X": "1"}, InvalidTargetError, "axis X: expected a number, got '1'"),
    ({"X": None}, InvalidTargetError, "axis X: expected a number, got None"),
    ({"X": 1j}, InvalidTargetError, "axis X is complex"),
    ({"X": float("nan")}, InvalidTargetError, "axis X is not finite"),
    ({"X": 10 ** 400}, InvalidTargetError, "too large"),
    ({"X": True}, InvalidTargetError, "expected a number, got True"),
])
def test_axis_values_refused(value, err, match):
    with pytest.raises(err, match=match):
        as_axis_values(value, ("X", "B"), "current")


def test_axis_values_accept_numpy_scalars():
    assert as_axis_values({"X": np.float32(1.5), "B": np.array(2)}, ("X", "B"), "c") == {"X": 1.5, "B": 2.0}


LIM = {"X": (-3000.0, 3000.0), "A2": (-200.0, 200.0), "B": (-5.0, 5.0)}


def test_current_checked_against_limits_and_2pi_aware():
    assert as_current({"A2": -210.0}, LIM, {"A2", "B"}) == {"A2": 150.0}
    assert as_current({"B": 360.5}, LIM, {"A2", "B"}) == {"B": pytest.approx(0.5)}
    assert as_current({"X": 3000.0000001}, LIM, {"A2", "B"}) == {"X": 3000.0000001}   # read-out noise
    with pytest.raises(InvalidTargetError, match=r"current: X = 6305 mm is outside its limits \[-3000, 3000\] mm"):
        as_current({"X": 6305}, LIM, {"A2", "B"})
    with pytest.raises(InvalidTargetError, match=r"B = 20 deg is outside its limits \[-5, 5\] deg"):
        as_current({"B": 20}, LIM, {"A2", "B"})


@settings(max_examples=100, deadline=None, derandomize=True)
@given(v=st.floats(-1e4, 1e4))
def test_current_rotary_equivalent_is_an_equivalent_inside(v):
    try:
        w = as_current({"A2": v}, LIM, {"A2"})["A2"]
    except InvalidTargetError:
        return
    assert -200 - 1e-6 <= w <= 200 + 1e-6 and abs((w - v) / 360 - round((w - v) / 360)) < 1e-9


def test_joint_values():
    q, n = as_joint_values({"X": [1, 2], "B": 0}, ("X", "B"))
    assert n == 2 and q["B"].tolist() == [0.0, 0.0]
    for value, match in [({"X": 1}, "needs values for B"), ([1, 2], "expected a mapping"),
                         ({"X": [1, 2], "B": [1, 2, 3]}, "different lengths"),
                         ({"X": 1, "B": 1j}, "complex"), ({"X": 1, "B": "0"}, "got str"),
                         ({"X": 1, "B": float("inf")}, "not finite"),
                         ({"X": 1, "B": 0, "Q": 0}, "unknown joint 'Q'"),
                         ({"X": [[1]], "B": 0}, "1-D array")]:
        with pytest.raises(ArgumentError, match=match):
            as_joint_values(value, ("X", "B"))


@settings(max_examples=150, deadline=None, derandomize=True)
@given(a=hnp.arrays(dtype=st.one_of(hnp.scalar_dtypes(), hnp.unicode_string_dtypes()),
                    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4)))
def test_any_array_is_accepted_as_real_float_or_refused_typed(a):
    try:
        out = as_array(a, "a", None)
    except DrillrivetError:
        return
    assert out.dtype == np.float64 and out.shape == a.shape and a.dtype.kind in "iuf"
