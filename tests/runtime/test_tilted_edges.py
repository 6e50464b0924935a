"""A tilted (nutating) rotary axis in the batch path: unreachable directions are recorded as the
runtime's typed error with their index counted from ``start`` (issue 16's mutation gaps).

Slower than the other gap tests (the machine's closed form is derived once, ~2 s): mutation
subsets run it last.
"""

from pathlib import Path

import numpy as np
import pytest

import drillrivet
import drillrivet.application.api
from drillrivet.foundation.errors import InvalidTargetError
from drillrivet.models.machine import load_machine
from drillrivet.runtime.batch import solve_columns

NUTATING = Path(__file__).parents[1] / "data" / "nutating_table.yaml"


@pytest.fixture(scope="module")
def nutating():
    m = load_machine(NUTATING)
    drillrivet.application.api.kinematics(m)                 # derived into the session's cache
    return m


def test_unreachable_rows_of_a_chunk_are_typed_errors_indexed_from_start(nutating):
    """Row 1 points down (O_z < 0, a direction the 45 deg B cannot reach; |O| = 1 + 8e-7,
    reported normalised as solve() reports it); rows 0 and 2 solve as solve() does."""
    P = np.array([[5.0, 6.0, 7.0], [0.0, 0.0, 0.0], [5.0, 6.0, 7.0]])
    down = np.array([0.05, -0.03, -1.0])
    O = np.array([[0.3, -0.2, 0.932738], down / np.linalg.norm(down) * (1 + 8e-7), [0.0, 0.6, 0.8]])
    out = solve_columns([P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2]], nutating,
                        errors="mask", start=7)
    assert out.ok.tolist() == [True, False, True]
    assert out.branch[1] == 0 and list(out.failures) == [8]
    e = out.failures[8]
    with pytest.raises(InvalidTargetError) as ref:
        drillrivet.solve(P[1], O[1], nutating)
    assert type(e) is InvalidTargetError and e.index == 8
    assert out.status[1] == str(ref.value)
    assert str(e) == f"target 8: {ref.value}"
    for i in (0, 2):
        sol = drillrivet.solve(P[i], O[i], nutating)
        for a in sol.axes:
            assert out.axes[a][i] == pytest.approx(sol.axes[a], abs=1e-9), (i, a)


def test_unreachable_singular_direction_is_a_typed_error(nutating):
    """Along the free axis C (z): +z is reachable (singular, C kept), -z is not (the 45 deg B
    cannot tilt the tool axis down): InvalidTargetError single and batch, never a NaN."""
    assert drillrivet.solve([5, 6, 7], [0, 0, 1.0], nutating).singular
    with pytest.raises(InvalidTargetError, match="cannot be reached"):
        drillrivet.solve([0, 0, 0], [0, 0, -1.0], nutating)
    out = drillrivet.solve_batch([[5, 6, 7], [0, 0, 0], [5, 6, 7]], [[0, 0, 1.0], [0, 0, -1.0], [0, 0.6, 0.8]],
                                 nutating, errors="mask")
    assert out.ok.tolist() == [True, False, True] and out.singular[0]
    assert type(out.failures[1]) is InvalidTargetError and "cannot be reached" in str(out.failures[1])


def test_unreachable_row_beside_a_non_finite_point_is_still_reported(nutating):
    """A chunk with a NaN point (row 0) and a direction the rotary axes cannot reach (row 1):
    the chunk goes row by row, and row 1 is still the runtime's unreachable error."""
    P = np.array([[np.nan, 6.0, 7.0], [0.0, 0.0, 0.0], [5.0, 6.0, 7.0]])
    down = np.array([0.05, -0.03, -1.0])
    O = np.array([[0.3, -0.2, 0.932738], down / np.linalg.norm(down), [0.0, 0.6, 0.8]])
    out = drillrivet.solve_batch(P, O, nutating, errors="mask")
    assert out.ok.tolist() == [False, False, True]
    assert "finite" in str(out.failures[0])
    with pytest.raises(InvalidTargetError) as ref:
        drillrivet.solve(P[1], O[1], nutating)
    assert type(out.failures[1]) is InvalidTargetError and out.status[1] == str(ref.value)
