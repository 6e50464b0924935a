"""The parts of a machine description: joints, support columns, the supports and the opposed
tool (immutable; numbers in mm and radians), and the helpers that freeze their arrays.

Example
-------
>>> import numpy as np
>>> j = Joint("A", "revolute", np.array([1.0, 0, 0]), (-1.0, 1.0), np.zeros(3))
>>> j.revolute, j.unit, j.axis.flags.writeable
(True, 'deg', False)
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

__all__ = ["Joint", "Column", "Supports", "OpposedTool"]


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint: ``type`` 'prismatic' or 'revolute'; ``limits`` in mm or radians.

    ``axis`` is a unit vector and ``point`` a point on a revolute axis, both in the base frame at
    the zero pose (mm). ``virtual``: realised by other actuators (the supports), not commanded;
    ``reported``: part of the solver's output.
    """

    name: str
    type: str
    axis: np.ndarray
    limits: tuple[float, float]
    point: np.ndarray | None = None
    point_name: str | None = None
    virtual: bool = False
    assumed: bool = False
    reported: bool = True

    def __post_init__(self):
        _freeze_fields(self, ("axis", "point"))

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"

    @property
    def unit(self) -> str:
        return "deg" if self.revolute else "mm"


@dataclass(frozen=True, eq=False)
class Column:
    """A support column: ball point ``at`` in the work frame relative to the work origin (mm).
    ``at_lengths``: per coordinate the length name it was written with ('l12', '-l12') or None
    (a number), so that :meth:`Machine.replace` with ``lengths=`` moves the column too."""

    name: str
    at: np.ndarray
    limits: tuple[float, float]
    assumed: bool = False
    at_lengths: tuple = (None, None, None)

    def __post_init__(self):
        _freeze_fields(self, ("at",))


@dataclass(frozen=True, eq=False)
class Supports:
    """Parallel columns under the work link; a column's height is the displacement of its ball
    point along ``direction`` (base frame) when the work chain moves."""

    direction: np.ndarray
    columns: Mapping[str, Column]

    def __post_init__(self):
        _freeze_fields(self, ("direction",))
        if not isinstance(self.columns, MappingProxyType):
            object.__setattr__(self, "columns", _frozen(self.columns))


@dataclass(frozen=True, eq=False)
class OpposedTool:
    """A second tool, coaxial with and opposite to the main one, its tip ``on`` mm along the
    main tool axis from the main tool point. ``tip``: at the zero pose, base frame (mm)."""

    chain: tuple[str, ...]
    tip: np.ndarray
    axis: np.ndarray
    on: float = 0.0
    point_name: str | None = None        # tip = points[point_name] + offset * axis
    offset_name: str | None = None       # a length name, or None for a number
    offset: float = 0.0

    def __post_init__(self):
        _freeze_fields(self, ("tip", "axis"))
        object.__setattr__(self, "chain", tuple(self.chain))

    @property
    def symbolic(self) -> bool:
        """Whether the tip enters the derivation as (named point, named length) symbols."""
        return self.point_name is not None and (self.offset_name is not None or self.offset == 0.0)


def _frozen(d: Mapping) -> Mapping:
    return MappingProxyType(dict(d))


def _readonly(a):
    """A read-only float array (the Machine's numbers cannot be changed in place)."""
    if a is None:
        return None
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _freeze_fields(obj, names) -> None:
    for n in names:
        v = getattr(obj, n)
        if isinstance(v, np.ndarray) and v.flags.writeable or isinstance(v, (list, tuple)) and n != "chain":
            object.__setattr__(obj, n, _readonly(v))

