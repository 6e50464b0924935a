"""Find and load a machine's generated closed-form module: a committed one for a shipped
machine (``drillrivet.generated``, indexed by structure key), else the cache directory
(``platformdirs`` user cache, or ``$DRILLRIVET_CACHE``), keyed by a hash of the structure.

Nothing is imported unverified: every generated module starts with a hash header (sha256 of the
rest of the file, generator version) checked on the bytes read once, and its statements are
checked to be what codegen writes (:func:`check_source`) before it is compiled; a committed
module's hash is also in ``drillrivet/generated/__init__.py`` (checked once per process). The
cache directory must be the user's own and not group/world-writable, a cached module a regular
file of the user (no symbolic link).

A machine bound to its module and checked against it is a :class:`Kinematics`.

Example
-------
>>> from drillrivet.models.machine import load_machine
>>> kin = kinematics(load_machine())
>>> kin.module.__name__, kin.free_axis
('drillrivet.generated.seed000_gantry', 'B')
"""

from __future__ import annotations

import ast
import builtins
import hashlib
import importlib
import importlib.util
import os
import re
import stat
import weakref
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from drillrivet.foundation.errors import CacheIntegrityError, CacheSecurityError, DescriptionError, NotDerivedError
from drillrivet.models.machine import Machine

__all__ = ["Kinematics", "kinematics", "cache_dir", "cache_file", "module_name", "find_module",
           "seal", "check_source", "verify_file", "check_cache_dir", "read_cached", "load_verified",
           "CODEGEN_VERSION", "COMPAT_TOL", "CACHE_ENV"]

#: the generated modules' interface version (part of a cached module's file name)
CODEGEN_VERSION = 4
#: residual (mm) of the derived compatibility condition a machine must meet
COMPAT_TOL = 1e-9
#: environment variable overriding the cache directory
CACHE_ENV = "DRILLRIVET_CACHE"


def module_name(machine: Machine) -> str:
    """A Python module name for a machine: its name with non-identifier characters as '_'.

    >>> from drillrivet.models.machine import load_machine
    >>> module_name(load_machine())
    'seed000_gantry'
    """
    name = re.sub(r"\W", "_", machine.name, flags=re.ASCII).strip("_").lower() or "machine"
    return name if not name[0].isdigit() else f"m_{name}"


def cache_dir() -> Path:
    """Where generated modules of non-shipped machines are written and found."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    import platformdirs
    return Path(platformdirs.user_cache_dir("drillrivet")) / "generated"


def cache_file(machine: Machine) -> Path:
    return cache_dir() / f"{module_name(machine)}_{machine.structure_key()}_v{CODEGEN_VERSION}.py"


# -- verification before import ---------------------------------------------------------------
#: the first line of every generated module: the sha256 of the rest of the file, the version
HEADER = re.compile(rb"# drillrivet generated module: sha256=([0-9a-f]{64}) codegen=([0-9]+)\n")
#: generated modules are small (the shipped ones are 7-20 KB); a bound before anything is hashed
MAX_MODULE_BYTES = 4 << 20
#: what a generated module may import (from numpy) and call
NUMPY_NAMES = frozenset({"add", "arctan2", "copyto", "cos", "divide", "maximum", "minimum", "multiply", "negative", "power",
                         "sin", "sqrt", "subtract"})
#: math's names as a machine module imports them (its one-pose forms: inverse_one, residual_one)
MACHINE_MATH_NAMES = {"cos": "mcos", "sin": "msin", "sqrt": "msqrt"}
_NODES = (ast.Module, ast.Expr, ast.Assign, ast.Name, ast.Load, ast.Store, ast.Constant, ast.Tuple,
          ast.List, ast.Dict, ast.FunctionDef, ast.arguments, ast.arg, ast.Return, ast.Call, ast.keyword,
          ast.BinOp, ast.UnaryOp, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow, ast.USub, ast.UAdd,
          ast.Subscript, ast.Slice, ast.ImportFrom, ast.alias)
#: what a generated six-axis robot module (drillrivet.symbolic.families.codegen6r) imports:
#: its batch form's numpy names, and math's atan2, cos and sin for its single-pose form on
#: Python floats (it calls no builtin)
ROBOT_NUMPY_NAMES = frozenset({"arctan2", "asarray", "bool_", "cos", "empty", "float64", "fromiter", "maximum",
                               "ndim", "reshape", "shape", "sin", "sqrt", "where"})
#: math's names as imported (name -> alias: cos and sin are numpy's names in the same module)
ROBOT_MATH_NAMES = {"atan2": None, "cos": "mcos", "sin": "msin"}
ROBOT_BUILTINS = frozenset()
#: attributes a robot module reads: only ndarray.tolist (the pose as Python floats)
ROBOT_ATTRIBUTES = frozenset({"tolist"})
#: and the node types of its flags (comparisons, |), its guarded values (x if c else y) and
#: its single-pose return (if single:)
_ROBOT_NODES = (ast.Compare, ast.Lt, ast.Gt, ast.Eq, ast.IfExp, ast.If, ast.BitOr, ast.Attribute)
#: kind -> ({module: {importable name: its alias or None}}, callable builtins, node types, attributes)
_PROFILES = {
    "machine": ({"numpy": dict.fromkeys(NUMPY_NAMES), "math": MACHINE_MATH_NAMES}, frozenset(), _NODES, frozenset()),
    "robot": ({"numpy": dict.fromkeys(ROBOT_NUMPY_NAMES), "math": ROBOT_MATH_NAMES}, ROBOT_BUILTINS,
              _NODES + _ROBOT_NODES, ROBOT_ATTRIBUTES),
}
_BUILTIN_NAMES = frozenset(dir(builtins))


def seal(body: str, version: int = CODEGEN_VERSION) -> str:
    """A module's text with its hash header (what :func:`verify_file` checks); ``version``
    the generator's (a robot module's: ``ROBOT_CODEGEN_VERSION``)."""
    digest = hashlib.sha256(body.encode("utf-8")).hexdigest()
    return f"# drillrivet generated module: sha256={digest} codegen={version}\n{body}"


def check_source(text: str, path: str = "<generated>", kind: str = "machine") -> None:
    """The module is made only of what codegen writes: one docstring, ``from numpy import``
    of known names, assignments of literals, and functions of assignments, calls of those
    numpy names, arithmetic, subscripts and a return -- no attribute, no other call, no
    statement at the top level that does anything, no builtin named and no imported name
    rebound. ``kind="robot"``: a six-axis robot module's profile (ROBOT_NUMPY_NAMES, math's
    ROBOT_MATH_NAMES, comparisons, conditional values, ``if`` and ``asarray(...).tolist()``).
    :class:`CacheIntegrityError` otherwise."""
    imports, called_builtins, nodes, attributes = _PROFILES[kind]
    callable_names = frozenset(a or n for names in imports.values() for n, a in names.items()) | called_builtins
    try:
        tree = ast.parse(text, path)
    except (SyntaxError, ValueError) as exc:
        raise CacheIntegrityError(path, f"not valid Python ({exc})") from None
    for i, stmt in enumerate(tree.body):
        if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant) and i == 0:
            continue
        if isinstance(stmt, ast.ImportFrom):
            if stmt.module not in imports or stmt.level or \
                    any(a.name not in imports[stmt.module] or a.asname != imports[stmt.module][a.name]
                        for a in stmt.names):
                raise CacheIntegrityError(path, f"line {stmt.lineno}: an import a generated module does not make")
            continue
        if isinstance(stmt, ast.Assign):
            try:
                ast.literal_eval(stmt.value)
            except ValueError:
                raise CacheIntegrityError(path, f"line {stmt.lineno}: a module constant that is not a "
                                          "literal") from None
            continue
        if isinstance(stmt, ast.FunctionDef) and not stmt.decorator_list and not stmt.args.defaults \
                and not stmt.args.kw_defaults and stmt.returns is None:
            continue
        raise CacheIntegrityError(path, f"line {getattr(stmt, 'lineno', '?')}: a statement a generated "
                                  "module does not hold")
    for node in ast.walk(tree):
        if not isinstance(node, nodes):
            raise CacheIntegrityError(path, f"line {getattr(node, 'lineno', '?')}: "
                                      f"{type(node).__name__} is not in a generated module")
        if isinstance(node, ast.Attribute) and (node.attr not in attributes or not isinstance(node.value, ast.Call)):
            raise CacheIntegrityError(path, f"line {node.lineno}: the attribute {node.attr!r}")
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name) and node.func.id in callable_names) \
                and not (isinstance(node.func, ast.Attribute) and node.func.attr in attributes and not node.args):
            raise CacheIntegrityError(path, f"line {node.lineno}: a call of something other than "
                                      "the numpy functions it imports")
        if isinstance(node, ast.Name) and node.id.startswith("_"):
            raise CacheIntegrityError(path, f"line {node.lineno}: the name {node.id!r}")
        if isinstance(node, ast.Name) and node.id in _BUILTIN_NAMES and node.id not in called_builtins:
            raise CacheIntegrityError(path, f"line {node.lineno}: the builtin {node.id!r}")
        bound = node.id if isinstance(node, ast.Name) and not isinstance(node.ctx, ast.Load) else \
            node.arg if isinstance(node, ast.arg) else node.name if isinstance(node, ast.FunctionDef) else None
        if bound is not None and (bound in callable_names or bound in _BUILTIN_NAMES):
            raise CacheIntegrityError(path, f"line {node.lineno}: the name {bound!r} rebound")
        if isinstance(node, ast.Expr) and not isinstance(node.value, (ast.Constant, ast.Call)):
            raise CacheIntegrityError(path, f"line {node.lineno}: an expression statement")


def verify_file(path, data: bytes, expected: str | None = None, *, version: int = CODEGEN_VERSION,
                kind: str = "machine") -> str:
    """The module text of ``data`` (a generated module's bytes) if its hash header matches the
    rest of the file and the generator's ``version`` (and ``expected``, a committed hash of the
    whole file) and :func:`check_source` accepts it; else :class:`CacheIntegrityError`. With a
    committed hash that matches, the file is byte for byte what codegen wrote and checked, so
    :func:`check_source` is not repeated (import stays fast)."""
    path = str(path)
    if expected is not None and hashlib.sha256(data).hexdigest() != expected:
        raise CacheIntegrityError(path, "its hash differs from the committed one "
                                  "(drillrivet/generated/__init__.py): the file was changed")
    m = HEADER.match(data)
    if m is None:
        what = "empty" if not data else "without a valid hash header (truncated, or not written by drillrivet)"
        raise CacheIntegrityError(path, f"the file is {what}")
    body = data[m.end():]
    if hashlib.sha256(body).hexdigest() != m.group(1).decode():
        raise CacheIntegrityError(path, "its content does not match its hash header (edited, truncated "
                                  "or appended to)")
    if int(m.group(2)) != version:
        raise CacheIntegrityError(path, f"written by generator version {int(m.group(2))}, this is "
                                  f"version {version} (stale)")
    try:
        text = body.decode("utf-8")
    except UnicodeDecodeError:
        raise CacheIntegrityError(path, "not UTF-8") from None
    if expected is None:
        check_source(text, path, kind)
    return text


def _unsafe_mode(st) -> str | None:
    if st.st_uid != os.geteuid():
        return f"owned by another user (uid {st.st_uid})"
    if st.st_mode & 0o022:
        return f"group- or world-writable (mode {stat.S_IMODE(st.st_mode):04o})"
    return None


def check_cache_dir(directory: Path | None = None, create: bool = False) -> Path:
    """The cache directory, refused (:class:`CacheSecurityError`) if it is a symbolic link,
    not a directory, owned by another user or group- or world-writable; ``create``: made (with
    its missing parents) mode 0700 whatever the umask."""
    d = Path(directory) if directory is not None else cache_dir()
    if create and not os.path.lexists(d):
        try:
            d.mkdir(parents=True, mode=0o700)
            os.chmod(d, 0o700)
        except FileExistsError:
            pass
        except OSError as exc:
            raise CacheSecurityError(str(d), f"cannot be created ({exc.strerror or exc})") from None
    try:
        st = os.lstat(d)
    except FileNotFoundError:
        return d
    except OSError as exc:
        raise CacheSecurityError(str(d), exc.strerror or str(exc)) from None
    if stat.S_ISLNK(st.st_mode):
        raise CacheSecurityError(str(d), "is a symbolic link: give the real directory")
    if not stat.S_ISDIR(st.st_mode):
        raise CacheSecurityError(str(d), "is not a directory")
    why = _unsafe_mode(st)
    if why:
        raise CacheSecurityError(str(d), f"is {why}: others could plant code; use a private "
                                 f"directory ({CACHE_ENV}=...) or chmod go-w it")
    return d


def read_cached(path: Path, **verify) -> str | None:
    """The verified text of a cached module, None if there is none; the file is opened once
    (no symbolic link followed) and its owner and mode checked on the open descriptor;
    ``verify``: :func:`verify_file`'s version and kind."""
    check_cache_dir(path.parent)
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        return None
    except OSError as exc:
        if os.path.islink(path):
            raise CacheIntegrityError(str(path), "is a symbolic link: not followed") from None
        raise CacheIntegrityError(str(path), exc.strerror or str(exc)) from None
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise CacheIntegrityError(str(path), "is not a regular file")
        why = _unsafe_mode(st)
        if why:
            raise CacheIntegrityError(str(path), f"is {why}")
        data = fh.read(MAX_MODULE_BYTES + 1)
    if len(data) > MAX_MODULE_BYTES:
        raise CacheIntegrityError(str(path), f"is larger than {MAX_MODULE_BYTES} bytes")
    return verify_file(path, data, **verify)


def _exec(text: str, name: str, path: str) -> ModuleType:
    mod = ModuleType(name)
    exec(compile(text, path, "exec"), mod.__dict__)
    return mod


_LOADED: dict[Path, ModuleType] = {}


def load_verified(text: str, path: Path) -> ModuleType:
    """A cached module's verified text (:func:`read_cached`) compiled, kept per path."""
    mod = _exec(text, f"drillrivet_generated_{path.stem}", str(path))
    _LOADED[path] = mod
    return mod


_SHIPPED: dict[str, ModuleType] = {}


def _shipped(mod_name: str, hashes: dict | None = None, **verify) -> ModuleType:
    """A committed module, imported once its hash is the committed one (``hashes``, default
    drillrivet/generated/__init__.py's SHA256; checked once per process)."""
    hit = _SHIPPED.get(mod_name)
    if hit is not None:
        return hit
    if hashes is None:
        from drillrivet.generated import SHA256 as hashes

    full = f"drillrivet.generated.{mod_name}"
    spec = importlib.util.find_spec(full)
    if spec is None or not spec.origin:
        raise CacheIntegrityError(full, "the committed module is missing")
    with open(spec.origin, "rb") as fh:
        data = fh.read(MAX_MODULE_BYTES + 1)
    verify_file(spec.origin, data, expected=hashes.get(mod_name, ""), **verify)
    mod = importlib.import_module(full)
    _SHIPPED[mod_name] = mod
    return mod


def find_module(machine: Machine) -> ModuleType:
    """The generated module for the machine's structure, verified before it is imported
    (:func:`verify_file`); :class:`NotDerivedError` if there is none,
    :class:`CacheIntegrityError` (a NotDerivedError: derive again) if a cached one fails the
    check, :class:`CacheSecurityError` if the cache directory is unsafe."""
    from drillrivet.generated import MODULES

    key = machine.structure_key()
    if key in MODULES:
        mod = _shipped(MODULES[key][0])
    else:
        path = cache_file(machine)
        mod = _LOADED.get(path)
        if mod is None:
            text = read_cached(path)
            if text is None:
                raise NotDerivedError(f"no generated module for machine {machine.name!r} (structure "
                                      f"{key}) yet: run `drillrivet derive {machine.source or 'MACHINE.yaml'}`")
            mod = load_verified(text, path)
    if mod.STRUCTURE != machine.structure() or getattr(mod, "CODEGEN_VERSION", None) != CODEGEN_VERSION:
        raise CacheIntegrityError(mod.__name__, "derived for another structure or generator version; "
                                  f"derive {machine.name!r} again")
    return mod


@dataclass(frozen=True, eq=False)
class Kinematics:
    """A machine bound to its generated module: parameters, outputs, the free axis."""

    machine: Machine
    module: ModuleType
    params: dict
    #: every axis whose limits are checked (machine.checked_axes), internal names
    checked: tuple[str, ...]
    #: rotary axes among them
    rotary: frozenset
    free_axis: str
    free_vector: np.ndarray


_CACHE: "weakref.WeakKeyDictionary[Machine, Kinematics]" = weakref.WeakKeyDictionary()


def kinematics(machine: Machine) -> Kinematics:
    """The machine's :class:`Kinematics` (cached per machine object; a Machine is immutable).

    Checks the derived compatibility condition of the geometry (the opposed tool's tip can lie
    on the tool axis: seed 000's coaxial assumption, Eq. 15): a :class:`DescriptionError`.
    """
    hit = _CACHE.get(machine)
    if hit is not None:
        return hit
    mod = find_module(machine)
    params = machine.flat_parameters()
    for expr, value in mod.compatibility(params):
        if abs(value) > COMPAT_TOL:
            raise DescriptionError(
                "opposed_tool", f"the opposed tool cannot reach the tool axis: {expr} = {value:.6g} mm, "
                "the closed form requires 0 (the coaxial assumption of seed 000's Eq. 15)", machine.source)
    kin = Kinematics(machine, mod, params, machine.checked_axes, frozenset(machine.rotary_axes),
                     mod.FREE_AXIS, np.asarray(mod.FREE_VECTOR, float))
    _CACHE[machine] = kin
    return kin
