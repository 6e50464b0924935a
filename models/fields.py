"""Validation helpers shared by the description loaders (machine, rig): every error names the
field and the file.

>>> vector([1, 2, 3], 3, "points.P").tolist()
[1.0, 2.0, 3.0]
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from drillrivet.errors import DescriptionError

#: tolerance on |v| - 1 for a unit vector in a description
UNIT_TOL = 1e-9


def number(value: Any, fld: str, src: str | None = None, positive: bool = False) -> float:
    """A finite number (bool is not a number); ``positive`` requires > 0."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise DescriptionError(fld, f"expected a finite number, got {value!r}", src)
    if positive and value <= 0:
        raise DescriptionError(fld, f"expected a positive number, got {value!r}", src)
    return float(value)


def vector(value: Any, n: int, fld: str, src: str | None = None) -> np.ndarray:
    """A list of ``n`` finite numbers; an element's error names ``fld[i]``."""
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise DescriptionError(fld, f"expected a list of {n} numbers, got {value!r}", src)
    return np.array([number(v, f"{fld}[{i}]", src) for i, v in enumerate(value)])


def unit_vector(value: Any, n: int, fld: str, src: str | None = None, tol: float = UNIT_TOL) -> np.ndarray:
    v = vector(value, n, fld, src)
    norm = float(np.linalg.norm(v))
    if abs(norm - 1.0) > tol:
        raise DescriptionError(fld, f"expected a unit vector, norm is {norm:.12g}", src)
    return v


def named_root(d: Any, src: str | None = None) -> str:
    """Check a description's top level is a mapping with a non-empty ``name``; return the name."""
    from collections.abc import Mapping

    if not isinstance(d, Mapping):
        raise DescriptionError("<root>", "expected a mapping at the top level", src)
    name = d.get("name")
    if not isinstance(name, str) or not name:
        raise DescriptionError("name", "expected a non-empty string", src)
    return name


def read_yaml(path: Path | str | None, default: str) -> tuple[Any, str]:
    """(parsed YAML, source name); ``None`` reads the embedded ``models/data/<default>``."""
    if path is None:
        text = resources.files("drillrivet.models").joinpath("data", default).read_text()
        return yaml.safe_load(text), f"<builtin {default}>"
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise DescriptionError("<file>", f"cannot read: {exc.strerror}", str(p)) from None
    try:
        return yaml.safe_load(text), str(p)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "<yaml>"
        raise DescriptionError(where, f"not valid YAML: {getattr(exc, 'problem', exc)}", str(p)) from None
