"""Name rules of a machine description: every name that reaches generated code is a safe
identifier, checked when the machine is built (YAML, URDF, :meth:`Machine.replace`).

A joint, point, length or support-column name is ASCII ``[A-Za-z][A-Za-z0-9_]{0,63}``, not a
Python keyword or builtin, not one of the generated module's own names (its arguments ``px py
pz dx dy dz s p h free out work``, the numpy functions it imports or sympy's printer can emit,
its constants and functions, the work buffers ``t0, t1, ...`` and folded constants ``k0, ...``
of ``inverse_into``), and no two roles make the same identifier in the module (a joint ``cA``
beside a revolute ``A`` whose cosine is ``cA``; a point ``C_point`` beside a revolute ``C``
whose unnamed point parameters are ``C_point_x, ...``). A machine ``name`` is
``[A-Za-z][A-Za-z0-9_.-]{0,63}``. A refusal is a :class:`~drillrivet.foundation.errors.NameRuleError`
naming the field, the file and the line.

>>> check_identifier("P_A1", "points.P_A1")
'P_A1'
>>> check_identifier("dx", "joints.dx")
Traceback (most recent call last):
...
drillrivet.foundation.errors.NameRuleError: field 'joints.dx': 'dx' is a name of the generated module (the direction argument dx): choose another name
"""

from __future__ import annotations

import builtins
import keyword
import re
from typing import Iterable

from drillrivet.foundation.errors import NameRuleError

__all__ = ["IDENTIFIER", "MACHINE_NAME", "RESERVED", "check_identifier", "check_machine_name",
           "check_machine_names", "find_line"]

#: a name that reaches generated code
IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,63}")
#: a machine's name (it names the module file and is printed with repr into the module)
MACHINE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_.-]{0,63}")
#: the work buffers and folded constants of inverse_into (symbolic/fused.py)
_GENERATED_PATTERN = re.compile(r"[tk][0-9]+|w[0-9]+_[xyzk]")

_ARGUMENTS = {"px": "the target point argument px", "py": "the target point argument py",
              "pz": "the target point argument pz", "dx": "the direction argument dx",
              "dy": "the direction argument dy", "dz": "the direction argument dz",
              "s": "the branch argument s", "p": "the geometry mapping p",
              "h": "the derived root h", "free": "the free axis' value argument",
              "out": "the output mapping of inverse_into", "work": "the work buffers of inverse_into",
              "k": "the geometry argument of residual_one", "q": "the joint values argument of residual_one"}
_MODULE = ("MACHINE", "STRUCTURE", "STRUCTURE_KEY", "CODEGEN_VERSION", "PARAMETERS", "VARIABLES",
           "OUTPUTS", "FREE_AXIS", "FREE_VECTOR", "FREE_REACHABLE", "INTO_OUTPUTS", "INTO_ALIASES", "WORK_BUFFERS",
           "DENOMINATORS", "zk", "zx", "zy", "zz", "detN",
           "ONE_OUTPUTS", "RESIDUAL_INPUTS", "RESIDUAL_KEY", "inverse_one", "residual_one", "mcos", "msin",
           "msqrt",
           "inverse", "inverse_singular", "inverse_into", "compatibility", "numpy", "np", "math",
           "mpmath", "sympy")
#: every function and constant sympy's numpy printer can emit (tests/symbolic/test_generated_security.py
#: checks this list against sympy's own), and the ones the module imports
_NUMPY = ("add", "arctan2", "copyto", "cos", "divide", "multiply", "negative", "sin", "sqrt",
          "subtract", "arccos", "arccosh", "arcsin", "arcsinh", "arctan", "arctanh", "ceil", "cosh",
          "e", "euler_gamma", "exp", "exp2", "expm1", "floor", "hypot", "inf", "isinf", "isnan", "log",
          "log10", "log1p", "log2", "logaddexp", "logaddexp2", "nan", "pi", "sign", "sinh", "tan",
          "tanh", "absolute", "amax", "amin", "maximum", "minimum", "select", "where", "power", "mod",
          "fmod", "real", "imag", "conjugate", "dot", "matmul", "array", "sinc", "heaviside", "square",
          "reciprocal", "true_divide", "fabs", "angle")

#: names a description may not use (see the module docstring)
RESERVED = frozenset(_ARGUMENTS) | frozenset(_MODULE) | frozenset(_NUMPY) | frozenset(keyword.kwlist) | \
    frozenset(getattr(keyword, "softkwlist", ())) | frozenset(dir(builtins))


def _why(name: object) -> str | None:
    if not isinstance(name, str):
        return f"expected a name (a string), got {type(name).__name__}"
    if not IDENTIFIER.fullmatch(name):
        if not name.isascii():
            return f"{name!r} is not ASCII: a name is [A-Za-z][A-Za-z0-9_]{{0,63}}"
        return f"{name!r} is not an identifier [A-Za-z][A-Za-z0-9_]{{0,63}} (ASCII letter first)"
    if name in _ARGUMENTS:
        return f"{name!r} is a name of the generated module ({_ARGUMENTS[name]}): choose another name"
    if keyword.iskeyword(name) or name in getattr(keyword, "softkwlist", ()):
        return f"{name!r} is a Python keyword: choose another name"
    if name in _MODULE or name in _NUMPY:
        return f"{name!r} is a name of the generated module (a function or constant it uses): choose another name"
    if name in RESERVED:
        return f"{name!r} is a Python builtin: choose another name"
    if _GENERATED_PATTERN.fullmatch(name):
        return f"{name!r} is a name of the generated module (a work buffer or constant): choose another name"
    return None


def check_identifier(name: object, fld: str, src: str | None = None, line: int | None = None) -> str:
    """``name`` if it may reach generated code, else a :class:`NameRuleError` naming ``fld``."""
    why = _why(name)
    if why is not None:
        raise NameRuleError(fld, str(name), why, src, line)
    return name


def check_machine_name(name: object, src: str | None = None, line: int | None = None) -> str:
    if not isinstance(name, str) or not MACHINE_NAME.fullmatch(name):
        raise NameRuleError("name", str(name), f"{name!r} is not a machine name: "
                            "[A-Za-z][A-Za-z0-9_.-]{0,63} (ASCII letter first)", src, line)
    return name


def find_line(path: str | None, name: str, fld: str = "") -> int | None:
    """The 1-based line of a file where ``name`` is defined (a YAML key, a URDF name="..."),
    else where it first occurs; None if the file cannot be read or the name is not in it."""
    if not path or path.startswith("<"):
        return None
    try:
        from drillrivet.io.strict import read_text
        text = read_text(path)
    except Exception:        # a message for an error already being raised: best effort
        return None
    lines = text.splitlines()
    if fld == "name":
        pats = [re.compile(r"^name\s*:")]
    else:
        esc = re.escape(name)
        pats = [re.compile(rf"^\s*[\"']?{esc}[\"']?\s*:"), re.compile(rf"name\s*=\s*[\"']{esc}[\"']"),
                re.compile(rf"(?<![A-Za-z0-9_]){esc}(?![A-Za-z0-9_])")]
    for pat in pats:
        for i, ln in enumerate(lines, 1):
            if pat.search(ln):
                return i
    return None


def check_machine_names(m) -> None:
    """Every name of a :class:`~drillrivet.models.machine.Machine` that reaches generated code
    (see the module); the first refusal is raised, naming its field, file and line."""
    def fail(fld: str, name: str, why: str, urdf: bool = False):
        path = m.urdf if urdf and m.urdf else m.source
        if not str(name).isprintable() or not str(name).isascii():     # one line, readable
            fld = fld.replace(str(name), ascii(str(name)))
        raise NameRuleError(fld, str(name), why, path, find_line(path, str(name), fld))

    if not isinstance(m.name, str) or not MACHINE_NAME.fullmatch(m.name):
        fail("name", m.name, f"{m.name!r} is not a machine name: [A-Za-z][A-Za-z0-9_.-]{{0,63}} "
             "(ASCII letter first)")
    groups: Iterable = (("joints", m.joints, bool(m.urdf)), ("points", m.points, False),
                        ("lengths", m.lengths, False),
                        ("supports.columns", m.supports.columns if m.supports else {}, False))
    for kind, names, urdf in groups:
        for k in names:
            why = _why(k)
            if why:
                fail(f"{kind}.{k}", k, why, urdf)
    # every identifier of the module, with the one thing it stands for
    owner: dict[str, tuple[tuple[str, str], str, str]] = {}

    def claim(ident: str, what: tuple[str, str], fld: str, name: str):
        why = _why(ident)
        if why:
            fail(fld, name, f"it makes the module's name {ident!r}, and {why}")
        prev, pfld, pname = owner.setdefault(ident, (what, fld, name))
        if prev != what:
            if pname == ident and name != ident:        # blame the entry named so by the file
                fld, name = pfld, pname
            fail(fld, name, f"the generated module would use the name {ident!r} for both "
                 f"{what[0]} {what[1]!r} and {prev[0]} {prev[1]!r}: rename one")

    for j, jt in m.joints.items():
        claim(j, ("joint", j), f"joints.{j}", j)
    for c in (m.supports.columns if m.supports else {}):
        claim(c, ("column", c), f"supports.columns.{c}", c)
    for j, jt in m.joints.items():
        if jt.revolute:
            for pre in ("c", "s", "x", "y", "r"):     # x, y, r: float-axis derivations' atan2 parts
                claim(f"{pre}{j}", ("derived cosine/sine of", j), f"joints.{j}", j)
    prefixes = [((m.tool_point_name, ("point", m.tool_point_name)) if m.tool_point_name
                 else ("tool_point", ("tool point", "tool")), "tool.point"),
                ((m.work_origin_name, ("point", m.work_origin_name)) if m.work_origin_name
                 else ("work_origin", ("work origin", "work")), "work.origin")]
    for j, jt in m.joints.items():
        if jt.revolute:
            prefixes.append(((jt.point_name, ("point", jt.point_name)) if jt.point_name
                             else (f"{j}_point", ("point of joint", j)), f"joints.{j}.point"))
    for c in (m.supports.columns if m.supports else {}):
        prefixes.append(((f"{c}_at", ("position of column", c)), f"supports.columns.{c}.at"))
    ot = m.opposed_tool
    if ot is not None:
        if ot.symbolic:
            prefixes.append(((ot.point_name, ("point", ot.point_name)), "opposed_tool.point"))
        else:
            prefixes.append((("opposed_tip", ("opposed tool tip", "opposed_tool")), "opposed_tool.point"))
        if ot.symbolic and ot.offset_name:
            claim(ot.offset_name, ("length", ot.offset_name), "opposed_tool.offset", ot.offset_name)
    for (prefix, what), fld in prefixes:
        name = what[1] if what[0] == "point" else prefix
        for ax in "xyz":
            claim(f"{prefix}_{ax}", what, fld, name)
