"""Machine description: load and validate the YAML file that is the single source of geometry.

The description holds points, lengths, tool axes, joints (type, axis, point on axis, chain,
limits) and POGO columns of a gantry drilling-riveting machine, in mm and degrees. It is
loaded into an immutable :class:`Machine` whose numbers are in mm and radians.

Example
-------
>>> m = load_machine()
>>> m.name, m.points["O_w"].tolist()
('seed000-gantry', [2205.0, -481.27, 1502.977])
>>> round(float(m.joints["A2"].limits[1]), 6)   # radians inside
0.610865
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import yaml

from drillrivet.errors import DescriptionError
from drillrivet.models.fields import named_root, number, read_yaml, unit_vector, vector

#: Axes whose values the solver reports, in this order (mm, except A1, A2, B in degrees).
AXES = ("X", "Y1", "Y2", "Z1", "Z2", "Z3", "Z4", "Z5", "A1", "A2", "B")
CHAINS = ("lower", "upper", "bracket")
#: points and columns whose coordinates are parameters of the closed form
PARAMETER_POINTS = ("P_A1", "P_A2", "O_t", "O_w")
COLUMN_NAMES = ("Z1", "Z2", "Z3", "Z4")
DEFAULT_MACHINE = "seed000_gantry.yaml"
DEFAULT_EXAMPLE = "seed000_example.yaml"
#: Tolerance (mm) for the consistency checks of printed lengths against points.
LENGTH_TOL = 1e-6


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint: ``type`` 'prismatic' or 'revolute'; ``limits`` in mm or radians."""

    name: str
    type: str
    axis: np.ndarray
    chain: tuple[str, ...]
    limits: tuple[float, float]
    point: np.ndarray | None = None      # a point on a revolute axis (base frame, mm)
    point_name: str | None = None
    virtual: bool = False                # realised by other actuators (bracket Z, B)
    assumed: bool = False                # limit not from the paper

    @property
    def revolute(self) -> bool:
        return self.type == "revolute"

    @property
    def unit(self) -> str:
        return "deg" if self.revolute else "mm"


@dataclass(frozen=True, eq=False)
class Column:
    """A POGO column: ball point ``at`` in the bracket frame relative to O_w (mm)."""

    name: str
    at: np.ndarray
    limits: tuple[float, float]
    assumed: bool = False


@dataclass(frozen=True, eq=False)
class Machine:
    """A validated machine description (mm, radians).

    Immutable; compared and hashed by identity (it holds arrays), so it can key a cache.
    """

    name: str
    points: Mapping[str, np.ndarray]
    lengths: Mapping[str, float]
    tool_axes: Mapping[str, np.ndarray]
    joints: Mapping[str, Joint]
    chains: Mapping[str, tuple[str, ...]]
    columns: Mapping[str, Column]
    source: str | None = None
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def limits(self, axis: str) -> tuple[float, float]:
        """Limits of a reported axis (mm or radians): a joint or a POGO column."""
        if axis in self.columns:
            return self.columns[axis].limits
        return self.joints[axis].limits

    def is_rotary(self, axis: str) -> bool:
        return axis in self.joints and self.joints[axis].revolute

    @property
    def upper_tool_tip(self) -> np.ndarray:
        """Upper tool tip at the zero pose: P_A1 + l_T1 * upper tool axis."""
        return self.points["P_A1"] + self.lengths["l_T1"] * self.tool_axes["upper"]

    def structure(self) -> dict:
        """Joint types, axes and axis points, chains and tool axes: what a derivation assumes."""
        def num(x):
            return int(x) if float(x).is_integer() else float(x)
        return {
            "joints": {j: (jt.type, tuple(num(x) for x in jt.axis), jt.point_name)
                       for j, jt in sorted(self.joints.items())},
            "chains": {c: tuple(v) for c, v in sorted(self.chains.items())},
            "tool_axes": {k: tuple(num(x) for x in v) for k, v in sorted(self.tool_axes.items())},
        }

    def flat_parameters(self) -> dict[str, float]:
        """Geometry as a flat name -> mm mapping; the names are the symbols of the derivation.

        >>> load_machine().flat_parameters()["Z3_at_x"]
        -4420.0
        """
        vals: dict[str, float] = {}
        for k in PARAMETER_POINTS:
            for ax, v in zip("xyz", self.points[k]):
                vals[f"{k}_{ax}"] = float(v)
        vals["l_T1"] = float(self.lengths["l_T1"])
        for c in COLUMN_NAMES:
            for ax, v in zip("xyz", self.columns[c].at):
                vals[f"{c}_at_{ax}"] = float(v)
        return vals

    def with_limits(self, **limits_deg_or_mm: tuple[float, float]) -> "Machine":
        """A copy with some limits replaced (mm / degrees, like the file)."""
        raw = yaml.safe_load(yaml.safe_dump(dict(self.raw)))
        for axis, lim in limits_deg_or_mm.items():
            section = "columns" if axis in raw.get("columns", {}) else "joints"
            if axis not in raw.get(section, {}):
                raise DescriptionError(axis, "no such joint or column")
            raw[section][axis]["limits"] = [float(lim[0]), float(lim[1])]
        return machine_from_dict(raw, source=f"{self.source} (modified limits)")


def _vec3(value: Any, fld: str, src: str | None, unit: bool = False) -> np.ndarray:
    return unit_vector(value, 3, fld, src) if unit else vector(value, 3, fld, src)


_number = number


def _section(d: Mapping, key: str, src: str | None) -> Mapping:
    if key not in d:
        raise DescriptionError(key, "missing section", src)
    sec = d[key]
    if not isinstance(sec, Mapping) or not sec:
        raise DescriptionError(key, "expected a non-empty mapping", src)
    return sec


def _limits(value: Any, fld: str, src: str | None, to_rad: bool) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise DescriptionError(fld, f"expected [min, max], got {value!r}", src)
    lo = _number(value[0], f"{fld}[0]", src)
    hi = _number(value[1], f"{fld}[1]", src)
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
    return _number(value, fld, src)


_REQUIRED_POINTS = ("P_A1", "P_A2", "O_t", "O_w")
_REQUIRED_LENGTHS = ("l_T1", "l_T2")
_REQUIRED_JOINTS = ("X", "Y1", "Y2", "Z5", "A1", "A2", "Z", "B")


def machine_from_dict(d: Any, source: str | None = None) -> Machine:
    """Validate a parsed description (a mapping as in the YAML file) into a :class:`Machine`."""
    src = source
    name = named_root(d, src)

    pts_raw = _section(d, "points", src)
    points = {k: _vec3(v, f"points.{k}", src) for k, v in pts_raw.items()}
    for k in _REQUIRED_POINTS:
        if k not in points:
            raise DescriptionError(f"points.{k}", "missing point", src)

    len_raw = _section(d, "lengths", src)
    lengths = {k: _number(v, f"lengths.{k}", src, positive=True) for k, v in len_raw.items()}
    for k in _REQUIRED_LENGTHS:
        if k not in lengths:
            raise DescriptionError(f"lengths.{k}", "missing length", src)

    ax_raw = _section(d, "tool_axes", src)
    tool_axes = {}
    for k in ("lower", "upper"):
        if k not in ax_raw:
            raise DescriptionError(f"tool_axes.{k}", "missing tool axis", src)
        tool_axes[k] = _vec3(ax_raw[k], f"tool_axes.{k}", src, unit=True)

    # the printed l_T2 must agree with the points it is the distance between
    lower_offset = points["O_t"] - points["P_A2"]
    if abs(np.linalg.norm(lower_offset) - lengths["l_T2"]) > LENGTH_TOL:
        raise DescriptionError(
            "lengths.l_T2", f"{lengths['l_T2']:g} mm disagrees with |O_t - P_A2| = "
            f"{np.linalg.norm(lower_offset):.6f} mm", src)
    if np.linalg.norm(lower_offset / lengths["l_T2"] - tool_axes["lower"]) > 1e-9:
        raise DescriptionError("tool_axes.lower", "is not the direction from P_A2 to O_t", src)

    j_raw = _section(d, "joints", src)
    joints: dict[str, Joint] = {}
    for jname, spec in j_raw.items():
        f = f"joints.{jname}"
        if not isinstance(spec, Mapping):
            raise DescriptionError(f, "expected a mapping", src)
        jtype = spec.get("type")
        if jtype not in ("prismatic", "revolute"):
            raise DescriptionError(f"{f}.type", f"expected 'prismatic' or 'revolute', got {jtype!r}", src)
        if "axis" not in spec:
            raise DescriptionError(f"{f}.axis", "missing axis", src)
        axis = _vec3(spec["axis"], f"{f}.axis", src, unit=True)
        chain = spec.get("chain")
        if isinstance(chain, str):
            chain = [chain]
        if not isinstance(chain, (list, tuple)) or not chain or any(c not in CHAINS for c in chain):
            raise DescriptionError(f"{f}.chain", f"expected a list of {CHAINS}, got {chain!r}", src)
        if "limits" not in spec:
            raise DescriptionError(f"{f}.limits", "missing limits", src)
        limits = _limits(spec["limits"], f"{f}.limits", src, to_rad=(jtype == "revolute"))
        point = point_name = None
        if jtype == "revolute":
            point_name = spec.get("point")
            if isinstance(point_name, str):
                if point_name not in points:
                    raise DescriptionError(f"{f}.point", f"unknown point {point_name!r}", src)
                point = points[point_name]
            elif point_name is None:
                raise DescriptionError(f"{f}.point", "a revolute joint needs a point on its axis", src)
            else:
                point = _vec3(point_name, f"{f}.point", src)
                point_name = None
        joints[jname] = Joint(jname, jtype, axis, tuple(chain), limits, point, point_name,
                              bool(spec.get("virtual", False)), bool(spec.get("assumed", False)))
    for k in _REQUIRED_JOINTS:
        if k not in joints:
            raise DescriptionError(f"joints.{k}", "missing joint", src)

    ch_raw = _section(d, "chains", src)
    chains: dict[str, tuple[str, ...]] = {}
    for c in CHAINS:
        seq = ch_raw.get(c)
        if not isinstance(seq, (list, tuple)) or not seq:
            raise DescriptionError(f"chains.{c}", "expected a non-empty list of joint names", src)
        for jn in seq:
            if jn not in joints:
                raise DescriptionError(f"chains.{c}", f"unknown joint {jn!r}", src)
            if c not in joints[jn].chain:
                raise DescriptionError(f"chains.{c}", f"joint {jn!r} does not list chain {c!r}", src)
        chains[c] = tuple(seq)

    col_raw = _section(d, "columns", src)
    columns = {}
    for cname, spec in col_raw.items():
        f = f"columns.{cname}"
        if not isinstance(spec, Mapping):
            raise DescriptionError(f, "expected a mapping", src)
        at = spec.get("at")
        if not isinstance(at, (list, tuple)) or len(at) != 3:
            raise DescriptionError(f"{f}.at", f"expected [x, y, z], got {at!r}", src)
        at_v = np.array([_length_ref(v, lengths, f"{f}.at[{i}]", src) for i, v in enumerate(at)])
        if "limits" not in spec:
            raise DescriptionError(f"{f}.limits", "missing limits", src)
        columns[cname] = Column(cname, at_v, _limits(spec["limits"], f"{f}.limits", src, False),
                                bool(spec.get("assumed", False)))
    for k in ("Z1", "Z2", "Z3", "Z4"):
        if k not in columns:
            raise DescriptionError(f"columns.{k}", "missing column", src)

    return Machine(name, points, lengths, tool_axes, joints, chains, columns,
                   source=src, raw=dict(d))


_read_yaml = read_yaml


def load_machine(path: Path | str | None = None) -> Machine:
    """Load a machine description; ``None`` gives the embedded machine of seed 000."""
    data, src = _read_yaml(path, DEFAULT_MACHINE)
    return machine_from_dict(data, source=src)


@dataclass(frozen=True, eq=False)
class Example:
    """The published example: target (bracket frame) and the printed Tables 1 and 2."""

    point: np.ndarray
    normal: np.ndarray
    table1: Mapping[str, tuple[float, int]]      # axis -> (value, printed decimals)
    table2: Mapping[str, np.ndarray]


def load_example(path: Path | str | None = None) -> Example:
    """Seed 000's CATIA example (target and published tables)."""
    d, src = _read_yaml(path, DEFAULT_EXAMPLE)
    tgt = _section(d, "target", src)
    t1 = {k: (_number(v["value"], f"table1.{k}.value", src), int(v["decimals"]))
          for k, v in _section(d, "table1", src).items()}
    t2 = {k: _vec3(v, f"table2.{k}", src) for k, v in _section(d, "table2", src).items()}
    return Example(_vec3(tgt["point"], "target.point", src), _vec3(tgt["normal"], "target.normal", src),
                   t1, t2)
