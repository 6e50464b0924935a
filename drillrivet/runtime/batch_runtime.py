"""What the fused batch path (:mod:`drillrivet.runtime.batch_fused`) needs of the IK runtime,
in one place: :class:`_Runtime`, an adapter over the runtime's own functions (validation,
branch evaluation, selection, failures), imported where they are used.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from drillrivet.foundation.errors import DrillrivetError
from drillrivet.models.machine import Machine

__all__: list[str] = []


@dataclass
class _Runtime:
    """What the batch path needs of the IK runtime, in one place (the runtime's own functions)."""

    kin: object                        # drillrivet.runtime.modules.Kinematics
    machine: Machine
    params: dict
    names: tuple                       # the checked axes in block order: linear, then rotary
    checked: tuple                     # the checked axes in the runtime's order
    rotary: frozenset
    inverse: object                    # the generated closed form, inverse(p, px..dz, s) -> dict
    singular_tol: float
    free_index: int | None             # 0, 1, 2: the free axis is x, y or z; None: another axis
    norm2: tuple                       # |n|^2 within the unit tolerance (validate_targets')
    plan: object = None                # the residual check's plan (drillrivet.runtime.residual)
    same: dict = field(default_factory=dict)   # block rows the closed form copies (A1 = A2)
    near_tol: float = 1e-3             # NEAR_SINGULAR_TOL

    @classmethod
    def of(cls, machine: Machine | None) -> "_Runtime":
        from drillrivet.models.machine import default_machine
        from drillrivet.runtime.branches import SINGULAR_TOL
        from drillrivet.runtime.modules import kinematics

        from drillrivet.runtime.branches import checked_axes

        kin = kinematics(machine or default_machine())
        checked = checked_axes(kin)
        names = tuple(sorted(checked, key=lambda a: a in kin.rotary))
        from drillrivet.runtime.targets import _NORM2_HI, _NORM2_LO

        free = np.asarray(kin.free_vector, float)
        axis = int(np.flatnonzero(free)[0]) if np.count_nonzero(free) == 1 else None  # unit vector
        from drillrivet.runtime.branches import NEAR_SINGULAR_TOL
        from drillrivet.runtime.residual import plan_of

        return cls(kin, kin.machine, kin.params, names, checked, kin.rotary, kin.module.inverse,
                   SINGULAR_TOL, axis, (_NORM2_LO, _NORM2_HI), plan_of(kin), NEAR_SINGULAR_TOL)

    def check_current(self, current):
        from drillrivet.runtime.targets import check_current

        return check_current(self.machine, current)

    def validate(self, P, O, offset):
        """validate_targets: the normalised normals, or its typed error for the first bad row."""
        from drillrivet.runtime.targets import validate_targets

        return validate_targets(P, O, offset=offset, batch=True)

    def evaluate(self, P, O, s, cur):
        from drillrivet.runtime.branches import evaluate_branch

        return evaluate_branch(self.kin, P, O, s, cur)

    def branch_values(self, values, violated, feasible, cost=None):
        from drillrivet.runtime.branches import BranchValues

        n = len(feasible)
        return BranchValues(values, violated, feasible, cost, np.zeros(n, dtype=bool), np.ones(n, dtype=bool),
                            (np.zeros(n), np.zeros(n)))

    def infeasible(self, evs, i, O, index) -> DrillrivetError:
        from drillrivet.runtime.failures import raise_infeasible

        try:
            raise_infeasible(self.kin, evs, i, O, index=index)
        except DrillrivetError as exc:
            return exc
        raise AssertionError("unreachable")

    def prefer_second(self, ev1, ev2):
        from drillrivet.runtime.branches import select

        return select([ev1, ev2])[0].astype(bool)

    def equivalent(self, v, lo, hi):
        from drillrivet.runtime.branches import equivalent

        return equivalent(v, lo, hi, None)

    def off_free_axis2_min(self, sq, xz):
        """min |O x free|^2 from the squares (dx^2, dy^2, dz^2) of an axis-aligned free axis
        (``xz`` = dx^2 + dz^2, computed already), or None (another axis: the cross product is
        needed)."""
        k = self.free_index
        if k is None:
            return None
        if k == 1:
            return xz.min()
        a, b = [sq[j] for j in range(3) if j != k]
        return (a + b).min()
