"""Write a machine's derived closed form into a readable numpy module.

    python -m drillrivet.symbolic.codegen                 # (re)write every shipped machine's module
    python -m drillrivet.symbolic.codegen --check         # exit 1 if a committed module is stale
    python -m drillrivet.symbolic.codegen --machine FILE --out MODULE.py

Shipped machines' modules are committed in ``drillrivet/generated/`` with an index
(``drillrivet/generated/__init__.py``: structure key -> module); any other machine's module is
written into the cache directory on first use or by ``drillrivet derive`` (:func:`generate`).
A module holds one assignment per derived variable, in derivation order, and needs only numpy.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from pprint import pformat

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from drillrivet.models.machine import Machine, load_machine
from drillrivet.runtime.modules import CODEGEN_VERSION, check_source, module_name, seal  # noqa: F401 (re-exported)
from drillrivet.symbolic.codegen_write import (COMMAND, _generated_dir, _write, cache_path,  # noqa: F401 (re-exported)
                                               generate, render_index, shipped, write_shipped)
from drillrivet.symbolic.derive import FREE, S, TARGET_NORMAL, TARGET_POINT, Derivation, derive

__all__ = ["render", "render_index", "module_name", "generate", "write_shipped", "CODEGEN_VERSION"]


_HEADER = '''"""GENERATED FILE - do not edit. Written by `{command}`
from the sympy derivation in drillrivet.symbolic.derive (sympy {sympy_version}); a test
regenerates it and fails if this file is stale.

Closed-form inverse kinematics of the machine {name_doc}, in algebraic form: the cosine and sine
of each derived angle atan2(y, x) are x/r and y/r (simplified for a unit normal), so no
trigonometric function is evaluated but the atan2 of the reported angles. Target point
(px, py, pz) [mm] and unit direction (dx, dy, dz) in the work frame; branch s = +1 (principal
root of subproblem 2) or s = -1 (the other root).
Angles in radians, lengths in mm. All arguments may be numpy arrays (broadcast).
Geometry comes in `p`, a mapping of the parameter names below (Machine.flat_parameters()).

Decomposition chosen by the engine:
{decomposition}
"""

from numpy import add, arctan2, copyto, cos, divide, multiply, negative, sin, sqrt, subtract

#: the machine this module was derived for, and the structure (joint types, axes, chains, tool
#: and opposed axes, locked joints, supports) it is valid for
MACHINE = {name!r}
STRUCTURE = {structure}
STRUCTURE_KEY = {key!r}
CODEGEN_VERSION = {version}

#: geometry parameters used below (mm)
PARAMETERS = {parameters}

#: derived variables, in the order they are computed
VARIABLES = {variables}

#: the joints and columns inverse() assigns (the runtime's outputs)
OUTPUTS = {outputs}

#: at a singular direction (O parallel to FREE_VECTOR, work frame) FREE_AXIS turns freely:
#: inverse_singular() takes its value
FREE_AXIS = {free!r}
FREE_VECTOR = {free_vector!r}
#: the signs sigma for which O = sigma * FREE_VECTOR can be reached at all
FREE_REACHABLE = {reachable!r}
'''


class _Printer(NumPyPrinter):
    """numpy printer whose floats (a measured machine's coefficients, 30-digit in the
    derivation) are written as the nearest double, in Python's shortest round-trip form."""

    #: radicands of the target direction that may round below 0 are clamped within this
    #: (Derivation.reach_tol; 0: printed as they are)
    reach_tol = 0.0

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Pow(self, expr, rational=False):
        g = clamped_radicand(expr) if self.reach_tol else None
        if g is None:
            return super()._print_Pow(expr, rational=rational)
        gs = self._print(g)
        return f"sqrt(maximum({gs}, 0.0) + minimum({gs} + {self.reach_tol!r}, 0.0))"


def _printer() -> NumPyPrinter:
    return _Printer({"fully_qualified_modules": False, "allow_unknown_functions": False})


def _denominator_bases(e: sp.Expr) -> list[sp.Expr]:
    """Every non-constant denominator of an expression as the numpy printer divides by it."""
    out = []
    for t in sp.preorder_traversal(e):
        if t.is_Pow and t.exp.is_negative and t.base.free_symbols:
            out.append(t.base ** -t.exp if t.exp != -1 else t.base)
    return out


def denominators(d: Derivation, samples: int = 2000) -> list[tuple[str, str]]:
    """Every denominator of the printed module (algebraic and singular forms), with a verdict:
    ``non-zero: ...`` (a number after c^2 + s^2 = 1, or bounded away from 0 on FK images of
    ``samples`` random joint values: the reachable directions) or ``singular set: ...``
    (the set where it vanishes, named). Recorded as the module's ``DENOMINATORS``."""
    import numpy as np

    from drillrivet.symbolic.derive import TARGET_NORMAL as O_

    sm = d.sm
    m = sm.machine
    exprs = {}
    for v, e in list(d.algebraic) + list(d.singular.assignments):
        for b in _denominator_bases(e):
            exprs.setdefault(sp.srepr(b), (b, str(v)))
    if not exprs:
        return []
    rng = np.random.default_rng(0)
    geom = {sp.Symbol(k, real=True): x for k, x in m.flat_parameters().items()}
    rev = [j for j in m.joints if m.joints[j].revolute]
    q = {sm.q[j]: rng.uniform(-np.pi, np.pi, samples) for j in rev}
    if sm.measured:     # float axes: the numeric FK of the description (sympy's chains of 30-digit
        from drillrivet.runtime.fk import forward      # floats took 0.7 s; the same directions)
        zero = np.zeros(samples)
        pose = forward(m, {j: (q[sm.q[j]] if j in rev else zero) for j in m.joints if j not in m.locked})
        O = [np.ascontiguousarray(pose.normal[:, i]) for i in range(3)]
    else:
        _, o_w = sm.target_in_work()
        f = sp.lambdify(list(q), list(o_w.subs(geom).subs({sm.q[j]: 0 for j in m.joints if j not in rev})), "numpy")
        O = [np.broadcast_to(np.asarray(x, float), (samples,)) for x in f(*q.values())]
    env = dict(zip(O_, O))
    out = []
    # the joint values themselves: the joint space (a torus of the two angles) is connected, so a
    # denominator that changes sign over it vanishes somewhere
    env.update({sp.Symbol(f"c{j}", real=True): np.cos(q[sm.q[j]]) for j in rev})
    env.update({sp.Symbol(f"s{j}", real=True): np.sin(q[sm.q[j]]) for j in rev})
    env.update({sm.q[j]: q[sm.q[j]] for j in rev})
    for b, where in exprs.values():
        text = str(b)
        if b.free_symbols & {FREE}:
            out.append((text, f"in {where} (singular form): a number's sine/cosine, checked where used"))
            continue
        if b == sp.Symbol("h", real=True) or (b.is_Symbol and str(b) == "h"):
            out.append((text, "singular set: h = 0, the two roots of subproblem 2 coincide (the edge of "
                              "the reachable directions, and O parallel to FREE_VECTOR where that is reachable)"))
            continue
        name = str(b)
        if b.is_Symbol and name.startswith("r") and name[1:] in m.joints:
            kind = ("O parallel to FREE_VECTOR (the free axis turns freely; inverse_singular)"
                    if name[1:] == d.singular.free else f"the atan2 of {name[1:]} undefined")
            out.append((text, f"singular set: {name} = 0, {kind}"))
            continue
        if b.is_Symbol and name == "detN":
            out.append((text, "singular set: detN = 0, the prismatic directions coplanar (a position "
                              "singularity of the machine)"))
            continue
        bb = b.subs(geom)
        syms = sorted(bb.free_symbols, key=str)
        if not all(x in env for x in syms):
            out.append((text, f"in {where}: depends on {', '.join(str(x) for x in syms if x not in env)}; "
                              "not decided"))
            continue
        with np.errstate(all="ignore"):
            v = np.broadcast_to(np.asarray(sp.lambdify(syms, bb, "numpy")(*(env[x] for x in syms)), float),
                                (samples,))
        ok = np.isfinite(v)
        lo, hi = (float(v[ok].min()), float(v[ok].max())) if ok.any() else (0.0, 0.0)
        if lo * hi <= 0:
            out.append((text, f"singular set: {text} = 0 (it changes sign over the joint space: a "
                              "singularity of the machine: its closed form is undefined there)"))
        else:
            out.append((text, f"non-zero: one sign over {int(ok.sum())} random joint values "
                              f"(|value| in [{min(abs(lo), abs(hi)):.3g}, {max(abs(lo), abs(hi)):.3g}])"))
    return out


def clamped_radicand(e):
    """The radicand g of sqrt(g) when the printed module decides its sign in floating point:
    g depends on the target direction and sympy cannot show it non-negative (gamma^2 of
    subproblem 2, not a sum of squares). The module takes g in [-reach_tol, 0) as 0 (a
    reachable tangent direction whose g rounds below 0: both roots coincide) and keeps g <
    -reach_tol negative (NaN: unreachable); for g >= 0 the value is g exactly."""
    from drillrivet.symbolic.derive import TARGET_NORMAL as O_

    zk = sp.Symbol("zk", real=True)           # k2 . O of a measured derivation
    if e.is_Pow and e.exp == sp.Rational(1, 2) and e.base.has(*O_, zk) and not e.base.is_nonnegative:
        return e.base
    return None


def _print_assignment(pr, v, e, tol: float) -> str:
    pr.reach_tol = tol
    try:
        return pr.doprint(e)
    finally:
        pr.reach_tol = 0.0


def render(machine: Machine | None = None, derivation: Derivation | None = None) -> str:
    """The text of the generated module of a machine (default: seed 000's)."""
    d = derivation or derive(machine)
    m = d.sm.machine
    pr = _printer()
    used: set[str] = set()
    body = []
    for v, e in d.algebraic:
        g = clamped_radicand(e) if d.reach_tol else None
        if g is not None:       # the radicand printed once: h = g, then h's clamped root
            body.append(f"    {v} = {pr.doprint(g)}")
            body.append(f"    {v} = sqrt(maximum({v}, 0.0) + minimum({v} + {d.reach_tol!r}, 0.0))")
        else:
            body.append(f"    {v} = {_print_assignment(pr, v, e, d.reach_tol)}")
        used |= {str(s) for s in e.free_symbols}
    sing = []
    for v, e in d.singular.assignments:
        sing.append(f"    {v} = {pr.doprint(e)}")
        used |= {str(s) for s in e.free_symbols}
    derived = {str(v) for v, _ in d.algebraic} | {str(v) for v, _ in d.singular.assignments}
    target = {str(s) for s in (*TARGET_POINT, *TARGET_NORMAL, S, FREE)}
    params = sorted(used - derived - target)
    compat_used = sorted({str(s) for e in d.compatibility for s in e.free_symbols})
    variables = tuple(str(v) for v, _ in d.algebraic)
    out = [_HEADER.format(command=COMMAND, sympy_version=sp.__version__, name=m.name, name_doc=doc_text(repr(m.name)),
                          decomposition="\n".join(f"* {doc_text(line)}" for line in d.decomposition),
                          structure=pformat(m.structure(), width=92, sort_dicts=True),
                          key=m.structure_key(), version=CODEGEN_VERSION,
                          parameters=pformat(tuple(params), width=92),
                          variables=pformat(variables, width=92),
                          outputs=pformat(d.outputs, width=92),
                          free=d.singular.free,
                          free_vector=tuple(float(x) for x in d.singular.vector),
                          reachable=tuple(d.singular.reachable))]
    dens = denominators(d)
    d.denominators = dens
    out.append("#: every denominator of the formulas below, with its verdict: non-zero on the reachable")
    out.append("#: directions, or the singular set where it vanishes (symbolic.codegen.denominators)")
    out.append("DENOMINATORS = " + pformat(tuple(dens), width=92))
    if any("maximum(" in b for b in body):
        out.append("\nfrom numpy import maximum, minimum  # noqa: E402 (h's floating-point reachability)")
    out.append("\ndef inverse(p, px, py, pz, dx, dy, dz, s):")
    out.append('    """Every derived variable of branch s, as a dict (mm, rad)."""')
    for name in params:
        if any(re.search(rf"\b{name}\b", b) for b in body):
            out.append(f"    {name} = p[{name!r}]")
    out += body
    out.append("    return {" + ", ".join(f"{v!r}: {v}" for v in variables) + "}")
    out.append("\n\ndef inverse_singular(p, px, py, pz, dx, dy, dz, free):")
    out.append(f'    """The solution at a singular direction (O parallel to FREE_VECTOR): '
               f'{doc_text(d.singular.free)} = free,')
    out.append(f'    {doc_text(d.singular.other)} by subproblem 1 (trigonometric form; both roots coincide)."""')
    for name in params:
        if any(re.search(rf"\b{name}\b", b) for b in sing):
            out.append(f"    {name} = p[{name!r}]")
    out += sing
    names = [str(v) for v, _ in d.singular.assignments]
    out.append("    return {" + ", ".join(f"{v!r}: {v}" for v in names) + "}")
    out += _render_into(d, params, body)
    out += _render_one(d, params)
    out.append("\n\ndef compatibility(p):")
    out.append('    """Residuals (mm) the geometry must make zero (the opposed tool\'s tip on the tool axis)."""')
    for name in compat_used:
        out.append(f"    {name} = p[{name!r}]")
    out.append("    return [" + ", ".join(f"({str(e)!r}, {pr.doprint(e)})" for e in d.compatibility) + "]")
    body = "\n".join(out) + "\n"
    check_source(body, f"<generated module of {m.name!r}>")    # the printer's output, checked
    return seal(body)


def doc_text(text: str) -> str:
    """Text that can stand inside a triple-quoted docstring and read back as itself: backslashes
    and double quotes escaped, non-printable characters (but newlines) as escapes.

    >>> print(doc_text('say "hi"'))
    say \\"hi\\"
    """
    text = str(text).replace("\\", "\\\\").replace('"', '\\"')
    return "".join(c if c.isprintable() or c == "\n" else c.encode("unicode_escape").decode("ascii")
                   for c in text)


def _render_one(d: Derivation, params) -> list[str]:
    """The one-pose forms: inverse_one and residual_one (drillrivet.symbolic.codegen_one)."""
    from drillrivet.symbolic.codegen_one import render_one

    return render_one(d, params)


def _render_into(d: Derivation, params, printed: list[str]) -> list[str]:
    """``inverse_into``: the three-address form of ``inverse``'s printed assignments
    (``printed``, its body lines; :func:`drillrivet.symbolic.fused.emit_into`), writing every
    output of the derivation (the joints and support columns) into ``out``."""
    from drillrivet.symbolic.fused import emit_into

    axes = d.sm.machine.axes
    outputs = tuple(a for a in axes if a in d.outputs) + tuple(a for a in d.outputs if a not in axes)
    statements = [tuple(line.strip().split(" = ", 1)) for line in printed]
    try:
        body, n_work, aliases = emit_into(statements, outputs)
    except NotImplementedError as exc:      # an expression without a three-address form
        return ["\n\n#: no three-address form for this machine (solve_batch evaluates inverse()): "
                + str(exc).splitlines()[0][:80],
                "INTO_OUTPUTS = None", "INTO_ALIASES = {}", "WORK_BUFFERS = 0", "inverse_into = None"]
    text = "\n".join(body)
    used = [w for w in params if re.search(rf"\b{w}\b", text)]
    power = ["\nfrom numpy import power  # noqa: E402 (inverse_into's powers other than 2, -1, 1/2)"] \
        if re.search(r"^    power\(", text, re.M) else []
    return [*power, "\n\n#: what inverse_into() writes (out[name] for each), the outputs it copies from another",
            "#: variable (A1 = A2: the same doubles), and the work buffers it needs",
            f"INTO_OUTPUTS = {outputs!r}",
            f"INTO_ALIASES = {aliases!r}",
            f"WORK_BUFFERS = {n_work}",
            "\n\ndef inverse_into(p, px, py, pz, dx, dy, dz, s, out, work):",
            '    """inverse() in three-address form, bit for bit: the same operations in the same order on',
            "    the same doubles, each numpy operation writing into a buffer (out[name] for INTO_OUTPUTS,",
            "    work[:WORK_BUFFERS] for the rest; arrays of one length), scalar sub-expressions first,",
            '    each repeated sub-expression once (symbolic.fused). s is a number (+1 or -1)."""',
            *[f"    {name} = p[{name!r}]" for name in used],
            *body]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if a committed module is stale")
    ap.add_argument("--out", type=Path, default=None, help="module file (with --machine)")
    ap.add_argument("--machine", default=None, help="machine description to derive for")
    args = ap.parse_args(argv)
    if args.machine is None and args.out is None:
        return write_shipped(check=args.check)
    from drillrivet.symbolic.printed_check import check_printed

    m = load_machine(args.machine)
    d = derive(m)
    text = render(m, d)
    check_printed(d, text)
    out = args.out or cache_path(m)
    if args.check:
        current = out.read_text() if out.exists() else ""
        if current != text:
            print(f"{out} is stale: run `{COMMAND}`", file=sys.stderr)
            return 1
        print(f"{out} is fresh")
        return 0
    _write(out, text, cached=args.out is None)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
