"""The rounding bounds of seed 000's Table 2 check (:mod:`drillrivet.optimization.table2`).

Every printed input (machine points, lengths, target point and normal, Table 1's values) moved
by half a unit of its last printed digit, propagated through the forward kinematics as a
worst-case linear bound (sum of |central difference| per input; the model is smooth and the
steps tiny): :func:`rounding_bound`. The printed digits are read from the shipped description
files by the strict reader with every scalar kept as text (a trailing zero the YAML kept, e.g.
533.120, counts as printed; ``2205.0`` is the paper's integer 2205, so +-0.5):
:func:`printed_inputs`.

The propagation uses the numpy forward kinematics (product of exponentials), independent of
Drake, and the closed form: other methods, which this package (the Drake side) does not import;
the application layer passes them in (:class:`Methods`).

Example
-------
>>> _decimals("533.120"), _decimals("2205.0"), _decimals("1.5e-3")
(3, 0, 4)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from drillrivet.io.strict import load_yaml
from drillrivet.models.fields import read_text
from drillrivet.models.machine import (DEFAULT_EXAMPLE, DEFAULT_MACHINE, Example, Machine,
                                       default_machine, load_example)

__all__ = ["POINTS", "OFFSETS", "COLUMNS", "MACHINE_AXES", "ROTARY", "Methods", "numpy_points",
           "printed_inputs", "RoundingBound", "rounding_bound"]

POINTS = ("tool_tip", "rivet_point", "bucking_bar")
OFFSETS = (("tool_tip", "rivet_point"), ("bucking_bar", "rivet_point"), ("tool_tip", "bucking_bar"))
COLUMNS = ("Z1", "Z2", "Z3", "Z4")
MACHINE_AXES = ("X", "Y1", "Y2", "Z5", "A1", "A2")
ROTARY = ("A1", "A2", "B")

# -- the same with numpy (independent of Drake), for the bounds ------------------------------

@dataclass(frozen=True)
class Methods:
    """The methods other than Drake that the report uses, passed in by the application layer.

    ``closed_form(point, unit normal, machine)`` -> joint values (mm, rad);
    ``forward(machine, q)`` -> a pose with ``tool_point``, ``opposed_tip`` and ``to_world``
    (numeric product of exponentials); ``work_from_columns(machine, heights)`` -> (Z, B, rms).
    """

    closed_form: Callable
    forward: Callable
    work_from_columns: Callable


def numpy_points(machine: Machine, point, q: Mapping[str, float] | None = None,
                 heights: Mapping[str, float] | None = None,
                 axes: Mapping[str, float] | None = None, *, methods: Methods) -> dict[str, np.ndarray]:
    """World tool tip, rivet point, bucking bar with the numeric forward kinematics (mm).

    Either ``q`` (mm, rad incl. Z and B) or ``axes`` (mm, deg: X, Y1, Y2, Z5, A1, A2) with
    ``heights`` (Z1-Z4, mm; the bracket's Z, B by least squares).
    """
    if q is None:
        Z, B, _ = methods.work_from_columns(machine, heights)
        q = {a: (math.radians(axes[a]) if a in ROTARY else axes[a]) for a in MACHINE_AXES}
        q.update(Z=Z, B=B)
    pose = methods.forward(machine, {j: q[j] for j in machine.joints})
    return {"tool_tip": pose.opposed_tip[0], "rivet_point": pose.to_world(np.asarray(point, float)[None])[0],
            "bucking_bar": pose.tool_point[0]}


# -- printed digits ----------------------------------------------------------------------------

def _decimals(text: str) -> int:
    """Digits after the decimal point as written; ``N.0`` counts as the integer ``N`` (the YAML
    writes the paper's integers 2205, 4420, 1400, 567 as floats)."""
    t = str(text).strip().lower()
    if t.endswith(".0"):
        t = t[:-2]
    if "e" in t:
        mant, exp = t.split("e")
        return max(0, _decimals(mant) - int(exp))
    return len(t.split(".")[1]) if "." in t else 0


def _as_printed(name: str) -> dict:
    """A shipped description (``models/data/NAME``) read by the strict reader with every scalar
    kept as its printed text."""
    text, src = read_text(None, name)
    return load_yaml(text, src, text_scalars=True)


def printed_inputs(machine_file: str = DEFAULT_MACHINE, example_file: str = DEFAULT_EXAMPLE):
    """Half a unit of the last printed digit of every input, read from the files as text.

    Returns ``{name: (kind, key, half_step)}``: kind 'point' (key (name, index)), 'length',
    'target' (index), 'normal' (index), 'table1' (axis; degrees for A1, A2).
    """
    mtext, etext = (_as_printed(name) for name in (machine_file, example_file))
    out = {}
    for p in ("P_A1", "P_A2", "O_t", "O_w"):
        for i, s in enumerate(mtext["points"][p]):
            out[f"{p}_{'xyz'[i]}"] = ("point", (p, i), 0.5 * 10.0 ** -_decimals(s))
    for ln in ("l_T1", "l12", "l23"):
        out[ln] = ("length", ln, 0.5 * 10.0 ** -_decimals(mtext["lengths"][ln]))
    for i, s in enumerate(etext["target"]["point"]):
        out[f"P_{'xyz'[i]}"] = ("target", i, 0.5 * 10.0 ** -_decimals(s))
    for i, s in enumerate(etext["target"]["normal"]):
        out[f"n_{'xyz'[i]}"] = ("normal", i, 0.5 * 10.0 ** -_decimals(s))
    for a, spec in etext["table1"].items():
        out[f"T1_{a}"] = ("table1", a, 0.5 * 10.0 ** -int(spec["decimals"]))
    return out


def _machine_with(machine: Machine, changes: Mapping[tuple, float]) -> Machine:
    """A copy with point coordinates / lengths moved: {('point', (name, i)) | ('length', name): d}."""
    points = {k: np.array(v, float) for k, v in machine.points.items()}
    lengths = dict(machine.lengths)
    for (kind, key), d in changes.items():
        if kind == "point":
            for name, i in (key if isinstance(key[0], tuple) else (key,)):
                points[name][i] += d
        elif kind == "length":
            lengths[key] += d
    # l_T2 is the distance O_t - P_A2 (the loader checks it); keep it and the tool axis consistent
    lo = points["O_t"] - points["P_A2"]
    lengths["l_T2"] = float(np.linalg.norm(lo))
    m = machine.replace(points=points, lengths=lengths)     # the columns move with the lengths
    return m.replace(tool_axis=lo / np.linalg.norm(lo), source=f"{machine.source} (perturbed)")


def _evaluate(machine: Machine, example: Example, source: str, changes: Mapping[str, tuple] = {},
              *, methods: Methods):
    """World points of ``source`` ('table1' | 'closed_form') with some inputs moved."""
    geo = {(k, key): d for k, key, d in changes.values() if k in ("point", "length")}
    m = _machine_with(machine, geo) if geo else machine
    P = example.point.copy()
    n = example.normal.copy()
    t1 = {a: v for a, (v, _) in example.table1.items()}
    for kind, key, d in changes.values():
        if kind == "target":
            P[key] += d
        elif kind == "normal":
            n[key] += d
        elif kind == "table1":
            t1[key] += d
    if source == "table1":
        return numpy_points(m, P, heights={c: t1[c] for c in COLUMNS},
                            axes={a: t1[a] for a in MACHINE_AXES}, methods=methods)
    return numpy_points(m, P, q=dict(methods.closed_form(P, n / np.linalg.norm(n), m)), methods=methods)


def _quantities(pts: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    q = {k: np.asarray(pts[k], float) for k in POINTS}
    for a, b in OFFSETS:
        q[f"{a}-{b}"] = q[a] - q[b]
    return q


@dataclass(frozen=True)
class RoundingBound:
    """Worst-case linear bound (mm, per x, y, z) of each point and offset; top contributors."""

    source: str
    inputs: tuple[str, ...]
    bound: dict[str, np.ndarray]
    contributions: dict[str, dict[str, np.ndarray]] = field(repr=False)

    def top(self, quantity: str, axis: int = 0, k: int = 3) -> list[tuple[str, float]]:
        c = sorted(((name, float(v[quantity][axis])) for name, v in self.contributions.items()),
                   key=lambda t: -t[1])
        return [t for t in c[:k] if t[1] > 0]


def rounding_bound(source: str = "table1", machine: Machine | None = None,
                   example: Example | None = None, kinds=("point", "length", "target", "normal", "table1"),
                   exclude: tuple[str, ...] = (), *, methods: Methods) -> RoundingBound:
    """Propagate +-half a unit of the last printed digit of the inputs (see module doc)."""
    machine = machine or default_machine()
    example = example or load_example()
    inputs = {k: v for k, v in printed_inputs().items() if v[0] in kinds and k not in exclude}
    if source == "table1":
        inputs = {k: v for k, v in inputs.items() if v[0] != "normal"}
    else:
        # the closed form needs coaxial effectors and a lower tool axis along z: move the
        # coordinates it ties together as one input (the largest half-step of the group)
        inputs = {k: v for k, v in inputs.items() if v[0] != "table1"}
        for group, members in (("effectors_x", ("P_A1_x", "P_A2_x", "O_t_x")),
                               ("lower_effector_y", ("P_A2_y", "O_t_y"))):
            present = [k for k in members if k in inputs]
            if present:
                h = max(inputs[k][2] for k in present)
                keys = tuple(inputs[k][1] for k in present)
                for k in present:
                    del inputs[k]
                inputs[group] = ("point", keys, h)
    contrib = {}
    for name, (kind, key, h) in inputs.items():
        plus = _quantities(_evaluate(machine, example, source, {name: (kind, key, h)}, methods=methods))
        minus = _quantities(_evaluate(machine, example, source, {name: (kind, key, -h)}, methods=methods))
        contrib[name] = {q: np.abs(plus[q] - minus[q]) / 2 for q in plus}
    keys = list(_quantities(_evaluate(machine, example, source, {}, methods=methods)).keys())
    bound = {q: sum((c[q] for c in contrib.values()), np.zeros(3)) for q in keys}
    return RoundingBound(source, tuple(inputs), bound, contrib)
