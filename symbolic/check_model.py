"""The derivation behind a small interface: what the checker needs of a machine's derivation."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Mapping

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import FormulaError
from drillrivet.symbolic.check_parse import TARGET

__all__ = ["CheckModel", "check_model"]


@dataclass
class CheckModel:
    """What the checker needs of a machine's derivation (all geometry numeric, exact rationals).

    ``assignments``: ordered (name, expression) of the derived solution, each in the target
    symbols, the root sign ``s`` and earlier names; ``axes``: the names a formula may use or
    check; ``independent``: the joints the forward model is written in; ``outputs``: the forward
    model, output name -> expression in the independent joints; ``dependent``: expressions of
    the other axes in the independent joints (for FK formulas).
    """

    name: str
    assignments: list[tuple[str, sp.Expr]]
    axes: tuple[str, ...]
    rotary: frozenset
    independent: tuple[str, ...]
    outputs: dict[str, sp.Expr]
    dependent: dict[str, sp.Expr]
    geometry: dict[str, sp.Expr]            # description name -> exact value
    limits: dict[str, tuple[float, float]]  # axis -> (lo, hi), mm / rad
    example: tuple[np.ndarray, np.ndarray] | None
    symbols: dict[str, sp.Symbol] = field(default_factory=dict)
    #: the root sign (a machine) or the signs of the two-root subproblems (a robot)
    root_sign: sp.Symbol | tuple = sp.Symbol("s", real=True)
    builder: Any = None                     # rebuilds the model with other geometry values
    kind: str = "machine"                   # 'machine' | 'robot'
    #: every branch: the root sign's values, or the robot's sign tuples
    branches: tuple = (1, -1)
    #: the target symbols formulas are written in
    target_names: tuple[str, ...] = TARGET
    #: numeric forms of the derivation's own functions (lambdify's modules), if any
    functions: dict | None = None
    #: the derivation's step per axis (shown as the correction where no formula is short)
    references: dict | None = None
    family: str | None = None
    labels: tuple = ()

    def with_parameters(self, values: Mapping[str, float]) -> "CheckModel":
        return self.builder(values)

    def sign_subs(self, s) -> dict:
        """The substitution of branch ``s`` into the derivation's sign symbol(s)."""
        if isinstance(self.root_sign, tuple):
            return {k: sp.Integer(v) for k, v in zip(self.root_sign, s)}
        return {self.root_sign: sp.Integer(s)}


def _exact(x: float) -> sp.Expr:
    return sp.nsimplify(float(x), rational=True)


def check_model(machine=None, overrides: Mapping[str, float] | None = None) -> CheckModel:
    """The :class:`CheckModel` of a machine from the current derivation (``symbolic.derive``)."""
    return _check_model_cached(machine, tuple(sorted((overrides or {}).items())))


@lru_cache(maxsize=16)
def _check_model_cached(machine, overrides: tuple) -> CheckModel:
    from drillrivet.models.machine import load_example
    from drillrivet.symbolic.derive import S, TARGET_NORMAL, TARGET_POINT, derive

    m = machine if machine is not None else _default_machine()
    d = _derive_cached(m, derive)
    sm = d.sm
    geom = {}
    for k, p in m.points.items():
        for ax, v in zip("xyz", p):
            geom[f"{k}_{ax}"] = _exact(v)
    for k, v in m.lengths.items():
        geom[k] = _exact(v)
    for k, v in m.flat_parameters().items():
        geom.setdefault(k, _exact(v))
    for k, v in overrides:
        if k not in geom:
            raise FormulaError("parameters", f"unknown geometry name '{k}' (known: {', '.join(sorted(geom))})")
        geom[k] = _exact(v)
    gsubs = {sp.Symbol(k, real=True): v for k, v in geom.items()}
    gsubs.update({sp.Symbol(k, positive=True): v for k, v in geom.items()})
    tsyms = dict(zip(TARGET, (*TARGET_POINT, *TARGET_NORMAL)))
    assignments = [(str(v), e.xreplace(gsubs)) for v, e in d.assignments]
    helpers = {"h"}
    axes = tuple(n for n, _ in assignments if n not in helpers)
    qs = {j: sm.q[j] for j in m.joints}
    locked = set(m.locked or {})
    independent = tuple(j for j in dict.fromkeys(m.tool_chain + m.work_chain) if j not in locked)
    p_b, o_b = sm.target_in_work()
    outs = {"tool_point": p_b, "tool_axis": o_b, "tool_point_base": sm.tool_tip(),
            "tool_axis_base": sm.tool_direction()}
    if m.opposed_tool is not None:
        outs.update(opposed_point_base=sm.opposed_tip_at(), opposed_axis_base=sm.opposed_direction())
    outputs = {f"{k}.{ax}": sp.expand(v[i].xreplace(gsubs)) for k, v in outs.items()
               for i, ax in enumerate("xyz")}
    # dependent axes in the independent joints (no target symbols), in assignment order
    dep: dict[str, sp.Expr] = {}
    for n, e in assignments:
        if n in independent or n in helpers:
            continue
        e2 = e.xreplace({sp.Symbol(k, real=True): v for k, v in dep.items()})
        if not (e2.free_symbols & set(tsyms.values())):
            dep[n] = sp.simplify(e2) if n in {j for j in m.joints if m.joints[j].revolute} else e2
    limits = {a: m.limits(a) for a in axes if a in m.joints or a in m.columns}
    rotary = frozenset(a for a in axes if a in m.joints and m.joints[a].revolute)
    example = None
    if m.name == _default_machine().name:
        ex = load_example()
        example = (np.asarray(ex.point, float), np.asarray(ex.normal, float) / np.linalg.norm(ex.normal))
    syms = dict(tsyms)
    syms.update({a: qs.get(a, sp.Symbol(a, real=True)) for a in axes})
    syms.update({k: sp.Symbol(k, real=True) for k in geom})
    cm = CheckModel(name=m.name, assignments=assignments, axes=axes, rotary=rotary,
                    independent=independent, outputs=outputs, dependent=dep, geometry=geom,
                    limits=limits, example=example, symbols=syms, root_sign=S)
    base = dict(overrides)
    cm.builder = lambda values: _check_model_cached(machine, tuple(sorted({**base, **values}.items())))
    return cm


_DERIVED: dict = {}


def _default_machine():
    from drillrivet.models.machine import default_machine
    return default_machine()


def _derive_cached(m, derive):
    if m not in _DERIVED:
        _DERIVED[m] = derive(m)
    return _DERIVED[m]
