"""The five-axis machine family: today's engine (:mod:`drillrivet.symbolic.derive`,
:mod:`drillrivet.symbolic.proof`, :mod:`drillrivet.symbolic.codegen`) behind the seam,
imported and called unchanged."""

from __future__ import annotations

from typing import Any

from drillrivet.foundation.errors import StructureError
from drillrivet.symbolic.families import Family, Verdict

__all__ = ["FiveAxisFamily"]


class FiveAxisFamily(Family):
    """Machines with a tool chain and a work chain: two revolute joints for the direction, three
    prismatic ones for the position (seed 000's decomposition, generalised)."""

    name = "five_axis"

    def accepts(self, description: Any) -> Verdict:
        from drillrivet.models.machine import Machine

        if not isinstance(description, Machine):
            n = len(getattr(description, "joints", ()))
            return Verdict(False, f"a serial robot of {n} revolute joints, not a machine with tool "
                                  "and work chains", float("inf"))
        from drillrivet.symbolic.derive import derive
        try:
            derive(description)
        except StructureError as exc:
            return Verdict(False, str(exc), float("inf"))
        return Verdict(True, "two revolute joints for the direction (subproblem 2), prismatic "
                             "joints for the position (linear)")

    def derive(self, description: Any):
        from drillrivet.symbolic.derive import derive
        return derive(description)

    def prove(self, description: Any, derivation=None) -> list:
        from drillrivet.symbolic.proof import prove
        return prove(description, derivation)

    def generate(self, description: Any, out=None, derivation=None):
        from drillrivet.symbolic.codegen import generate
        return generate(description, out)
