"""symbolic/fused.py's law: the three-address form of a program of printed assignments computes
the program's doubles, bit for bit, whatever its expressions -- random programs of numpy
arithmetic, powers, calls and repeated sub-expressions over array and scalar names, evaluated
as Python evaluates them (the generated ``inverse``) and in three-address form."""

from __future__ import annotations

import numpy as np
import pytest

from drillrivet.runtime.modules import check_source, NUMPY_NAMES
from drillrivet.symbolic.fused import ARRAY_INPUTS, emit_into

SCALARS = ("a", "b", "s")
UFUNCS = {"sqrt": 1, "arctan2": 2, "maximum": 2, "minimum": 2, "cos": 1, "sin": 1}
POWERS = ("2", "(-1.0)", "0.5", "3", "(3/2)", "(-2.0)", "2.0")


def _expr(rng, names, depth, pool):
    """A random printed expression over ``names`` (arrays and scalars); ``pool`` holds earlier
    sub-expressions, reused now and then (a repeated sub-expression, as sympy prints them)."""
    if pool and rng.random() < 0.15:
        return pool[rng.integers(len(pool))]
    if depth == 0 or rng.random() < 0.2:
        r = rng.random()
        if r < 0.15:
            return repr(float(np.round(rng.normal(), 3)))
        return names[rng.integers(len(names))]
    r = rng.random()
    if r < 0.55:
        op = "+-*/"[rng.integers(4)]
        e = f"{_expr(rng, names, depth - 1, pool)} {op} {_expr(rng, names, depth - 1, pool)}"
    elif r < 0.65:
        e = f"-{_expr(rng, names, depth - 1, pool)}"
    elif r < 0.8:
        e = f"({_expr(rng, names, depth - 1, pool)})**{POWERS[rng.integers(len(POWERS))]}"
    else:
        f = list(UFUNCS)[rng.integers(len(UFUNCS))]
        e = f"{f}({', '.join(_expr(rng, names, depth - 1, pool) for _ in range(UFUNCS[f]))})"
    e = f"({e})"
    pool.append(e)
    return e


def _program(rng, n_vars=6):
    names = list(ARRAY_INPUTS) + list(SCALARS)
    pool: list[str] = []
    statements = []
    for i in range(n_vars):
        statements.append((f"v{i}", _expr(rng, names, 3, pool)))
        names.append(f"v{i}")
    if rng.random() < 0.3:                           # an alias, as A1 = A2
        statements.append(("w", statements[rng.integers(len(statements))][0]))
    return statements


def _run(statements, outputs, args, params):
    ns = {k: getattr(np, k) for k in NUMPY_NAMES | {"power"}}
    src = "def inverse(p, px, py, pz, dx, dy, dz, s):\n"
    src += "".join(f"    {k} = p[{k!r}]\n" for k in ("a", "b"))
    src += "".join(f"    {v} = {e}\n" for v, e in statements)
    src += "    return {" + ", ".join(f"{v!r}: {v}" for v, _ in statements) + "}\n"
    body, n_work, aliases = emit_into(statements, outputs)
    into = "def inverse_into(p, px, py, pz, dx, dy, dz, s, out, work):\n"
    into += "".join(f"    {k} = p[{k!r}]\n" for k in ("a", "b")) + "\n".join(body) + "\n"
    imports = "from numpy import " + ", ".join(sorted(NUMPY_NAMES)) + "\n"
    check_source(imports + src + "\n\n" + into, "<random program>")   # what a generated module may hold
    exec(compile(src + into, "<random program>", "exec"), ns)
    n = len(args[0])
    out = {v: np.full(n, 7.0) for v in outputs}
    with np.errstate(all="ignore"):
        try:
            ref = ns["inverse"](params, *args)
        except (TypeError, ZeroDivisionError, OverflowError):   # Python's scalar arithmetic refused
            return None                                        # it (complex, 0.0**-1): no program
        if any(np.iscomplexobj(v) for v in ref.values()):   # or returned
            return None
        ns["inverse_into"](params, *args[:6], args[6], out, [np.full(n, 7.0) for _ in range(n_work)])
    return ref, out, aliases


@pytest.mark.parametrize("seed", range(100))
def test_random_programs_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):              # a program whose values are real (as a closed form's are)
        statements = _program(rng)
        names = [v for v, _ in statements]
        outputs = tuple(v for v in names if rng.random() < 0.5) or (names[-1],)
        n = 257
        args = [rng.normal(size=n) * 100 for _ in range(6)] + [float(rng.choice([1.0, -1.0]))]
        params = {"a": float(rng.normal()), "b": float(rng.normal() * 10)}
        run = _run(statements, outputs, args, params)
        if run is not None:
            break
    ref, out, aliases = run
    for v in outputs:
        want = np.broadcast_to(np.asarray(ref[v], float), (n,))
        assert np.array_equal(out[v].view(np.int64), want.view(np.int64)) or \
            np.array_equal(out[v], want, equal_nan=True), (v, statements)
    env = {**dict(zip(ARRAY_INPUTS, args)), **ref}   # an alias may copy an input (v = py)
    for a, b in aliases.items():
        assert np.array_equal(np.asarray(ref[a]), np.asarray(env[b]), equal_nan=True)


def test_dead_variables_are_not_computed_and_buffers_are_reused():
    """``dead`` feeds no output: not computed; ``u*pz`` is printed twice: computed once; u's
    buffer is reused once u is dead; operands go straight into the output where they can."""
    statements = [("u", "sqrt(dx**2 + dy**2)"), ("dead", "u*px + py"), ("X", "u*pz - px*u"),
                  ("Y", "u*pz + 1.0")]
    body, n_work, aliases = emit_into(statements, ("X", "Y"))
    ops = [line.strip() for line in body if not line.strip().startswith("#")]
    assert ops == ["t0, t1 = work[:2]", "X = out['X']", "Y = out['Y']",
                   "multiply(dx, dx, out=t0)", "multiply(dy, dy, out=t1)", "add(t0, t1, out=t0)",
                   "sqrt(t0, out=t0)",
                   "multiply(t0, pz, out=t1)", "multiply(px, t0, out=X)", "subtract(t1, X, out=X)",
                   "add(t1, 1.0, out=Y)"]
    assert (n_work, aliases) == (2, {})


def test_what_it_cannot_rewrite_is_said():
    with pytest.raises(NotImplementedError, match="array exponent"):
        emit_into([("X", "px**dx")], ("X",))
    with pytest.raises(NotImplementedError, match="assigned twice"):
        emit_into([("X", "px + 1"), ("X", "px + 2")], ("X",))
    with pytest.raises(NotImplementedError, match="not assigned"):
        emit_into([("X", "px + 1")], ("X", "Y"))
