"""solve_batch on a machine with a locked joint (issue 16's mutation gaps): the locked value in
``q`` for every row, the other axes as solve() gives them, row by row.

Derives a six-joint machine's closed form once (~2 s): mutation subsets run it last.
"""

import copy

import numpy as np
import pytest

import drillrivet
from drillrivet.models.machine import load_machine, machine_from_dict


@pytest.fixture(scope="module")
def locked():
    d = copy.deepcopy(load_machine("xyzac").to_dict())
    d["joints"]["B"] = {"type": "revolute", "axis": [0, 1, 0], "point": [0, 0, 650], "limits": [-30, 30]}
    d["tool_chain"] = ["X", "Y", "Z", "B"]
    d["locked"] = {"B": 0.0}
    return machine_from_dict(d, "six-axis.yaml")


def test_batch_on_a_machine_with_a_locked_joint_equals_solve_row_by_row(locked):
    rng = np.random.default_rng(11)
    n = rng.normal([0.0, 0.5, 0.8], 0.15, (20, 3))
    O = n / np.linalg.norm(n, axis=1, keepdims=True)
    P = rng.uniform(-50, 50, (20, 3))
    sol = drillrivet.solve_batch(P, O, machine=locked, errors="mask")
    assert sol.ok.sum() > 10
    assert "B" not in sol.axes and sol.q["B"].tolist() == [0.0] * 20
    for i in np.flatnonzero(sol.ok):
        one = drillrivet.solve(P[i], O[i], machine=locked)
        for a in one.axes:
            assert sol.axes[a][i] == pytest.approx(one.axes[a], abs=1e-9), (i, a)
        for j in one.q:
            assert sol.q[j][i] == pytest.approx(one.q[j], abs=1e-12), (i, j)
