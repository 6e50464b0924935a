"""Machine description: load and validate the YAML (or URDF + YAML) file that is the single
source of a machine's geometry. Format: ``docs/machine-format.md``.

A description names its joints (prismatic or revolute; axis, point on a revolute axis and
limits at the zero pose, base frame), the serial ``tool_chain`` and ``work_chain`` from the base
to the tool link and to the work link, the tool (point and axis at the zero pose) and the work
frame (base axes at the zero pose, origin given). The task: the tool point on the target point
and the tool axis along the target direction, the target given in the work frame. Dependent
mechanisms, solved after the main task: ``opposed_tool`` (a second tool coaxial with and opposite
to the main one, its tip on the main tool axis) and ``supports`` (parallel columns under the work
link whose heights follow from its pose).

It is loaded into an immutable :class:`Machine` whose numbers are in mm and radians, with named
accessors for the roles (``tool_point``, ``tool_axis``, ``work_origin``, ``axes``, ...) and a
validating :meth:`Machine.replace`.

This module is the one import path of the description; its parts live beside it:
``machine_parts`` (joints, columns, supports, opposed tool), ``machine_core`` (the
:class:`Machine`), ``machine_validate`` (its invariants), ``machine_values`` (the value readers),
``machine_parse`` (the YAML mapping -> Machine), ``machine_serial`` (Machine -> mapping); here:
the catalogue of shipped machines, loading, and seed 000's published example.

Example
-------
>>> m = load_machine()
>>> m.name, m.work_origin.tolist(), m.tool_chain
('seed000-gantry', [2205.0, -481.27, 1502.977], ('X', 'Y2', 'A2'))
>>> round(float(m.joints["A2"].limits[1]), 6)   # radians inside
0.610865
>>> m.axes[:3], m.rotary_axes
(('X', 'Y1', 'Y2'), ('A1', 'A2', 'B'))
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Mapping

import numpy as np

from drillrivet.foundation.errors import DescriptionError
from drillrivet.models.fields import check_keys, data_file, number, parse_yaml, read_text, read_yaml, vector
# the parts of the description, one module each (this module is their one import path)
from drillrivet.models.machine_core import Machine
from drillrivet.models.machine_parse import machine_from_dict
from drillrivet.models.machine_parts import Column, Joint, OpposedTool, Supports
from drillrivet.models.machine_validate import LENGTH_TOL
from drillrivet.models.machine_values import AXIS_NORMALIZE_TOL, _section

__all__ = ["Joint", "Column", "Supports", "OpposedTool", "Machine", "Example", "load_machine",
           "machine_from_dict", "load_example", "default_machine", "shipped_machines",
           "resolve_machine", "DEFAULT_MACHINE", "DEFAULT_EXAMPLE", "LENGTH_TOL", "AXIS_NORMALIZE_TOL"]

DEFAULT_MACHINE = "seed000_gantry.yaml"
DEFAULT_EXAMPLE = "seed000_example.yaml"


def shipped_machines() -> dict[str, str]:
    """Short name -> file name of the machines shipped in ``models/data`` (``*_machine.yaml``
    and seed 000's gantry)."""
    out = {"seed000": DEFAULT_MACHINE}
    for f in sorted(data_file("").iterdir(), key=lambda t: t.name):
        if f.name.endswith("_machine.yaml"):
            out[f.name[: -len("_machine.yaml")]] = f.name
    return out


def load_machine(path: Path | str | None = None) -> Machine:
    """Load a machine description; ``None`` gives the embedded machine of seed 000.

    A path, or the short name of a shipped machine (``shipped_machines()``: 'xyzac', ...).
    """
    if path is not None and not isinstance(path, Path) and str(path) in shipped_machines():
        path_name, path = shipped_machines()[str(path)], None
        if path_name == DEFAULT_MACHINE:
            return default_machine()
        text, src = read_text(None, path_name)
        return machine_from_dict(parse_yaml(text, src), source=src)
    if path is None:
        text, src = read_text(None, DEFAULT_MACHINE)
        return machine_from_dict(parse_yaml(text, src), source=src)
    text, src = read_text(path, DEFAULT_MACHINE)
    return machine_from_dict(parse_yaml(text, src), source=src, base_dir=Path(path).parent)


@lru_cache(maxsize=1)
def default_machine() -> Machine:
    """Seed 000's gantry, loaded once (the embedded default)."""
    return load_machine()


def resolve_machine(machine: Machine | Path | str | None) -> Machine:
    """A Machine, a path, a shipped machine's short name, or None (seed 000)."""
    if machine is None:
        return default_machine()
    if isinstance(machine, Machine):
        return machine
    if not isinstance(machine, (str, Path)) and not hasattr(machine, "__fspath__"):
        from drillrivet.foundation.errors import ArgumentError

        raise ArgumentError("machine", "expected a Machine, a description file or a shipped "
                                       f"machine's name, got {type(machine).__name__}")
    return load_machine(machine)


def __getattr__(name: str):
    # the reported axes of the default machine (seed 000), read from its description
    if name == "AXES":
        return default_machine().axes
    if name == "COLUMN_NAMES":
        return tuple(default_machine().columns)
    raise AttributeError(name)


@dataclass(frozen=True, eq=False)
class Example:
    """The published example: target (bracket frame) and the printed Tables 1 and 2."""

    point: np.ndarray
    normal: np.ndarray
    table1: Mapping[str, tuple[float, int]]      # axis -> (value, printed decimals)
    table2: Mapping[str, np.ndarray]


def load_example(path: Path | str | None = None) -> Example:
    """Seed 000's CATIA example (target and published tables)."""
    d, src = read_yaml(path, DEFAULT_EXAMPLE)
    check_keys(d, ("machine", "target", "table1", "table2"), "", src, required=("target", "table1", "table2"))
    tgt = _section(d, "target", src)
    check_keys(tgt, ("point", "normal"), "target", src, required=("point", "normal"))
    t1 = {}
    for k, v in _section(d, "table1", src).items():
        check_keys(v, ("value", "decimals"), f"table1.{k}", src, required=("value", "decimals"))
        dec = v["decimals"]
        if isinstance(dec, bool) or not isinstance(dec, int) or not 0 <= dec <= 15:
            raise DescriptionError(f"table1.{k}.decimals", f"expected an integer 0..15, got {dec!r}", src)
        t1[str(k)] = (number(v["value"], f"table1.{k}.value", src), dec)
    t2 = {str(k): vector(v, 3, f"table2.{k}", src) for k, v in _section(d, "table2", src).items()}
    return Example(vector(tgt["point"], 3, "target.point", src), vector(tgt["normal"], 3, "target.normal", src),
                   t1, t2)
