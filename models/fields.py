"""Validation helpers shared by the description loaders (machine, rig): every error names the
field and the file.

>>> vector([1, 2, 3], 3, "points.P").tolist()
[1.0, 2.0, 3.0]
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from drillrivet.foundation.errors import DescriptionError, InputFileError
from drillrivet.io.strict import load_yaml, number_problem
from drillrivet.io.strict import read_text as strict_read_text

#: tolerance on |v| - 1 for a unit vector in a description
UNIT_TOL = 1e-9


#: YAML 1.2's float forms that YAML 1.1 (PyYAML) reads as strings: an exponent without a
#: decimal point (1e3, 1e-09) or with one but an unsigned exponent (6.5e2)
_YAML12_FLOAT = re.compile(r"[-+]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)[eE][-+]?[0-9]+")


def number(value: Any, fld: str, src: str | None = None, positive: bool = False) -> float:
    """A finite number within +-1e12 (bool is not a number); ``positive`` requires > 0.
    YAML 1.2's float forms that the YAML 1.1 reader leaves as strings are numbers:

    >>> number("1e3", "x"), number("6.5e2", "x"), number("-1e-09", "x")
    (1000.0, 650.0, -1e-09)
    """
    if isinstance(value, str) and _YAML12_FLOAT.fullmatch(value):
        value = float(value)
    why = number_problem(value)
    if why is not None:
        raise DescriptionError(fld, why, src)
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


def _description_error(exc: InputFileError, src: str) -> DescriptionError:
    """A strict reader's InputFileError as a DescriptionError (field = the key or the line)."""
    where = f"line {exc.line}" if exc.line is not None else "<file>"
    if exc.byte is not None:
        where += f", byte {exc.byte}"
    return DescriptionError(where, exc.reason, src)


def parse_yaml(text: str, src: str) -> Any:
    """Parse YAML text strictly (:func:`drillrivet.io.strict.load_yaml`: safe tags, no repeated
    key, only true/false as booleans): an error is a :class:`DescriptionError` naming the line
    (and the key)."""
    try:
        return load_yaml(text, src)
    except InputFileError as exc:
        raise _description_error(exc, src) from None


def check_keys(d: Any, allowed, fld: str, src: str | None = None, required=()) -> None:
    """``d`` is a mapping whose keys are all in ``allowed`` and include ``required``."""
    from collections.abc import Mapping

    if not isinstance(d, Mapping):
        raise DescriptionError(fld or "<root>", f"expected a mapping, got {d!r}", src)
    prefix = f"{fld}." if fld else ""
    for k in d:
        if k not in allowed:
            raise DescriptionError(f"{prefix}{k}", f"unknown key (allowed: {', '.join(allowed)})", src)
    for k in required:
        if k not in d:
            raise DescriptionError(f"{prefix}{k}", "missing", src)


def read_text(path: Path | str | None, default: str) -> tuple[str, str]:
    """(text, source name) of a description; ``None`` reads the embedded ``models/data/<default>``.

    A file is read strictly (UTF-8; an undecodable byte names its line and offset)."""
    if path is None:
        return data_file(default).read_text(), f"<builtin {default}>"
    if not isinstance(path, (str, Path)):
        raise DescriptionError("<file>", f"expected a path (str or Path), got {type(path).__name__}")
    p = str(path)
    try:
        return strict_read_text(p), p
    except InputFileError as exc:
        raise _description_error(exc, p) from None


def data_file(name: str):
    """A file of ``models/data`` as an importlib.resources Traversable."""
    return resources.files("drillrivet.models").joinpath("data", name)


def read_yaml(path: Path | str | None, default: str) -> tuple[Any, str]:
    """(parsed YAML, source name); ``None`` reads the embedded ``models/data/<default>``."""
    text, src = read_text(path, default)
    return parse_yaml(text, src), src
