"""Write the derived closed form into a readable numpy module: ``drillrivet/closed_form.py``.

    python -m drillrivet.symbolic.codegen          # (re)write the module
    python -m drillrivet.symbolic.codegen --check  # exit 1 if the committed module is stale

The module holds one assignment per derived variable, in derivation order, and needs only
numpy. A test regenerates the text and compares it with the committed file.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from pprint import pformat

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from drillrivet.models.machine import Machine, load_machine
from drillrivet.symbolic.derive import S, TARGET_NORMAL, TARGET_POINT, derive

TARGET = Path(__file__).resolve().parent.parent / "drillrivet" / "closed_form.py"
COMMAND = "python -m drillrivet.symbolic.codegen"

_HEADER = '''"""GENERATED FILE - do not edit. Written by `{command}`
from the sympy derivation in drillrivet.symbolic.derive (sympy {sympy_version}); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the gantry drilling-riveting machine (seed 000), in
algebraic form: the cosine and sine of each derived angle atan2(y, x) are x/r and y/r
(simplified for a unit normal), so no trigonometric function is evaluated but the atan2 of
the reported angles. Target point (px, py, pz) [mm] and unit normal (dx, dy, dz) in the
bracket frame; branch
s = +1 (principal root of A2) or s = -1 (A2 -> pi - A2 paired with B -> B + pi).
Angles in radians, lengths in mm. All arguments may be numpy arrays (broadcast).
Geometry comes in `p`, a mapping of the parameter names below (Machine.flat_parameters()).
"""

from numpy import add, arctan2, copyto, divide, multiply, negative, sqrt, subtract

#: the machine structure (joint type, axis, point; chains; tool axes) this was derived for
STRUCTURE = {structure}

#: geometry parameters used below (mm)
PARAMETERS = {parameters}

#: derived variables, in the order they are computed
VARIABLES = {variables}
'''


def _printer() -> NumPyPrinter:
    return NumPyPrinter({"fully_qualified_modules": False, "allow_unknown_functions": False})


def render(machine: Machine | None = None) -> str:
    d = derive(machine)
    pr = _printer()
    used: set[str] = set()
    body = []
    for v, e in d.algebraic:
        body.append(f"    {v} = {pr.doprint(e)}")
        used |= {str(s) for s in e.free_symbols}
    derived = {str(v) for v, _ in d.algebraic}
    target = {str(s) for s in (*TARGET_POINT, *TARGET_NORMAL, S)}
    params = sorted(used - derived - target)
    compat_used = sorted({str(s) for e in d.compatibility for s in e.free_symbols})
    variables = tuple(str(v) for v, _ in d.algebraic)
    out = [_HEADER.format(command=COMMAND, sympy_version=sp.__version__,
                          structure=pformat(d.sm.structure(), width=92, sort_dicts=True),
                          parameters=pformat(tuple(params), width=92),
                          variables=pformat(variables, width=92))]
    out.append("\ndef inverse(p, px, py, pz, dx, dy, dz, s):")
    out.append('    """Every derived variable of branch s, as a dict (mm, rad)."""')
    for name in params:
        out.append(f"    {name} = p[{name!r}]")
    out += body
    out.append("    return {" + ", ".join(f"{v!r}: {v}" for v in variables) + "}")
    out += _render_into(d, params)
    out.append("\n\ndef compatibility(p):")
    out.append('    """Residuals (mm) the geometry must make zero for the upper tip to reach the bucking bar."""')
    for name in compat_used:
        out.append(f"    {name} = p[{name!r}]")
    out.append("    return [" + ", ".join(f"({str(e)!r}, {pr.doprint(e)})" for e in d.compatibility) + "]")
    return "\n".join(out) + "\n"


def _render_into(d, params) -> list[str]:
    from drillrivet.models.machine import AXES
    from drillrivet.symbolic.fused import emit_into

    body, n_tmps, named = emit_into(d.algebraic, set(AXES), params)
    buffers = named + [f"t{i}" for i in range(n_tmps)]
    import re
    text = "\n".join(body)
    used = [w for w in params if re.search(rf"\b{w}\b", text)]
    out = ["\n\n#: axes inverse_into() writes, and the work buffers it needs",
           f"INTO_OUTPUTS = {tuple(AXES)!r}",
           f"WORK_BUFFERS = {len(buffers)}",
           "\n\ndef inverse_into(p, px, py, pz, dx, dy, dz, s, out, work):",
           '    """The same closed form as inverse(), in three-address form for batches: each numpy',
           "    operation writes into a buffer (out[axis] for INTO_OUTPUTS, work[:WORK_BUFFERS] for",
           '    the rest; arrays of one length), geometry-only sub-expressions are folded first."""']
    out += [f"    {name} = p[{name!r}]" for name in used]
    out.append(f"    {', '.join(buffers)} = work[:{len(buffers)}]")
    out += body
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if the committed module is stale")
    ap.add_argument("--out", type=Path, default=TARGET)
    ap.add_argument("--machine", type=Path, default=None,
                    help="machine description to derive for (default: the embedded seed-000 machine)")
    args = ap.parse_args(argv)
    text = render(load_machine(args.machine) if args.machine else None)
    if args.check:
        current = args.out.read_text() if args.out.exists() else ""
        if current != text:
            print(f"{args.out} is stale: run `{COMMAND}`", file=sys.stderr)
            return 1
        print(f"{args.out} is fresh")
        return 0
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
