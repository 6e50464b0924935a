"""Derivation families behind one seam: each says whether it accepts a description (and why
not, and how far the description is from it), derives, proves and generates.

* :class:`~drillrivet.symbolic.families.five_axis.FiveAxisFamily`: today's engine for machines
  (:mod:`drillrivet.symbolic.derive`, unchanged, only called);
* the six-axis robot families of :mod:`drillrivet.symbolic.families.sixr`:
  ``spherical_two_parallel`` (IRB 6640, KUKA KR, FANUC R-2000), ``spherical_two_intersecting``
  and ``three_parallel`` (UR).

:func:`classify` tries every family in order and returns the first that accepts; when none
does it raises one :class:`~drillrivet.foundation.errors.StructureError` giving each family's reason and
distance.

Example
-------
>>> from drillrivet.models.robot import load_robot
>>> classify(load_robot("ur5")).name
'three_parallel'
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from drillrivet.foundation.errors import StructureError

__all__ = ["Family", "Verdict", "families", "classify", "family_named", "TOL_MM", "TOL_RAD"]

#: distances (mm) within this are zero for the classifier (axes meet, a point is on an axis)
TOL_MM = 1e-9
#: |sin| of angles within this are zero (axes parallel)
TOL_RAD = 1e-12


@dataclass(frozen=True)
class Verdict:
    """A family's answer: ``ok``, the ``reason`` (why it accepts or refuses) and the
    ``distance`` of the description from the family (mm or rad; 0 when it accepts)."""

    ok: bool
    reason: str
    distance: float = 0.0

    def __bool__(self) -> bool:
        return self.ok

    def __iter__(self):          # (ok, reason), as in the interface
        return iter((self.ok, self.reason))


class Family(ABC):
    """One closed-form derivation family."""

    #: short identifier, also the generated module's FAMILY
    name: str = ""

    @abstractmethod
    def accepts(self, description: Any) -> Verdict:
        """Whether this family solves the description in closed form, why (not), how far."""

    @abstractmethod
    def derive(self, description: Any):
        """The derivation (family-specific object)."""

    @abstractmethod
    def prove(self, description: Any, derivation=None) -> list:
        """The proof's checks (each with ``ok``)."""

    @abstractmethod
    def generate(self, description: Any, out=None, derivation=None):
        """Write the generated module; returns (path, derivation)."""

    def decomposition(self, description: Any, derivation=None) -> list[str]:
        """The decomposition, one line per step (printed by ``drillrivet derive``)."""
        d = derivation if derivation is not None else self.derive(description)
        return list(getattr(d, "decomposition", []))


def families() -> list[Family]:
    from drillrivet.symbolic.families.five_axis import FiveAxisFamily
    from drillrivet.symbolic.families.sixr import SIXR_FAMILIES

    return [FiveAxisFamily(), *SIXR_FAMILIES]


def family_named(name: str) -> Family:
    for f in families():
        if f.name == name:
            return f
    raise KeyError(name)


def classify(description: Any) -> Family:
    """The first family that accepts the description; else one StructureError with every
    family's reason and distance."""
    reasons = []
    for fam in families():
        v = fam.accepts(description)
        if v.ok:
            return fam
        reasons.append(f"{fam.name}: {v.reason}")
    src = getattr(description, "source", None)
    raise StructureError("joints", "no closed-form family accepts this structure (" + "; ".join(reasons) + ")",
                         src)
