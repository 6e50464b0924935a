"""Fuzzing the public API with hypothesis (issue 12): hostile types, shapes and dtypes for
``solve``, ``solve_batch`` and ``forward``. Nothing escapes but a DrillrivetError, no warning
is raised (a complex array is an error, not a ComplexWarning), and whatever is accepted gives
finite numbers."""

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import drillrivet
from drillrivet.foundation.errors import ArgumentError, DescriptionError, DrillrivetError, InvalidTargetError

FUZZ = settings(max_examples=200, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])

GOOD_P = [-3009.117, 533.120, 522.966]
GOOD_N = [-0.0077771, -0.310949, 0.950395]

scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30),
    st.integers(10**300, 10**400), st.complex_numbers(max_magnitude=10), st.booleans(), st.none(),
    st.text(max_size=4), st.just(b"1"), st.just(1e200), st.just(-0.0))

hostile = st.one_of(
    scalars,
    st.lists(scalars, max_size=4),
    st.lists(st.lists(scalars, max_size=4), max_size=3),                       # ragged
    st.dictionaries(st.text(max_size=3), scalars, max_size=3),
    st.sampled_from([np.zeros((0, 3)), np.zeros(0), np.zeros((2, 3, 3)), np.ones((3, 3), complex),
                     np.array(GOOD_N, dtype=complex), np.array(GOOD_N) + 1e-3j,
                     np.array(["1", "2", "3"]), np.array([1, 2, 3], dtype=object),
                     np.array([True, False, True]), np.array(GOOD_N, dtype=np.float16),
                     np.array(GOOD_P, dtype=np.int64), np.array([GOOD_P, GOOD_P]),
                     np.array(GOOD_P, dtype=">f8"), np.ma.masked_array(GOOD_P, [0, 1, 0])]),
    st.just(GOOD_P), st.just(GOOD_N), st.just(tuple(GOOD_N)), st.just(np.array(GOOD_N)))


def _machine_arg():
    return st.one_of(st.none(), st.just("models/data/seed000_gantry.yaml"), st.just(42), st.just({}),
                     st.just(drillrivet.load_machine()))


currents = st.one_of(
    st.none(), st.lists(scalars, max_size=3), st.text(max_size=3), st.just(np.zeros(11)),
    st.dictionaries(st.sampled_from(["X", "Y1", "A2", "B", "Z", "Q", "", "x"]), scalars, max_size=3),
    st.just({"X": -199.387, "A2": 18.1164}))


def _call(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            return fn(*args, **kw)
        except DrillrivetError:
            return None


def _finite(values):
    return all(math.isfinite(float(v)) for v in np.ravel(list(values)))


@FUZZ
@given(point=hostile, normal=hostile, machine=_machine_arg(), current=currents)
def test_solve_hostile(point, normal, machine, current):
    sol = _call(drillrivet.solve, point, normal, machine=machine, current=current)
    if sol is not None:
        assert _finite(sol.axes.values())


@FUZZ
@given(points=hostile, normals=hostile, current=currents)
def test_solve_batch_hostile(points, normals, current):
    sol = _call(drillrivet.solve_batch, points, normals, current=current)
    if sol is not None:
        assert np.isfinite(sol.as_array()).all()


@FUZZ
@given(q=st.one_of(hostile, st.dictionaries(
    st.sampled_from(["X", "Y1", "Y2", "Z", "Z5", "A1", "A2", "B", "Q"]), hostile, max_size=9)),
    machine=_machine_arg())
def test_forward_hostile(q, machine):
    pose = _call(drillrivet.forward, machine if machine is not None else drillrivet.load_machine(), q)
    if pose is not None:
        assert np.isfinite(pose.point).all()


@pytest.mark.parametrize("call, err, match", [
    (lambda: drillrivet.solve("1,2,3", GOOD_N), InvalidTargetError, "point: expected an array of numbers, got str"),
    (lambda: drillrivet.solve({"x": 1}, GOOD_N), InvalidTargetError, "got dict"),
    (lambda: drillrivet.solve([[1, 2, 3], [1, 2]], GOOD_N), InvalidTargetError, "ragged"),
    (lambda: drillrivet.solve(GOOD_P, np.array(GOOD_N) + 0j), InvalidTargetError, "complex"),
    (lambda: drillrivet.solve_batch(np.zeros((0, 3)), np.zeros((0, 3))), InvalidTargetError, "empty"),
    (lambda: drillrivet.solve(GOOD_P, GOOD_N, machine="no/such/m.yaml"), DescriptionError,
     "no/such/m.yaml: field '<file>': cannot read"),
    (lambda: drillrivet.solve(GOOD_P, GOOD_N, machine=42), ArgumentError,
     "machine: expected a Machine, a description file or a shipped machine's name, got int"),
    (lambda: drillrivet.solve(GOOD_P, GOOD_N, current=[0, 0, 0]), ArgumentError,
     r"current: expected a mapping \{axis: value\}, got list"),
    (lambda: drillrivet.solve(GOOD_P, GOOD_N, current={"X": 1e200}), InvalidTargetError, "too large"),
    (lambda: drillrivet.solve(GOOD_P, GOOD_N, current={"X": 6305}), InvalidTargetError,
     r"current: X = 6305 mm is outside its limits \[-3000, 3000\] mm"),
    (lambda: drillrivet.solve(GOOD_P, GOOD_N, current={"Z": 0}), InvalidTargetError, "unknown axis 'Z'"),
    (lambda: drillrivet.solve([1e200, 0, 0], GOOD_N), InvalidTargetError, "too large"),
    (lambda: drillrivet.forward(drillrivet.load_machine(), {"X": 0.0}), ArgumentError,
     "needs values for"),
    (lambda: drillrivet.forward(drillrivet.load_machine(), [0.0] * 8), ArgumentError,
     "expected a mapping"),
])
def test_named_api_errors(call, err, match):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(err, match=match):
            call()
