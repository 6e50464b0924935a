"""The PRINTED.yaml file: validated into formulas (:mod:`drillrivet.symbolic.check` describes it)."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from drillrivet.foundation.errors import FormulaError, InputFileError

__all__ = ["FORMULA_KEYS", "FILE_KEYS", "Formula", "load_printed", "resolve_machine"]

FORMULA_KEYS = {"id", "axis", "output", "printed", "branch", "parameters", "text", "note", "erratum"}
FILE_KEYS = {"machine", "branch", "formulas", "text_errata", "title", "source", "parameters", "definitions"}
#: a definition's name
NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


@dataclass(frozen=True)
class Formula:
    """One printed formula: ``axis`` (IK) or ``output`` (FK), the ``printed`` text, its branches."""

    id: str
    printed: str
    axis: str | None = None
    output: str | None = None
    branches: tuple[int, ...] = (1,)
    parameters: tuple[tuple[str, float], ...] = ()
    text: str | None = None
    note: str | None = None
    erratum: str | None = None

    @property
    def target(self) -> str:
        return self.axis or self.output


def _branches(v: Any, fid: str) -> tuple[int, ...]:
    if v in (None,):
        return (1,)
    if v == "both":
        return (1, -1)
    if isinstance(v, list):         # a robot's signs, one per two-root subproblem
        if not v or any(isinstance(x, bool) or x not in (1, -1, "both") for x in v):
            raise FormulaError(fid, f"a branch list holds signs 1, -1 or 'both', got {v!r}")
        return (tuple(v),)
    if isinstance(v, bool) or v not in (1, -1):
        raise FormulaError(fid, f"branch must be 1, -1 or 'both', got {v!r}")
    return (int(v),)


def _parameters(v: Any, fid: str) -> tuple[tuple[str, float], ...]:
    if v is None:
        return ()
    if not isinstance(v, Mapping):
        raise FormulaError(fid, "parameters: expected a mapping {name: value (mm)}")
    out = []
    for k, x in v.items():
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise FormulaError(fid, f"parameters.{k}: expected a finite number, got {x!r}")
        out.append((str(k), float(x)))
    return tuple(sorted(out))


def _type(v: Any) -> str:
    return {list: "a list", dict: "a mapping", bool: "a boolean"}.get(type(v), type(v).__name__)


def load_printed(data: Mapping | str | Path) -> dict:
    """Validate a PRINTED.yaml mapping (or read the file) into ``{"machine", "formulas", ...}``."""
    src = None
    base = Path.cwd()
    if isinstance(data, (str, Path)):
        from drillrivet.io.strict import load_yaml, read_text
        src = str(data)
        base = Path(data).resolve().parent
        # the strict reader: a regular file within the size bound, UTF-8, no repeated key,
        # aliases bounded
        data = load_yaml(read_text(src), src)
    if not isinstance(data, Mapping):
        raise InputFileError(src or "<printed>", "expected a mapping with 'machine' and 'formulas'")
    unknown = set(data) - FILE_KEYS
    if unknown:
        raise InputFileError(src or "<printed>", f"unknown keys {sorted(unknown)} (known: {sorted(FILE_KEYS)})")
    for key in ("title", "source"):
        if data.get(key) is not None and not isinstance(data[key], str):
            raise InputFileError(src or "<printed>", f"{key!r} must be a string, got {_type(data[key])}")
    if data.get("machine") is not None and not isinstance(data["machine"], (str, Path)):
        raise InputFileError(src or "<printed>", f"'machine' must be a machine name or a file, "
                                                 f"got {_type(data['machine'])}")
    forms = data.get("formulas")
    if not isinstance(forms, list) or not forms:
        raise InputFileError(src or "<printed>", "'formulas' must be a non-empty list")
    default_branch = data.get("branch", 1)
    _branches(default_branch, "branch")
    default_params = dict(_parameters(data.get("parameters"), "parameters"))
    out, seen = [], set()
    for i, f in enumerate(forms, 1):
        if not isinstance(f, Mapping):
            raise InputFileError(src or "<printed>", f"formula {i}: expected a mapping")
        fid = str(f.get("id", f"#{i}"))
        if "id" not in f:
            raise FormulaError(fid, "missing 'id'", src)
        if fid in seen:
            raise FormulaError(fid, "duplicate id", src)
        seen.add(fid)
        bad = set(f) - FORMULA_KEYS
        if bad:
            raise FormulaError(fid, f"unknown keys {sorted(bad)} (known: {sorted(FORMULA_KEYS)})", src)
        if ("axis" in f) == ("output" in f):
            raise FormulaError(fid, "give exactly one of 'axis' (an IK formula) or 'output' (an FK formula)", src)
        if "printed" not in f:
            raise FormulaError(fid, "missing 'printed'", src)
        for key in ("text", "note", "erratum"):
            if f.get(key) is not None and not isinstance(f[key], str):
                raise FormulaError(fid, f"{key!r} must be a string, got {_type(f[key])}", src)
        params = {**default_params, **dict(_parameters(f.get("parameters"), fid))}
        out.append(Formula(
            id=fid, printed=f["printed"] if isinstance(f["printed"], str) else f["printed"],
            axis=str(f["axis"]) if "axis" in f else None,
            output=str(f["output"]) if "output" in f else None,
            branches=_branches(f.get("branch", default_branch), fid),
            parameters=tuple(sorted(params.items())),
            text=f.get("text"), note=f.get("note"), erratum=f.get("erratum")))
    definitions = data.get("definitions") or {}
    if not isinstance(definitions, Mapping):
        raise InputFileError(src or "<printed>", "'definitions' must be a mapping {name: formula}")
    for name, text in definitions.items():
        if not isinstance(name, str) or not NAME_RE.match(name):
            raise FormulaError(f"definitions.{name}", "a definition's name is a letter, then letters, "
                                                      "digits or _", src)
        if isinstance(text, bool) or not isinstance(text, (str, int, float)):
            raise FormulaError(f"definitions.{name}", f"expected a formula, got {_type(text)}", src)
    text_errata = data.get("text_errata") or []
    if not isinstance(text_errata, list) or not all(
            isinstance(t, Mapping) and {"where", "printed", "corrected"} <= set(t) for t in text_errata):
        raise InputFileError(src or "<printed>", "text_errata: a list of {where, printed, corrected}")
    return {"machine": data.get("machine"), "formulas": out, "text_errata": text_errata,
            "definitions": dict(definitions),
            "title": data.get("title"), "source": src, "base": base}


def resolve_machine(spec: Any, base: Path | None = None):
    """A shipped machine's or robot's short name (``seed000``, ``ur5``, ...) or a description
    path (relative to ``base`` first) -> Machine or Robot; None gives seed 000's gantry."""
    from drillrivet.models import machine as mm
    from drillrivet.models.robot import is_robot_source, load_robot, shipped_robots
    if spec is None:
        return mm.default_machine()
    if not isinstance(spec, (str, Path)):
        raise InputFileError("machine", f"expected a machine name or path, got {spec!r}")
    shipped = mm.shipped_machines()
    if str(spec) in shipped:
        return mm.default_machine() if str(spec) == "seed000" else mm.load_machine(str(spec))
    if str(spec) in shipped_robots():
        return load_robot(str(spec))
    p = Path(str(spec))
    if not p.is_absolute() and base is not None and (base / p).exists():
        p = base / p
    if not p.exists():
        raise InputFileError(str(spec), f"no such machine (a shipped name: "
                                        f"{', '.join([*shipped, *shipped_robots()])}; or a description file)")
    return load_robot(p) if is_robot_source(p) else mm.load_machine(p)
