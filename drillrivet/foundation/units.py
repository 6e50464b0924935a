"""Units: mm and radians inside drillrivet, mm and degrees at every user-facing edge.

One vocabulary for the conversion, used by every layer (foundation: imports nothing of
drillrivet).

>>> to_user(3.141592653589793, rotary=True), to_internal(90.0, rotary=True) == 3.141592653589793 / 2
(180.0, True)
>>> unit_of(rotary=False)
'mm'
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["M_PER_MM", "MM_PER_M", "to_internal", "to_user", "unit_of"]

#: metres per millimetre (Drake and URDF files are in metres)
M_PER_MM = 1e-3
MM_PER_M = 1e3


def to_user(value, *, rotary: bool):
    """Internal value (mm or rad; float or array) to the user unit (mm or degrees)."""
    if not rotary:
        return value
    return math.degrees(value) if isinstance(value, float) else np.degrees(value)


def to_internal(value, *, rotary: bool):
    """User value (mm or degrees; float or array) to the internal unit (mm or rad)."""
    if not rotary:
        return value
    return math.radians(value) if isinstance(value, (int, float)) else np.radians(value)


def unit_of(*, rotary: bool) -> str:
    """'deg' for a rotary axis, 'mm' for a linear one (the user unit)."""
    return "deg" if rotary else "mm"
