"""The printed module is what the proof covers: evaluate a generated module, imported in
isolation from its text (verified as the runtime verifies it), against the proven sympy
expressions (the trigonometric form of :mod:`drillrivet.symbolic.proof`), lambdified
independently and evaluated in 30-digit mpmath, on random and near-singular inputs.

    python -m drillrivet.symbolic.printed_check [MACHINE]     # exit 1 on a mismatch

Inputs: the machine's own geometry; random unit directions and points in a 2 m box, and FK
images of random joint values (targets it reaches), both roots s = +-1; directions 1e-3 and 1e-5 rad from the free-axis direction (each reachable sign);
the singular form at that direction with random free-axis values; and ``inverse_into`` against
``inverse`` on the same arrays, bit for bit (``==``: one program, :mod:`drillrivet.symbolic.fused`). Tolerance: 1e-9 (1 + |value|) mm or rad on random inputs, divided
by the angle to the singular direction near it (both sides evaluate the same closed form; a
printing mistake -- a shadowed name, a wrong constant -- is off by far more). Angles compare
modulo 2 pi. A target the closed form does not reach (the reference is complex) is skipped.

>>> from drillrivet.symbolic.derive import derive
>>> from drillrivet.symbolic.codegen import render
>>> d = derive()
>>> report = check_printed(d, render(derivation=d))
>>> report.compared > 500, report.worst < 1e-6
(True, True)
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import PrintedCheckError
from drillrivet.symbolic.derive import FREE, S, TARGET_NORMAL, TARGET_POINT, Derivation

__all__ = ["PrintedReport", "check_printed", "load_printed"]

#: relative tolerance on random inputs (see the module)
TOL = 1e-9
#: mpmath digits of the reference
DIGITS = 30


@dataclass
class PrintedReport:
    compared: int = 0          # values compared
    skipped: int = 0           # targets out of reach (complex reference)
    worst: float = 0.0         # largest error / tolerance-scale seen (mm or rad, relative)


def load_printed(text: str, name: str = "<printed>"):
    """The module of a printed text, verified (hash header, :func:`check_source`) and executed
    in a fresh namespace (never put into sys.modules)."""
    from drillrivet.runtime.modules import _exec, verify_file

    return _exec(verify_file(name, text.encode("utf-8")), "drillrivet_printed_check", name)


def _reference(assignments, names, symbols):
    """f(args) -> {name: float} or None: the proven assignments (variable, expression), each
    lambdified on its own and evaluated in order in :data:`DIGITS`-digit mpmath (the same
    values as the nested expressions, without substituting them into each other: a measured
    machine's nested form is megabytes of sympy and took minutes to build). None where an
    intermediate is complex (out of reach) or a pole."""
    import mpmath
    steps = []
    for v, e in assignments:
        syms = sorted(e.free_symbols, key=str)
        steps.append((v, syms, sp.lambdify(syms, e, modules="mpmath")))
    tol = mpmath.mpf(10) ** (-DIGITS // 2)

    def ev(args):
        with mpmath.workdps(DIGITS):
            env = {x: mpmath.mpf(repr(float(a))) for x, a in zip(symbols, args)}
            for v, syms, f in steps:
                try:
                    val = mpmath.mpmathify(f(*(env[x] for x in syms)))
                except (TypeError, AttributeError, ValueError, ZeroDivisionError, KeyError):
                    return None          # a complex intermediate (out of reach) or a pole
                if isinstance(val, mpmath.mpc):
                    if abs(val.imag) > tol * (1 + abs(val.real)):
                        return None
                    val = val.real
                env[v] = val
            by_name = {str(k): val for k, val in env.items()}
            try:
                return {n: float(by_name[n]) for n in names}
            except KeyError:
                return None
    return ev


def _diff(a: float, b: float, angle: bool) -> float:
    d = a - b
    if angle:
        d = math.remainder(d, 2 * math.pi)
    return abs(d)


def _directions(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _near(vector, eps, rng):
    k = np.asarray(vector, float)
    k = k / np.linalg.norm(k)
    t = np.cross(k, rng.normal(size=3))
    t /= np.linalg.norm(t)
    return math.cos(eps) * k + math.sin(eps) * t


def _fk_images(m, n: int, seed: int) -> list:
    """Targets the machine reaches: FK images of random joint values (a machine whose
    reachable directions are a thin band -- the tool axis 1 mrad from its last rotary axis --
    leaves every random direction unreachable). Their own generator: the other inputs stay
    those of the same seed."""
    from drillrivet.runtime.fk import forward

    rng = np.random.default_rng(seed + 1)
    q = {j: (rng.uniform(-np.pi, np.pi, n) if jt.revolute else rng.uniform(-300, 300, n))
         for j, jt in m.joints.items() if j not in m.locked}
    pose = forward(m, q)
    return [(pose.point[i], pose.normal[i] / np.linalg.norm(pose.normal[i]), 1.0, f"FK image {i}")
            for i in range(n)]


def check_printed(d: Derivation, text: str, *, samples: int = 24, seed: int = 20261222) -> PrintedReport:
    """Compare the printed module ``text`` with the derivation ``d`` it was printed from;
    :class:`PrintedCheckError` naming the variable, the input and both values on a mismatch."""
    m = d.sm.machine
    mod = load_printed(text, f"<printed module of {m.name!r}>")
    params = m.flat_parameters()
    outputs = list(d.outputs)
    angles = {j for j in outputs if j in m.joints and m.joints[j].revolute}
    psyms = sorted({s for _, e in d.assignments for s in e.free_symbols} - set(TARGET_POINT)
                   - set(TARGET_NORMAL) - {S, FREE} - {v for v, _ in d.assignments}, key=str)
    missing = [str(s) for s in psyms if str(s) not in params]
    if missing:
        raise PrintedCheckError(f"printed module of {m.name!r}: the derivation uses {missing}, "
                                "which the machine's parameters do not define")
    symbols = [*TARGET_POINT, *TARGET_NORMAL, *psyms]
    pvals = [params[str(s)] for s in psyms]
    refs = {s: _reference([(S, sp.Integer(s))] + list(d.assignments), outputs, symbols) for s in (1, -1)}
    rng = np.random.default_rng(seed)
    report = PrintedReport()

    def compare(got: dict, ref: dict, scale: float, what: str):
        for n in outputs:
            g = float(np.asarray(got[n]))
            tol = TOL * scale * (1 + abs(ref[n]))
            err = _diff(g, ref[n], n in angles) if math.isfinite(g) else math.inf
            report.compared += 1
            report.worst = max(report.worst, err / (scale * (1 + abs(ref[n]))))
            if not err <= tol:
                raise PrintedCheckError(
                    f"printed module of {m.name!r} disagrees with the proven expressions: {n} = {g!r} "
                    f"instead of {ref[n]!r} ({what}); the module is not written")

    cases = []
    for i, o in enumerate(_directions(rng, samples)):
        cases.append((rng.uniform(-1000, 1000, 3), o, 1.0, f"random target {i}"))
    cases += _fk_images(m, samples, seed)
    vec = np.asarray(mod.FREE_VECTOR, float)
    for sigma in mod.FREE_REACHABLE:
        for eps in (1e-3, 1e-5):
            cases.append((rng.uniform(-1000, 1000, 3), _near(sigma * vec, eps, rng), 1.0 / eps,
                          f"{eps:g} rad from the singular direction {sigma:+d} FREE_VECTOR"))
    with np.errstate(all="ignore"):
        batch = {1.0: [], -1.0: []}
        for P, O, scale, what in cases:
            args = [*P, *O]
            for s in (1, -1):
                ref = refs[s]([*args, *pvals])
                if ref is None or not all(math.isfinite(v) for v in ref.values()):
                    report.skipped += 1
                    continue
                got = mod.inverse(params, *map(float, P), *map(float, O), float(s))
                compare(got, ref, scale, f"{what}, s = {s:+d}, point {P.tolist()}, direction {O.tolist()}")
                if scale == 1.0:
                    batch[float(s)].append((P, O, got))
        # the singular form, exactly at the singular direction
        ref_sing = _reference(d.singular.assignments, outputs, [*symbols, FREE])
        for sigma in mod.FREE_REACHABLE:
            for _ in range(4):
                P, free = rng.uniform(-1000, 1000, 3), float(rng.uniform(-3, 3))
                O = sigma * vec
                ref = ref_sing([*P, *O, *pvals, free])
                if ref is None:
                    report.skipped += 1
                    continue
                got = mod.inverse_singular(params, *map(float, P), *map(float, O), free)
                compare(got, ref, 1.0, f"singular form, O = {sigma:+d} FREE_VECTOR, free = {free!r}")
        # the batch form against inverse() on the same arrays: the same program, bit for bit
        if mod.inverse_into is not None:
            for s, rows in batch.items():
                if not rows:
                    continue
                P = np.array([r[0] for r in rows])
                O = np.array([r[1] for r in rows])
                _check_into(mod, params, P, O, s, m.name)
                report.compared += len(rows) * len(mod.INTO_OUTPUTS)
    if report.compared == 0:
        raise PrintedCheckError(f"printed module of {m.name!r}: no input could be compared")
    return report


def _check_into(mod, params, P, O, s, name) -> None:
    """inverse_into (symbolic.fused) against inverse on the arrays P, O: every output equal to
    the double (NaN where inverse has NaN), every alias of INTO_ALIASES the same doubles."""
    n = len(P)
    out = {a: np.empty(n) for a in mod.INTO_OUTPUTS}
    work = [np.empty(n) for _ in range(mod.WORK_BUFFERS)]
    cols = (P[:, 0], P[:, 1], P[:, 2], O[:, 0], O[:, 1], O[:, 2])
    with np.errstate(all="ignore"):
        mod.inverse_into(params, *cols, s, out, work)
        ref = mod.inverse(params, *cols, s)
    for a in mod.INTO_OUTPUTS:
        want = np.broadcast_to(np.asarray(ref[a], float), (n,))
        if not np.array_equal(out[a], want, equal_nan=True):
            k = int(np.flatnonzero(~((out[a] == want) | (np.isnan(out[a]) & np.isnan(want))))[0])
            raise PrintedCheckError(f"printed module of {name!r}: inverse_into's {a} is not inverse()'s "
                                    f"double ({out[a][k]!r} vs {want[k]!r}, s = {s:+g})")
    for a, b in mod.INTO_ALIASES.items():
        if not np.array_equal(np.asarray(ref[a]), np.asarray(ref[b]), equal_nan=True):
            raise PrintedCheckError(f"printed module of {name!r}: INTO_ALIASES says {a} is {b}; it is not")


def main(argv=None) -> int:
    from drillrivet.models.machine import resolve_machine
    from drillrivet.symbolic.codegen import render
    from drillrivet.symbolic.derive import derive

    argv = sys.argv[1:] if argv is None else argv
    d = derive(resolve_machine(argv[0] if argv else None))
    r = check_printed(d, render(derivation=d))
    print(f"printed module of {d.sm.machine.name}: {r.compared} values equal the proven expressions "
          f"({r.skipped} targets out of reach skipped; worst relative error {r.worst:.2e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
