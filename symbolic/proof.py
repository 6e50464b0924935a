"""Symbolic proof that the derived closed form inverts the forward kinematics.

For each branch s = +1, -1 and each half-space of the normal (dz = sigma sqrt(1 - dx^2 - dy^2),
sigma = +1, -1, which is the unit-normal assumption), the derived axis values are substituted
into the PoE chains and these residuals are simplified:

* FK(IK(P, O)) - (P, O): the lower tool point and axis in the bracket frame (Eq. 6);
* upper tool tip - lower bucking-bar point, under the derived compatibility condition;
* upper tool axis + lower tool axis (opposite axes).

Both forms are proved: the trigonometric one (as in the paper) and the algebraic one that
drillrivet/closed_form.py is generated from.

    python -m drillrivet.symbolic.proof
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import sympy as sp

from drillrivet.models.machine import Machine
from drillrivet.symbolic.derive import TARGET_NORMAL, TARGET_POINT, derive


@dataclass
class Check:
    name: str
    branch: int
    half_space: int
    residual: sp.Matrix
    form: str = "trigonometric"     # or "algebraic": the generated module's form

    @property
    def ok(self) -> bool:
        return all(e == 0 for e in self.residual)


def prove(machine: Machine | None = None) -> list[Check]:
    d = derive(machine)
    sm = d.sm
    dx, dy, dz = TARGET_NORMAL
    P = sp.Matrix(TARGET_POINT)
    O = sp.Matrix(TARGET_NORMAL)
    # the compatibility condition, solved for one geometry symbol each
    compat_subs = {}
    for e in d.compatibility:
        sym = sorted(e.free_symbols, key=sp.default_sort_key)[-1]
        compat_subs[sym] = sp.solve(e, sym)[0]
    checks = []
    for form, s in ((f, s) for f in ("trigonometric", "algebraic") for s in (1, -1)):
        sol = d.substituted(s, algebraic=(form == "algebraic"))
        q = {sm.q[j]: sol[j] for j in sm.q if j in sol}
        for sigma in (1, -1):
            unit = {dz: sigma * sp.sqrt(1 - dx**2 - dy**2)}

            def simp(v: sp.Matrix) -> sp.Matrix:
                return v.subs(q).subs(compat_subs).subs(unit).applyfunc(sp.simplify)

            p_b, o_b = sm.target_in_bracket()
            for name, res in (("FK(IK) point - P", p_b - P), ("FK(IK) normal - O", o_b - O),
                              ("upper tip - bucking bar", sm.upper_tip() - sm.lower_tip()),
                              ("upper axis + lower axis", sm.upper_axis() + sm.lower_axis())):
                checks.append(Check(name, s, sigma, simp(res), form))
    return checks


def main() -> int:
    checks = prove()
    for c in checks:
        print(f"{c.form:13s} branch s={c.branch:+d} dz sign={c.half_space:+d}  {c.name:26s} "
              f"{'0 (proved)' if c.ok else list(c.residual)}")
    return 0 if all(c.ok for c in checks) else 1


if __name__ == "__main__":
    sys.exit(main())
