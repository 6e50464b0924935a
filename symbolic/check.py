"""Check a paper's printed formulas, written as data, against the derivation.

A PRINTED.yaml file lists formulas (``docs/printed/seed000.yaml``)::

    machine: seed000        # a shipped machine name or a description path (relative to the file)
    branch: 1               # the branch the formulas describe (default: the principal one, +1)
    formulas:
      - {id: "Eq. 11", axis: B, printed: "atan2(dx, dz)"}
      - {id: "Eq. 3 (z)", output: tool_point_base.z, printed: "O_t_z + A2"}

Each formula is an inverse-kinematics formula (``axis:``, written in the target ``px, py, pz``,
``dx, dy, dz``, the geometry and the *other* axes, which take their derived values on the same
branch) or a forward-kinematics formula (``output:`` a component of a tool point or axis,
written in the axes), compared with the product-of-exponentials model. Optional keys: ``branch``
(1, -1 or ``both``), ``parameters`` (printed geometry values replacing the description's, for this
formula and its reference alike), ``text`` (the formula as the paper prints it), ``note`` and
``erratum`` (a label for the errata document).

Formulas are parsed without ``eval``: Python's ``ast`` parses the text, a whitelist admits
numbers, the known symbols, ``+ - * / **`` (``^`` is power) and the functions ``sin, cos, tan,
asin, acos, atan, atan2, sqrt, Abs, sign`` and the constant ``pi``; everything else (attribute
access, subscripts, keywords, lambdas, unknown names, powers above 64) is a
:class:`~drillrivet.foundation.errors.FormulaError` naming the formula. Angles are radians inside formulas.

Verdicts, for the formula's branch (both branches with ``branch: both``):

* ``holds``: the difference simplifies to 0 for every unit normal (both half-spaces
  dz = +-sqrt(1 - dx^2 - dy^2)), FK formulas for every pose; where simplification is
  inconclusive, the difference is <= 1e-9 on >= 1000 random reachable targets, on 1000 targets
  with normals over the whole sphere and at the machine's example (``method`` says which);
* ``holds on a subset``: on one branch of two, or on one half-space of the normal (``subset``);
* ``fails``: the largest difference, the target where it occurs and a diagnosis where one
  applies: undefined, the other branch, atan2's arguments swapped or negated, a constant offset,
  a term's sign flipped, a missing or an extra term (else the terms that differ).

Example
-------
>>> res = check_formulas({"machine": "seed000",
...                       "formulas": [{"id": "B", "axis": "B", "printed": "atan2(dx, dz)"}]},
...                      samples=200)
>>> res.results[0].verdict, res.results[0].diagnosis
('fails', "atan2's first argument negated")
"""

from __future__ import annotations

import ast
import html
import json
import math
import re
import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import sympy as sp

from drillrivet.foundation.errors import FormulaError, InputFileError

__all__ = [
    "FUNCTIONS", "parse_formula", "Formula", "load_printed", "CheckModel", "check_model",
    "FormulaResult", "CheckResult", "check_formulas", "check_file", "markdown", "html_report", "rows",
    "as_json", "text_table", "resolve_machine", "sample_targets", "TOL",
]

#: the whitelist of functions a formula may call (name -> (sympy function, argument count))
FUNCTIONS: dict[str, tuple[Any, int]] = {
    "sin": (sp.sin, 1), "cos": (sp.cos, 1), "tan": (sp.tan, 1), "asin": (sp.asin, 1),
    "acos": (sp.acos, 1), "atan": (sp.atan, 1), "atan2": (sp.atan2, 2), "sqrt": (sp.sqrt, 1),
    "Abs": (sp.Abs, 1), "sign": (sp.sign, 1),
}
CONSTANTS = {"pi": sp.pi}
TARGET = ("px", "py", "pz", "dx", "dy", "dz")
#: |difference| (mm, rad or unit-vector component) under which a formula holds numerically
TOL = 1e-9
MAX_LENGTH = 4000
MAX_POWER = 64
#: the most digits of a number in a formula, written or computed (10**30 is the integer bound)
MAX_DIGITS = 40
_BINOPS = {ast.Add: sp.Add, ast.Sub: lambda a, b: a - b, ast.Mult: sp.Mul,
           ast.Div: lambda a, b: a / b, ast.Pow: None}


# -- 1. safe parsing ----------------------------------------------------------------------
def parse_formula(text: Any, symbols: Mapping[str, sp.Symbol], formula_id: str = "?") -> sp.Expr:
    """Parse ``text`` into a sympy expression over ``symbols``, without ``eval``.

    >>> x = sp.Symbol("x")
    >>> parse_formula("2*sin(x)^2 + pi", {"x": x})
    2*sin(x)**2 + pi
    >>> parse_formula("x.__class__", {"x": x}, "Eq. 1")
    Traceback (most recent call last):
    ...
    drillrivet.foundation.errors.FormulaError: formula 'Eq. 1': attribute access is not allowed ('.__class__')
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise FormulaError(formula_id, f"expected a formula string, got {type(text).__name__}")
    text = str(text)
    if len(text) > MAX_LENGTH:
        raise FormulaError(formula_id, f"formula longer than {MAX_LENGTH} characters")
    if not text.strip():
        raise FormulaError(formula_id, "empty formula")
    run = re.search(r"\d{%d,}" % (MAX_DIGITS + 1), text)
    if run:
        raise FormulaError(formula_id, f"a number with more than {MAX_DIGITS} digits (column {run.start() + 1})")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tree = ast.parse(text.strip().replace("^", "**"), mode="eval")   # ^ is power (as sympy)
    except SyntaxError as exc:
        raise FormulaError(formula_id, f"syntax error at column {exc.offset}: {exc.msg}") from None
    except (ValueError, RecursionError, MemoryError):
        raise FormulaError(formula_id, "formula could not be parsed") from None
    try:
        return _build(tree.body, symbols, formula_id)
    except RecursionError:
        raise FormulaError(formula_id, "formula nested too deeply") from None


def _build(node: ast.AST, symbols: Mapping[str, sp.Symbol], fid: str) -> sp.Expr:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise FormulaError(fid, f"only numbers are allowed as constants, got {node.value!r}")
        if isinstance(node.value, float):
            if not math.isfinite(node.value):
                raise FormulaError(fid, "number is not finite")
            return sp.nsimplify(node.value, rational=True)
        if abs(node.value) > 10**30:
            raise FormulaError(fid, "integer constant too large")
        return sp.Integer(node.value)
    if isinstance(node, ast.Name):
        if node.id in symbols:
            return symbols[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            raise FormulaError(fid, f"function '{node.id}' used without arguments")
        raise FormulaError(fid, f"unknown symbol '{node.id}' (known: target {', '.join(TARGET)}, "
                                f"pi, and {len(symbols) - len(TARGET)} machine names: "
                                f"{', '.join(sorted(s for s in symbols if s not in TARGET))})")
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _build(node.operand, symbols, fid)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
        a, b = _build(node.left, symbols, fid), _build(node.right, symbols, fid)
        if isinstance(node.op, ast.Pow):
            if b.is_number and (not b.is_real or abs(float(b)) > MAX_POWER):
                raise FormulaError(fid, f"power {_short(b)} refused (|exponent| <= {MAX_POWER})")
            if a.is_number and b.is_number and a != 0:
                # a power of numbers is evaluated exactly: bound its size (a tower of powers
                # each <= 64 would otherwise build numbers of millions of digits)
                digits = abs(float(b)) * abs(math.log10(abs(complex(a)))) if a.is_real else 0.0
                if digits > MAX_DIGITS:
                    raise FormulaError(fid, f"power of numbers refused: about {digits:.3g} digits "
                                            f"(at most {MAX_DIGITS})")
            r = a ** b
            for p in (r.atoms(sp.Pow) if isinstance(r, sp.Basic) else ()):
                e = p.exp
                if e.is_number and e.is_real and abs(float(e)) > MAX_POWER:
                    raise FormulaError(fid, f"power refused: the exponents multiply to {_short(e)} "
                                            f"(|exponent| <= {MAX_POWER})")
            return r
        if isinstance(node.op, ast.Div) and b == 0:
            raise FormulaError(fid, "division by zero")
        return _BINOPS[type(node.op)](a, b)
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            raise FormulaError(fid, "only the whitelisted functions may be called "
                                    f"({', '.join(FUNCTIONS)})")
        name = node.func.id
        if name not in FUNCTIONS:
            raise FormulaError(fid, f"function '{name}' is not allowed (allowed: {', '.join(FUNCTIONS)})")
        if node.keywords:
            raise FormulaError(fid, f"keyword arguments are not allowed in {name}()")
        fn, nargs = FUNCTIONS[name]
        if len(node.args) != nargs or any(isinstance(a, ast.Starred) for a in node.args):
            raise FormulaError(fid, f"{name}() takes {nargs} argument{'s' if nargs > 1 else ''}, "
                                    f"got {len(node.args)}")
        return fn(*(_build(a, symbols, fid) for a in node.args))
    if isinstance(node, ast.Attribute):
        raise FormulaError(fid, f"attribute access is not allowed ('.{node.attr}')")
    what = {ast.Subscript: "subscripts", ast.Lambda: "lambda", ast.Compare: "comparisons",
            ast.BoolOp: "boolean operators", ast.IfExp: "conditional expressions",
            ast.List: "lists", ast.Tuple: "tuples", ast.Dict: "dicts", ast.Set: "sets",
            ast.JoinedStr: "f-strings", ast.NamedExpr: "assignment expressions"}.get(type(node))
    raise FormulaError(fid, f"{what or type(node).__name__ + ' expressions'} not allowed")


# -- 2. the derivation, behind a small interface --------------------------------------------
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
    root_sign: sp.Symbol = sp.Symbol("s", real=True)
    builder: Any = None                     # rebuilds the model with other geometry values

    def with_parameters(self, values: Mapping[str, float]) -> "CheckModel":
        return self.builder(values)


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


# -- 3. the PRINTED.yaml file ---------------------------------------------------------------
FORMULA_KEYS = {"id", "axis", "output", "printed", "branch", "parameters", "text", "note", "erratum"}
FILE_KEYS = {"machine", "branch", "formulas", "text_errata", "title", "source", "parameters"}


@dataclass(frozen=True)
class Formula:
    """One printed formula: ``axis`` (IK) or ``output`` (FK), the ``printed`` text, its branches."""

    id: str
    printed: str
    axis: str | None = None
    output: str | None = None
    branches: tuple[int, ...] = (1,)
    parameters: tuple[tuple[str, float], ...] = ()
    text: str | None = None
    note: str | None = None
    erratum: str | None = None

    @property
    def target(self) -> str:
        return self.axis or self.output


def _branches(v: Any, fid: str) -> tuple[int, ...]:
    if v in (None,):
        return (1,)
    if v == "both":
        return (1, -1)
    if isinstance(v, bool) or v not in (1, -1):
        raise FormulaError(fid, f"branch must be 1, -1 or 'both', got {v!r}")
    return (int(v),)


def _parameters(v: Any, fid: str) -> tuple[tuple[str, float], ...]:
    if v is None:
        return ()
    if not isinstance(v, Mapping):
        raise FormulaError(fid, "parameters: expected a mapping {name: value (mm)}")
    out = []
    for k, x in v.items():
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            raise FormulaError(fid, f"parameters.{k}: expected a finite number, got {x!r}")
        out.append((str(k), float(x)))
    return tuple(sorted(out))


def _short(v: Any, n: int = 40) -> str:
    t = str(v)
    return t if len(t) <= n else t[:n - 3] + "..."


def _type(v: Any) -> str:
    return {list: "a list", dict: "a mapping", bool: "a boolean"}.get(type(v), type(v).__name__)


def load_printed(data: Mapping | str | Path) -> dict:
    """Validate a PRINTED.yaml mapping (or read the file) into ``{"machine", "formulas", ...}``."""
    src = None
    base = Path.cwd()
    if isinstance(data, (str, Path)):
        from drillrivet.io.strict import load_yaml, read_text
        src = str(data)
        base = Path(data).resolve().parent
        # the strict reader: a regular file within the size bound, UTF-8, no repeated key,
        # aliases bounded
        data = load_yaml(read_text(src), src)
    if not isinstance(data, Mapping):
        raise InputFileError(src or "<printed>", "expected a mapping with 'machine' and 'formulas'")
    unknown = set(data) - FILE_KEYS
    if unknown:
        raise InputFileError(src or "<printed>", f"unknown keys {sorted(unknown)} (known: {sorted(FILE_KEYS)})")
    for key in ("title", "source"):
        if data.get(key) is not None and not isinstance(data[key], str):
            raise InputFileError(src or "<printed>", f"{key!r} must be a string, got {_type(data[key])}")
    if data.get("machine") is not None and not isinstance(data["machine"], (str, Path)):
        raise InputFileError(src or "<printed>", f"'machine' must be a machine name or a file, "
                                                 f"got {_type(data['machine'])}")
    forms = data.get("formulas")
    if not isinstance(forms, list) or not forms:
        raise InputFileError(src or "<printed>", "'formulas' must be a non-empty list")
    default_branch = data.get("branch", 1)
    _branches(default_branch, "branch")
    default_params = dict(_parameters(data.get("parameters"), "parameters"))
    out, seen = [], set()
    for i, f in enumerate(forms, 1):
        if not isinstance(f, Mapping):
            raise InputFileError(src or "<printed>", f"formula {i}: expected a mapping")
        fid = str(f.get("id", f"#{i}"))
        if "id" not in f:
            raise FormulaError(fid, "missing 'id'", src)
        if fid in seen:
            raise FormulaError(fid, "duplicate id", src)
        seen.add(fid)
        bad = set(f) - FORMULA_KEYS
        if bad:
            raise FormulaError(fid, f"unknown keys {sorted(bad)} (known: {sorted(FORMULA_KEYS)})", src)
        if ("axis" in f) == ("output" in f):
            raise FormulaError(fid, "give exactly one of 'axis' (an IK formula) or 'output' (an FK formula)", src)
        if "printed" not in f:
            raise FormulaError(fid, "missing 'printed'", src)
        for key in ("text", "note", "erratum"):
            if f.get(key) is not None and not isinstance(f[key], str):
                raise FormulaError(fid, f"{key!r} must be a string, got {_type(f[key])}", src)
        params = {**default_params, **dict(_parameters(f.get("parameters"), fid))}
        out.append(Formula(
            id=fid, printed=f["printed"] if isinstance(f["printed"], str) else f["printed"],
            axis=str(f["axis"]) if "axis" in f else None,
            output=str(f["output"]) if "output" in f else None,
            branches=_branches(f.get("branch", default_branch), fid),
            parameters=tuple(sorted(params.items())),
            text=f.get("text"), note=f.get("note"), erratum=f.get("erratum")))
    text_errata = data.get("text_errata") or []
    if not isinstance(text_errata, list) or not all(
            isinstance(t, Mapping) and {"where", "printed", "corrected"} <= set(t) for t in text_errata):
        raise InputFileError(src or "<printed>", "text_errata: a list of {where, printed, corrected}")
    return {"machine": data.get("machine"), "formulas": out, "text_errata": text_errata,
            "title": data.get("title"), "source": src, "base": base}


def resolve_machine(spec: Any, base: Path | None = None):
    """A shipped machine's short name (``seed000``, ...) or a description path (relative to
    ``base`` first) -> Machine; None gives seed 000's gantry."""
    from drillrivet.models import machine as mm
    if spec is None:
        return mm.default_machine()
    if not isinstance(spec, (str, Path)):
        raise InputFileError("machine", f"expected a machine name or path, got {spec!r}")
    shipped = mm.shipped_machines()
    if str(spec) in shipped:
        return mm.default_machine() if str(spec) == "seed000" else mm.load_machine(str(spec))
    p = Path(str(spec))
    if not p.is_absolute() and base is not None and (base / p).exists():
        p = base / p
    if not p.exists():
        raise InputFileError(str(spec), f"no such machine (a shipped name: {', '.join(shipped)}; "
                                        "or a description file)")
    return mm.load_machine(p)


# -- 4. targets ---------------------------------------------------------------------------
def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


class _Numeric:
    """Lambdified derivation and forward model of one CheckModel (cached per model)."""

    def __init__(self, cm: CheckModel):
        self.cm = cm
        self._asg = [(n, e, sorted(e.free_symbols, key=str)) for n, e in cm.assignments]
        self._asg = [(n, sp.lambdify(a, e, "numpy"), a) for n, e, a in self._asg]
        self._out = {}

    def derived(self, target: Mapping[str, np.ndarray], s: int) -> dict[str, np.ndarray]:
        n = len(next(iter(target.values())))
        env = {_sym(k): v for k, v in target.items()}
        env[self.cm.root_sign] = np.full(n, float(s))
        out = {}
        with np.errstate(all="ignore"):
            for name, fn, args in self._asg:
                v = np.broadcast_to(np.asarray(fn(*[env[a] for a in args]), float), (n,)).copy()
                env[_sym(name)] = v
                out[name] = v
        return out

    def output(self, name: str, q: Mapping[str, np.ndarray]) -> np.ndarray:
        if name not in self._out:
            e = self.cm.outputs[name]
            args = sorted(e.free_symbols, key=str)
            self._out[name] = (sp.lambdify(args, e, "numpy"), args)
        fn, args = self._out[name]
        n = len(next(iter(q.values())))
        with np.errstate(all="ignore"):
            return np.broadcast_to(np.asarray(fn(*[q[str(a)] for a in args]), float), (n,)).copy()


_NUMERIC: dict[int, _Numeric] = {}


def _numeric(cm: CheckModel) -> _Numeric:
    key = id(cm)
    if key not in _NUMERIC or _NUMERIC[key].cm is not cm:
        _NUMERIC[key] = _Numeric(cm)
    return _NUMERIC[key]


@dataclass
class Targets:
    """Sample targets: ``reachable`` ones (within every limit on branch +1), ``sphere`` ones
    (normals over the whole sphere) and the machine's example (last, if any)."""

    values: dict[str, np.ndarray]
    kind: np.ndarray                  # 'reachable' | 'sphere' | 'example'

    def __len__(self) -> int:
        return len(self.kind)


def sample_targets(cm: CheckModel, samples: int = 1000, seed: int = 0) -> Targets:
    """Seeded targets: forward model of uniform joint values within the limits, kept where every
    derived axis is within its limits (reachable), then as many with uniform unit normals."""
    rng = np.random.default_rng(seed)
    num = _numeric(cm)
    got: list[dict[str, np.ndarray]] = []
    have = 0
    for _ in range(200):
        m = max(4 * (samples - have), 256)
        q = {}
        for j in cm.independent:
            lo, hi = cm.limits[j]
            c, r = (lo + hi) / 2, (hi - lo) / 2 * 0.98
            q[j] = rng.uniform(c - r, c + r, m)
        t = {k: num.output(f"tool_{'point' if k[0] == 'p' else 'axis'}.{k[1]}", q) for k in TARGET}
        ax = num.derived(t, 1)
        ok = np.ones(m, bool)
        for a, (lo, hi) in cm.limits.items():
            ok &= np.isfinite(ax[a]) & (ax[a] >= lo - 1e-9) & (ax[a] <= hi + 1e-9)
        ok &= _round_trip_ok(num, t)
        got.append({k: v[ok] for k, v in t.items()})
        have += int(ok.sum())
        if have >= samples:
            break
    else:
        raise FormulaError("targets", f"only {have} of {samples} drawn poses were reachable")
    reach = {k: np.concatenate([g[k] for g in got])[:samples] for k in TARGET}
    # normals over the sphere, points in the box of the reachable ones
    sph: dict[str, list] = {k: [] for k in TARGET}
    have = 0
    while have < samples:
        m = 2 * samples
        n = rng.normal(size=(m, 3))
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        t = {k: rng.uniform(reach[k].min() - 100, reach[k].max() + 100, m) for k in ("px", "py", "pz")}
        t.update(dx=n[:, 0], dy=n[:, 1], dz=n[:, 2])
        ok = _round_trip_ok(num, t) & _round_trip_ok(num, t, -1)
        for k in TARGET:
            sph[k].append(t[k][ok])
        have += int(ok.sum())
    values = {k: np.concatenate([reach[k], np.concatenate(sph[k])[:samples]]) for k in TARGET}
    kind = np.array(["reachable"] * samples + ["sphere"] * samples, dtype=object)
    if cm.example is not None:
        P, O = cm.example
        for k, v in zip(TARGET, (*P, *O)):
            values[k] = np.append(values[k], v)
        kind = np.append(kind, "example")
    return Targets(values, kind)


def _round_trip_ok(num: _Numeric, t, s: int = 1, tol: float = 1e-10, margin: float = 0.05) -> np.ndarray:
    """Targets the derivation solves well: FK(IK) = target, and not within ``margin`` (relative
    change under a 1e-6 perturbation of the normal) of a singular direction."""
    ax = num.derived(t, s)
    ok = np.ones(len(t["px"]), bool)
    for k in TARGET:
        back = num.output(f"tool_{'point' if k[0] == 'p' else 'axis'}.{k[1]}", ax)
        ok &= np.isfinite(back) & (np.abs(back - t[k]) <= tol * max(1.0, float(np.nanmax(np.abs(t[k])))))
    eps = 1e-6
    t2 = dict(t)
    t2["dx"] = t["dx"] + eps
    ax2 = num.derived(t2, s)
    for a in num.cm.rotary:
        ok &= np.abs(ax2[a] - ax[a]) <= eps / margin
    return ok


# -- 5. verdicts --------------------------------------------------------------------------
@dataclass
class FormulaResult:
    formula: Formula
    verdict: str                      # 'holds' | 'holds on a subset' | 'fails'
    max_abs_diff: float | None
    counterexample: dict | None = None
    diagnosis: str | None = None
    method: str | None = None         # 'symbolic' | 'numeric' (for holds)
    subset: str | None = None
    unit: str = "mm"
    example_diff: float | None = None
    example: tuple[float, float] | None = None   # (printed, derived) at the machine's example
    reference: str | None = None      # the derived formula (the correction)
    samples: int = 0

    def as_dict(self) -> dict:
        f = self.formula
        finite = self.max_abs_diff is not None and math.isfinite(self.max_abs_diff)
        d = {"id": f.id, ("axis" if f.axis else "output"): f.target, "verdict": self.verdict,
             "max_abs_diff": self.max_abs_diff if finite else None, "counterexample": self.counterexample,
             "diagnosis": self.diagnosis, "method": self.method, "subset": self.subset,
             "unit": self.unit, "branch": list(f.branches), "example_diff": self.example_diff,
             "example": [x if math.isfinite(x) else None for x in self.example] if self.example else None,
             "printed": f.printed, "reference": self.reference}
        return d


@dataclass
class CheckResult:
    machine: str
    results: list[FormulaResult]
    text_errata: list = field(default_factory=list)
    source: str | None = None
    title: str | None = None
    samples: int = 0
    has_example: bool = False

    @property
    def exit_code(self) -> int:
        """0 when every formula holds, 3 otherwise."""
        return 0 if all(r.verdict == "holds" for r in self.results) else 3

    def as_dict(self) -> dict:
        return {"machine": self.machine, "source": self.source,
                "formulas": [r.as_dict() for r in self.results]}


def _wrap(d: np.ndarray) -> np.ndarray:
    return (d + np.pi) % (2 * np.pi) - np.pi


def _diff(p: np.ndarray, t: np.ndarray, angle: bool) -> np.ndarray:
    with np.errstate(all="ignore"):
        d = p - t
        return _wrap(d) if angle else d


def _close(p, t, angle: bool, tol: float) -> bool:
    d = _diff(np.asarray(p, float), np.asarray(t, float), angle)
    return bool(np.all(np.isfinite(d)) and np.max(np.abs(d)) <= tol)


def _fmt(e: sp.Expr) -> str:
    """An expression with its exact rationals shown as short decimals."""
    if not any(not r.is_Integer for r in e.atoms(sp.Rational)):
        return sp.sstr(e)
    text = sp.sstr(sp.nfloat(e, n=12, exponent=False), full_prec=False)
    return re.sub(r"(?<![\d.])(\d+)\.0(?![\d])", r"\1", text)


class _Formula:
    """A parsed formula bound to a model: printed expression and numeric reference."""

    def __init__(self, f: Formula, cm: CheckModel):
        self.f, self.cm = f, cm
        syms = cm.symbols
        if f.axis is not None and f.axis not in cm.axes:
            raise FormulaError(f.id, f"unknown axis '{f.axis}' (known: {', '.join(cm.axes)})")
        if f.output is not None and f.output not in cm.outputs:
            raise FormulaError(f.id, f"unknown output '{f.output}' (known: {', '.join(cm.outputs)})")
        expr = parse_formula(f.printed, syms, f.id)
        free = {str(x) for x in expr.free_symbols}
        if f.axis is not None and f.axis in free:
            raise FormulaError(f.id, f"the formula for {f.axis} uses {f.axis} itself")
        if f.output is not None and free & set(TARGET):
            raise FormulaError(f.id, f"an FK formula is written in the axes; it uses the target "
                                     f"symbol(s) {', '.join(sorted(free & set(TARGET)))}")
        gsubs = {_sym(k): v for k, v in cm.geometry.items()}
        self.expr = expr.xreplace(gsubs)
        self.angle = f.axis in cm.rotary if f.axis else False
        self.args = sorted(self.expr.free_symbols, key=str)
        self.fn = sp.lambdify(self.args, self.expr, "numpy")

    def printed(self, env: Mapping[str, np.ndarray], n: int) -> np.ndarray:
        with np.errstate(all="ignore"):
            v = np.asarray(self.fn(*[env[str(a)] for a in self.args]))
        if np.iscomplexobj(v):
            v = np.where(np.abs(v.imag) < 1e-12, v.real, np.nan)
        return np.broadcast_to(v.astype(float), (n,)).copy()

    def reference(self, env: Mapping[str, np.ndarray], num: _Numeric) -> np.ndarray:
        if self.f.axis:
            return env[self.f.axis]
        return num.output(self.f.output, env)


def _env(targets: Targets, num: _Numeric, s: int, cache: dict) -> dict[str, np.ndarray]:
    key = (id(num.cm), s)
    if key not in cache:
        env = dict(targets.values)
        env.update(num.derived(targets.values, s))
        cache[key] = env
    return cache[key]


def check_formulas(data: Mapping | str | Path, *, machine=None, samples: int = 1000, seed: int = 0,
                   symbolic: bool = True) -> CheckResult:
    """Check every formula of a PRINTED mapping or file (see the module docstring)."""
    spec = load_printed(data)
    m = machine if machine is not None else resolve_machine(spec["machine"], spec["base"])
    cm0 = check_model(m)
    bound = []
    for f in spec["formulas"]:     # every formula is parsed before any is checked: bad input first
        cm = cm0.with_parameters(dict(f.parameters)) if f.parameters else cm0
        bound.append(_Formula(f, cm))
    targets = _targets_cached(cm0, samples, seed)
    cache: dict = {}
    results = [_check_one(b, targets, cache, symbolic) for b in bound]
    return CheckResult(cm0.name, results, spec["text_errata"], spec["source"], spec["title"], samples,
                       cm0.example is not None)


_TARGETS: dict = {}


def _targets_cached(cm: CheckModel, samples: int, seed: int) -> Targets:
    key = (id(cm), samples, seed)
    if key not in _TARGETS or _TARGETS[key][0] is not cm:
        _TARGETS[key] = (cm, sample_targets(cm, samples, seed))
    return _TARGETS[key][1]


def check_file(path: str | Path, **kw) -> CheckResult:
    return check_formulas(path, **kw)


HALF_SPACES = [(k, sgn) for k in ("dx", "dy", "dz") for sgn in (1, -1)]


def _check_one(b: _Formula, targets: Targets, cache: dict, symbolic: bool) -> FormulaResult:
    f, cm = b.f, b.cm
    num = _numeric(cm)
    n = len(targets)
    unit = "rad" if b.angle else ("1" if f.output and "axis" in f.output else "mm")
    per: dict[int, dict] = {}
    for s in f.branches:
        env = _env(targets, num, s, cache)
        P, T = b.printed(env, n), b.reference(env, num)
        d = _diff(P, T, b.angle)
        bad = ~np.isfinite(d) | (np.abs(np.nan_to_num(d, nan=np.inf)) > TOL)
        per[s] = {"env": env, "P": P, "T": T, "d": d, "bad": bad}
    ex = np.nonzero(targets.kind == "example")[0]
    s0 = f.branches[0]
    example_diff = float(np.abs(per[s0]["d"][ex[0]])) if len(ex) else None
    example = (float(per[s0]["P"][ex[0]]), float(per[s0]["T"][ex[0]])) if len(ex) else None
    holds = {s: not r["bad"].any() for s, r in per.items()}
    reference = _fmt(sp.expand(_compared(b, s0, per[s0]["env"])[1]))
    res = FormulaResult(f, "fails", None, unit=unit, example_diff=example_diff, example=example,
                        reference=reference,
                        samples=int(np.sum(targets.kind == "reachable")))
    reach = targets.kind != "sphere"
    pool = reach if any(r["bad"][reach].any() for r in per.values()) else np.ones(n, bool)
    finite = [np.abs(r["d"][pool & np.isfinite(r["d"])]) for r in per.values()]
    res.max_abs_diff = float(max((x.max() for x in finite if len(x)), default=float("nan")))
    if all(holds.values()):
        res.verdict = "holds"
        res.method = "symbolic" if symbolic and _symbolic_holds(b) else "numeric"
        return res
    if any(holds.values()):
        good = [s for s, h in holds.items() if h]
        res.verdict, res.subset = "holds on a subset", f"branch {good[0]:+d} only"
        s_bad = [s for s, h in holds.items() if not h][0]
        res.diagnosis = f"on branch {s_bad:+d}: " + (_diagnose(b, targets, per[s_bad], s_bad, cache) or "no class applies")
        res.counterexample = _counterexample(targets, per[s_bad], s_bad, b.angle)
        return res
    s = s0
    r = per[s]
    for k, sgn in HALF_SPACES:
        mask = targets.values[k] * sgn > 0
        if mask.sum() >= 50 and not r["bad"][mask].any():
            res.verdict = "holds on a subset"
            res.subset = f"{k} {'>' if sgn > 0 else '<'} 0 (branch {s:+d})"
            res.counterexample = _counterexample(targets, r, s, b.angle)
            res.diagnosis = f"fails where {k} {'<' if sgn > 0 else '>'} 0"
            return res
    if not r["bad"][reach].any():
        res.verdict, res.subset = "holds on a subset", "the reachable targets only"
        res.counterexample = _counterexample(targets, r, s, b.angle)
        res.diagnosis = "fails for normals outside the reachable workspace"
        return res
    res.counterexample = _counterexample(targets, r, s, b.angle)
    diags = []
    for s in f.branches:
        if per[s]["bad"].any():
            dg = _diagnose(b, targets, per[s], s, cache)
            if dg:
                diags.append(dg if len(f.branches) == 1 else f"branch {s:+d}: {dg}")
    res.diagnosis = "; ".join(diags) or None
    return res


def _counterexample(targets: Targets, r: dict, s: int, angle: bool) -> dict:
    d = np.abs(np.nan_to_num(r["d"], nan=np.inf))
    reach = targets.kind != "sphere"
    pool = np.nonzero(reach & (d > TOL))[0]
    if not len(pool):
        pool = np.nonzero(d > TOL)[0]
    i = int(pool[np.argmax(d[pool])]) if np.isfinite(d[pool]).any() else int(pool[0])
    v = targets.values

    def num(x):
        x = float(x)
        return x if math.isfinite(x) else None
    return {"point": [num(v[k][i]) for k in ("px", "py", "pz")],
            "normal": [num(v[k][i]) for k in ("dx", "dy", "dz")],
            "branch": s, "kind": str(targets.kind[i]), "printed": num(r["P"][i]),
            "derived": num(r["T"][i]), "diff": num(r["d"][i])}


# -- 6. symbolic proof --------------------------------------------------------------------
MAX_OPS = 600


def _target_level(cm: CheckModel, s: int) -> dict[sp.Symbol, sp.Expr]:
    env = {cm.root_sign: sp.Integer(s)}
    out = {}
    for n, e in cm.assignments:
        v = e.xreplace(env)
        env[_sym(n)] = v
        out[_sym(n)] = v
    return out


def _is_zero(e: sp.Expr, angle: bool) -> bool:
    if sp.count_ops(e) > MAX_OPS:
        return False
    try:
        z = sp.simplify(e)
    except Exception:   # noqa: BLE001 - sympy may fail on exotic input: then inconclusive
        return False
    if z == 0:
        return True
    if angle:
        k = sp.simplify(z / (2 * sp.pi))
        return bool(k.is_integer)
    return False


def _symbolic_holds(b: _Formula) -> bool:
    """The difference simplifies to 0: IK formulas on each of their branches and both
    half-spaces of the unit normal, FK formulas for every pose."""
    cm = b.cm
    if b.f.output:
        dep = {_sym(k): v for k, v in cm.dependent.items()}
        e = b.expr
        for _ in range(len(dep) + 1):
            e2 = e.xreplace(dep)
            if e2 == e:
                break
            e = e2
        if {str(x) for x in e.free_symbols} - set(cm.independent):
            return False
        return _is_zero(sp.expand(e - cm.outputs[b.f.output]), False)
    dx, dy, dz = (_sym(k) for k in ("dx", "dy", "dz"))
    for s in b.f.branches:
        tl = _target_level(cm, s)
        diff = b.expr.xreplace(tl) - tl[_sym(b.f.axis)]
        for sigma in (1, -1):
            if not _is_zero(diff.xreplace({dz: sigma * sp.sqrt(1 - dx**2 - dy**2)}), b.angle):
                return False
    return True


# -- 7. diagnosis -------------------------------------------------------------------------
def _aliases(cm: CheckModel, env: Mapping[str, np.ndarray]) -> dict[sp.Symbol, sp.Symbol]:
    """Axes equal to an earlier axis on every target (A1 = A2, Z1 = Z): mapped to it."""
    out: dict[sp.Symbol, sp.Symbol] = {}
    names = list(cm.axes)
    for i, a in enumerate(names):
        for b in names[:i]:
            if _sym(b) in out:
                continue
            angle = a in cm.rotary and b in cm.rotary
            if (a in cm.rotary) == (b in cm.rotary) and _close(env[a], env[b], angle, 1e-9):
                out[_sym(a)] = _sym(b)
                break
    return out


def _values(e: sp.Expr, env: Mapping[str, np.ndarray], n: int) -> np.ndarray:
    args = sorted(e.free_symbols, key=str)
    with np.errstate(all="ignore"):
        v = np.asarray(sp.lambdify(args, e, "numpy")(*[env[str(a)] for a in args]))
    if np.iscomplexobj(v):
        v = np.where(np.abs(v.imag) < 1e-12, v.real, np.nan)
    return np.broadcast_to(v.astype(float), (n,))


def _truth_expr(b: _Formula, s: int) -> sp.Expr:
    cm = b.cm
    if b.f.output:
        return cm.outputs[b.f.output]
    asg = dict(cm.assignments)
    e = asg[b.f.axis].xreplace({cm.root_sign: s})
    if "h" in asg:
        e = e.xreplace({_sym("h"): asg["h"]})
    return e


def _compared(b: _Formula, s: int, env: Mapping[str, np.ndarray]) -> tuple[sp.Expr, sp.Expr]:
    """(printed, reference) at the level of the axes: axes equal on every target are one symbol
    (A1 = A2, Z1 = Z), and an IK reference is written in the axes the printed formula uses: a
    linear axis the printed formula does not use is replaced by its derivation (Z1 = Z -> Z's
    formula); angles are kept."""
    alias = _aliases(b.cm, env)
    pe = b.expr.xreplace(alias)
    te = _truth_expr(b, s).xreplace(alias)
    if b.f.axis:
        asg = {_sym(k): v.xreplace({b.cm.root_sign: s}).xreplace(alias) for k, v in b.cm.assignments
               if k not in b.cm.rotary}
        for _ in range(len(asg)):
            extra_axes = {x for x in te.free_symbols if x in asg and x not in pe.free_symbols}
            if not extra_axes:
                break
            te = te.xreplace({x: asg[x] for x in extra_axes})
    return pe, te


def _diagnose(b: _Formula, targets: Targets, r: dict, s: int, cache: dict) -> str | None:
    """Name how the printed formula is wrong, where a class applies (None otherwise)."""
    P, T, env = r["P"], r["T"], r["env"]
    n = len(targets)
    angle = b.angle
    tol = 1e-7 * max(1.0, float(np.nanmax(np.abs(T))))
    fin = np.isfinite(P)
    if not fin.all():
        k = int((~fin).sum())
        return ("undefined at every target (the printed formula evaluates to nan)" if k == n
                else f"undefined (not real) at {k} of {n} targets")
    # the other branch
    for s2 in (1, -1):
        if s2 != s:
            env2 = _env(targets, _numeric(b.cm), s2, cache)
            if _close(b.printed(env2, n), b.reference(env2, _numeric(b.cm)), angle, tol):
                return f"the other branch: holds on branch {s2:+d}"
    pe, te = _compared(b, s, env)
    # atan2's arguments
    if isinstance(pe, sp.atan2) and isinstance(te, sp.atan2):
        a, bb = (_values(x, env, n) for x in pe.args)
        c, d = (_values(x, env, n) for x in te.args)
        for name, (c2, d2) in (("swapped", (d, c)), ("negated (first)", (-c, d)),
                               ("negated (second)", (c, -d)), ("both negated", (-c, -d)),
                               ("swapped and the first negated", (-d, c)),
                               ("swapped and the second negated", (d, -c))):
            scale = (np.abs(a) + np.abs(bb)) * (np.abs(c2) + np.abs(d2)) + 1e-300
            if np.all(np.abs(a * d2 - bb * c2) <= 1e-9 * scale) and np.all(a * c2 + bb * d2 > 0):
                return {"negated (first)": "atan2's first argument negated",
                        "negated (second)": "atan2's second argument negated",
                        "both negated": "atan2's arguments both negated (an offset of pi)",
                        }.get(name, f"atan2's arguments {name}")
        for i, (x, y) in enumerate(((a, c), (bb, d))):
            if np.all(x * y > 0) or np.all(np.abs(x - y) <= tol * (1 + np.abs(y))):
                j = 1 - i
                return (f"atan2's {('first', 'second')[i]} argument agrees, the {('first', 'second')[j]} "
                        f"differs: printed {_fmt(pe.args[j])}, derived {_fmt(te.args[j])}")
    # a constant offset
    dd = _diff(P, T, angle)
    if np.ptp(dd) <= tol and abs(float(np.mean(dd))) > TOL:
        c = float(np.mean(dd))
        if angle:
            return f"a constant offset of {c:+.9g} rad ({math.degrees(c):+.6g} deg)"
        return f"a constant offset of {c:+.9g} {'mm' if not (b.f.output and 'axis' in b.f.output) else ''}".rstrip()
    # terms: sign flipped, missing, extra
    tt = list(sp.Add.make_args(sp.expand(te)))
    pt = list(sp.Add.make_args(sp.expand(pe)))
    tv = [_values(t, env, n) for t in tt]
    pv = [_values(p, env, n) for p in pt]

    def same(x):
        return _close(P, x, angle, tol)
    for t, v in zip(tt, tv):
        if same(T - 2 * v):
            return f"the sign of the term {_fmt(t)} is flipped"
    for i in range(len(tt)):
        for j in range(i + 1, len(tt)):
            if same(T - 2 * (tv[i] + tv[j])):
                return f"the signs of the terms {_fmt(tt[i])} and {_fmt(tt[j])} are flipped"
    for t, v in zip(tt, tv):
        if same(T - v):
            return f"a missing term: {_fmt(t)}"
    for p, v in zip(pt, pv):
        if _close(P - v, T, angle, tol):
            return f"an extra term: {_fmt(p)}"
    missing = [t for t in tt if t not in pt]
    extra = [p for p in pt if p not in tt]
    if (missing or extra) and len(missing) + len(extra) <= 12:
        parts = []
        if missing:
            parts.append("missing " + _fmt(sp.Add(*missing)))
        if extra:
            parts.append("extra " + _fmt(sp.Add(*extra)))
        return "terms differ: " + "; ".join(parts)
    return None


# -- 8. reports ---------------------------------------------------------------------------
def _num(x: float | None, unit: str) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    if unit == "rad":
        return f"{x:.3g} rad ({math.degrees(x):.4g} deg)"
    return f"{x:.3g} {unit}" if unit != "1" else f"{x:.3g}"


def _verdict_text(r: FormulaResult) -> str:
    if r.verdict == "holds":
        return f"holds ({r.method})"
    if r.verdict == "holds on a subset":
        return f"holds on a subset: {r.subset}"
    return "fails"


def _cex_text(r: FormulaResult) -> str:
    c = r.counterexample
    if not c:
        return ""
    p = ", ".join(f"{v:.3f}" for v in c["point"])
    o = ", ".join(f"{v:.4f}" for v in c["normal"])
    return f"P = ({p}), O = ({o}), branch {c['branch']:+d}"


def _example_text(r: FormulaResult) -> str:
    if not r.example:
        return ""
    p, d = r.example
    if r.unit == "rad":
        p, d, u = math.degrees(p), math.degrees(d), " deg"
        fmt = "{:.4f}"
    else:
        fmt, u = ("{:.3f}", " mm") if r.unit == "mm" else ("{:.6f}", "")
    ps = fmt.format(p) if math.isfinite(p) else "undefined"
    return f"{ps} / {fmt.format(d)}{u}"


def rows(result: CheckResult) -> list[dict[str, str]]:
    """One row per formula: id, target, printed, verdict, max |diff|, counterexample, diagnosis."""
    out = []
    for r in result.results:
        f = r.formula
        out.append({"id": f.id, "checks": f.target, "printed": f.printed,
                    "verdict": _verdict_text(r),
                    "max |diff|": _num(r.max_abs_diff, r.unit) if r.verdict != "holds" else
                    f"<= {TOL:g}" if r.method == "numeric" else "0",
                    "example (printed / derived)": _example_text(r),
                    "counterexample": _cex_text(r), "diagnosis": r.diagnosis or ""})
    return out


def text_table(result: CheckResult) -> str:
    lines = [f"machine: {result.machine}; {result.samples} reachable targets + {result.samples} "
             f"over the sphere of normals{' + the example' if result.has_example else ''}"]
    for row in rows(result):
        lines.append(f"{row['id']:34s} {row['checks']:20s} {row['verdict']:28s} {row['max |diff|']}")
        if row["diagnosis"]:
            lines.append(f"{'':34s} diagnosis: {row['diagnosis']}")
        if row["counterexample"]:
            lines.append(f"{'':34s} counterexample: {row['counterexample']}")
    n = len(result.results)
    k = sum(r.verdict == "holds" for r in result.results)
    f = sum(r.verdict == "fails" for r in result.results)
    lines.append(f"{k} of {n} formulas hold, {f} fail, {n - k - f} hold on a subset")
    return "\n".join(lines) + "\n"


def _md(s: str) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def markdown(result: CheckResult, *, title: str | None = None, preamble: str = "") -> str:
    """The check as a Markdown document: every formula, then the text misprints (data)."""
    lines = [f"# {title or result.title or 'Printed formulas checked against the derivation'}", ""]
    if preamble:
        lines += [preamble, ""]
    lines += ["| # | formula | checks | as printed | verdict | max \\|diff\\| | at the example (printed / derived) "
              "| counterexample | diagnosis |",
              "|---|---|---|---|---|---|---|---|---|"]
    for i, (row, r) in enumerate(zip(rows(result), result.results), 1):
        printed = f"`{_md(r.formula.printed)}`"
        if r.formula.text:
            printed = f"{_md(r.formula.text)}<br>{printed}"
        lines.append(f"| {i} | {_md(row['id'])} | {row['checks']} | {printed} | {row['verdict']} | "
                     f"{row['max |diff|']} | {row['example (printed / derived)']} | {_md(row['counterexample'])} | "
                     f"{_md(row['diagnosis'])} |")
    wrong = [r for r in result.results if r.verdict != "holds"]
    if wrong:
        lines += ["", "Corrections (the derived formula, geometry as numbers, on the formula's branch):", "",
                  "| formula | erratum | derived |", "|---|---|---|"]
        for r in wrong:
            lines.append(f"| {_md(r.formula.id)} | {_md(r.formula.erratum or '')} | `{_md(r.reference)}` |")
    if result.text_errata:
        lines += ["", "Misprints of the text (the checker cannot express them; kept as data):", "",
                  "| where | as printed | corrected |", "|---|---|---|"]
        lines += [f"| {_md(t['where'])} | {_md(t['printed'])} | {_md(t['corrected'])} |"
                  for t in result.text_errata]
    return "\n".join(lines) + "\n"


def html_report(result: CheckResult, *, title: str | None = None) -> str:
    """A self-contained HTML page of the check."""
    t = html.escape(title or result.title or "Printed formulas checked against the derivation")
    head = ["#", "formula", "checks", "as printed", "verdict", "max |diff|", "at the example (printed / derived)",
            "counterexample", "diagnosis"]
    colour = {"holds": "#e6f4e6", "holds on a subset": "#fff5d6", "fails": "#fbe3e3"}
    body = []
    for i, (row, r) in enumerate(zip(rows(result), result.results), 1):
        cells = [str(i), row["id"], row["checks"], row["printed"], row["verdict"], row["max |diff|"],
                 row["example (printed / derived)"], row["counterexample"], row["diagnosis"]]
        tds = [html.escape(c) for c in cells]
        tds[3] = (html.escape(r.formula.text) + "<br>" if r.formula.text else "") + f"<code>{tds[3]}</code>"
        body.append(f'<tr style="background:{colour[r.verdict]}">' + "".join(f"<td>{c}</td>" for c in tds) + "</tr>")
    text = ""
    if result.text_errata:
        text = ("<h2>Misprints of the text</h2><table><tr><th>where</th><th>as printed</th>"
                "<th>corrected</th></tr>" + "".join(
                    f"<tr><td>{html.escape(x['where'])}</td><td>{html.escape(x['printed'])}</td>"
                    f"<td>{html.escape(x['corrected'])}</td></tr>" for x in result.text_errata) + "</table>")
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>" + t + "</title><style>"
            "body{font-family:sans-serif;margin:2em}table{border-collapse:collapse;font-size:13px}"
            "td,th{border:1px solid #bbb;padding:4px 6px;vertical-align:top}code{font-size:12px}"
            "</style></head><body><h1>" + t + "</h1><p>machine: " + html.escape(result.machine) +
            "</p><table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>" +
            "".join(body) + "</table>" + text + "</body></html>\n")


def as_json(result: CheckResult) -> str:
    return json.dumps(result.as_dict(), indent=2)
