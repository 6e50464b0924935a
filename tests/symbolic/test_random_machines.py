"""Right everywhere the machine reaches (issue 25), derivation side: no removable denominators
(the C1 -> 180 degree sequence on head-head machines with non-orthogonal B1, C1), every
denominator of a printed module listed with a verdict. The FK is tests/random_machines.py's own.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from drillrivet.application import api
from drillrivet.models.machine import load_machine
from tests.random_machines import PoE, description, write

B1 = np.array([0.0, 1.0, 0.0])
C1 = np.array([0.6, 0.0, 0.8])            # 36.87 degrees off B1's normal plane: non-orthogonal
NUTATING = np.array([0.0, math.sqrt(0.5), math.sqrt(0.5)])   # a 45-degree nutating head


def _machine(tmp_path, name, axes, chain):
    rng = np.random.default_rng(sum(map(ord, name)))
    desc = description(name, "tool-tool", axes, rng)
    desc["tool_chain"] = chain
    return desc, load_machine(write(desc, tmp_path / f"{name}.yaml"))


@pytest.mark.parametrize("name, axes, chain", [
    ("hh-xyz-b1c1", [B1, C1], ["X", "Y", "Z", "R1", "R2"]),
    ("hh-b1c1-xyz", [B1, C1], ["R1", "R2", "X", "Y", "Z"]),
    ("hh-nutating", [np.array([0.0, 0.0, 1.0]), NUTATING], ["X", "Y", "Z", "R1", "R2"]),
])
def test_c1_to_180_degrees(tmp_path, name, axes, chain):
    desc, m = _machine(tmp_path, name, axes, chain)
    fk = PoE(desc)
    for c1 in (170, 179, 179.9, 179.99, 179.999, 180, 180 - 1e-6, 180 + 1e-6):
        q = {"X": 12.5, "Y": -40.0, "Z": 7.0, "R1": math.radians(35.0), "R2": math.radians(c1)}
        P, O = fk.target(q)
        sol = api.solve(P, O, m)
        got = {a: math.radians(v) if a in ("R1", "R2") else v for a, v in sol.axes.items()}
        P2, O2 = fk.target(got)
        assert np.abs(P2 - P).max() <= 1e-9, (c1, P2 - P)
        assert np.abs(O2 - O).max() <= 1e-9, (c1, O2 - O)


def test_no_trigonometric_denominator_is_removable(tmp_path):
    """Every denominator left in the position formulas is a genuine singular set: reduced
    modulo c^2 + s^2 = 1 it is not a number, and no sin^2 + cos^2 survives."""
    from drillrivet.symbolic.codegen import denominators
    from drillrivet.symbolic.derive import derive
    _, m = _machine(tmp_path, "hh-b1c1-xyz", [B1, C1], ["R1", "R2", "X", "Y", "Z"])
    d = derive(m)
    dens = denominators(d)
    for text, verdict in dens:
        assert "sin" not in text or "**2" not in text, text
        assert verdict.startswith(("non-zero", "singular set", "in ")), verdict
    for v, e in d.algebraic:
        for c in ("cR1", "cR2"):
            s_ = sp.Symbol("s" + c[1:], real=True)
            cc = sp.Symbol(c, real=True)
            assert not any(t.is_Pow and t.exp.is_negative and (t.base - (cc**2 + s_**2)).expand() == 0
                           for t in sp.preorder_traversal(e)), (v, e)


def test_shipped_modules_list_their_denominators():
    from drillrivet.generated import MODULES
    import importlib
    for mod_name, _ in MODULES.values():
        mod = importlib.import_module(f"drillrivet.generated.{mod_name}")
        assert mod.DENOMINATORS, mod_name
        for text, verdict in mod.DENOMINATORS:
            assert verdict.startswith(("non-zero", "singular set")), (mod_name, text, verdict)
