"""The value readers of a machine description (limits, length and point references, unit
axes, sections, chains, flags): each names the field and the file of a bad value.

Example
-------
>>> import math
>>> [round(math.degrees(x), 9) for x in _limits([-30, 30], "joints.A.limits", None, True)]
[-30.0, 30.0]
>>> _length_ref("-l1", {"l1": 5.0}, "tool.offset", None)
-5.0
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import number, vector

#: an axis off unit length by at most this (typed to 4 digits: [0, 0.7071, 0.7071]) is
#: normalised with a DescriptionWarning naming the field; beyond it, refused
AXIS_NORMALIZE_TOL = 1e-4


def _limits(value: Any, fld: str, src: str | None, to_rad: bool) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise DescriptionError(fld, f"expected [min, max], got {value!r}", src)
    lo = number(value[0], f"{fld}[0]", src)
    hi = number(value[1], f"{fld}[1]", src)
    if not lo < hi:
        raise DescriptionError(fld, f"min {lo:g} is not below max {hi:g}", src)
    if to_rad:
        lo, hi = math.radians(lo), math.radians(hi)
    return (lo, hi)


def _length_ref(value: Any, lengths: Mapping[str, float], fld: str, src: str | None) -> float:
    """A number, a length name, or a negated length name ('-l12')."""
    if isinstance(value, str):
        sign, name = (-1.0, value[1:]) if value.startswith("-") else (1.0, value)
        if name not in lengths:
            raise DescriptionError(fld, f"unknown length {name!r} (known: {sorted(lengths)})", src)
        return sign * lengths[name]
    return number(value, fld, src)


def _point_ref(value: Any, points: Mapping[str, np.ndarray], fld: str, src: str | None):
    """(point, name or None): a point name or [x, y, z]."""
    if isinstance(value, str):
        if value not in points:
            raise DescriptionError(fld, f"unknown point {value!r} (points: {', '.join(points) or 'none'})", src)
        return points[value], value
    return vector(value, 3, fld, src), None


def _axis(value: Any, fld: str, src: str | None) -> np.ndarray:
    """A unit axis; off unit length by <= AXIS_NORMALIZE_TOL: normalised, with a warning."""
    import warnings

    from drillrivet.foundation.errors import DescriptionWarning
    from drillrivet.models.fields import UNIT_TOL

    v = vector(value, 3, fld, src)
    norm = float(np.linalg.norm(v))
    if abs(norm - 1.0) <= UNIT_TOL:
        return v
    if abs(norm - 1.0) <= AXIS_NORMALIZE_TOL:
        warnings.warn(f"{src or '<description>'}: field '{fld}': norm {norm:.12g}, normalised to "
                      f"unit length (accepted within {AXIS_NORMALIZE_TOL:g})", DescriptionWarning,
                      stacklevel=2)
        return v / norm
    raise DescriptionError(fld, f"expected a unit vector, norm is {norm:.12g} (an axis off unit "
                           f"length by at most {AXIS_NORMALIZE_TOL:g} is normalised)", src)


def _section(d: Mapping, key: str, src: str | None, required: bool = True) -> Mapping:
    if key not in d:
        if not required:
            return {}
        raise DescriptionError(key, "missing section", src)
    sec = d[key]
    from collections.abc import Mapping as _M
    if not isinstance(sec, _M) or (required and not sec):
        raise DescriptionError(key, "expected a non-empty mapping", src)
    return sec


def _chain(d: Mapping, key: str, src: str | None, required: bool = True) -> tuple[str, ...]:
    seq = d.get(key, None)
    if seq is None:
        if required:
            raise DescriptionError(key, "missing (a list of joint names, base first)", src)
        return ()
    if not isinstance(seq, (list, tuple)) or not all(isinstance(s, str) for s in seq):
        raise DescriptionError(key, f"expected a list of joint names, got {seq!r}", src)
    return tuple(seq)


def _bool(spec: Mapping, key: str, default: bool, fld: str, src) -> bool:
    v = spec.get(key, default)
    if not isinstance(v, bool):
        raise DescriptionError(f"{fld}.{key}", f"expected true or false, got {v!r}", src)
    return v

